//! Any text into the transcript parser and onto some timed words: never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use xsheet_core::WordCut;
use xsheet_cuts::transcript::{apply_transcript, parse_transcript, strip_tags};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let parsed = parse_transcript(&text);
    let stripped = strip_tags(&text);
    assert_eq!(parsed.is_ok(), stripped.is_ok());
    let mut words: Vec<WordCut> = ["i", "love", "you", "<sil>", "me"]
        .iter()
        .enumerate()
        .map(|(i, w)| WordCut::new(*w, i as f64, i as f64 + 0.5))
        .collect();
    let _ = apply_transcript(&mut words, &text);
});
