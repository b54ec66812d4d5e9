//! The live session against independent truth: known cuts replayed through it at a long delay
//! give the batch engine's frames; a stop loses no frame; bad input is refused by name.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use xsheet_pipeline::live::{run, LiveOptions, LiveRecognizer, LiveSource, Session};
use xsheet_pocketsphinx::streaming::Replay;
use xsheet_rules::{Config, Provenance};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

fn hand_labels(name: &str) -> xsheet_core::Cuts {
    xsheet_cuts::read_file(&fixture(name), Some("timit"), &Default::default())
        .expect("hand labels")
        .cuts
}

#[test]
fn replayed_cuts_at_a_long_delay_give_the_batch_engines_frames() {
    let cuts = hand_labels("movie.phn");
    let offline = xsheet_rules::animate(&cuts, &Config::default()).expect("batch");
    let replay = Replay::new(cuts.phones.clone(), 0.09).expect("replay");
    let mut session = Session::start(LiveOptions {
        source: LiveSource::Pushed,
        delay: 1.0,
        recognizer: LiveRecognizer::Source(Box::new(replay)),
        ..LiveOptions::default()
    })
    .expect("session");
    assert_eq!(session.recognizer(), "replay");
    assert_eq!(session.lookahead(), 0.09);
    assert_eq!(session.output_delay(), 1.0);
    // Pushed in uneven pieces, as a caller's audio callback might.
    let silence = vec![0.0f32; (cuts.duration() * 16_000.0).round() as usize];
    for piece in silence.chunks(357) {
        session.push(piece, 16_000).expect("push");
    }
    session.finish_input();
    let frames: Vec<_> = (&mut session).map(|f| f.expect("frame")).collect();
    let stats = session.stop().expect("stats");
    assert_eq!(stats.overruns, 0);
    assert_eq!(frames.len(), offline.frames.len());
    // Every frame is the batch engine's. Those due while the audio still ran were decided
    // with all their lookahead (final); the last ones, due after the input ended, go out from
    // the engine flushed at the last committed phone (provisional by name, the same frame).
    let mut finals = 0;
    for (lf, g) in frames.iter().zip(&offline.frames) {
        assert_eq!(&lf.frame, g);
        if lf.time(30.0) + 1.0 <= cuts.duration() - 0.2 {
            assert_eq!(lf.provenance, Provenance::Final, "{lf:?}");
            finals += 1;
        }
        assert!(lf.latency_ms.is_some());
    }
    assert!(finals > 0);
    assert!((stats.audio_seconds - cuts.duration()).abs() < 0.011);
}

#[test]
fn a_stop_ends_a_paced_file_early_and_loses_no_frame() {
    let mut session = Session::start(LiveOptions {
        source: LiveSource::File(fixture("movie.wav")),
        ..LiveOptions::default()
    })
    .expect("session");
    let mut taken = Vec::new();
    while taken.len() < 10 {
        if let Some(f) = session.next_frame(Duration::from_secs(5)).expect("frame") {
            taken.push(f);
        }
    }
    let asked = Instant::now();
    let stats = session.stop().expect("stats");
    assert!(
        asked.elapsed() < Duration::from_secs(1),
        "{:?}",
        asked.elapsed()
    );
    // movie.wav is 2.17 s (65 frames); the stop came after about 0.5 s of it.
    assert!(stats.audio_seconds < 1.5, "{}", stats.audio_seconds);
    let all: Vec<u32> = taken
        .iter()
        .chain(&stats.unread)
        .map(|f| f.frame.index)
        .collect();
    assert_eq!(all, (0..all.len() as u32).collect::<Vec<_>>());
    assert_eq!(stats.frames as usize, all.len());
    // Every frame of the audio heard went out.
    let heard = (stats.audio_seconds * 30.0).round() as usize;
    assert_eq!(all.len(), heard);
}

#[test]
fn the_stop_flag_ends_run() {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let setter = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(500));
        flag.store(true, Ordering::Release);
    });
    let mut n = 0u32;
    let stats = run(
        LiveOptions {
            source: LiveSource::File(fixture("movie.wav")),
            stop: Some(stop),
            ..LiveOptions::default()
        },
        |f| {
            assert_eq!(f.frame.index, n);
            n += 1;
            Ok(())
        },
    )
    .expect("run");
    setter.join().expect("setter");
    assert!(n > 0 && n < 65, "{n} frames");
    assert_eq!(stats.frames, u64::from(n));
    assert!(stats.unread.is_empty());
    assert!(stats.latency_p50_ms > 100.0, "{}", stats.latency_p50_ms);
}

#[test]
fn bad_input_is_refused_by_name() {
    let err = |o: LiveOptions| Session::start(o).expect_err("refused").to_string();
    let e = err(LiveOptions {
        source: LiveSource::File(fixture("love.tsv")),
        ..LiveOptions::default()
    });
    assert!(e.contains("love.tsv") && e.contains("not a WAV"), "{e}");
    let e = err(LiveOptions {
        recognizer: LiveRecognizer::Named("nobody".into()),
        ..LiveOptions::default()
    });
    assert!(e.contains("'nobody'"), "{e}");
    let e = err(LiveOptions {
        delay: -1.0,
        ..LiveOptions::default()
    });
    assert!(e.contains("delay"), "{e}");
    let e = err(LiveOptions {
        push_rate: 1000,
        ..LiveOptions::default()
    });
    assert!(e.contains("1000 Hz"), "{e}");

    let session = Session::start(LiveOptions {
        recognizer: LiveRecognizer::Source(Box::new(Replay::new(Vec::new(), 0.0).expect("r"))),
        ..LiveOptions::default()
    })
    .expect("session");
    let e = session.push(&[0.0; 160], 44_100).expect_err("rate");
    assert!(e.to_string().contains("44100 Hz"), "{e}");
    session.push(&[0.0; 160], 16_000).expect("push");
    session.finish_input();
    assert!(session.push(&[0.0; 160], 16_000).is_err());
    let stats = session.stop().expect("stats");
    assert_eq!(stats.audio_seconds, 0.01);
    // A file session takes no pushed samples.
    let file = Session::start(LiveOptions {
        source: LiveSource::File(fixture("love.wav")),
        ..LiveOptions::default()
    })
    .expect("session");
    assert!(file.push(&[0.0; 160], 16_000).is_err());
}

#[test]
fn sessions_and_their_options_go_to_other_threads() {
    fn send<T: Send>() {}
    send::<Session>();
    send::<LiveOptions>();
    send::<xsheet_pipeline::live::LiveStats>();
}
