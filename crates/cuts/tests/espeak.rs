//! eSpeak NG's own output for the fixture sentences: its mnemonics (`-x`) and its IPA (`--ipa`)
//! are two independent spellings of one pronunciation, so our two tables must read them to the
//! same phones; and the phones must be close to Festival's for the same sentence.

use std::path::PathBuf;

use xsheet_core::phoneset::transcribe;
use xsheet_core::{Alphabet, Phone};
use xsheet_cuts::{read_file, ReadOptions};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

fn flat(words: Vec<Vec<Phone>>) -> Vec<Phone> {
    words.into_iter().flatten().collect()
}

/// Edit distance between two phone strings.
fn distance(a: &[Phone], b: &[Phone]) -> usize {
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, x) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, y) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(x != y)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[test]
fn mnemonics_and_ipa_agree_and_match_festival() {
    for name in ["movie", "love", "tom", "apple"] {
        let x = std::fs::read_to_string(fixture(&format!("{name}.espeak.txt"))).expect("espeak");
        let ipa = std::fs::read_to_string(fixture(&format!("{name}.ipa.txt"))).expect("ipa");
        let from_x =
            flat(transcribe(Alphabet::Espeak, &x).unwrap_or_else(|e| panic!("{name}: {e}")));
        let from_ipa =
            flat(transcribe(Alphabet::Ipa, &ipa).unwrap_or_else(|e| panic!("{name}: {e}")));
        assert_eq!(from_x, from_ipa, "{name}: -x and --ipa");
        let festival: Vec<Phone> = read_file(
            &fixture(&format!("{name}.segs")),
            None,
            &ReadOptions::default(),
        )
        .expect("segs")
        .cuts
        .phones
        .iter()
        .map(|c| c.phone)
        .filter(|p| *p != Phone::Pau)
        .collect();
        // Two engines, two lexicons: they may differ on a reduced vowel or two, not more.
        let d = distance(&from_x, &festival);
        assert!(
            d * 5 <= festival.len(),
            "{name}: eSpeak {from_x:?} vs Festival {festival:?}: {d} edits"
        );
    }
}
