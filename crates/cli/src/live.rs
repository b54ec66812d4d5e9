//! `xsheet live`: a live voice (or a WAV played at real-time pace through the same capture
//! path) in, one JSON line per frame out, each frame at a fixed delay behind the audio.

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Result};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};

use xsheet::device::{CaptureConfig, MonitorConfig, Reconnect};
use xsheet::pipeline::live::{
    bench, Config, Fallback, LiveFrame, LiveOptions, LiveRecognizer, LiveSource, Session,
};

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
    #[arg(
        long,
        default_value = "hold",
        value_parser = PossibleValuesParser::new(Fallback::NAMES).try_map(|s| s.parse::<Fallback>())
    )]
    pub fallback: Fallback,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Also show the avatar talking in a web page served on 127.0.0.1 (the URL is printed).
    #[arg(long)]
    pub view: bool,
    /// The avatar for --view.
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub avatar: String,
    /// Where --view listens (default 127.0.0.1 on a free port).
    #[arg(long, value_name = "ADDR:PORT")]
    pub bind: Option<std::net::SocketAddr>,
    /// Let --view listen on an address other than loopback (anyone who can reach it sees the
    /// avatar).
    #[arg(long)]
    pub allow_remote: bool,
    /// Play the input back through an output device, delayed by D like the frames, so that
    /// voice and mouth are in sync.
    #[arg(long)]
    pub monitor: bool,
    /// The output device for --monitor (see `xsheet devices`); the default output otherwise.
    #[arg(long, value_name = "NAME", requires = "monitor")]
    pub monitor_device: Option<String>,
    /// When the input device fails or disappears, reopen it by name (with backoff) instead of
    /// stopping; the time it was gone is filled with silence, so frame times stay right.
    #[arg(long)]
    pub reconnect: bool,
    /// The input device's period, in frames (default: the device's own).
    #[arg(long, value_name = "FRAMES")]
    pub period: Option<u32>,
    /// The input device's rate to ask for (default: the device's own).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<u32>,
    /// The input device's channel count to ask for.
    #[arg(long, value_name = "N")]
    pub channels: Option<u16>,
    /// The input device's sample format to ask for.
    #[arg(long, value_enum, value_name = "FORMAT")]
    pub sample_format: Option<FormatArg>,
    /// Stop after this many seconds of audio.
    #[arg(long, value_name = "SECS")]
    pub seconds: Option<f64>,
    /// Write the phones the recognizer committed to this file (JSON cuts) at the end; they are
    /// kept in memory until then.
    #[arg(long, value_name = "FILE.json")]
    pub cuts: Option<PathBuf>,
    /// The streaming recogniser: auto (the one right most often at the delay: allphone below
    /// 80 ms, whisper-probe-h40 up to 140 ms, whisper-probe beyond; allphone, with a notice, where
    /// the acoustic model cannot be loaded), pocketsphinx-allphone, acoustic (the default model of models/acoustic/) or
    /// acoustic:NAME, with any decoder settings (acoustic:NAME,lag=6,min=3,penalty=4,scale=1).
    #[arg(long, value_name = "NAME", default_value = xsheet::pipeline::live::AUTO)]
    pub recognizer: String,
}

/// `--sample-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// 16-bit integer.
    I16,
    /// 32-bit integer.
    I32,
    /// 32-bit float.
    F32,
}

/// Runs the live pipeline.
pub fn live(args: LiveArgs) -> Result<()> {
    let delay = args.delay_ms / 1000.0;
    let config = Config::at_fps(args.fps);
    config.validate()?;
    let fallback = args.fallback;
    if let Some(s) = args.seconds {
        if !(s.is_finite() && s > 0.0) {
            bail!("--seconds {s}: give a positive number of seconds");
        }
    }
    if args.reconnect && args.input.is_some() {
        bail!("--reconnect is for a device; a file (--input) cannot disappear");
    }
    let source = match (&args.input, &args.device) {
        (Some(path), _) => LiveSource::File(path.clone()),
        (None, device) => LiveSource::Device(device.clone()),
    };
    let mut session = Session::start(LiveOptions {
        source,
        config,
        delay,
        fallback,
        capture: CaptureConfig {
            buffer_frames: args.period,
            sample_rate: args.rate,
            channels: args.channels,
            sample_format: args.sample_format.map(|f| match f {
                FormatArg::I16 => xsheet::device::SampleFormat::I16,
                FormatArg::I32 => xsheet::device::SampleFormat::I32,
                FormatArg::F32 => xsheet::device::SampleFormat::F32,
            }),
            reconnect: args.reconnect.then(Reconnect::default),
            ..CaptureConfig::default()
        },
        monitor: args.monitor.then(|| MonitorConfig {
            device: args.monitor_device.clone(),
            ..MonitorConfig::default()
        }),
        limit_seconds: args.seconds,
        keep_cuts: args.cuts.is_some(),
        recognizer: LiveRecognizer::Named(args.recognizer.clone()),
        ..LiveOptions::default()
    })?;
    eprintln!(
        "xsheet live: {} at {} Hz; delay D = {} ms (+ capture {} ms); recogniser {} \
         (commits {:.1} ms after a phone's end)",
        session.input_info().name,
        session.input_info().rate,
        args.delay_ms,
        session.capture_delay() * 1000.0,
        session.recognizer(),
        session.lookahead() * 1000.0
    );
    if let Some(m) = session.monitor() {
        eprintln!(
            "xsheet live: monitor on {} at {} Hz, {} ch {}; it adds {:.1} ms of resampling and \
             {:.1} ms of device latency inside D",
            m.info.name,
            m.info.rate,
            m.info.channels,
            m.info.format,
            m.output_delay * 1000.0,
            m.device_latency.as_secs_f64() * 1000.0
        );
    }
    let view = if args.view {
        let avatar = std::sync::Arc::new(crate::visual::load_avatar(&args.avatar)?);
        let mut vc = xsheet::view::ViewConfig::new(avatar, args.fps);
        // The page shows D: the mouth is that far behind the voice (unless --monitor delays it).
        vc.delay = Duration::try_from_secs_f64(args.delay_ms / 1000.0).ok();
        if let Some(bind) = args.bind {
            vc.bind = bind;
        }
        vc.allow_remote = args.allow_remote;
        let server = xsheet::view::serve(vc)?;
        eprintln!("xsheet live: the avatar is at {}", server.url());
        Some(server)
    } else {
        None
    };
    let sender = view.as_ref().map(|v| v.sender());
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let fps = args.fps;
    for lf in &mut session {
        let lf = lf?;
        let f = &lf.frame;
        if let Some(s) = &sender {
            // The frame goes out now, at its deadline: the page draws it at once.
            s.push(*f, s.now());
        }
        writeln!(out, "{}", frame_line(&lf, fps))?;
        out.flush()?;
    }
    let stats = session.stop()?;
    eprintln!(
        "xsheet live: {} frames; latency p50 {:.1} ms, p95 {:.1} ms, max {:.1} ms; {} overruns; \
         {} frames sent ahead of their audio",
        stats.frames,
        stats.latency_p50_ms,
        stats.latency_p95_ms,
        stats.latency_max_ms,
        stats.overruns,
        stats.ahead_of_audio
    );
    if stats.reconnects > 0 {
        eprintln!(
            "xsheet live: {} reconnects; {:.2} s of silence filled the gaps",
            stats.reconnects,
            stats.gap_samples as f64 / xsheet::core::audio::SAMPLE_RATE_F64
        );
    }
    if args.monitor {
        eprintln!(
            "xsheet live: monitor: {} underruns",
            stats.monitor_underruns
        );
    }
    if let Some(path) = &args.cuts {
        let found = xsheet::Cuts {
            phones: stats.cuts.clone(),
            ..xsheet::Cuts::default()
        };
        let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
        xsheet::cuts::writer_for("json")?.write(&found, &mut out)?;
        out.flush()?;
    }
    if stats.overruns > 0 {
        bail!("{} capture chunks were lost (overruns)", stats.overruns);
    }
    Ok(())
}

/// One frame as `xsheet live` writes it: a JSON object on one line.
fn frame_line(lf: &LiveFrame, fps: f64) -> serde_json::Value {
    let f = &lf.frame;
    let t = lf.time(fps);
    serde_json::json!({
        "frame": f.index,
        "time": (t * 1e6).round() / 1e6,
        "from": f.from.get(),
        "to": f.to.get(),
        "offset": f.offset,
        "phone": f.phone.name(),
        "eyes": f.eyes.name(),
        "emotion": f.emotion.map(|e| e.name()),
        "latency_ms": lf.latency_ms.map(|l| (l * 10.0).round() / 10.0),
        "provenance": lf.provenance.name(),
    })
}

/// `xsheet bench latency` arguments.
#[derive(Args)]
pub struct BenchLatencyArgs {
    /// A folder of WAVs (with `.phn` hand labels where available): fixtures/ or timit-dev.
    #[arg(long, value_name = "DIR")]
    pub corpus: PathBuf,
    /// The delays to try, in ms.
    #[arg(long, value_delimiter = ',', default_value = "50,100,150,200,300")]
    pub delay_ms: Vec<f64>,
    /// Use only the first N files.
    #[arg(long)]
    pub limit: Option<usize>,
    /// The streaming recogniser: auto (the one right most often at the delay: allphone below
    /// 80 ms, whisper-probe-h40 up to 140 ms, whisper-probe beyond; allphone, with a notice, where
    /// the acoustic model cannot be loaded), pocketsphinx-allphone, acoustic (the default model of models/acoustic/) or
    /// acoustic:NAME, with any decoder settings (acoustic:NAME,lag=6,min=3,penalty=4,scale=1).
    #[arg(long, value_name = "NAME", default_value = xsheet::pipeline::live::AUTO)]
    pub recognizer: String,
    /// Also compare every live frame with what `xsheet sync FILE` draws (the default ears, no
    /// transcript): the same_as_sync column (mouth image and eyes), and key_as_sync (the
    /// nearest keyframe).
    #[arg(long)]
    pub against_sync: bool,
    /// Push each file at once, the audio being the clock, instead of playing it at real-time
    /// pace: the same frames (they depend on the audio only), as fast as the CPU allows; the
    /// latency columns are then 0.
    #[arg(long)]
    pub audio_clock: bool,
}

/// `n` of `of` as a percentage, or `-` where nothing was checked.
fn share(n: usize, of: usize) -> String {
    if of > 0 {
        format!("{:.1}%", 100.0 * n as f64 / of as f64)
    } else {
        "-".into()
    }
}

/// Streams every file at real-time pace for each delay and prints the latency/accuracy curve.
pub fn bench_latency(args: BenchLatencyArgs) -> Result<()> {
    let wavs = bench::corpus_wavs(&args.corpus, args.limit)?;
    // same_picture: the frame shows what the offline frame shows (mouth image, eyes, emotion);
    // identical: every field, the engine's phone numbering included.
    let sync = if args.against_sync {
        let (frames, notices) = bench::sync_frames(&wavs)?;
        for n in notices {
            crate::warn(&n);
        }
        Some(frames)
    } else {
        None
    };
    println!("D_ms\tp50_ms\tp95_ms\tmax_ms\tsame_picture\tidentical\tkeyframe_acc\tsame_as_sync\tcpu_per_audio_s\toverruns\tfiles\tkey_as_sync\trecognizer\tload_cpu_s");
    for &d in &args.delay_ms {
        let pace = if args.audio_clock {
            bench::Pace::AudioClock
        } else {
            bench::Pace::RealTime
        };
        let row = bench::latency_row_paced(&wavs, d, &args.recognizer, sync.as_deref(), pace)?;
        let total = row.frames.max(1) as f64;
        println!(
            "{d}\t{:.1}\t{:.1}\t{:.1}\t{:.1}%\t{:.1}%\t{}\t{}\t{:.3}\t{}\t{}\t{}\t{}\t{:.3}",
            row.p50_ms,
            row.p95_ms,
            row.max_ms,
            100.0 * row.same_picture as f64 / total,
            100.0 * row.identical as f64 / total,
            share(row.keyframe_ok, row.keyframe_checked),
            share(row.same_as_sync, row.sync_checked),
            row.cpu_per_audio_s,
            row.overruns,
            row.files,
            share(row.key_as_sync, row.sync_checked),
            row.recognizer,
            row.load_cpu_s
        );
        if std::env::var_os("XSHEET_DEBUG").is_some() {
            let why = row.differ;
            eprintln!(
                "  differ: from {} to {} offset {} (phone differs {})",
                why[0], why[1], why[2], why[3]
            );
            for (name, (n, ok)) in ["final", "provisional", "fallback"]
                .iter()
                .zip(row.by_provenance)
            {
                eprintln!(
                    "  {name}: {:.1}% of frames, {:.1}% same image",
                    100.0 * n as f64 / total,
                    100.0 * ok as f64 / n.max(1) as f64
                );
            }
        }
    }
    Ok(())
}
