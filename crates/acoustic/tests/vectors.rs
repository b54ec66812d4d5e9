//! The Rust inference against the training framework's (JAX) output, and the front end against
//! librosa, on fixtures/love.wav.
//!
//! The vectors (`tests/data/NAME.vectors.json`) and the librosa reference
//! (`tests/data/love.librosa.json`) are written by `tools/train`; the models are
//! `tests/data/NAME.json` (random-init models, for the arithmetic) or `models/acoustic/NAME.json`
//! (the trained ones).
//!
//! Tolerances, stated:
//! - front end vs librosa and vs JAX's features: 1e-4 absolute on every ln(mel energy) (the
//!   references compute in float32; measured: 1.9e-6 against librosa, 9.5e-7 against JAX);
//! - network on JAX's own features, and end to end on the Rust features: 1e-3 absolute on every
//!   logit (measured on the random-init models: 4.8e-6 at most).

use std::path::{Path, PathBuf};

use serde_json::Value;
use xsheet_acoustic::encoder::{Encoder, StreamConfig, StreamingEncoder};
use xsheet_acoustic::frontend::N_MELS;
use xsheet_acoustic::network::WHISPER_KIND;
use xsheet_acoustic::{FrontEnd, Input, Network};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn love() -> Vec<f32> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/love.wav");
    xsheet_decode::read_all_16k(&path)
        .expect("love.wav")
        .samples
}

fn matrix(v: &Value, key: &str) -> Vec<Vec<f32>> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no '{key}'"))
        .iter()
        .map(|row| {
            row.as_array()
                .expect("a row")
                .iter()
                .map(|x| x.as_f64().expect("a number") as f32)
                .collect()
        })
        .collect()
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn rust_features(samples: &[f32]) -> Vec<[f32; N_MELS]> {
    let mut fe = FrontEnd::new();
    let mut out = Vec::new();
    // Odd chunk sizes: frames must not depend on how the audio is cut.
    for c in samples.chunks(237) {
        fe.push(c, |f| out.push(*f));
    }
    out
}

/// The largest difference, and where, under the stated tolerance rule.
fn compare_log_mel(ours: &[[f32; N_MELS]], theirs: &[Vec<f32>], what: &str) -> f32 {
    assert_eq!(ours.len(), theirs.len(), "{what}: frame counts");
    let mut worst = 0.0f32;
    for (t, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert_eq!(b.len(), N_MELS, "{what}: frame {t} has {} values", b.len());
        for m in 0..N_MELS {
            let d = (a[m] - b[m]).abs();
            let tol = 1e-4;
            assert!(
                d <= tol,
                "{what}: frame {t} mel {m}: ours {} theirs {} (tolerance {tol})",
                a[m],
                b[m]
            );
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn front_end_equals_librosa() {
    let reference = read_json(&data().join("love.librosa.json"));
    let theirs = matrix(&reference, "log_mel");
    let ours = rust_features(&love());
    let worst = compare_log_mel(&ours, &theirs, "librosa");
    eprintln!(
        "front end vs librosa: max |diff| {worst:.2e} over {} frames",
        ours.len()
    );
}

fn vector_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(data())
        .expect("tests/data")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".vectors.json"))
        .collect();
    v.sort();
    v
}

fn model_for(name: &str) -> Network {
    let here = data().join(format!("{name}.json"));
    let path = if here.is_file() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../models/acoustic/{name}.json"))
    };
    Network::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn run<F: AsRef<[f32]>>(net: &mut Network, features: impl IntoIterator<Item = F>) -> Vec<Vec<f32>> {
    net.reset();
    let mut out = Vec::new();
    for f in features {
        net.push(f.as_ref(), |l| out.push(l.to_vec()));
    }
    net.finish(|l| out.push(l.to_vec()));
    out
}

fn max_diff(a: &[Vec<f32>], b: &[Vec<f32>], tol: f32, what: &str) -> f32 {
    assert_eq!(a.len(), b.len(), "{what}: frame counts");
    let mut worst = 0.0f32;
    for (t, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.len(), y.len(), "{what}: frame {t}: logit counts");
        for (c, (p, q)) in x.iter().zip(y).enumerate() {
            let d = (p - q).abs();
            assert!(
                d <= tol,
                "{what}: frame {t} class {c}: ours {p} theirs {q} (tolerance {tol})"
            );
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn network_equals_jax_on_the_test_vectors() {
    let files = vector_files();
    assert!(!files.is_empty(), "no test vectors in tests/data");
    let samples = love();
    let ours_features = rust_features(&samples);
    for file in files {
        let v = read_json(&file);
        let name = v["model"].as_str().expect("model name");
        let mut net = model_for(name);
        if v["front_end"]["kind"].as_str() == Some(WHISPER_KIND) {
            whisper_probe(&mut net, &v, &samples);
            continue;
        }
        assert_eq!(
            v["samples"].as_u64(),
            Some(samples.len() as u64),
            "{name}: samples"
        );
        let features = matrix(&v, "features");
        let logits = matrix(&v, "logits");
        let fw = compare_log_mel(&ours_features, &features, name);
        // The network alone, on JAX's features.
        let theirs_in: Vec<[f32; N_MELS]> = features
            .iter()
            .map(|f| {
                let mut a = [0.0; N_MELS];
                a.copy_from_slice(f);
                a
            })
            .collect();
        let alone = run(&mut net, theirs_in);
        let w1 = max_diff(&alone, &logits, 1e-3, &format!("{name} on JAX features"));
        // End to end, on our features; twice, to check reset.
        let ours = run(&mut net, ours_features.iter().copied());
        let w2 = max_diff(&ours, &logits, 1e-3, &format!("{name} end to end"));
        let again = run(&mut net, ours_features.iter().copied());
        assert_eq!(ours, again, "{name}: a reset network gives the same logits");
        eprintln!(
            "{name}: features max |diff| {fw:.2e}; logits on JAX features {w1:.2e}, end to end \
             {w2:.2e} ({} frames)",
            logits.len()
        );
    }
}

/// A Whisper-probe model: the head on the vectors' encoder frames equals JAX's logits (1e-3);
/// and, with the Whisper model installed, our streaming encoder gives those frames again (they
/// were written by it: 1e-4, a check that the encoder and the stream did not change).
fn whisper_probe(net: &mut Network, v: &Value, samples: &[f32]) {
    let name = net.name().to_string();
    let features = matrix(v, "features");
    let logits = matrix(v, "logits");
    let alone = run(net, &features);
    let w1 = max_diff(
        &alone,
        &logits,
        1e-3,
        &format!("{name} on the vectors' encoder frames"),
    );
    eprintln!(
        "{name}: logits on the vectors' encoder frames {w1:.2e} ({} frames)",
        logits.len()
    );
    let Input::Whisper(w) = net.input().clone() else {
        panic!("{name}: the vectors are a Whisper probe's, the model is not");
    };
    let path = match xsheet_whisper_model::models::resolve(&w.model) {
        Ok((p, _)) => p,
        Err(e) => {
            eprintln!("SKIPPED: {name} end to end: {e}");
            return;
        }
    };
    let encoder = Encoder::load(&path, w.window).expect("encoder");
    let config = StreamConfig {
        window: w.window,
        hop: w.hop,
        lookahead: w.lookahead,
        layers: w.layers,
    };
    let mut stream = StreamingEncoder::new(encoder, config).expect("stream");
    let mut ours = Vec::new();
    for c in samples.chunks(237) {
        stream.push(c, |_, f| ours.push(f.to_vec())).expect("push");
    }
    stream.finish(|_, f| ours.push(f.to_vec())).expect("finish");
    let w2 = max_diff(&ours, &features, 1e-4, &format!("{name} encoder frames"));
    let end = run(net, &ours);
    let w3 = max_diff(&end, &logits, 1e-3, &format!("{name} end to end"));
    eprintln!("{name}: encoder frames {w2:.2e}, end to end {w3:.2e}");
}
