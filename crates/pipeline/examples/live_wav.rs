//! A live session on a WAV played at real-time pace: each frame printed as it goes out, with
//! its capture-to-emit latency.
//!
//! `cargo run -p xsheet-pipeline --example live_wav -- FILE.wav [DELAY_MS]` (default 150 ms)
//! prints one tab-separated line per frame on standard output (after a header line):
//! `frame time from to offset phone eyes emotion provenance latency_ms`, the same fields as
//! `xsheet live --input FILE.wav` writes as JSON; the latency summary goes to standard error.

use std::error::Error;
use std::io::Write;

use xsheet_pipeline::live::{run, LiveOptions, LiveSource, Provenance};

fn main() -> Result<(), Box<dyn Error>> {
    let wav = std::env::args()
        .nth(1)
        .ok_or("usage: live_wav FILE.wav [DELAY_MS]")?;
    let delay_ms: f64 = std::env::args().nth(2).map_or(Ok(150.0), |s| s.parse())?;
    let options = LiveOptions {
        source: LiveSource::File(wav.into()),
        delay: delay_ms / 1000.0,
        ..LiveOptions::default()
    };
    let fps = options.config.fps;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    writeln!(
        out,
        "frame\ttime\tfrom\tto\toffset\tphone\teyes\temotion\tprovenance\tlatency_ms"
    )?;
    let stats = run(options, |lf| {
        let f = &lf.frame;
        let line = format!(
            "{}\t{:.6}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
            f.index,
            lf.time(fps),
            f.from.get(),
            f.to.get(),
            f.offset,
            f.phone.name(),
            f.eyes.name(),
            f.emotion.map_or("-", |e| e.name()),
            match lf.provenance {
                Provenance::Final => "final",
                Provenance::Provisional => "provisional",
                _ => "fallback",
            },
            lf.latency_ms.map_or("-".into(), |l| format!("{l:.1}")),
        );
        writeln!(out, "{line}")
            .and_then(|()| out.flush())
            .map_err(|e| xsheet_core::Error::Io {
                at: xsheet_core::Location::default(),
                source: e,
            })
    })?;
    eprintln!(
        "{} frames; latency p50 {:.1} ms, p95 {:.1} ms, max {:.1} ms; {} overruns; \
         {} frames sent ahead of their audio",
        stats.frames,
        stats.latency_p50_ms,
        stats.latency_p95_ms,
        stats.latency_max_ms,
        stats.overruns,
        stats.ahead_of_audio
    );
    Ok(())
}
