//! The engines, run for real: each speaks the fixtures' sentences; its words come back in
//! order, with the text's emotion tags; Festival's own timings agree with a forced alignment
//! of the same wave (the independent truth here: PocketSphinx, which never saw Festival's
//! durations). An engine that is not installed skips, saying so.

use xsheet_tts::{engine, Engine, Timing};

const SENTENCES: &[&str] = &[
    "Would you like to see a movie with me?",
    "I <love> you.",
    "He hit Tom with the ball.",
    "Hide the apple.",
];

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

/// PocketSphinx's aligner, as the pipeline gives it to the engines.
fn aligner() -> Result<Box<dyn xsheet_core::PhonemeSource + Send>, xsheet_core::Error> {
    Ok(Box::new(xsheet_pocketsphinx::PocketSphinx::new(
        xsheet_pocketsphinx::Recognizer::Words,
    )?))
}

fn load(name: &str) -> Option<Box<dyn Engine>> {
    match engine(name, Some(aligner)) {
        Ok(e) => Some(e),
        Err(e) => {
            eprintln!("skipping {name}: {e}");
            None
        }
    }
}

fn check_words(speech: &xsheet_tts::Speech, text: &str) {
    let heard: Vec<String> = speech
        .cuts
        .words
        .iter()
        .map(|w| {
            w.word
                .trim_matches(|c: char| !c.is_alphanumeric())
                .to_lowercase()
        })
        .collect();
    assert_eq!(heard, words_of(text), "{text}");
    let end = speech.cuts.phones.last().map_or(0.0, |p| p.end);
    assert!(
        (end - speech.duration()).abs() < 0.3,
        "{text}: cuts end at {end:.2} s, the wave at {:.2} s",
        speech.duration()
    );
}

#[test]
fn espeak_speaks_in_several_accents_and_the_aligner_times_it() {
    let Some(mut espeak) = load("espeak") else {
        return;
    };
    let voices = espeak.voices().expect("voices");
    for accent in ["en-us", "en-gb", "en-gb-scotland"] {
        assert!(
            voices.iter().any(|v| v.name == accent),
            "{accent}: {voices:?}"
        );
    }
    for (text, voice) in SENTENCES
        .iter()
        .zip(["en-us", "en-gb", "en-gb-scotland", "en-us+f3"])
    {
        let speech = espeak.speak(text, Some(voice)).expect("speech");
        assert_eq!(speech.timing, Timing::Aligned);
        check_words(&speech, text);
    }
    let love = espeak.speak("I <love> you.", None).expect("speech");
    assert!(
        love.cuts.words.iter().any(|w| w.emotion.is_some()),
        "the tag is on a word: {:?}",
        love.cuts.words
    );
}

#[test]
fn unknown_voices_are_refused_by_name() {
    let Some(mut espeak) = load("espeak") else {
        return;
    };
    for bad in ["../../etc/passwd", "en-us+nope", "-w /tmp/x"] {
        let e = espeak
            .speak("hello", Some(bad))
            .err()
            .map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains("no ")), "{bad}");
    }
}

#[test]
fn festival_timings_agree_with_a_forced_alignment_of_its_wave() {
    let Some(mut festival) = load("festival") else {
        return;
    };
    let voices = festival.voices().expect("voices");
    if voices.is_empty() {
        eprintln!("skipping: no Festival voice installed");
        return;
    }
    let mut aligner =
        xsheet_pocketsphinx::PocketSphinx::new(xsheet_pocketsphinx::Recognizer::Words)
            .expect("aligner");
    let mut total = xsheet_eval::metrics::BoundaryCounts::default();
    for voice in &voices {
        let mut counts = xsheet_eval::metrics::BoundaryCounts::default();
        for text in SENTENCES {
            let speech = festival.speak(text, Some(&voice.name)).expect("speech");
            assert_eq!(speech.timing, Timing::Engine);
            check_words(&speech, text);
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
            counts.add(&xsheet_eval::metrics::boundary_matches(
                &aligned.phones,
                &speech.cuts.phones,
            ));
        }
        let within = counts.accuracy_20ms().unwrap_or(0.0);
        eprintln!(
            "festival {}: {:.1}% of boundaries within 20 ms of the forced alignment, {:.1}% within 50 ms",
            voice.name,
            within * 100.0,
            counts.accuracy_50ms().unwrap_or(0.0) * 100.0
        );
        let within_50 = counts.accuracy_50ms().unwrap_or(0.0);
        assert!(
            within_50 > 0.85,
            "{}: {:.1}% within 50 ms",
            voice.name,
            within_50 * 100.0
        );
        total.add(&counts);
    }
    // Most boundaries within 20 ms, over the voices (measured: slt 83%, kal 69%, ked 51%; the
    // aligner itself is within 20 ms of hand labels on 78% of real speech's boundaries).
    let within = total.accuracy_20ms().unwrap_or(0.0);
    assert!(within > 0.6, "{:.1}% within 20 ms", within * 100.0);
}
