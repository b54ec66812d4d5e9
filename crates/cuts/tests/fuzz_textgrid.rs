//! Fuzzing the TextGrid reader with proptest: arbitrary bytes and text, token soups in Praat's
//! vocabulary, and damaged valid files must give `Ok` or a clear error, never a panic; what reads
//! must write and read back. More cases: `PROPTEST_CASES=100000 cargo test --test fuzz_textgrid`.

mod fuzz_support;

use fuzz_support::{edit, fixtures, mutate, nasty_piece};
use proptest::prelude::*;
use xsheet_core::phoneset::MapOptions;
use xsheet_cuts::textgrid::TextGrid;
use xsheet_cuts::{decode_text, read_str, CutReader, CutWriter, ReadOptions};

const LONG: &str = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = 0.8\ntiers? <exists>\nsize = 2\nitem []:\n    item [1]:\n        class = \"IntervalTier\"\n        name = \"phones\"\n        xmin = 0\n        xmax = 0.8\n        intervals: size = 3\n        intervals [1]:\n            xmin = 0\n            xmax = 0.1\n            text = \"\"\n        intervals [2]:\n            xmin = 0.1\n            xmax = 0.5\n            text = \"ay\"\n        intervals [3]:\n            xmin = 0.5\n            xmax = 0.8\n            text = \"sil\"\n    item [2]:\n        class = \"TextTier\"\n        name = \"words\"\n        xmin = 0\n        xmax = 0.8\n        points: size = 1\n        points [1]:\n            number = 0.3\n            mark = \"I \"\"me\"\"\"\n";

const SHORT: &str = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n0.8\n<exists>\n2\n\"IntervalTier\"\n\"phones\"\n0\n0.8\n2\n0\n0.3\n\"hh\"\n0.3\n0.8\n\"ay\"\n\"IntervalTier\"\n\"words\"\n0\n0.8\n1\n0\n0.8\n\"hi\"\n";

fn seeds() -> Vec<String> {
    let mut s = vec![LONG.to_string(), SHORT.to_string()];
    s.extend(fixtures("TextGrid"));
    s
}

/// Reads with default and with lenient options; when it reads, writing and reading back works.
fn check(text: &str) {
    let _ = TextGrid.sniff(text);
    for options in [
        ReadOptions::default(),
        ReadOptions {
            map: MapOptions {
                alphabet: None,
                lenient: true,
            },
            tier: Some("words".into()),
            word_tier: Some("phones".into()),
            ..ReadOptions::default()
        },
    ] {
        if let Ok(first) = read_str(&TextGrid, text, &options) {
            let mut out = Vec::new();
            TextGrid
                .write(&first.cuts, &mut out)
                .unwrap_or_else(|e| panic!("read but cannot write: {e}\n{text:?}"));
            let written = String::from_utf8(out).expect("the writer writes UTF-8");
            read_str(&TextGrid, &written, &ReadOptions::default())
                .unwrap_or_else(|e| panic!("wrote what it cannot read: {e}\n{written}"));
        }
    }
}

fn praat_token() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("File type = \"ooTextFile\"\n".to_string()),
        Just("Object class = \"TextGrid\"\n".to_string()),
        Just("xmin = ".to_string()),
        Just("xmax = ".to_string()),
        Just("tiers? <exists>\n".to_string()),
        Just("<absent>".to_string()),
        Just("size = ".to_string()),
        Just("item []:\n".to_string()),
        Just("item [1]:\n".to_string()),
        Just("class = \"IntervalTier\"\n".to_string()),
        Just("class = \"TextTier\"\n".to_string()),
        Just("name = \"phones\"\n".to_string()),
        Just("name = \"words\"\n".to_string()),
        Just("intervals: size = ".to_string()),
        Just("points: size = ".to_string()),
        Just("intervals [2]:\n".to_string()),
        Just("text = ".to_string()),
        Just("\"aa\"".to_string()),
        Just("\"\"".to_string()),
        Just("\"a\"\"b\"".to_string()),
        Just("0 ".to_string()),
        Just("1 ".to_string()),
        Just("2 ".to_string()),
        Just("0.5 ".to_string()),
        nasty_piece(),
    ]
}

proptest! {
    #[test]
    fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        if let Ok(text) = decode_text(&bytes) {
            check(&text);
        }
        check(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn arbitrary_text(text in "\\PC{0,400}") {
        check(&text);
        check(&format!("File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n{text}"));
    }

    #[test]
    fn token_soup(tokens in prop::collection::vec(praat_token(), 0..80)) {
        let text = format!(
            "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0 1 <exists> 1 \"IntervalTier\" \"phones\" 0 1 {}",
            tokens.join(" ")
        );
        check(&text);
        check(&tokens.concat());
    }

    #[test]
    fn damaged_files(seed in prop::sample::select(seeds()), edits in prop::collection::vec(edit(), 1..6)) {
        check(&mutate(&seed, &edits));
    }

    #[test]
    fn utf16_of_damaged_files(seed in prop::sample::select(seeds()), edits in prop::collection::vec(edit(), 0..3), big_endian in any::<bool>()) {
        let text = mutate(&seed, &edits);
        let mut bytes = if big_endian { vec![0xFE, 0xFF] } else { vec![0xFF, 0xFE] };
        for u in text.encode_utf16() {
            bytes.extend_from_slice(&if big_endian { u.to_be_bytes() } else { u.to_le_bytes() });
        }
        if let Ok(decoded) = decode_text(&bytes) {
            check(&decoded);
        }
        // An odd byte count or a lone surrogate must be an error, not a panic.
        bytes.pop();
        let _ = decode_text(&bytes);
    }
}
