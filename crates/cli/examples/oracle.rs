//! What the delay costs the rule engine alone: hand-labelled cuts streamed as if a perfect
//! recognizer knew each phone the instant it is heard.
//!
//! `cargo run --release -p xsheet-cli --example oracle -- CORPUS [COMMIT_LAG_S]` streams every
//! `<utt>.phn` of CORPUS through `DelayedStream` in 10 ms steps: a cut is committed `COMMIT_LAG_S`
//! after its end (default 0), what has been heard of the rest is the tentative guess. It prints,
//! for each D, the share of frames showing the same image as the batch engine on all the cuts.

use std::error::Error;
use std::path::PathBuf;

use xsheet::rules::{Config, DelayedStream, Fallback};

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: oracle CORPUS [COMMIT_LAG_S]")?;
    let lag: f64 = std::env::args().nth(2).map_or(Ok(0.0), |s| s.parse())?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "phn"))
        .collect();
    files.sort();
    for d in [0.05, 0.1, 0.15, 0.2, 0.3] {
        let (mut same, mut total) = (0usize, 0usize);
        for file in &files {
            let cuts = xsheet::cuts::read_file(file, Some("timit"), &Default::default())?.cuts;
            let all = xsheet::Cuts {
                phones: cuts.phones.clone(),
                ..Default::default()
            };
            let offline = xsheet::rules::animate(&all, &Config::default())?;
            let mut stream = DelayedStream::new(Config::default(), d, Fallback::Hold)?;
            let mut frames = Vec::new();
            let mut pushed = 0;
            let end = cuts.phones.last().map_or(0.0, |c| c.end);
            let mut tentative = Vec::new();
            let mut step = 0u32;
            while f64::from(step) * 0.01 < end + 1.0 {
                step += 1;
                let t = f64::from(step) * 0.01;
                while pushed < cuts.phones.len() && cuts.phones[pushed].end <= t - lag {
                    stream.push_phone(cuts.phones[pushed])?;
                    pushed += 1;
                }
                tentative.clear();
                tentative.extend(
                    cuts.phones[pushed..]
                        .iter()
                        .filter(|c| c.start < t)
                        .map(|c| {
                            let mut c = *c;
                            c.end = c.end.min(t);
                            c
                        }),
                );
                stream.set_tentative(&tentative);
                stream.emit_due(t, &mut |f, _| frames.push(f));
            }
            for (a, b) in frames.iter().zip(&offline.frames) {
                total += 1;
                same += usize::from(a.image() == b.image());
            }
        }
        println!(
            "D = {:.0} ms, commit {:.0} ms after a phone's end: {:.1}% of {total} frames show the offline image",
            d * 1000.0,
            lag * 1000.0,
            100.0 * same as f64 / total.max(1) as f64
        );
    }
    Ok(())
}
