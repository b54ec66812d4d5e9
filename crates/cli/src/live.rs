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
use xsheet_live::{LiveConfig, LiveInput, Monitor, MonitorConfig, Reconnect, Recv};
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

/// How [`run`] runs, beyond the engine's settings.
#[derive(Default)]
pub struct RunOptions {
    /// Keep the frames and cuts for the caller (the benchmark compares them with offline); a
    /// live session keeps nothing, so its memory stays flat.
    pub keep: bool,
    /// Keep the committed cuts only.
    pub keep_cuts: bool,
    /// Stop after this many 16 kHz samples.
    pub limit: Option<u64>,
    /// Play the input back at the delay.
    pub monitor: Option<Monitor>,
}

/// What one run of the live pipeline did.
pub struct RunStats {
    /// Every frame emitted, how it was made, and its capture-to-emit latency in ms.
    pub frames: Vec<(Frame, Provenance, Option<f64>)>,
    /// The committed phones, as the recognizer finally gave them.
    pub cuts: Vec<xsheet::PhoneCut>,
    /// Seconds of audio.
    pub audio_seconds: f64,
    /// Capture chunks lost.
    pub overruns: u64,
    /// Times the input device was reopened, and the 16 kHz samples of silence that filled the
    /// gaps.
    pub reconnects: u64,
    /// See `reconnects`.
    pub gap_samples: u64,
    /// Monitor underruns (callbacks that found nothing to play).
    pub monitor_underruns: u64,
}

/// Runs the pipeline on one input: capture → streaming recognition → the engine at delay D.
/// `on_frame` sees each frame as it goes out.
pub fn run(
    mut input: LiveInput,
    config: Config,
    delay: f64,
    fallback: Fallback,
    options: RunOptions,
    mut on_frame: impl FnMut(&Frame, Provenance, Option<f64>) -> Result<()>,
) -> Result<RunStats> {
    let RunOptions {
        keep,
        keep_cuts,
        limit,
        mut monitor,
    } = options;
    let keep_cuts = keep || keep_cuts;
    let fps = config.fps;
    let mut stream = DelayedStream::new(config, delay, fallback)?;
    let model = xsheet_recognize::PocketSphinx::model()?;
    let mut recognizer = StreamingPhones::new(&model)?;
    let mut clock = CaptureClock {
        chunks: VecDeque::with_capacity(256),
    };
    let mut stats = RunStats {
        frames: Vec::new(),
        cuts: Vec::new(),
        audio_seconds: 0.0,
        overruns: 0,
        reconnects: 0,
        gap_samples: 0,
        monitor_underruns: 0,
    };
    let (mut committed, mut tentative) = (Vec::new(), Vec::new());
    let mut heard_end = 0u64;
    let mut last_at = Instant::now();
    let mut emit =
        |f: Frame, how: Provenance, clock: &CaptureClock, stats: &mut RunStats| -> Result<()> {
            let t = f64::from(f.index) / fps;
            let latency = clock
                .captured(t)
                .map(|at| at.elapsed().as_secs_f64() * 1000.0);
            on_frame(&f, how, latency)?;
            if keep {
                stats.frames.push((f, how, latency));
            }
            Ok(())
        };
    let mut due = Vec::new();
    loop {
        let mut reached_limit = false;
        match input.recv_timeout(Duration::from_millis(5))? {
            Recv::Chunk(mut chunk) => {
                if let Some(limit) = limit {
                    let room = limit.saturating_sub(chunk.start_sample) as usize;
                    if chunk.samples.len() >= room {
                        chunk.samples.truncate(room);
                        reached_limit = true;
                    }
                }
                if let Some(m) = &mut monitor {
                    m.push(&chunk)?;
                }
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
                    if keep_cuts {
                        stats.cuts.push(c);
                    }
                    stream.push_phone(c)?;
                }
                stream.set_tentative(&tentative);
            }
            Recv::Timeout => {}
            Recv::Ended => break,
            Recv::Lost(why) => {
                eprintln!("xsheet live: {why}; reconnecting (frames go on from the fallback)");
            }
            Recv::Reconnected {
                gap_samples,
                attempts,
            } => {
                eprintln!(
                    "xsheet live: {} is back after {:.2} s ({attempts} attempts); the gap is silence",
                    input.info().name,
                    gap_samples as f64 / 16_000.0
                );
            }
        }
        if let Some(m) = &monitor {
            m.check()?;
        }
        // The capture clock now: the newest audio's time plus how long ago it was captured.
        let now = heard_end as f64 / 16_000.0 + last_at.elapsed().as_secs_f64();
        due.clear();
        stream.emit_due(now, &mut |f, how| due.push((f, how)));
        for &(f, how) in &due {
            emit(f, how, &clock, &mut stats)?;
        }
        if reached_limit {
            break;
        }
    }
    committed.clear();
    recognizer.finish(&mut committed)?;
    for c in committed.drain(..) {
        if keep_cuts {
            stats.cuts.push(c);
        }
        stream.push_phone(c)?;
    }
    stream.set_tentative(&[]);
    // Frames of the last of the audio still go out at their deadlines.
    let total = (heard_end as f64 / 16_000.0 * fps).round() as u32;
    while stream.next_frame() < total {
        let now = heard_end as f64 / 16_000.0 + last_at.elapsed().as_secs_f64();
        due.clear();
        stream.emit_due(now, &mut |f, how| {
            if f.index < total {
                due.push((f, how));
            }
        });
        for &(f, how) in &due {
            emit(f, how, &clock, &mut stats)?;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    stats.audio_seconds = heard_end as f64 / 16_000.0;
    stats.overruns = input.overruns();
    stats.reconnects = input.reconnects();
    stats.gap_samples = input.gap_samples();
    input.stop();
    if let Some(mut m) = monitor {
        // What is queued is D of audio: let it play out.
        m.drain(Duration::from_secs_f64(delay + 0.5));
        stats.monitor_underruns = m.underruns();
    }
    Ok(stats)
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
    if let Some(s) = args.seconds {
        if !(s.is_finite() && s > 0.0) {
            bail!("--seconds {s}: give a positive number of seconds");
        }
    }
    if args.reconnect && args.input.is_some() {
        bail!("--reconnect is for a device; a file (--input) cannot disappear");
    }
    let input = match (&args.input, &args.device) {
        (Some(path), _) => LiveInput::from_file_paced(path)?,
        (None, device) => LiveInput::open_with(&LiveConfig {
            device: device.clone(),
            buffer_frames: args.period,
            sample_rate: args.rate,
            channels: args.channels,
            sample_format: args.sample_format.map(|f| match f {
                FormatArg::I16 => xsheet_live::SampleFormat::I16,
                FormatArg::I32 => xsheet_live::SampleFormat::I32,
                FormatArg::F32 => xsheet_live::SampleFormat::F32,
            }),
            reconnect: args.reconnect.then(Reconnect::default),
            ..LiveConfig::default()
        })?,
    };
    eprintln!(
        "xsheet live: {} at {} Hz; delay D = {} ms (+ capture {} ms)",
        input.info().name,
        input.info().rate,
        args.delay_ms,
        input.output_delay() as f64 / 16.0
    );
    let monitor = if args.monitor {
        let m = Monitor::open(&MonitorConfig {
            device: args.monitor_device.clone(),
            delay,
            ..MonitorConfig::default()
        })?;
        eprintln!(
            "xsheet live: monitor on {} at {} Hz, {} ch {}; it adds {:.1} ms of resampling and \
             {:.1} ms of device latency inside D",
            m.info().name,
            m.info().rate,
            m.info().channels,
            m.info().format,
            m.output_delay() as f64 * 1000.0 / f64::from(m.info().rate),
            m.device_latency().as_secs_f64() * 1000.0
        );
        Some(m)
    } else {
        None
    };
    let options = RunOptions {
        keep: false,
        keep_cuts: args.cuts.is_some(),
        limit: args.seconds.map(|s| (s * 16_000.0).round() as u64),
        monitor,
    };
    let view = if args.view {
        let avatar = std::sync::Arc::new(crate::visual::load_avatar(&args.avatar)?);
        let mut vc = xsheet_view::ViewConfig::new(avatar, args.fps);
        // The page shows D: the mouth is that far behind the voice (unless --monitor delays it).
        vc.delay = Duration::try_from_secs_f64(args.delay_ms / 1000.0).ok();
        if let Some(bind) = args.bind {
            vc.bind = bind;
        }
        vc.allow_remote = args.allow_remote;
        let server = xsheet_view::serve(vc)?;
        eprintln!("xsheet live: the avatar is at {}", server.url());
        Some(server)
    } else {
        None
    };
    let sender = view.as_ref().map(|v| v.sender());
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let fps = args.fps;
    // Latencies in 0.1 ms bins up to 10 s: a fixed-size histogram, not a growing list.
    let mut histogram = vec![0u64; 100_001];
    let mut frames = 0u64;
    let stats = run(
        input,
        config,
        delay,
        fallback,
        options,
        |f, how, latency| {
            frames += 1;
            if let Some(l) = latency {
                histogram[((l * 10.0).round() as usize).min(100_000)] += 1;
            }
            if let Some(s) = &sender {
                // The frame goes out now, at its deadline: the page draws it at once.
                s.push(*f, s.now());
            }
            let t = f64::from(f.index) / fps;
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
                "provenance": provenance_name(how),
            });
            writeln!(out, "{line}")?;
            out.flush()?;
            Ok(())
        },
    )?;
    let counted: u64 = histogram.iter().sum();
    let quantile = |q: f64| {
        let target = (q * counted as f64).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (bin, n) in histogram.iter().enumerate() {
            seen += n;
            if seen >= target {
                return bin as f64 / 10.0;
            }
        }
        0.0
    };
    eprintln!(
        "xsheet live: {frames} frames; latency p50 {:.1} ms, p95 {:.1} ms, max {:.1} ms; {} overruns",
        quantile(0.5),
        quantile(0.95),
        quantile(1.0),
        stats.overruns
    );
    if stats.reconnects > 0 {
        eprintln!(
            "xsheet live: {} reconnects; {:.2} s of silence filled the gaps",
            stats.reconnects,
            stats.gap_samples as f64 / 16_000.0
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

/// The provenance as the JSON lines write it.
pub fn provenance_name(how: Provenance) -> &'static str {
    match how {
        Provenance::Final => "final",
        Provenance::Provisional => "provisional",
        Provenance::Fallback => "fallback",
    }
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
}

/// Process CPU seconds so far (user + system), from /proc.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1.to_string();
            let f: Vec<&str> = rest.split_whitespace().collect();
            let utime: f64 = f.get(11)?.parse().ok()?;
            let stime: f64 = f.get(12)?.parse().ok()?;
            Some((utime + stime) / 100.0)
        })
        .unwrap_or(0.0)
}

/// Streams every file at real-time pace for each delay and prints the latency/accuracy curve.
pub fn bench_latency(args: BenchLatencyArgs) -> Result<()> {
    let mut wavs: Vec<PathBuf> = std::fs::read_dir(&args.corpus)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    wavs.sort();
    if let Some(n) = args.limit {
        wavs.truncate(n);
    }
    if wavs.is_empty() {
        bail!("{}: no .wav files", args.corpus.display());
    }
    let keymap = xsheet::KeyMap::default();
    // same_picture: the frame shows what the offline frame shows (mouth image, eyes, emotion);
    // identical: every field, the engine's phone numbering included.
    println!("D_ms\tp50_ms\tp95_ms\tmax_ms\tsame_picture\tidentical\tkeyframe_acc\tcpu_per_audio_s\toverruns\tfiles");
    for &d in &args.delay_ms {
        let (mut lat, mut same, mut total, mut kf_ok, mut kf_n) =
            (Vec::new(), 0usize, 0usize, 0usize, 0usize);
        let mut same_picture = 0usize;
        // Per provenance (final, provisional, fallback): frames, and frames showing the same image.
        let mut by_how = [(0usize, 0usize); 3];
        let mut why = [0usize; 4];
        let (mut cpu, mut audio, mut overruns) = (0.0, 0.0, 0u64);
        for wav in &wavs {
            let input = LiveInput::from_file_paced(wav)?;
            let c0 = cpu_seconds();
            let stats = run(
                input,
                Config::default(),
                d / 1000.0,
                Fallback::Hold,
                RunOptions {
                    keep: true,
                    ..RunOptions::default()
                },
                |_, _, _| Ok(()),
            )?;
            cpu += cpu_seconds() - c0;
            audio += stats.audio_seconds;
            overruns += stats.overruns;
            // The same recognizer offline: its committed cuts through the batch engine.
            let offline = xsheet::rules::animate(
                &xsheet::Cuts {
                    phones: stats.cuts.clone(),
                    ..xsheet::Cuts::default()
                },
                &Config::default(),
            )?;
            for ((f, how, l), g) in stats.frames.iter().zip(&offline.frames) {
                total += 1;
                same += usize::from(f == g);
                same_picture += usize::from(
                    f.image() == g.image() && f.eyes == g.eyes && f.emotion == g.emotion,
                );
                let k = match how {
                    Provenance::Final => 0,
                    Provenance::Provisional => 1,
                    _ => 2,
                };
                by_how[k].0 += 1;
                by_how[k].1 += usize::from(f.image() == g.image());
                if f.image() != g.image() {
                    let c = if f.from != g.from {
                        0
                    } else if f.to != g.to {
                        1
                    } else {
                        2
                    };
                    why[c] += 1;
                    if f.phone != g.phone {
                        why[3] += 1;
                    }
                }
                if let Some(l) = l {
                    lat.push(*l);
                }
            }
            let phn = wav.with_extension("phn");
            if phn.exists() {
                let reference =
                    xsheet::cuts::read_file(&phn, Some("timit"), &Default::default())?.cuts;
                let key_at = |t: f64| {
                    reference
                        .phones
                        .iter()
                        .find(|c| c.start <= t && t < c.end)
                        .map_or(1, |c| keymap.spec(c.phone).first(true).get())
                };
                for (f, _, _) in &stats.frames {
                    let t = (f64::from(f.index) + 0.5) / 30.0;
                    if t >= reference.duration() {
                        continue;
                    }
                    kf_n += 1;
                    kf_ok += usize::from(keymap.spec(f.phone).first(true).get() == key_at(t));
                }
            }
        }
        lat.sort_by(f64::total_cmp);
        println!(
            "{d}\t{:.1}\t{:.1}\t{:.1}\t{:.1}%\t{:.1}%\t{}\t{:.3}\t{overruns}\t{}",
            percentile(&lat, 0.5),
            percentile(&lat, 0.95),
            lat.last().copied().unwrap_or(0.0),
            100.0 * same_picture as f64 / total.max(1) as f64,
            100.0 * same as f64 / total.max(1) as f64,
            if kf_n > 0 {
                format!("{:.1}%", 100.0 * kf_ok as f64 / kf_n as f64)
            } else {
                "-".into()
            },
            cpu / audio.max(1e-9),
            wavs.len()
        );
        if std::env::var_os("XSHEET_DEBUG").is_some() {
            eprintln!(
                "  differ: from {} to {} offset {} (phone differs {})",
                why[0], why[1], why[2], why[3]
            );
            for (name, (n, ok)) in ["final", "provisional", "fallback"].iter().zip(by_how) {
                eprintln!(
                    "  {name}: {:.1}% of frames, {:.1}% same image",
                    100.0 * n as f64 / total.max(1) as f64,
                    100.0 * ok as f64 / n.max(1) as f64
                );
            }
        }
    }
    Ok(())
}
