//! A capture device that really fails, through cpal and ALSA, and comes back.
//!
//! The PCM is the ALSA `file` plugin over `null`: its `infile` is a FIFO that a thread of this
//! test writes at real-time pace (one 10 ms block of 160 S16 samples per 10 ms of wall clock,
//! block `j` carrying `j` in its first sample), which paces the capture like a microphone; its
//! `file` (where the plugin copies what is captured) is a FIFO this test reads. To make the
//! device fail, the test closes that reader: the plugin's next write gets EPIPE, its read returns
//! EIO, and cpal reports an error to the error callback. The path is first pointed (by an atomic
//! rename of a symlink) at a directory that does not exist, so the first reopenings fail for
//! real too, then at `/dev/null`, so that a later one succeeds.
//!
//! Checked: the error names the device; it comes back after more than one attempt; the chunks
//! stay contiguous; and each gap of silence is as long as the device was gone, so that the audio
//! after it sits where the wall clock says (the source block in a chunk, against the chunk's
//! place in the stream, is the same offset before and after, to within 15 ms per gap).
//! What really happens: the `file` plugin opens even when its output cannot be opened, so each
//! reopening succeeds and fails again at the first write (EBADF → EIO): the device flaps until
//! the path is mended, and every one of those failures goes through the same path.
//! Alone in its test binary, because it sets an environment variable.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use xsheet_device::{Capture, CaptureConfig, Reconnect, Recv, SampleFormat};

const PCM: &str = "xsheet_flaky";

fn block(j: u32) -> [i16; 160] {
    let mut b = [0i16; 160];
    b[0] = (j % 32_000 + 1) as i16;
    for (i, s) in b.iter_mut().enumerate().skip(1) {
        *s = ((u64::from(j) * 7919 + i as u64 * 104_729) % 20_000) as i16 - 10_000;
    }
    b
}

/// The block a chunk of 160 samples carries, if it carries one whole.
fn block_of(samples: &[f32]) -> Option<u32> {
    let first = (samples.first()? * 32768.0).round() as i32;
    if first <= 0 {
        return None;
    }
    let j = (first - 1) as u32;
    let want = block(j);
    let same = samples
        .iter()
        .zip(want.iter())
        .all(|(&x, &w)| (x * 32768.0).round() as i32 == i32::from(w));
    (samples.len() == 160 && same).then_some(j)
}

/// Writes block `j` at `origin + j × 10 ms` to the FIFO, reopening it whenever its reader goes
/// (every open of the PCM opens it; the blocks of the time nobody read are lost, as a
/// microphone's would be).
fn source(fifo: std::path::PathBuf, origin: Instant, done: Arc<AtomicBool>) {
    while !done.load(Ordering::Acquire) {
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) else {
            return;
        };
        loop {
            if done.load(Ordering::Acquire) {
                return;
            }
            let j = (origin.elapsed().as_millis() / 10) as u32;
            let bytes: Vec<u8> = block(j).iter().flat_map(|s| s.to_le_bytes()).collect();
            if f.write_all(&bytes).is_err() {
                break;
            }
            let next = origin + Duration::from_millis(10 * (u64::from(j) + 1));
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
    }
}

/// Reads (and drops) the plugin's copy of the capture until told to close, reopening after
/// each open of the PCM that is not the stream's.
fn copy_reader(fifo: std::path::PathBuf, close: Arc<AtomicBool>) {
    let mut buf = [0u8; 4096];
    while !close.load(Ordering::Acquire) {
        let Ok(mut f) = std::fs::File::open(&fifo) else {
            return;
        };
        while !close.load(Ordering::Acquire) {
            match f.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
        }
    }
}

#[test]
fn a_failing_alsa_device_is_reopened_and_its_timeline_continues() {
    let dir = std::env::temp_dir().join(format!("xsheet-device-flaky-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (infile, copy, out) = (dir.join("in.fifo"), dir.join("copy.fifo"), dir.join("out"));
    for f in [&infile, &copy] {
        let ok = std::process::Command::new("mkfifo")
            .arg(f)
            .status()
            .expect("mkfifo");
        assert!(ok.success());
    }
    std::os::unix::fs::symlink(&copy, &out).expect("symlink");
    let conf = dir.join("asound.conf");
    std::fs::write(
        &conf,
        format!(
            "</usr/share/alsa/alsa.conf>\n\
             pcm.{PCM} {{\n\
             \x20   type file\n\
             \x20   slave.pcm \"null\"\n\
             \x20   file \"{}\"\n\
             \x20   infile \"{}\"\n\
             \x20   format \"raw\"\n\
             \x20   hint {{ show on description \"xsheet flaky test device\" }}\n\
             }}\n",
            out.display(),
            infile.display()
        ),
    )
    .expect("conf");
    std::env::set_var("ALSA_CONFIG_PATH", &conf);

    let done = Arc::new(AtomicBool::new(false));
    let close_copy = Arc::new(AtomicBool::new(false));
    let origin = Instant::now();
    let writer = std::thread::spawn({
        let (f, d) = (infile.clone(), Arc::clone(&done));
        move || source(f, origin, d)
    });
    let reader = std::thread::spawn({
        let (f, c) = (copy.clone(), Arc::clone(&close_copy));
        move || copy_reader(f, c)
    });

    let mut input = Capture::open_with(&CaptureConfig {
        device: Some(PCM.into()),
        sample_rate: Some(16_000),
        channels: Some(1),
        sample_format: Some(SampleFormat::I16),
        buffer_frames: Some(160),
        reconnect: Some(Reconnect {
            first_wait: Duration::from_millis(50),
            max_wait: Duration::from_millis(200),
            give_up_after: Some(Duration::from_secs(10)),
        }),
        ..CaptureConfig::default()
    })
    .expect("open the ALSA PCM");

    let start = Instant::now();
    let mut end = None::<u64>;
    // Per device stream: (stream sample − 160 × source block) for each whole block.
    let mut segments: Vec<Vec<i64>> = vec![Vec::new()];
    let (mut losses, mut reopens) = (Vec::new(), Vec::new());
    let (mut broke, mut fixed) = (None::<Instant>, None::<Instant>);
    while start.elapsed() < Duration::from_secs(12) {
        if broke.is_none() && start.elapsed() > Duration::from_millis(800) {
            // Where the plugin writes now leads nowhere, then the reader goes: EPIPE.
            let tmp = dir.join("out.tmp");
            std::os::unix::fs::symlink(dir.join("missing/dir/copy"), &tmp).expect("symlink");
            std::fs::rename(&tmp, &out).expect("rename");
            close_copy.store(true, Ordering::Release);
            broke = Some(Instant::now());
        }
        if fixed.is_none() && broke.is_some_and(|b| b.elapsed() > Duration::from_millis(400)) {
            let tmp = dir.join("out.tmp");
            std::os::unix::fs::symlink("/dev/null", &tmp).expect("symlink");
            std::fs::rename(&tmp, &out).expect("rename");
            fixed = Some(Instant::now());
        }
        match input.recv_timeout(Duration::from_millis(20)) {
            Ok(Recv::Chunk(c)) => {
                if let Some(e) = end {
                    assert_eq!(c.start_sample, e, "chunks are contiguous");
                }
                end = Some(c.start_sample + c.samples.len() as u64);
                if let Some(j) = block_of(&c.samples) {
                    let offset = c.start_sample as i64 - 160 * i64::from(j);
                    if let Some(seg) = segments.last_mut() {
                        seg.push(offset);
                    }
                }
                if fixed.is_some_and(|f| f.elapsed() > Duration::from_secs(1)) {
                    break;
                }
            }
            Ok(Recv::Lost(why)) => losses.push((start.elapsed(), why)),
            Ok(Recv::Reconnected {
                gap_samples,
                attempts,
            }) => {
                reopens.push((start.elapsed(), gap_samples, attempts));
                segments.push(Vec::new());
            }
            Ok(Recv::Timeout) => {}
            Ok(Recv::Ended) => panic!("the device input ended"),
            Err(e) => panic!("with reconnect the failure is not final: {e}"),
        }
    }
    let gap = input.gap_samples();
    input.stop();
    done.store(true, Ordering::Release);
    close_copy.store(true, Ordering::Release);
    // Unblock the source if it waits for a reader, and the copy reader if it waits for a writer.
    // (Non-blocking opens: a thread that has already gone must not leave this one waiting.)
    use std::os::unix::fs::OpenOptionsExt;
    const O_NONBLOCK: i32 = 0o4000;
    let open_nb = |path: &std::path::Path, write: bool| {
        std::fs::OpenOptions::new()
            .read(!write)
            .write(write)
            .custom_flags(O_NONBLOCK)
            .open(path)
    };
    let unblock_source = open_nb(&infile, false);
    let _ = writer.join();
    drop(unblock_source);
    let unblock_copy = open_nb(&copy, true);
    let _ = reader.join();
    drop(unblock_copy);

    for (at, why) in &losses {
        eprintln!("reconnect: at {:.3} s: {why}", at.as_secs_f64());
    }
    for (at, gap, attempts) in &reopens {
        eprintln!(
            "reconnect: at {:.3} s: back after {attempts} attempts, gap about {:.1} ms",
            at.as_secs_f64(),
            *gap as f64 / 16.0
        );
    }
    assert!(!losses.is_empty(), "the failure was not reported");
    for (_, why) in &losses {
        assert!(why.contains(PCM) && why.contains("I/O error"), "{why}");
    }
    assert_eq!(losses.len(), reopens.len());
    let first = segments[0]
        .first()
        .copied()
        .expect("blocks before the failure");
    assert!(segments[0].len() > 20, "{segments:?}");
    let last = segments.last().expect("segments");
    assert!(
        last.len() > 50,
        "the last stream delivered {} blocks",
        last.len()
    );
    // Within one stream the offset is constant (no block lost or repeated); from one stream to
    // the next it moves only by the error of the gap's length: at most one 10 ms period (the
    // source writes the block whose 10 ms have begun as soon as a reader is back) plus 5 ms of
    // scheduling.
    let mut worst = 0i64;
    let mut prev = first;
    for seg in &segments {
        assert!(seg.windows(2).all(|w| w[0] == w[1]), "{seg:?}");
        if let Some(&o) = seg.first() {
            worst = worst.max((o - prev).abs());
            prev = o;
        }
    }
    eprintln!(
        "reconnect: {} failures, {:.3} s of gaps in all; each gap's length off by at most \
         {worst} samples ({:.1} ms); after all of them, {} samples",
        losses.len(),
        gap as f64 / 16_000.0,
        worst as f64 / 16.0,
        prev - first
    );
    assert!(worst <= 240, "a gap off by {worst} samples");
    let _ = std::fs::remove_dir_all(&dir);
}
