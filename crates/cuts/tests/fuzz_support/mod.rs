//! Shared pieces of the proptest "fuzz" harnesses: edits that damage a valid file, and number
//! texts that readers find hard.

#![allow(dead_code)]

use proptest::prelude::*;

/// One edit of a text, at positions taken modulo its length (in chars).
#[derive(Debug, Clone)]
pub enum Edit {
    Insert(usize, String),
    Delete(usize, usize),
    Replace(usize, usize, String),
    Truncate(usize),
    /// Copies a stretch of the text to another place (duplicated lines, blocks).
    Duplicate(usize, usize, usize),
    /// Swaps two lines.
    SwapLines(usize, usize),
}

/// Texts that are hard for readers: huge, tiny, non-finite, negative, malformed numbers, quotes,
/// brackets, separators and non-ASCII.
pub fn nasty_piece() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("1e999".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("NaN".to_string()),
        Just("--undefined--".to_string()),
        Just("-0".to_string()),
        Just("0".to_string()),
        Just("999999999999".to_string()),
        Just("18446744073709551616".to_string()),
        Just("1e-320".to_string()),
        Just("0.5".to_string()),
        Just("\"".to_string()),
        Just("\"\"".to_string()),
        Just("<".to_string()),
        Just(">".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just("{".to_string()),
        Just("}".to_string()),
        Just(",".to_string()),
        Just("!".to_string()),
        Just("#".to_string()),
        Just("\n".to_string()),
        Just("\r\n".to_string()),
        Just("\t".to_string()),
        Just(" ".to_string()),
        Just("\u{feff}".to_string()),
        Just("é".to_string()),
        Just("ɑː".to_string()),
        Just("\u{0}".to_string()),
        any::<f64>().prop_map(|f| f.to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        "[a-zA-Z0-9_#@:]{0,6}",
    ]
}

/// An edit of a text.
pub fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), nasty_piece()).prop_map(|(p, s)| Edit::Insert(p, s)),
        (any::<usize>(), 0usize..20).prop_map(|(p, n)| Edit::Delete(p, n)),
        (any::<usize>(), 0usize..8, nasty_piece()).prop_map(|(p, n, s)| Edit::Replace(p, n, s)),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 0usize..200, any::<usize>())
            .prop_map(|(p, n, to)| Edit::Duplicate(p, n, to)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
    ]
}

/// Applies the edits, one after another.
pub fn mutate(seed: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = seed.chars().collect();
    for e in edits {
        let len = chars.len();
        let at = |p: usize| if len == 0 { 0 } else { p % (len + 1) };
        match e {
            Edit::Insert(p, s) => {
                let p = at(*p);
                chars.splice(p..p, s.chars());
            }
            Edit::Delete(p, n) => {
                let p = at(*p);
                let end = (p + n).min(len);
                chars.drain(p..end);
            }
            Edit::Replace(p, n, s) => {
                let p = at(*p);
                let end = (p + n).min(len);
                chars.splice(p..end, s.chars());
            }
            Edit::Truncate(p) => chars.truncate(at(*p)),
            Edit::Duplicate(p, n, to) => {
                let p = at(*p);
                let end = (p + n).min(len);
                let piece: Vec<char> = chars[p..end].to_vec();
                let to = at(*to);
                chars.splice(to..to, piece);
            }
            Edit::SwapLines(a, b) => {
                let text: String = chars.iter().collect();
                let mut lines: Vec<&str> = text.split('\n').collect();
                let n = lines.len();
                lines.swap(a % n, b % n);
                chars = lines.join("\n").chars().collect();
            }
        }
    }
    chars.into_iter().collect()
}

/// The fixtures of one extension, as extra seeds (none when the folder is missing).
pub fn fixtures(ext: &str) -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<(std::path::PathBuf, String)> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some(ext))
        .filter_map(|p| {
            let bytes = std::fs::read(&p).ok()?;
            let text = xsheet_cuts::decode_text(&bytes).ok()?;
            Some((p, text))
        })
        .collect();
    out.sort();
    out.into_iter().map(|(_, t)| t).collect()
}
