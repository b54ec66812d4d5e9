//! `xsheet live`: a live voice (or a WAV played at real-time pace through the same capture
//! path) in, one JSON line per frame out, each frame at a fixed delay behind the audio.

use std::collections::VecDeque;
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use clap::{Args, ValueEnum};

use xsheet::rules::{Config, DelayedStream, Fallback, Provenance};
use xsheet::Frame;
use xsheet_live::{LiveInput, Recv};
use xsheet_recognize::stream::StreamingPhones;

/// `xsheet live` arguments.
#[derive(Args)]
pub struct LiveArgs {
    /// Play this WAV at real-time pace through the capture path instead of a microphone.
    #[arg(long, value_name = "FILE.wav")]
    pub input: Option<PathBuf>,
    /// The input device (see `xsheet devices`); the default input otherwise.
    #[arg(long, value_name = "NAME")]
    pub device: Option<String>,
    /// The fixed delay D: frame n goes out when its audio is D old.
    #[arg(long, default_value_t = 150.0)]
    pub delay_ms: f64,
    /// What to show where nothing is known yet: hold the last mouth, or go to rest.
    #[arg(long, value_enum, default_value = "hold")]
    pub fallback: FallbackArg,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
}

/// `--fallback`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FallbackArg {
    /// Hold the last key.
    Hold,
    /// Go to rest.
    Rest,
}

/// When each stretch of 16 kHz audio was captured.
struct CaptureClock {
    chunks: VecDeque<(u64, u64, Instant)>,
}

impl CaptureClock {
    /// The instant the sound at `time` seconds was captured.
    fn captured(&self, time: f64) -> Option<Instant> {
        let s = (time * 16_000.0) as u64;
        let &(_, end, at) = self.chunks.iter().find(|(a, b, _)| *a <= s && s < *b)?;
        at.checked_sub(Duration::from_secs_f64((end - s) as f64 / 16_000.0))
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Runs the live pipeline.
pub fn live(args: LiveArgs) -> Result<()> {
    let delay = args.delay_ms / 1000.0;
    let config = Config::at_fps(args.fps);
    config.validate()?;
    let fallback = match args.fallback {
        FallbackArg::Hold => Fallback::Hold,
        FallbackArg::Rest => Fallback::Rest,
    };
    let mut stream = DelayedStream::new(config, delay, fallback)?;
    let model = xsheet_recognize::PocketSphinx::model()?;
    let mut recognizer = StreamingPhones::new(&model)?;
    let mut input = match (&args.input, &args.device) {
        (Some(path), _) => LiveInput::from_file_paced(path)?,
        (None, device) => LiveInput::open(device.as_deref())?,
    };
    eprintln!(
        "xsheet live: {} at {} Hz; delay D = {} ms (+ capture {} ms)",
        input.info().name,
        input.info().rate,
        args.delay_ms,
        input.output_delay() as f64 / 16.0
    );
    let mut clock = CaptureClock {
        chunks: VecDeque::with_capacity(256),
    };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let mut latencies: Vec<f64> = Vec::new();
    let (mut committed, mut tentative) = (Vec::new(), Vec::new());
    let mut heard_end = 0u64;
    let mut last_at = Instant::now();
    let mut emit =
        |f: Frame, how: Provenance, clock: &CaptureClock, out: &mut dyn Write| -> Result<()> {
            let fps = args.fps;
            let t = f64::from(f.index) / fps;
            let latency = clock
                .captured(t)
                .map(|at| at.elapsed().as_secs_f64() * 1000.0);
            if let Some(l) = latency {
                latencies.push(l);
            }
            let line = serde_json::json!({
                "frame": f.index,
                "time": (t * 1e6).round() / 1e6,
                "from": f.from.get(),
                "to": f.to.get(),
                "offset": f.offset,
                "phone": f.phone.name(),
                "eyes": f.eyes.name(),
                "emotion": f.emotion.map(|e| e.name()),
                "latency_ms": latency.map(|l| (l * 10.0).round() / 10.0),
                "provenance": match how {
                    Provenance::Final => "final",
                    Provenance::Provisional => "provisional",
                    Provenance::Fallback => "fallback",
                },
            });
            writeln!(out, "{line}")?;
            out.flush()?;
            Ok(())
        };
    loop {
        match input.recv_timeout(Duration::from_millis(5))? {
            Recv::Chunk(chunk) => {
                let end = chunk.start_sample + chunk.samples.len() as u64;
                clock
                    .chunks
                    .push_back((chunk.start_sample, end, chunk.captured_at));
                if clock.chunks.len() > 400 {
                    clock.chunks.pop_front();
                }
                heard_end = end;
                last_at = chunk.captured_at;
                committed.clear();
                recognizer.feed(&chunk.samples, &mut committed, &mut tentative)?;
                for c in committed.drain(..) {
                    stream.push_phone(c)?;
                }
                stream.set_tentative(&tentative);
            }
            Recv::Timeout => {}
            Recv::Ended => break,
        }
        // The capture clock now: the newest audio's time plus how long ago it was captured.
        let now = heard_end as f64 / 16_000.0 + last_at.elapsed().as_secs_f64();
        let mut due = Vec::new();
        stream.emit_due(now, &mut |f, how| due.push((f, how)));
        for (f, how) in due {
            emit(f, how, &clock, &mut out)?;
        }
    }
    committed.clear();
    recognizer.finish(&mut committed)?;
    for c in committed.drain(..) {
        stream.push_phone(c)?;
    }
    stream.set_tentative(&[]);
    // Frames of the last of the audio still go out at their deadlines.
    let total = (heard_end as f64 / 16_000.0 * args.fps).round() as u32;
    while stream.next_frame() < total {
        let now = heard_end as f64 / 16_000.0 + last_at.elapsed().as_secs_f64();
        let mut due = Vec::new();
        stream.emit_due(now, &mut |f, how| {
            if f.index < total {
                due.push((f, how));
            }
        });
        for (f, how) in due {
            emit(f, how, &clock, &mut out)?;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    if std::env::var_os("XSHEET_DEBUG").is_some() {
        eprintln!(
            "xsheet live: capture clock covers {:?} to {:?} (samples), {} chunks",
            clock.chunks.front().map(|c| c.0),
            clock.chunks.back().map(|c| c.1),
            clock.chunks.len()
        );
    }
    let overruns = input.overruns();
    latencies.sort_by(f64::total_cmp);
    eprintln!(
        "xsheet live: {} frames; latency p50 {:.1} ms, p95 {:.1} ms, max {:.1} ms; {} overruns",
        latencies.len(),
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.95),
        latencies.last().copied().unwrap_or(0.0),
        overruns
    );
    if overruns > 0 {
        bail!("{overruns} capture chunks were lost (overruns)");
    }
    Ok(())
}
