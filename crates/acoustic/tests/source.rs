//! The acoustic source keeps the streaming-source contract on real audio (the fixtures): the
//! committed phones are appended only, contiguous from 0, cover all the audio after `finish`,
//! and each is committed exactly `lookahead()` after its end; the tentative phones follow them
//! up to the present. Offline, the same phones come out of the `PhonemeSource`.
//!
//! These run on the random-init model in tests/data (the arithmetic is the trained one's); how
//! right the phones are is measured by `xsheet bench latency` and `xsheet eval`, and by the
//! last test when a trained model is installed.

use std::path::{Path, PathBuf};

use xsheet_acoustic::{AcousticRecognizer, AcousticSource, DecoderConfig, Network};
use xsheet_core::PhoneCut;
use xsheet_core::StreamingSource;
use xsheet_core::{Audio, PhonemeSource};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn random_model() -> Network {
    Network::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/random-gru.json"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn fixtures() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("fixtures"))
        .expect("fixtures")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "wav"))
        .collect();
    v.sort();
    v
}

/// Streams `samples` in chunks of `chunk`, checking the contract after every feed; returns the
/// committed phones and, for each, the audio time at which it was committed.
fn stream(src: &mut AcousticSource, samples: &[f32], chunk: usize) -> (Vec<PhoneCut>, Vec<f64>) {
    let (mut committed, mut tentative) = (Vec::new(), Vec::new());
    let mut at = Vec::new();
    let mut before: Vec<PhoneCut> = Vec::new();
    for c in samples.chunks(chunk) {
        src.feed(c, &mut committed, &mut tentative).expect("feed");
        assert_eq!(
            &committed[..before.len()],
            &before[..],
            "committed phones changed"
        );
        at.resize(committed.len(), src.time());
        let end = committed.last().map_or(0.0, |c| c.end);
        if let Some(first) = tentative.first() {
            assert!(
                (first.start - end).abs() < 1e-9,
                "tentative starts at {} not {end}",
                first.start
            );
            assert!((tentative.last().map_or(0.0, |t| t.end) - src.time()).abs() < 1e-9);
        }
        for w in tentative.windows(2) {
            assert!(
                (w[0].end - w[1].start).abs() < 1e-9 && w[0].phone != w[1].phone,
                "{w:?}"
            );
        }
        before.clone_from(&committed);
    }
    src.finish(&mut committed).expect("finish");
    at.resize(committed.len(), src.time());
    (committed, at)
}

fn contiguous(cuts: &[PhoneCut], duration: f64) {
    assert_eq!(cuts.first().map(|c| c.start), Some(0.0), "starts at 0");
    for w in cuts.windows(2) {
        assert!((w[0].end - w[1].start).abs() < 1e-9, "{w:?}");
        assert!(
            w[0].phone != w[1].phone,
            "the same phone twice in a row: {w:?}"
        );
    }
    assert!(cuts.iter().all(|c| c.end > c.start), "{cuts:?}");
    let end = cuts.last().map_or(0.0, |c| c.end);
    assert!(
        (end - duration).abs() < 1e-9,
        "ends at {end}, audio {duration}"
    );
}

#[test]
fn committed_phones_keep_the_contract_on_every_fixture() {
    for wav in fixtures() {
        let audio = xsheet_decode::read_all_16k(&wav).expect("wav");
        for (chunk, config) in [
            (320, DecoderConfig::default()),
            (
                160,
                DecoderConfig {
                    lag: 0,
                    min_frames: 1,
                    ..DecoderConfig::default()
                },
            ),
            (
                441,
                DecoderConfig {
                    lag: 15,
                    min_frames: 5,
                    ..DecoderConfig::default()
                },
            ),
        ] {
            let mut src = AcousticSource::new(random_model(), config).expect("source");
            let (cuts, _) = stream(&mut src, &audio.samples, chunk);
            contiguous(&cuts, audio.samples.len() as f64 / 16_000.0);
        }
    }
}

#[test]
fn each_phone_is_committed_exactly_the_lookahead_after_its_end() {
    let audio = xsheet_decode::read_all_16k(root().join("fixtures/love.wav")).expect("wav");
    let mut src = AcousticSource::new(random_model(), DecoderConfig::default()).expect("source");
    // (lag 6 + R 3) × 10 ms + 17.5 ms.
    assert!(
        (src.lookahead() - 0.1075).abs() < 1e-12,
        "{}",
        src.lookahead()
    );
    // One sample at a time: the commit is seen at the sample it happens.
    let (cuts, at) = stream(&mut src, &audio.samples, 1);
    assert!(cuts.len() > 2, "{cuts:?}");
    // Every phone but the last (committed by finish) was committed at end + lookahead.
    for (c, &t) in cuts.iter().zip(&at).take(cuts.len() - 1) {
        assert!(
            (t - (c.end + src.lookahead())).abs() < 0.5 / 16_000.0,
            "{c:?} committed at {t}"
        );
    }
}

#[test]
fn offline_is_the_stream_fed_whole() {
    let audio = xsheet_decode::read_all_16k(root().join("fixtures/movie.wav")).expect("wav");
    let mut src = AcousticSource::new(random_model(), DecoderConfig::default()).expect("source");
    let (streamed, _) = stream(&mut src, &audio.samples, 160);
    let mut rec = AcousticRecognizer::new(src);
    let samples = audio.quantized();
    let cuts = rec
        .cuts(
            Audio {
                samples: &samples,
                path: None,
            },
            None,
        )
        .expect("cuts");
    // The i16 rounding of the samples may move a boundary by a frame at most.
    assert_eq!(cuts.phones.len(), streamed.len());
    for (a, b) in cuts.phones.iter().zip(&streamed) {
        assert_eq!(a.phone, b.phone);
        assert!((a.start - b.start).abs() <= 0.0101 && (a.end - b.end).abs() <= 0.0101);
    }
    // Empty and very short audio: covered by a pause (or nothing).
    assert!(rec.phones(&[]).expect("empty").is_empty());
    let short = rec.phones(&[0.0; 100]).expect("short");
    assert_eq!(short.len(), 1);
    assert!((short[0].end - 100.0 / 16_000.0).abs() < 1e-12);
}

/// The shipped log-mel model (models/acoustic/gru-r3, from tools/train) on the fixtures, against their
/// exact eSpeak timings (fixtures/*.json): the contract holds, and the keyframe of the
/// committed phone is right on most 30 fps frames (the share `xsheet bench latency` counts).
/// The fixtures were also where the decoder's defaults were chosen, so this guards against a
/// regression, not a measure of accuracy (timit-dev is, in the README).
#[test]
fn the_trained_model_hears_the_fixtures() {
    let json = root().join("models/acoustic/gru-r3.json");
    if !json.is_file() {
        eprintln!("skipped: no trained model at {}", json.display());
        return;
    }
    let net = Network::load(&json).unwrap_or_else(|e| panic!("{e}"));
    let keymap = xsheet_core::KeyMap::default();
    let key = |p: xsheet_core::Phone| keymap.spec(p).first(true).get();
    let (mut ok, mut n) = (0usize, 0usize);
    for wav in fixtures() {
        let reference =
            xsheet_cuts::read_file(&wav.with_extension("json"), None, &Default::default())
                .expect("fixture cuts")
                .cuts
                .phones;
        let audio = xsheet_decode::read_all_16k(&wav).expect("wav");
        let mut src = AcousticSource::new(net.clone(), DecoderConfig::default()).expect("source");
        let (cuts, _) = stream(&mut src, &audio.samples, 320);
        contiguous(&cuts, audio.samples.len() as f64 / 16_000.0);
        let at = |cuts: &[PhoneCut], t: f64| {
            cuts.iter()
                .find(|c| c.start <= t && t < c.end)
                .map(|c| c.phone)
        };
        let (mut fok, mut fnn) = (0, 0);
        for i in 0..(audio.duration_secs() * 30.0).round() as usize {
            let t = (i as f64 + 0.5) / 30.0;
            if let (Some(a), Some(b)) = (at(&cuts, t), at(&reference, t)) {
                fnn += 1;
                fok += usize::from(key(a) == key(b));
            }
        }
        eprintln!(
            "{}: keyframes {fok}/{fnn} right",
            wav.file_name()
                .map_or_else(Default::default, |f| f.to_string_lossy())
        );
        ok += fok;
        n += fnn;
    }
    let share = ok as f64 / n.max(1) as f64;
    eprintln!("all fixtures: {:.1}% of {n} frames", 100.0 * share);
    assert!(share >= 0.75, "{:.1}% keyframes right", 100.0 * share);
}
