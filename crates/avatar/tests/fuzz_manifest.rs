//! Fuzzing the avatar package loader with proptest: arbitrary text, soups of TOML and manifest
//! tokens, and damaged copies of real manifests, first through the manifest parser alone
//! (`manifest::parse`), then as the `avatar.toml` of a small valid package through
//! `Avatar::load`, must give `Ok` or an error that names the file (the manifest, with its line,
//! or the image at fault), never a panic; what parses must write and parse back the same. More
//! cases: `PROPTEST_CASES=3000 cargo test -p xsheet-avatar --test fuzz_manifest`.

// Test helpers may unwrap: a failure is the test failing.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use xsheet_avatar::draw::face;
use xsheet_avatar::manifest::{self, MANIFEST};
use xsheet_avatar::{Avatar, Png};
use xsheet_core::Error;

/// The package folder the parser is told about (it need not exist).
const DIR: &str = "pkg";

/// Parses `text` as `pkg/avatar.toml` and checks what comes out: an error is a parse error that
/// names the manifest and the line; a manifest writes and parses back the same.
fn check_parse(text: &str) -> Option<manifest::Manifest> {
    let dir = Path::new(DIR);
    let file = dir.join(MANIFEST);
    let m = match manifest::parse(text, dir, &file) {
        Ok(m) => m,
        Err(e) => {
            let message = e.to_string();
            assert!(matches!(e, Error::Parse { .. }), "not a parse error: {e:?}");
            assert!(
                message.starts_with("pkg/avatar.toml:"),
                "unnamed error: {message}"
            );
            let line = e.location().and_then(|l| l.line);
            assert!(
                line.is_some_and(|l| l >= 1 && l <= text.matches('\n').count() + 1),
                "no line, or a line not in the text, in '{message}' for {text:?}"
            );
            assert!(message.len() > 25, "vague error: {message}");
            return None;
        }
    };
    assert_eq!(m.keys.len(), 8);
    assert_eq!(m.strips.len(), 28);
    assert!(m
        .keys
        .iter()
        .chain(&m.strips)
        .chain(&m.eyes)
        .all(|p| p.starts_with(dir)));
    assert!(!m.name.is_empty());
    let map = m.keymap().unwrap();
    for (phone, spec) in &m.phones {
        assert_eq!(map.spec(*phone), *spec, "{phone} in {text:?}");
    }
    let written = manifest::write(&m.name, m.description.as_deref(), m.size, &m.phones, true);
    let back = manifest::parse(&written, dir, &file)
        .unwrap_or_else(|e| panic!("wrote what it cannot parse: {e}\n{written}\nfrom {text:?}"));
    assert_eq!(back.name, m.name, "{written}");
    assert_eq!(back.description, m.description, "{written}");
    assert_eq!(back.size, m.size, "{written}");
    assert_eq!(back.phones, m.phones, "{written}");
    Some(m)
}

/// A small valid package (24×24, with glances) in a temporary folder of its own.
fn package(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xsheet-avatar-fuzz-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    face::avatar(24).unwrap().save(&dir, Png::Fast).unwrap();
    dir
}

/// [`check_parse`], then `text` as the manifest of the package in `dir` through
/// `Avatar::load`: an error names a file of the package; an avatar is what the manifest says.
fn check_load(dir: &Path, text: &str) {
    let parsed = check_parse(text);
    std::fs::write(dir.join(MANIFEST), text).unwrap();
    match Avatar::load(dir) {
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.starts_with(&format!("{}/", dir.display())),
                "error that does not name a file of the package: {message}"
            );
            assert!(
                message.len() > dir.as_os_str().len() + 20,
                "vague: {message}"
            );
        }
        Ok(a) => {
            let m = parsed.unwrap_or_else(|| panic!("loaded what does not parse: {text:?}"));
            assert_eq!(a.name(), m.name);
            assert_eq!(a.size(), m.size);
            assert_eq!(a.phone_overrides(), &m.phones[..]);
        }
    }
}

fn models(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/avatars")
        .join(name)
        .join(MANIFEST);
    std::fs::read_to_string(path).unwrap()
}

/// Manifests that use every table, at the sizes of the package the loading tests use.
const RICH: &str = r#"# Every table of FORMAT.md, files at their default places.
format = 1
name = "rich"
description = "  every table  "
size = [24, 24]

[phones]
ay = "8>3"
l = "7/3"
uw = "6"
pau = "1"

[keys]
3 = "keys/3.png"
"8" = "./keys/8.png"

[strips]
"2-8" = "strips/2-8.png"
1-2 = "strips/1-2.png"

[eyes]
love = "eyes/love.png"
open = "eyes/open.png"
glance-left = "eyes/glance-left.png"
"#;

const INLINE: &str = "format = 1\nname = 'inline'\nsize = [ 24 , 24 ]\nphones = { m = \"2\", \"w\" = \"6\" }\nkeys = { 1 = \"keys/1.png\" }\neyes.half = \"eyes/half.png\"\n";

/// The real manifests, the small package's own, and the rich ones.
fn seeds() -> &'static [String] {
    static SEEDS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let default = models("default");
        let horsie = models("horsie");
        let small = manifest::write("small", None, (24, 24), &[], true);
        let at24 = |t: &str| t.replace("[256, 256]", "[24, 24]");
        vec![
            at24(&default),
            at24(&horsie),
            default,
            small,
            RICH.to_string(),
            INLINE.to_string(),
        ]
    })
}

/// Pieces of TOML and of manifests that parsers find hard.
const TOKENS: &[&str] = &[
    "format",
    "name",
    "description",
    "size",
    "[phones]",
    "[keys]",
    "[strips]",
    "[eyes]",
    "[[keys]]",
    "[phones.aa]",
    "colour",
    "aa",
    "AA1",
    "Aa0",
    "pau",
    "zh",
    "qq",
    "1",
    "01",
    "+1",
    "8",
    "9",
    "0",
    "-1",
    "1-2",
    "01-2",
    "2-1",
    "8-8",
    "1-9",
    "glance-left",
    "open",
    "happy",
    "love",
    "=",
    " = ",
    ".",
    ",",
    "[",
    "]",
    "{",
    "}",
    "[24, 24]",
    "[0, 24]",
    "[4096, 4096]",
    "[4097, 1]",
    "[24]",
    "[24, 24, 24]",
    "4294967296",
    "-0",
    "1e3",
    "inf",
    "nan",
    "0x10",
    "1979-05-27T07:32:00Z",
    "true",
    "\"\"",
    "\" \"",
    "\"8>3\"",
    "\"7/3\"",
    "\">\"",
    "\"/\"",
    "\"8>\"",
    "\"9\"",
    "\"keys/1.png\"",
    "\"./keys/2.png\"",
    "\"strips/1-2.png\"",
    "\"eyes/open.png\"",
    "\"keys\"",
    "\"avatar.toml\"",
    "\"../x.png\"",
    "\"/etc/passwd\"",
    "\"a\\\\b.png\"",
    "\"keys//1.png\"",
    "\"\\u0000\"",
    "'",
    "'''",
    "\"\"\"",
    "\"",
    "\\",
    "#",
    "é",
    "\u{feff}",
    "\u{0}",
    "\r",
    "\t",
];

const GAPS: &[&str] = &[" ", "", "\n", "\r\n", "\n\n", "\t"];

fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec(
        (prop::sample::select(TOKENS), prop::sample::select(GAPS)),
        0..60,
    )
    .prop_map(|parts| parts.into_iter().flat_map(|(t, g)| [t, g]).collect())
}

/// One damage done to a manifest, at positions taken modulo its length (in chars).
#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, &'static str),
    InsertChar(usize, char),
    Delete(usize, usize),
    /// Replaces what follows an `=` on its line.
    Value(usize, &'static str),
    /// Adds a line `key = value` at the end, or after the `n`th line.
    Line(usize, &'static str, &'static str),
    Truncate(usize),
    Duplicate(usize, usize, usize),
    SwapLines(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let token = prop::sample::select(TOKENS);
    prop_oneof![
        1 => (any::<usize>(), token.clone()).prop_map(|(p, t)| Edit::Insert(p, t)),
        1 => (any::<usize>(), any::<char>()).prop_map(|(p, c)| Edit::InsertChar(p, c)),
        1 => (any::<usize>(), 1usize..12).prop_map(|(p, n)| Edit::Delete(p, n)),
        3 => (any::<usize>(), token.clone()).prop_map(|(p, t)| Edit::Value(p, t)),
        3 => (any::<usize>(), token.clone(), token).prop_map(|(p, k, v)| Edit::Line(p, k, v)),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => (any::<usize>(), 0usize..120, any::<usize>())
            .prop_map(|(p, n, to)| Edit::Duplicate(p, n, to)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
    ]
}

fn mutate(seed: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = seed.chars().collect();
    for e in edits {
        let len = chars.len();
        let at = |p: usize| p % (len + 1);
        match e {
            Edit::Insert(p, s) => {
                let p = at(*p);
                chars.splice(p..p, s.chars());
            }
            Edit::InsertChar(p, c) => chars.insert(at(*p), *c),
            Edit::Delete(p, n) => {
                let p = at(*p);
                chars.drain(p..(p + n).min(len));
            }
            Edit::Value(p, s) => {
                let eqs: Vec<usize> = (0..len).filter(|&i| chars[i] == '=').collect();
                if eqs.is_empty() {
                    continue;
                }
                let start = eqs[p % eqs.len()] + 1;
                let end = (start..len).find(|&i| chars[i] == '\n').unwrap_or(len);
                chars.splice(start..end, format!(" {s}").chars());
            }
            Edit::Line(p, k, v) => {
                let text: String = chars.iter().collect();
                let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
                let n = lines.len();
                lines.insert(p % (n + 1), format!("{k} = {v}"));
                chars = lines.join("\n").chars().collect();
            }
            Edit::Truncate(p) => chars.truncate(at(*p)),
            Edit::Duplicate(p, n, to) => {
                let p = at(*p);
                let piece: Vec<char> = chars[p..(p + n).min(len)].to_vec();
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

/// 256 cases (or `PROPTEST_CASES`); loading a package is slower, so those tests take a quarter.
fn config(share: u32) -> ProptestConfig {
    let cases: u32 = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(256);
    ProptestConfig {
        cases: (cases / share).max(1),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(1))]

    #[test]
    fn arbitrary_text_parses_or_names_the_line(text in "\\PC{0,400}") {
        check_parse(&text);
    }

    #[test]
    fn token_soup_parses_or_names_the_line(text in token_soup()) {
        check_parse(&text);
    }

    #[test]
    fn damaged_manifests_parse_or_name_the_line(
        seed in 0usize..6,
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        check_parse(&mutate(&seeds()[seed], &edits));
    }

    #[test]
    fn deep_nesting_parses_or_names_the_line(
        depth in 0usize..3000,
        key in prop::sample::select(vec!["size", "phones", "colour"]),
        table in any::<bool>(),
    ) {
        let value = if table {
            format!("{}1{}", "{a = ".repeat(depth), "}".repeat(depth))
        } else {
            format!("{}{}", "[".repeat(depth), "]".repeat(depth))
        };
        check_parse(&format!("format = 1\nname = \"x\"\n{key} = {value}\n"));
    }
}

proptest! {
    #![proptest_config(config(4))]

    #[test]
    fn damaged_manifests_load_or_name_the_file(
        seed in 0usize..6,
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
        let dir = DIR.get_or_init(|| package("damaged"));
        check_load(dir, &mutate(&seeds()[seed], &edits));
    }

    #[test]
    fn token_soup_loads_or_names_the_file(text in token_soup()) {
        static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
        let dir = DIR.get_or_init(|| package("soup"));
        check_load(dir, &format!("format = 1\nname = \"x\"\nsize = [24, 24]\n{text}"));
    }
}

/// Every seed parses, the small ones load, and each cut off at every character fails cleanly.
#[test]
fn seeds_parse_and_every_truncation_is_named() {
    let dir = package("truncated");
    for (i, seed) in seeds().iter().enumerate() {
        assert!(check_parse(seed).is_some(), "{seed}");
        if i != 2 {
            Avatar::load(&{
                std::fs::write(dir.join(MANIFEST), seed).unwrap();
                dir.clone()
            })
            .unwrap();
        }
        for (n, _) in seed.char_indices() {
            check_parse(&seed[..n]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
