//! Fuzzing the TSV reader with proptest: arbitrary bytes and text, line soups, and damaged valid
//! files must give `Ok` or a clear error, never a panic; what reads must write and read back
//! within a microsecond. More cases: `PROPTEST_CASES=100000 cargo test --test fuzz_tsv`.

mod fuzz_support;

use fuzz_support::{edit, fixtures, mutate, nasty_piece};
use proptest::prelude::*;
use xsheet_core::phoneset::MapOptions;
use xsheet_cuts::tsv::Tsv;
use xsheet_cuts::{decode_text, read_str, CutReader, CutWriter, ReadOptions};

const SAMPLE: &str = "# comment\nstart\tend\tphone\n0\t0.22\tpau\n0.22 0.3 w\n0.3\t0.5\tuh1\n\nstart\tend\tword\n0.22\t0.5\twould you\n";

fn seeds() -> Vec<String> {
    let mut s = vec![SAMPLE.to_string()];
    s.extend(fixtures("tsv"));
    s
}

fn check(text: &str) {
    let _ = Tsv.sniff(text);
    let lenient = ReadOptions {
        map: MapOptions {
            alphabet: None,
            lenient: true,
        },
        ..ReadOptions::default()
    };
    for options in [ReadOptions::default(), lenient] {
        if let Ok(first) = read_str(&Tsv, text, &options) {
            let mut out = Vec::new();
            Tsv.write(&first.cuts, &mut out)
                .unwrap_or_else(|e| panic!("read but cannot write: {e}\n{text:?}"));
            let written = String::from_utf8(out).expect("the writer writes UTF-8");
            let again = read_str(&Tsv, &written, &ReadOptions::default())
                .unwrap_or_else(|e| panic!("wrote what it cannot read: {e}\n{written}"));
            let (a, b) = (&again.cuts, &first.cuts);
            assert_eq!(a.phones.len(), b.phones.len(), "{written}");
            for (x, y) in a.phones.iter().zip(&b.phones) {
                assert_eq!(x.phone, y.phone);
                assert!((x.start - y.start).abs() <= 1e-6 && (x.end - y.end).abs() <= 1e-6);
            }
            assert_eq!(a.words.len(), b.words.len(), "{written}");
        }
    }
}

fn line() -> impl Strategy<Value = String> {
    let field = prop_oneof![
        (0.0f64..5.0).prop_map(|f| format!("{f:.3}")),
        prop::sample::select(vec![
            "pau", "aa", "AY1", "h#", "start", "end", "phone", "word", "#"
        ])
        .prop_map(str::to_string),
        nasty_piece(),
    ];
    prop_oneof![
        Just(String::new()),
        Just("start\tend\tphone".to_string()),
        Just("start end word".to_string()),
        Just("# note".to_string()),
        prop::collection::vec(field, 0..5).prop_map(|f| f.join("\t")),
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
    }

    #[test]
    fn line_soup(lines in prop::collection::vec(line(), 0..40)) {
        check(&lines.join("\n"));
    }

    #[test]
    fn damaged_files(seed in prop::sample::select(seeds()), edits in prop::collection::vec(edit(), 1..6)) {
        check(&mutate(&seed, &edits));
    }
}
