//! The monitor end to end through cpal and a real ALSA playback PCM: the ALSA `file` plugin over
//! `null`, whose `file` is a FIFO that this test reads at real-time pace, like a loudspeaker.
//!
//! The `null` PCM takes samples as fast as they come, so on its own it would not pace the
//! stream; the FIFO does: the `file` plugin writes every period into it, and blocks while it is
//! full. The test shrinks the pipe to one page (4096 bytes, 21.3 ms of 48 kHz stereo S16) and
//! takes 5 ms blocks from it on absolute deadlines, so output frame `k` of the file "plays" at
//! `T0 + k / 48000`, `T0` being when the first block was read. The input is `fixtures/love.wav`
//! played at real-time pace (`Capture::from_file_paced`), whose capture times are known; the
//! monitor resamples it to 48 kHz and writes it to both channels as S16_LE. Cross-correlating
//! the file with the input finds where the input starts in it, and so when it came out.
//!
//! What the monitor cannot see is added on top of D: the pipe (at most 21.3 ms), the `file`
//! plugin's write buffer (it keeps one ALSA buffer back: 2 periods of 240 frames, 10 ms) and the
//! period being written (5 ms); the null slave reports no delay. So the lag must be within
//! [D − 5 ms, D + 21.3 + 10 + 5 + 5 ms]: 5 ms for the reader's and the feeder's scheduling.
//! Alone in its test binary, because it sets an environment variable.

use std::io::Read;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use xsheet_device::{Capture, Monitor, MonitorConfig, Recv, SampleFormat};

const PCM: &str = "xsheet_monitor";
const RATE: u32 = 48_000;
const BLOCK_FRAMES: usize = 240;

/// What the "loudspeaker" read: the bytes, and when it read the first block.
struct Heard {
    bytes: Vec<u8>,
    start: Instant,
    late_blocks: usize,
}

/// Reads the FIFO as a loudspeaker would: one block per 5 ms. Every open of the PCM opens the
/// FIFO (cpal opens it to read its configurations, then for the stream), so a session that ends
/// before `done` is set was one of those, and the next open starts over.
fn speaker(fifo: std::path::PathBuf, done: Arc<AtomicBool>) -> Heard {
    let block = BLOCK_FRAMES * 4;
    loop {
        let mut f = std::fs::File::open(&fifo).expect("open the FIFO");
        // The writer may already have filled more than a page (the pipe cannot shrink below
        // what it holds): drop that silence and try again.
        let mut junk = vec![0u8; 65536];
        for _ in 0..100 {
            if rustix::pipe::fcntl_setpipe_size(&f, 4096).is_ok() {
                break;
            }
            let _ = f.read(&mut junk);
        }
        let size = rustix::pipe::fcntl_getpipe_size(&f).expect("pipe size");
        let mut heard = Heard {
            bytes: Vec::new(),
            start: Instant::now(),
            late_blocks: 0,
        };
        let mut buf = vec![0u8; block];
        if size != 4096 {
            // Only an open that is not the stream's can end here; a stream's would fail below.
            heard.late_blocks = usize::MAX;
        }
        let mut j = 0u32;
        loop {
            if j > 0 {
                let due = heard.start
                    + Duration::from_secs_f64(f64::from(j) * BLOCK_FRAMES as f64 / f64::from(RATE));
                let now = Instant::now();
                if now < due {
                    std::thread::sleep(due - now);
                } else if now - due > Duration::from_millis(3) {
                    heard.late_blocks += 1;
                }
            }
            match f.read_exact(&mut buf) {
                Ok(()) => {
                    if j == 0 {
                        heard.start = Instant::now();
                    }
                    heard.bytes.extend_from_slice(&buf);
                    j += 1;
                }
                Err(_) => break,
            }
        }
        if done.load(Ordering::Acquire) {
            return heard;
        }
    }
}

fn normalised_correlation(a: &[f32], b: &[f32]) -> f64 {
    let (mut ab, mut aa, mut bb) = (0.0f64, 0.0f64, 0.0f64);
    for (&x, &y) in a.iter().zip(b) {
        ab += f64::from(x) * f64::from(y);
        aa += f64::from(x) * f64::from(x);
        bb += f64::from(y) * f64::from(y);
    }
    ab / (aa * bb).sqrt().max(1e-12)
}

#[test]
fn the_monitor_plays_the_input_delayed_by_d_through_an_alsa_pcm() {
    let delay = 0.150;
    let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/love.wav");
    let input_samples = xsheet_decode::read_all_16k(fixture)
        .expect("fixture")
        .samples;

    let dir = std::env::temp_dir().join(format!("xsheet-device-monitor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let fifo = dir.join("speaker.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo");
    assert!(made.success());
    let conf = dir.join("asound.conf");
    std::fs::write(
        &conf,
        format!(
            "</usr/share/alsa/alsa.conf>\n\
             pcm.{PCM} {{\n\
             \x20   type file\n\
             \x20   slave.pcm \"null\"\n\
             \x20   file \"{}\"\n\
             \x20   format \"raw\"\n\
             \x20   hint {{ show on description \"xsheet monitor test\" }}\n\
             }}\n",
            fifo.display()
        ),
    )
    .expect("conf");
    std::env::set_var("ALSA_CONFIG_PATH", &conf);

    let done = Arc::new(AtomicBool::new(false));
    let reader = std::thread::spawn({
        let (fifo, done) = (fifo.clone(), Arc::clone(&done));
        move || speaker(fifo, done)
    });

    let mut monitor = Monitor::open(&MonitorConfig {
        device: Some(PCM.into()),
        sample_rate: Some(RATE),
        channels: Some(2),
        sample_format: Some(SampleFormat::I16),
        buffer_frames: Some(BLOCK_FRAMES as u32),
        delay,
    })
    .expect("open the ALSA playback PCM");
    assert_eq!(monitor.info().rate, RATE);
    // rubato's delay for 10 ms chunks, 16 → 48 kHz: half an output chunk.
    assert_eq!(monitor.output_delay_frames(), 240);
    // Let the stream settle (the FIFO fills with silence), as a microphone would be opened first.
    std::thread::sleep(Duration::from_millis(200));

    let mut input = Capture::from_file_paced(fixture).expect("paced input");
    let mut origin: Option<Instant> = None;
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        assert!(Instant::now() < deadline, "the input never ended");
        match input
            .recv_timeout(Duration::from_millis(100))
            .expect("input")
        {
            Recv::Chunk(c) => {
                // The paced source delivers sample s at its start + s / 16 kHz: the earliest
                // chunk end minus its position is that start.
                let end = (c.start_sample + c.samples.len() as u64) as f64 / 16_000.0;
                let at = c
                    .captured_at
                    .checked_sub(Duration::from_secs_f64(end))
                    .expect("instant");
                origin = Some(origin.map_or(at, |o| o.min(at)));
                monitor.push(&c).expect("monitor");
            }
            Recv::Timeout => {}
            Recv::Ended => break,
            other => panic!("{other:?}"),
        }
    }
    let prefill = monitor.prefill().expect("prefill");
    let device_latency = monitor.device_latency();
    // The speaker's next end of file is the real one.
    done.store(true, Ordering::Release);
    monitor.drain(Duration::from_secs(2));
    let underruns = monitor.underruns();
    let underrun_frames = monitor.underrun_frames();
    drop(monitor);
    let heard = reader.join().expect("speaker thread");
    let origin = origin.expect("chunks");

    assert_ne!(
        heard.late_blocks,
        usize::MAX,
        "the pipe could not be shrunk"
    );
    assert_eq!(underruns, 0, "the ring ran dry ({underrun_frames} frames)");
    // S16_LE stereo: both channels carry the same mono signal.
    let frames: Vec<[i16; 2]> = heard
        .bytes
        .chunks_exact(4)
        .map(|b| {
            [
                i16::from_le_bytes([b[0], b[1]]),
                i16::from_le_bytes([b[2], b[3]]),
            ]
        })
        .collect();
    assert!(frames.iter().all(|f| f[0] == f[1]), "channels differ");
    // The upsampled signal has nothing above 8 kHz, so taking every third frame gives the
    // 16 kHz signal back (up to the filters' ripple), at each of the 3 phases.
    let left: Vec<f32> = frames.iter().map(|f| f32::from(f[0]) / 32768.0).collect();
    let n = input_samples.len();
    let (mut best, mut best_at) = (f64::MIN, (0usize, 0usize));
    // Searched within ±150 ms of D (a full search is too slow unoptimised): a lag found at an
    // edge of the window fails the bounds below.
    let expected = (origin + Duration::from_secs_f64(delay))
        .saturating_duration_since(heard.start)
        .as_secs_f64()
        * 16_000.0;
    let lo = (expected - 2400.0).max(0.0) as usize;
    let hi = expected as usize + 2400;
    for phase in 0..3 {
        let dec: Vec<f32> = left.iter().skip(phase).step_by(3).copied().collect();
        for lag in lo..hi.min(dec.len().saturating_sub(n)) {
            let c = normalised_correlation(&input_samples, &dec[lag..lag + n]);
            if c > best {
                best = c;
                best_at = (lag, phase);
            }
        }
    }
    let (lag, phase) = best_at;
    let out_frame = 3 * lag + phase;
    let came_out = heard.start + Duration::from_secs_f64(out_frame as f64 / f64::from(RATE));
    let lag_ms = came_out.duration_since(origin).as_secs_f64() * 1000.0;
    eprintln!(
        "monitor: correlation {best:.5}; the input starts at output frame {out_frame}; \
         lag {lag_ms:.1} ms for D = {:.0} ms (prefill {:.1} ms, device latency {:.1} ms as cpal \
         reports it, resampler {} frames); {} late speaker blocks",
        delay * 1000.0,
        prefill.as_secs_f64() * 1000.0,
        device_latency.as_secs_f64() * 1000.0,
        240,
        heard.late_blocks
    );
    // The file holds the input itself: correlation near 1, and the residual small.
    assert!(best > 0.999, "correlation {best}");
    let dec: Vec<f32> = left.iter().skip(phase).step_by(3).copied().collect();
    let (mut err, mut energy) = (0.0f64, 0.0f64);
    for (&x, &y) in input_samples.iter().zip(&dec[lag..lag + n]) {
        err += f64::from(x - y).powi(2);
        energy += f64::from(x).powi(2);
    }
    let rel = (err / energy).sqrt();
    assert!(rel < 0.03, "relative error {rel}");
    let slack = 21.3 + 10.0 + 5.0 + 5.0;
    assert!(
        lag_ms > delay * 1000.0 - 5.0 && lag_ms < delay * 1000.0 + slack,
        "lag {lag_ms:.1} ms"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
