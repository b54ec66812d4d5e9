//! Scoring on the hand-labelled development corpus `../shared/corpora/timit-dev` (or the directory
//! named by `XSHEET_TIMIT_DEV`). Each test skips, saying so, where the corpus is absent: it is
//! never copied into the repository.

use std::path::PathBuf;

use xsheet_core::{Phone, PhoneCut};
use xsheet_eval::metrics::shift_boundaries;
use xsheet_eval::{all_pause, Corpus, Reference, Scores, Timing};

fn corpus_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("XSHEET_TIMIT_DEV") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpora/timit-dev"),
    };
    if dir.is_dir() {
        Some(dir)
    } else {
        println!(
            "skipped: no timit-dev corpus at {} (set XSHEET_TIMIT_DEV to its directory)",
            dir.display()
        );
        None
    }
}

/// Every utterance with its hand labels.
fn load() -> Option<Vec<(xsheet_eval::Utterance, Reference)>> {
    let corpus = Corpus::open(corpus_dir()?).expect("the corpus opens");
    Some(
        corpus
            .utterances()
            .iter()
            .map(|u| (u.clone(), u.load().expect("the hand labels read")))
            .collect(),
    )
}

/// Scores every utterance with the hypothesis `make` builds from its reference phones.
fn score_all(
    refs: &[(xsheet_eval::Utterance, Reference)],
    make: impl Fn(&[PhoneCut]) -> Vec<PhoneCut>,
) -> Scores {
    let mut scores = Scores::new();
    for (u, r) in refs {
        let timing = Timing {
            audio_seconds: r.wav.duration_secs(),
            processing_seconds: 0.0,
        };
        let hyp = make(&r.cuts.phones);
        scores
            .add(&u.id, &u.speaker, &r.cuts.phones, &hyp, timing)
            .expect("scores");
    }
    scores
}

#[test]
fn corpus_loads_through_the_timit_reader() {
    let Some(refs) = load() else { return };
    assert_eq!(refs.len(), 80);
    let speakers: std::collections::BTreeSet<&str> =
        refs.iter().map(|(u, _)| u.speaker.as_str()).collect();
    assert_eq!(speakers.len(), 8);
    assert!(speakers.contains("dr1-fvmh0"));
    let audio: f64 = refs.iter().map(|(_, r)| r.wav.duration_secs()).sum();
    assert!((audio - 240.0).abs() < 5.0, "{audio} s of audio");
    for (u, r) in &refs {
        assert_eq!(r.wav.sample_rate, 16_000, "{}", u.id);
        assert!(!r.cuts.words.is_empty(), "{}", u.id);
        assert!(
            r.transcript.chars().next().is_some_and(char::is_alphabetic),
            "{}: {:?}",
            u.id,
            r.transcript
        );
        // Seconds, not samples: the labels end near the end of the audio.
        let end = r.cuts.duration();
        assert!(
            (end - r.wav.duration_secs()).abs() < 0.05,
            "{}: {end}",
            u.id
        );
    }
    // She had your dark suit...: h# sh iy hv ae dcl | y ...; the closure before y (no stop after
    // it) stands for its own d, and kcl before s likewise for k.
    let (_, sa1) = refs
        .iter()
        .find(|(u, _)| u.id == "dr1-fvmh0_sa1")
        .expect("sa1");
    let names: Vec<&str> = sa1.cuts.phones.iter().map(|c| c.phone.name()).collect();
    assert_eq!(
        &names[..12],
        ["pau", "sh", "iy", "hh", "ae", "d", "y", "ih", "d", "aa", "k", "s"]
    );
    // dcl + d join: the d of "dark" starts where its closure does.
    assert!((sa1.cuts.phones[8].start - 0.986938).abs() < 1e-9);
    assert_eq!(
        sa1.transcript,
        "She had your dark suit in greasy wash water all year."
    );
}

#[test]
fn hand_labels_against_themselves_score_perfectly() {
    let Some(refs) = load() else { return };
    let scores = score_all(&refs, <[PhoneCut]>::to_vec);
    print!("{}", scores.table());
    let all = scores.overall();
    assert_eq!(all.utterances, 80);
    assert_eq!(all.phones.errors(), 0);
    assert_eq!(all.phones.rate(), Some(0.0));
    // Counted independently from the raw .phn files: labels other than h#, pau, epi and q, less
    // the closures that join the stop after them; and the changes of folded label (2658 when q
    // is read as a pause; 2615 with q read as the vowel beside it, where it has one).
    assert_eq!(all.phones.reference, 2500);
    assert_eq!(all.boundaries.reference, 2615);
    assert_eq!(all.boundaries.accuracy_20ms(), Some(1.0));
    assert_eq!(all.boundaries.accuracy_50ms(), Some(1.0));
    assert_eq!(all.keyframes.accuracy(), Some(1.0));
    for (speaker, c) in scores.speakers() {
        assert_eq!(c.utterances, 10, "{speaker}");
        assert_eq!(c.phones.errors(), 0, "{speaker}");
    }
    let json = scores.to_json();
    assert_eq!(json["overall"]["phones"]["per"], 0.0);
    assert_eq!(json["speakers"].as_array().map(Vec::len), Some(8));
    assert_eq!(json["utterances"].as_array().map(Vec::len), Some(80));
}

/// TIMIT's vowel labels (its documentation's vowel table).
const TIMIT_VOWELS: [&str; 20] = [
    "iy", "ih", "eh", "ey", "ae", "aa", "aw", "ay", "ah", "ao", "oy", "ow", "uh", "uw", "ux", "er",
    "ax", "ix", "axr", "ax-h",
];

#[test]
fn all_silence_scores_the_share_of_silence_frames() {
    let Some(refs) = load() else { return };
    let scores = score_all(&refs, all_pause);
    let all = scores.overall();
    // Independent truth: the frames whose centre falls in a silence label of the raw .phn files
    // (h#, pau, epi, and a q with no vowel label on either side, which our folding reads as a
    // pause).
    let mut silent = 0u64;
    let mut frames = 0u64;
    for (u, _) in &refs {
        let text = std::fs::read_to_string(&u.phn).expect("reads");
        let spans: Vec<(f64, f64, &str)> = text
            .lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                Some((
                    f.first()?.parse().ok()?,
                    f.get(1)?.parse().ok()?,
                    *f.get(2)?,
                ))
            })
            .collect();
        let end = spans.last().map_or(0.0, |s| s.1);
        let mut k = 0u64;
        while (k as f64 + 0.5) * 0.01 < end {
            let t = (k as f64 + 0.5) * 0.01;
            let at = spans.iter().position(|s| s.0 <= t && t < s.1);
            let label = at.map_or("h#", |i| spans[i].2);
            let vowel_beside = at.is_some_and(|i| {
                [i.checked_sub(1), Some(i + 1)]
                    .into_iter()
                    .flatten()
                    .filter_map(|j| spans.get(j))
                    .any(|s| TIMIT_VOWELS.contains(&s.2))
            });
            silent +=
                u64::from(matches!(label, "h#" | "pau" | "epi") || (label == "q" && !vowel_beside));
            frames += 1;
            k += 1;
        }
    }
    assert_eq!(all.keyframes.frames, frames);
    assert_eq!(all.keyframes.matched, silent);
    assert_eq!(all.keyframes.accuracy(), all.keyframes.rest_share());
    // A hypothesis of silence has no phones and no boundaries.
    assert_eq!(all.phones.rate(), Some(1.0));
    assert_eq!(all.boundaries.within_50ms, 0);
    println!(
        "all-silence baseline: keyframe accuracy {:.2}% ({} of {} frames)",
        100.0 * all.keyframes.accuracy().unwrap_or(0.0),
        all.keyframes.matched,
        all.keyframes.frames
    );
}

#[test]
fn shifted_hand_labels_meet_the_tolerances() {
    let Some(refs) = load() else { return };
    let at = |shift: f64| score_all(&refs, |c| shift_boundaries(c, shift)).overall();
    let s15 = at(0.015);
    assert_eq!(s15.boundaries.accuracy_20ms(), Some(1.0));
    assert_eq!(s15.phones.errors(), 0);
    let s30 = at(0.030);
    assert_eq!(s30.boundaries.accuracy_50ms(), Some(1.0));
    // With real speech a 30 ms shift can land within 20 ms of the next boundary (bursts and flaps
    // are shorter than 50 ms), so within-20 ms is small but not zero; the synthetic test in
    // metrics.rs checks the exact 0%. (About a quarter here.)
    let w20 = s30.boundaries.accuracy_20ms().unwrap_or(1.0);
    assert!(w20 < 0.5, "{w20}");
    let s60 = at(0.060);
    println!(
        "boundaries of the hand labels shifted by 15 / 30 / 60 ms: within 20 ms {:.1}% / {:.1}% / {:.1}%, \
         within 50 ms {:.1}% / {:.1}% / {:.1}%; keyframe accuracy {:.1}% / {:.1}% / {:.1}%",
        100.0 * s15.boundaries.accuracy_20ms().unwrap_or(0.0),
        100.0 * w20,
        100.0 * s60.boundaries.accuracy_20ms().unwrap_or(0.0),
        100.0 * s15.boundaries.accuracy_50ms().unwrap_or(0.0),
        100.0 * s30.boundaries.accuracy_50ms().unwrap_or(0.0),
        100.0 * s60.boundaries.accuracy_50ms().unwrap_or(0.0),
        100.0 * s15.keyframes.accuracy().unwrap_or(0.0),
        100.0 * s30.keyframes.accuracy().unwrap_or(0.0),
        100.0 * s60.keyframes.accuracy().unwrap_or(0.0),
    );
    // Sanity: silence is where the corpus says it is.
    let pauses = refs
        .iter()
        .flat_map(|(_, r)| &r.cuts.phones)
        .filter(|c| c.phone == Phone::Pau)
        .count();
    assert!(pauses >= 160);
}
