//! A file longer than one utterance gives the same cuts read in chunks (two passes over the file,
//! one utterance at a time) as from memory, with and without its transcript.

use std::path::PathBuf;

use xsheet_pocketsphinx::{Audio, PhonemeSource, PocketSphinx, Recognizer};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

#[test]
fn a_long_file_read_in_chunks_gives_the_cuts_of_memory() {
    // Twelve "I love you"s and "hide the apple"s at 44.1 kHz stereo: about 25 s, so split into
    // two utterances, and resampled on the way in.
    let love = xsheet_decode::read_all_16k(fixture("love.wav")).expect("wav");
    let apple = xsheet_decode::read_all_16k(fixture("apple.wav")).expect("wav");
    let mut signal: Vec<f32> = Vec::new();
    let mut text = String::new();
    while signal.len() < 25 * 16_000 {
        signal.extend_from_slice(&love.samples);
        signal.extend_from_slice(&apple.samples);
        text.push_str("I love you. Hide the apple. ");
    }
    let dir = std::env::temp_dir().join(format!("xsheet-long-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("long.wav");
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: 44_100,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&path, spec).expect("create");
    let n_out = (signal.len() as f64 * 44_100.0 / 16_000.0) as usize;
    for i in 0..n_out {
        // Linear interpolation is enough: both paths read this same file.
        let x = i as f64 * 16_000.0 / 44_100.0;
        let (k, f) = (x as usize, x.fract() as f32);
        let a = signal[k.min(signal.len() - 1)];
        let b = signal[(k + 1).min(signal.len() - 1)];
        let v = ((a + (b - a) * f) * 32767.0) as i16;
        w.write_sample(v).expect("write");
        w.write_sample(v).expect("write");
    }
    w.finalize().expect("finalize");

    let whole = xsheet_decode::read_all_16k(&path)
        .expect("read")
        .quantized();
    assert!(whole.len() > 20 * 16_000);
    // A fresh decoder for each run: what one utterance leaves in it (the cepstral means) moves
    // the next one's boundaries by a frame here and there.
    let fresh = || match PocketSphinx::new(Recognizer::Words) {
        Ok(s) => s,
        Err(e) => panic!("PocketSphinx is part of the build (tools/setup installs it): {e}"),
    };
    for transcript in [Some(text.as_str()), None] {
        let from_memory = fresh()
            .cuts(
                Audio {
                    samples: &whole,
                    path: None,
                },
                transcript,
            )
            .expect("memory");
        let from_file = fresh().cuts_of_file(&path, transcript).expect("file");
        assert_eq!(
            from_file,
            from_memory,
            "transcript: {}",
            transcript.is_some()
        );
        assert!(from_file.words.len() >= 20, "{:?}", from_file.words.len());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
