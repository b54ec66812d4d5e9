//! A file's cuts do not depend on what the same ears heard before: a reused source gives what
//! a fresh one gives (PocketSphinx carried its Gaussian selection from one utterance to the
//! next, which moved boundaries by a frame).

use std::path::PathBuf;

use xsheet_pipeline::{Ears, EarsOptions, RecognizerName};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.wav"))
}

#[test]
fn reused_ears_give_what_fresh_ones_give() {
    let options = EarsOptions {
        recognizer: RecognizerName::Words,
        ..EarsOptions::default()
    };
    let sentences = [
        ("apple", "Hide the apple"),
        ("love", "I love you"),
        ("tom", "He hit tom with the ball"),
        ("movie", "Would you like to see a movie with me"),
    ];
    for aligned in [true, false] {
        let mut reused = Ears::new(&options).expect("ears");
        for (name, text) in sentences {
            let text = aligned.then_some(text);
            let mut fresh = Ears::new(&options).expect("ears");
            let want = fresh.cuts_of_file(&fixture(name), text).cuts.expect("cuts");
            let got = reused
                .cuts_of_file(&fixture(name), text)
                .cuts
                .expect("cuts");
            assert_eq!(got, want, "{name}, aligned: {aligned}");
        }
    }
}
