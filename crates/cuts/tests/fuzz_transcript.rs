//! Fuzzing the transcript parser with proptest: arbitrary text and soups of words, tags and
//! punctuation must give `Ok` or a clear error, never a panic; stripping the tags keeps the words
//! and sentence ends; applying to timed words never panics. More cases:
//! `PROPTEST_CASES=100000 cargo test --test fuzz_transcript`.

mod fuzz_support;

use fuzz_support::{edit, mutate};
use proptest::prelude::*;
use xsheet_core::WordCut;
use xsheet_cuts::transcript::{apply_transcript, parse_transcript, strip_tags};

const SEEDS: &[&str] = &[
    "Would you like to see a movie with me <question>?",
    "I am not pleased with you right now <angry>.",
    "I <love> you.",
    "<shrug> Whatever. <bored> Hi! me<scared>, you <suspicious>?! \"don't\" 3.5",
];

fn check(text: &str, timed: &[String]) {
    match parse_transcript(text) {
        Ok(words) => {
            let stripped = strip_tags(text).expect("what parses also strips");
            let plain = parse_transcript(&stripped)
                .unwrap_or_else(|e| panic!("stripped text does not parse: {e}\n{stripped:?}"));
            let key = |w: &[xsheet_cuts::transcript::TranscriptWord]| {
                w.iter()
                    .map(|w| (w.word.clone(), w.sentence_end))
                    .collect::<Vec<_>>()
            };
            assert_eq!(key(&plain), key(&words), "{text:?} -> {stripped:?}");
            assert!(plain.iter().all(|w| w.emotion.is_none()), "{stripped:?}");
        }
        Err(e) => {
            let message = e.to_string();
            assert!(message.starts_with("line "), "{message}");
            assert!(strip_tags(text).is_err());
        }
    }
    let mut cuts: Vec<WordCut> = timed
        .iter()
        .enumerate()
        .map(|(i, w)| WordCut::new(w.clone(), i as f64, i as f64 + 0.5))
        .collect();
    let _ = apply_transcript(&mut cuts, text);
}

fn piece() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "<love>",
            "<confused>",
            "<question>",
            "<shrug>",
            "<angry>",
            "<bored>",
            "<suspicious>",
            "<scared>",
            "<LOVE>",
            "<happy>",
            "</love>",
            "<love",
            "<3",
            "<",
            ">",
            ".",
            "!",
            "?",
            ",",
            "'",
            "-",
            "\"",
            " ",
            "\n",
            "…",
            "don't",
            "3.5",
            "me",
            "you",
            "I",
            "sil",
            "é",
        ])
        .prop_map(str::to_string),
        "[a-z]{1,5}",
    ]
}

fn timed_words() -> impl Strategy<Value = Vec<String>> {
    prop::collection::vec(
        prop_oneof![
            prop::sample::select(vec![
                "me", "you", "I", "<sil>", "[noise]", "sp", "love", "", "don't"
            ])
            .prop_map(str::to_string),
            "[a-z]{1,4}",
        ],
        0..16,
    )
}

proptest! {
    #[test]
    fn arbitrary_text(text in "\\PC{0,300}", timed in timed_words()) {
        check(&text, &timed);
    }

    #[test]
    fn soup(pieces in prop::collection::vec(piece(), 0..40), timed in timed_words()) {
        check(&pieces.concat(), &timed);
        check(&pieces.join(" "), &timed);
    }

    #[test]
    fn damaged(seed in prop::sample::select(SEEDS), edits in prop::collection::vec(edit(), 1..5), timed in timed_words()) {
        check(&mutate(seed, &edits), &timed);
    }
}
