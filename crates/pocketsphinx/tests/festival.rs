//! Alignment of self-made speech whose phone timings are exact: Festival's HTS voice says each
//! fixture sentence and writes where every phone is (`utt.save.segs`). PocketSphinx, given the
//! transcript, must land most boundaries within 20 ms of Festival's.

use std::path::PathBuf;

use xsheet_core::{Phone, PhoneCut};
use xsheet_cuts::{read_file, ReadOptions};
use xsheet_pocketsphinx::{Audio, PhonemeSource, PocketSphinx, Recognizer};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

/// Boundaries between different phones, pauses included.
fn boundaries(cuts: &[PhoneCut]) -> Vec<f64> {
    cuts.windows(2)
        .filter(|w| w[0].phone != w[1].phone)
        .map(|w| w[0].end)
        .collect()
}

#[test]
fn festival_fixtures_align_within_20_ms() {
    let mut sphinx = match PocketSphinx::new(Recognizer::Words) {
        Ok(s) => s,
        Err(e) => panic!("PocketSphinx is part of the build (tools/setup installs it): {e}"),
    };
    let mut total = 0usize;
    let mut within = 0usize;
    for (name, text) in [
        ("movie", "Would you like to see a movie with me"),
        ("love", "I love you"),
        ("tom", "He hit tom with the ball"),
        ("apple", "Hide the apple"),
    ] {
        let audio = xsheet_decode::read_all_16k(fixture(&format!("{name}.wav"))).expect("wav");
        let samples = audio.quantized();
        let cuts = sphinx
            .cuts(
                Audio {
                    samples: &samples,
                    path: None,
                },
                Some(text),
            )
            .expect("aligns");
        let truth = read_file(
            &fixture(&format!("{name}.segs")),
            None,
            &ReadOptions::default(),
        )
        .expect("segs")
        .cuts;
        // The same words: every one aligned, in order.
        let words: Vec<String> = cuts.words.iter().map(|w| w.word.to_lowercase()).collect();
        let want: Vec<String> = text.split_whitespace().map(str::to_lowercase).collect();
        assert_eq!(words, want, "{name}");
        // Dictionary and Festival pronunciations differ a little (ax/ah), so compare boundaries.
        let fold = |p: Phone| if p == Phone::Ax { Phone::Ah } else { p };
        let fold_all = |c: &[PhoneCut]| -> Vec<PhoneCut> {
            c.iter()
                .map(|c| PhoneCut::new(fold(c.phone), c.start, c.end))
                .collect()
        };
        let hyp = boundaries(&fold_all(&cuts.phones));
        for b in boundaries(&fold_all(&truth.phones)) {
            total += 1;
            if hyp.iter().any(|h| (h - b).abs() <= 0.020) {
                within += 1;
            }
        }
    }
    let share = within as f64 / total as f64;
    eprintln!(
        "Festival fixtures: {within} of {total} boundaries within 20 ms ({:.1}%)",
        100.0 * share
    );
    assert!(share > 0.6, "{within} of {total}");
}

#[test]
fn silence_and_empty_audio_give_rest_not_errors() {
    let mut sphinx = PocketSphinx::new(Recognizer::Words).expect("model");
    let empty = sphinx
        .cuts(
            Audio {
                samples: &[],
                path: None,
            },
            None,
        )
        .expect("empty is fine");
    assert!(empty.phones.is_empty());
    let quiet = vec![0.0f32; 16_000];
    let cuts = sphinx
        .cuts(
            Audio {
                samples: &quiet,
                path: None,
            },
            None,
        )
        .expect("silence is fine");
    assert!(
        cuts.phones.iter().all(|c| c.phone == Phone::Pau),
        "{cuts:?}"
    );
    assert!((cuts.duration() - 1.0).abs() < 1e-6);
}
