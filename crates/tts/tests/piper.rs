//! Piper, run for real (the voice and runtime `tools/install-piper` installs; skipped, saying so,
//! without them): its words come back in order with the text's tags; its durations add up to
//! its audio sample for sample; the same text gives the same speech; and its own cuts agree with
//! a forced alignment of its wave (PocketSphinx, which never saw Piper's durations).

use xsheet_tts::piper::{Piper, HOP};
use xsheet_tts::{Engine, Timing};

const SENTENCES: &[&str] = &[
    "Would you like to see a movie with me?",
    "I <love> you.",
    "He hit Tom with the ball.",
    "Hide the apple.",
    "Most of the time, I have 42 cats; they're co-educational!",
    "The quick brown fox jumps over the lazy dog. Then it sleeps.",
];

fn load() -> Option<Piper> {
    match Piper::new() {
        Ok(p) => Some(p),
        Err(e) => {
            eprintln!("skipping piper: {e}");
            None
        }
    }
}

fn words_of(text: &str) -> Vec<String> {
    xsheet_cuts::transcript::strip_tags(text)
        .expect("tags")
        .split_whitespace()
        .map(|w| {
            w.trim_matches(|c: char| !c.is_alphanumeric())
                .to_lowercase()
        })
        .collect()
}

#[test]
fn piper_speaks_with_its_own_durations_which_add_up_to_its_audio() {
    let Some(mut piper) = load() else {
        return;
    };
    let voices = piper.voices().expect("voices");
    assert!(
        voices.iter().any(|v| v.name == "en_US-joe-medium"),
        "{voices:?}"
    );
    for text in SENTENCES {
        let (speech, sentences) = piper.speak_timed(text, None).expect("speech");
        assert_eq!(speech.timing, Timing::Engine);
        assert_eq!(speech.rate, 16_000);
        for s in &sentences {
            assert_eq!(s.frames.len(), s.ids.len(), "{text}");
            let frames: u64 = s.frames.iter().map(|&f| u64::from(f)).sum();
            assert_eq!(frames * u64::from(HOP), s.samples as u64, "{text}");
        }
        // The cuts end where the audio does, at the voice's rate: exactly, to rounding.
        let native: usize = sentences.iter().map(|s| s.samples).sum();
        let rate = f64::from(sentences[0].rate);
        let end = speech.cuts.phones.last().map_or(0.0, |p| p.end);
        assert!(
            (end - native as f64 / rate).abs() < 1e-9,
            "{text}: cuts end at {end}, the audio at {}",
            native as f64 / rate
        );
        // And at 16 kHz, to the sample.
        let at_16k = (native as f64 * 16_000.0 / rate).round() as usize;
        assert_eq!(speech.samples.len(), at_16k, "{text}");
        // No gaps, no overlaps.
        for pair in speech.cuts.phones.windows(2) {
            assert!((pair[0].end - pair[1].start).abs() < 1e-9, "{pair:?}");
            assert!(pair[0].end > pair[0].start, "{pair:?}");
        }
        let heard: Vec<String> = speech
            .cuts
            .words
            .iter()
            .map(|w| w.word.to_lowercase())
            .collect();
        assert_eq!(heard, words_of(text), "{text}");
        for w in speech.cuts.words.windows(2) {
            assert!(w[0].end <= w[1].start + 1e-9, "{w:?}");
        }
        assert!(speech.warnings.is_empty(), "{text}: {:?}", speech.warnings);
    }
    let love = piper.speak("I <love> you.", None).expect("speech");
    assert!(
        love.cuts.words.iter().any(|w| w.emotion.is_some()),
        "the tag is on a word: {:?}",
        love.cuts.words
    );
}

#[test]
fn espeak_groups_are_its_plain_ipa_cut_per_phoneme() {
    // The ids come from `--ipa=1` with its `_` removed: that must be what plain `--ipa` (what
    // Piper's phonemiser reads) prints.
    let run = |flag: &str, text: &str| -> Option<String> {
        let mut child = std::process::Command::new("espeak-ng")
            .args(["-q", flag, "-v", "en-us"])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .ok()?;
        use std::io::Write;
        child.stdin.take()?.write_all(text.as_bytes()).ok()?;
        let out = child.wait_with_output().ok()?;
        Some(
            String::from_utf8_lossy(&out.stdout)
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        )
    };
    for text in SENTENCES {
        let plain = xsheet_cuts::transcript::strip_tags(text).expect("tags");
        let (Some(ipa), Some(grouped)) = (run("--ipa", &plain), run("--ipa=1", &plain)) else {
            eprintln!("skipping: espeak-ng is not installed");
            return;
        };
        let ungrouped = grouped
            .split(' ')
            .map(|w| w.replace('_', ""))
            .filter(|w| !w.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        assert_eq!(ungrouped, ipa, "{text}");
    }
}

#[test]
fn the_same_text_gives_the_same_speech_whatever_came_before() {
    let Some(mut piper) = load() else {
        return;
    };
    let first = piper.speak("Hide the apple.", None).expect("speech");
    piper
        .speak("He hit Tom with the ball.", None)
        .expect("speech");
    let again = piper.speak("Hide the apple.", None).expect("speech");
    assert_eq!(first.samples, again.samples);
    assert_eq!(first.cuts.phones, again.cuts.phones);
}

#[test]
fn unknown_voices_are_refused_by_name() {
    let Some(mut piper) = load() else {
        return;
    };
    for bad in ["../../etc/passwd", "en_US-nobody-medium", "-v"] {
        let e = piper.speak("hello", Some(bad)).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("no voice")), "{bad}");
    }
}

#[test]
fn piper_cuts_agree_with_a_forced_alignment_of_its_wave() {
    let Some(mut piper) = load() else {
        return;
    };
    let mut aligner =
        xsheet_pocketsphinx::PocketSphinx::new(xsheet_pocketsphinx::Recognizer::Words)
            .expect("aligner");
    let mut counts = xsheet_eval::metrics::BoundaryCounts::default();
    for text in SENTENCES {
        let speech = piper.speak(text, None).expect("speech");
        let plain = xsheet_cuts::transcript::strip_tags(text).expect("tags");
        let aligned = aligner
            .align(
                xsheet_pocketsphinx::Audio {
                    samples: &xsheet_core::audio::from_i16(&speech.samples),
                    path: None,
                },
                &plain,
            )
            .expect("alignment");
        let c = xsheet_eval::metrics::boundary_matches(&aligned.phones, &speech.cuts.phones);
        eprintln!(
            "piper {text:?}: {}/{} boundaries within 20 ms, {} within 50 ms",
            c.within_20ms, c.reference, c.within_50ms
        );
        counts.add(&c);
    }
    let within = counts.accuracy_20ms().unwrap_or(0.0);
    let within_50 = counts.accuracy_50ms().unwrap_or(0.0);
    eprintln!(
        "piper en_US-joe-medium: {:.1}% of boundaries within 20 ms of the forced alignment, {:.1}% within 50 ms",
        within * 100.0,
        within_50 * 100.0
    );
    assert!(within > 0.5, "{:.1}% within 20 ms", within * 100.0);
    assert!(within_50 > 0.85, "{:.1}% within 50 ms", within_50 * 100.0);
}
