//! What the delay costs the rule engine alone: hand-labelled cuts streamed through a live
//! session as if a perfect recognizer knew each phone the instant it is heard.
//!
//! `cargo run --release -p xsheet-pipeline --example oracle -- CORPUS [COMMIT_LAG_S] [sync]` replays
//! every `<utt>.phn` of CORPUS with the [`Replay`] streaming source in a
//! [`Session`](xsheet_pipeline::live::Session) fed pushed samples (the audio is the clock, so
//! the run is as fast as the engine and the same every time; the session hears 10 ms chunks): a
//! cut is committed `COMMIT_LAG_S` after its end (default 0), what has been heard of the rest is
//! the tentative guess. It prints, for each D, the share of frames showing the same image as the
//! batch engine on all the cuts; with `sync`, also the share showing what `xsheet sync` draws
//! for the `<utt>.wav` beside each (mouth image and eyes, as `xsheet bench latency
//! --against-sync` counts them): what a perfect phone recogniser would score there.

use std::error::Error;
use std::path::PathBuf;

use xsheet_pipeline::live::{LiveOptions, LiveRecognizer, LiveSource, Session};
use xsheet_pocketsphinx::streaming::Replay;
use xsheet_rules::{Config, Fallback};

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: oracle CORPUS [COMMIT_LAG_S]")?;
    let lag: f64 = std::env::args().nth(2).map_or(Ok(0.0), |s| s.parse())?;
    let against_sync = std::env::args().nth(3).is_some_and(|a| a == "sync");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "phn"))
        .collect();
    files.sort();
    let sync = if against_sync {
        let wavs: Vec<PathBuf> = files.iter().map(|f| f.with_extension("wav")).collect();
        let (frames, notices) = xsheet_pipeline::live::bench::sync_frames(&wavs)?;
        for n in notices {
            eprintln!("oracle: {n}");
        }
        Some(frames)
    } else {
        None
    };
    for d in [0.05, 0.1, 0.15, 0.2, 0.3] {
        let (mut same, mut total) = (0usize, 0usize);
        let (mut same_sync, mut key_sync, mut total_sync) = (0usize, 0usize, 0usize);
        for (n, file) in files.iter().enumerate() {
            let cuts = xsheet_cuts::read_file(file, Some("timit"), &Default::default())?.cuts;
            let all = xsheet_core::Cuts {
                phones: cuts.phones.clone(),
                ..Default::default()
            };
            let offline = xsheet_rules::animate(&all, &Config::default())?;
            let end = cuts.phones.last().map_or(0.0, |c| c.end);
            let mut session = Session::start(LiveOptions {
                source: LiveSource::Pushed,
                config: Config::default(),
                delay: d,
                fallback: Fallback::Hold,
                recognizer: LiveRecognizer::Source(Box::new(Replay::new(cuts.phones, lag)?)),
                ..LiveOptions::default()
            })?;
            // A second of silence after the last cut, so that every cut is committed while
            // the audio still runs.
            let silence = vec![0.0f32; ((end + 1.0) * 16_000.0).ceil() as usize];
            session.push(&silence, 16_000)?;
            session.finish_input();
            let mut frames = Vec::new();
            for f in &mut session {
                frames.push(f?.frame);
            }
            let stats = session.stop()?;
            if stats.overruns > 0 {
                return Err(format!("{}: {} chunks lost", file.display(), stats.overruns).into());
            }
            for (a, b) in frames.iter().zip(&offline.frames) {
                total += 1;
                same += usize::from(a.image() == b.image());
            }
            if let Some(s) = sync.as_ref().and_then(|s| s.get(n)) {
                for (a, b) in frames.iter().zip(s) {
                    total_sync += 1;
                    same_sync += usize::from(a.image() == b.image() && a.eyes == b.eyes);
                    key_sync += usize::from(a.nearest_key() == b.nearest_key());
                }
            }
        }
        println!(
            "D = {:.0} ms, commit {:.0} ms after a phone's end: {:.1}% of {total} frames show the offline image",
            d * 1000.0,
            lag * 1000.0,
            100.0 * same as f64 / total.max(1) as f64
        );
        if sync.is_some() {
            println!(
                "  and {:.1}% of {total_sync} show the image and eyes of `xsheet sync`, {:.1}% its nearest keyframe",
                100.0 * same_sync as f64 / total_sync.max(1) as f64,
                100.0 * key_sync as f64 / total_sync.max(1) as f64
            );
        }
    }
    Ok(())
}
