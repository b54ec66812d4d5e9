//! The streaming encoder against an independent reference: CTranslate2's Whisper encoder on the
//! CTranslate2 model of the wheel the installed ggml file was converted from, and a numpy
//! log-mel written from Whisper's definition (`tools/train/whisper_reference.py` writes
//! `tests/data/love.ct2.json`).
//!
//! Tolerances, stated:
//! - log10 mel energies: 1e-3 absolute (numpy computes in f64, the front end in f32);
//! - encoder frames with the installed model: 0.2 absolute on every value, 0.03 on the mean
//!   absolute difference (measured: 0.115 and 0.0176). It holds q8_0 weights (8 bits per weight,
//!   a scale per 32), CTranslate2 the wheel's float16 ones; the values are of order 1 to 5;
//! - encoder frames with f32 weights (`xsheet models install --type f32`, a file given in
//!   XSHEET_WHISPER_F32; measured 3e-5): 1e-3 absolute. The arithmetic is then exactly
//!   CTranslate2's, so the q8_0 differences are the weights'.

use std::path::Path;

use serde_json::Value;
use xsheet_acoustic::encoder::{scale_window, Encoder, StreamConfig, StreamingEncoder, SILENCE};
use xsheet_whisper_model::{models, ModelName};

fn reference() -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/love.ct2.json");
    let text = std::fs::read_to_string(&path).expect("love.ct2.json");
    serde_json::from_str(&text).expect("JSON")
}

fn rows(v: &Value, key: &str) -> Vec<Vec<f32>> {
    v[key]
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("a row")
                .iter()
                .map(|x| x.as_f64().expect("a number") as f32)
                .collect()
        })
        .collect()
}

fn love() -> Vec<f32> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/love.wav");
    xsheet_decode::read_all_16k(&path)
        .expect("love.wav")
        .samples
}

fn installed() -> Option<std::path::PathBuf> {
    match models::find(ModelName::TinyEn) {
        Ok(p) => Some(p),
        Err(e) => {
            eprintln!("SKIPPED: Whisper tiny.en is not installed ({e})");
            None
        }
    }
}

#[test]
fn log_mel_and_encoder_match_the_reference() {
    let Some(path) = installed() else { return };
    check(&path, 0.2, 0.03);
}

#[test]
fn f32_encoder_matches_the_reference_exactly() {
    match std::env::var_os("XSHEET_WHISPER_F32") {
        Some(p) => check(Path::new(&p), 1e-3, 1e-4),
        None => eprintln!(
            "SKIPPED: XSHEET_WHISPER_F32 names no f32 model (`xsheet models install --type f32`)"
        ),
    }
}

fn check(path: &Path, most: f32, mean_most: f64) {
    let reference = reference();
    let frames = reference["frames"].as_u64().expect("frames") as usize;
    let want_mel = rows(&reference, "log10_mel");
    let want_enc = rows(&reference, "encoder");

    let mut encoder = Encoder::load(path, frames).expect("encoder");
    let mut mel = encoder.mel().expect("mel");
    let mut ours = Vec::new();
    // Odd chunks: the frames must not depend on how the audio is cut.
    for c in love().chunks(173) {
        mel.push(c, |f| ours.push(f.to_vec()));
    }
    let mut worst_mel = 0.0f32;
    for (t, (a, b)) in ours.iter().zip(&want_mel).enumerate() {
        for (m, (x, y)) in a.iter().zip(b).enumerate() {
            let d = (x - y).abs();
            assert!(d <= 1e-3, "mel frame {t} band {m}: ours {x}, numpy {y}");
            worst_mel = worst_mel.max(d);
        }
    }
    assert!(ours.len() >= frames, "{} mel frames", ours.len());

    // The encoder on the reference's own window, scaled as Whisper scales it.
    let raw: Vec<f32> = want_mel.iter().flatten().copied().collect();
    let loudest = raw.iter().fold(SILENCE, |a, &b| a.max(b));
    let mut scaled = vec![0.0; raw.len()];
    scale_window(&raw, loudest, &mut scaled);
    let n = encoder.n_state();
    let layers = encoder.n_layers();
    let got = encoder.encode(&scaled, layers).expect("encode").to_vec();
    assert_eq!(got.len(), want_enc.len() * n);
    let (mut worst, mut sum) = (0.0f32, 0.0f64);
    for (k, want) in want_enc.iter().enumerate() {
        for (j, y) in want.iter().enumerate() {
            let x = got[k * n + j];
            let d = (x - y).abs();
            assert!(
                d <= most,
                "encoder frame {k} value {j}: ours {x}, CTranslate2 {y}"
            );
            worst = worst.max(d);
            sum += f64::from(d);
        }
    }
    let mean = sum / (want_enc.len() * n) as f64;
    eprintln!(
        "log-mel: largest difference {worst_mel:.2e}; encoder: largest {worst:.4}, mean {mean:.5}"
    );
    assert!(mean <= mean_most, "mean absolute difference {mean}");
}

/// A small stream for the tests below: a 320 ms window every 80 ms, 2 blocks.
const SMALL: StreamConfig = StreamConfig {
    window: 32,
    hop: 8,
    lookahead: 2,
    layers: 2,
};

/// Streaming gives the frames the window it encodes would: frame k of a stream equals row k of
/// the encoder run on the window ending where it was settled, and every frame of the audio
/// comes out once, in order, whatever the chunk sizes.
#[test]
fn streaming_frames_come_out_once_in_order() {
    let Some(path) = installed() else { return };
    let config = SMALL;
    let samples = love();
    let mut runs = Vec::new();
    for chunk in [160usize, 77, 1000] {
        let encoder = Encoder::load(&path, 32).expect("encoder");
        let mut s = StreamingEncoder::new(encoder, config).expect("stream");
        let mut got: Vec<(u64, Vec<f32>)> = Vec::new();
        for c in samples.chunks(chunk) {
            s.push(c, |k, f| got.push((k, f.to_vec()))).expect("push");
        }
        s.finish(|k, f| got.push((k, f.to_vec()))).expect("finish");
        let mels = samples.len() / 160 + 1;
        assert_eq!(got.len(), mels.div_ceil(2), "chunk {chunk}");
        for (i, (k, _)) in got.iter().enumerate() {
            assert_eq!(*k, i as u64);
        }
        runs.push(got);
    }
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
}

/// The delay a stream reports bounds, tightly, how long after its centre (encoder frame k is
/// centred on sample 320 k) each frame comes out: measured by pushing 10 ms at a time.
#[test]
fn streaming_delay_is_what_it_reports() {
    let Some(path) = installed() else { return };
    let config = SMALL;
    let encoder = Encoder::load_blocks(&path, 32, 2).expect("encoder");
    let mut s = StreamingEncoder::new(encoder, config).expect("stream");
    let (mut pushed, mut worst) = (0usize, 0usize);
    for c in love().chunks(160) {
        pushed += c.len();
        s.push(c, |k, _| {
            let centre = 320 * k as usize;
            assert!(pushed >= centre, "frame {k} came out before its centre");
            worst = worst.max(pushed - centre);
        })
        .expect("push");
    }
    let bound = config.delay() * 16000.0;
    assert!(
        worst as f64 <= bound,
        "waited {worst} samples, reported {bound}"
    );
    assert!(
        worst as f64 > bound - 160.0,
        "waited {worst} samples, reported {bound}"
    );
}

/// An encoder holding only its first blocks encodes as the whole model does through them, and
/// a stream cannot ask it for more.
#[test]
fn fewer_blocks_loaded_encode_the_same() {
    let Some(path) = installed() else { return };
    let mut whole = Encoder::load(&path, 32).expect("encoder");
    let mut first = Encoder::load_blocks(&path, 32, 2).expect("encoder");
    assert_eq!(first.n_layers(), 2);
    let mel: Vec<f32> = (0..32 * whole.n_mels())
        .map(|i| ((i * 7919) % 1000) as f32 / 500.0 - 1.0)
        .collect();
    let a = whole.encode(&mel, 2).expect("encode").to_vec();
    assert_eq!(first.encode(&mel, 2).expect("encode"), &a[..]);
    let config = StreamConfig { layers: 3, ..SMALL };
    assert!(StreamingEncoder::new(first, config).is_err());
}

/// Rows encoded alone (the last block run on them only) are the same bits as those rows of the
/// whole window, for every depth, and a range outside the window is refused.
#[test]
fn some_rows_encode_as_the_whole_window_does() {
    let Some(path) = installed() else { return };
    let mut encoder = Encoder::load(&path, 64).expect("encoder");
    let (m, n) = (encoder.n_mels(), encoder.n_state());
    let mel: Vec<f32> = (0..64 * m)
        .map(|i| ((i * 7919) % 1000) as f32 / 500.0 - 1.0)
        .collect();
    for layers in 1..=encoder.n_layers() {
        let whole = encoder.encode(&mel, layers).expect("encode").to_vec();
        for keep in [0..32, 28..30, 0..1, 31..32, 10..20] {
            let part = encoder
                .encode_rows(&mel, layers, keep.clone())
                .expect("encode rows");
            assert_eq!(
                part,
                &whole[keep.start * n..keep.end * n],
                "{layers} {keep:?}"
            );
        }
    }
    assert!(encoder.encode_rows(&mel, 2, 30..33).is_err());
    assert!(encoder.encode_rows(&mel, 2, 5..5).is_err());
}
