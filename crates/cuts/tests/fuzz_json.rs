//! Fuzzing the JSON reader with proptest: arbitrary bytes and text, random JSON values, cut-shaped
//! objects with hostile values, and damaged valid files must give `Ok` or a clear error, never a
//! panic; what reads must write and read back the same. More cases:
//! `PROPTEST_CASES=100000 cargo test --test fuzz_json`.

mod fuzz_support;

use fuzz_support::{edit, fixtures, mutate, nasty_piece};
use proptest::prelude::*;
use xsheet_cuts::json::{read_full, Json};
use xsheet_cuts::{decode_text, read_str, CutReader, CutWriter, ReadOptions};

const SAMPLE: &str = r#"{
  "alphabet": "arpabet",
  "phones": [
    {"phone": "pau", "start": 0.0, "end": 0.22},
    {"phone": "W", "start": 0.22, "end": 0.29},
    {"phone": "", "start": 0.29, "end": 0.5}
  ],
  "words": [
    {"word": "would", "start": 0.22, "end": 0.29, "emotion": null},
    {"word": "me", "start": 0.29, "end": 0.5, "emotion": "love", "scope": "sentence_end", "sentence_end": true}
  ]
}"#;

fn seeds() -> Vec<String> {
    let mut s = vec![SAMPLE.to_string()];
    s.extend(fixtures("json"));
    s
}

fn check(text: &str) {
    let _ = Json.sniff(text);
    let _ = read_str(&Json, text, &ReadOptions::default());
    if let Ok(first) = read_full(text, &ReadOptions::default()) {
        let mut out = Vec::new();
        Json.write(&first.cuts, &mut out)
            .unwrap_or_else(|e| panic!("read but cannot write: {e}\n{text}"));
        let written = String::from_utf8(out).expect("the writer writes UTF-8");
        let again = read_full(&written, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("wrote what it cannot read: {e}\n{written}"));
        assert_eq!(again.cuts.phones, first.cuts.phones, "{written}");
        assert_eq!(again.cuts.words, first.cuts.words, "{written}");
    }
}

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::Value;
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_map(|f| serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number)),
        any::<i64>().prop_map(|i| Value::Number(i.into())),
        "\\PC{0,8}".prop_map(Value::String),
        prop::sample::select(vec![
            "pau",
            "aa",
            "AY1",
            "h#",
            "love",
            "word",
            "sentence_end"
        ])
        .prop_map(|s| Value::String(s.to_string())),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec(
                (
                    prop::sample::select(vec![
                        "phones",
                        "words",
                        "alphabet",
                        "phone",
                        "word",
                        "start",
                        "end",
                        "emotion",
                        "scope",
                        "sentence_end",
                        "x"
                    ]),
                    inner
                ),
                0..6
            )
            .prop_map(|kv| Value::Object(
                kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
            )),
        ]
    })
}

/// A number as JSON text, including texts that are not JSON numbers.
fn number_text() -> impl Strategy<Value = String> {
    prop_oneof![
        (0.0f64..3.0).prop_map(|f| f.to_string()),
        Just("0".to_string()),
        nasty_piece(),
    ]
}

fn phone_object() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec![
            "pau", "aa", "AY1", "bcl", "b", "", "zz", "ɑː", "\\\"", "\\u0000",
        ]),
        number_text(),
        number_text(),
        any::<bool>(),
    )
        .prop_map(|(p, s, e, extra)| {
            let extra = if extra { ", \"x\": 1" } else { "" };
            format!("{{\"phone\": \"{p}\", \"start\": {s}, \"end\": {e}{extra}}}")
        })
}

fn word_object() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec!["hi", "", " ", "a\\nb", "\\ud800"]),
        number_text(),
        number_text(),
        prop::sample::select(vec!["null", "\"love\"", "\"happy\"", "3", "\"LOVE\""]),
        prop::sample::select(vec![
            "",
            ", \"scope\": \"word\"",
            ", \"scope\": \"sentence_end\"",
            ", \"scope\": 1",
            ", \"sentence_end\": true",
            ", \"sentence_end\": \"yes\"",
        ]),
    )
        .prop_map(|(w, s, e, emo, more)| {
            format!("{{\"word\": \"{w}\", \"start\": {s}, \"end\": {e}, \"emotion\": {emo}{more}}}")
        })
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
        check(&format!("{{\"phones\": [{text}]}}"));
    }

    #[test]
    fn random_json(value in json_value()) {
        check(&value.to_string());
        check(&serde_json::json!({"phones": [value.clone()]}).to_string());
        check(&serde_json::json!({"phones": [], "words": [value]}).to_string());
    }

    #[test]
    fn cut_shaped(phones in prop::collection::vec(phone_object(), 0..12), words in prop::collection::vec(word_object(), 0..6), alphabet in prop::sample::select(vec!["", "\"alphabet\": \"timit\",", "\"alphabet\": null,", "\"alphabet\": \"klingon\",", "\"alphabet\": 7,"])) {
        let text = format!("{{{alphabet}\n\"phones\": [\n{}\n],\n\"words\": [\n{}\n]}}", phones.join(",\n"), words.join(",\n"));
        check(&text);
    }

    #[test]
    fn damaged_files(seed in prop::sample::select(seeds()), edits in prop::collection::vec(edit(), 1..6)) {
        check(&mutate(&seed, &edits));
    }

    #[test]
    fn deep_nesting(depth in 0usize..2000) {
        check(&format!("{{\"phones\": [{}{}]}}", "[".repeat(depth), "]".repeat(depth)));
    }
}
