//! `xsheet live --device` end to end through cpal and a real ALSA PCM, checking FRAMES against
//! the offline result of the same recognizer on the same file.
//!
//! The PCM is the ALSA `file` plugin over `null` with `infile` a FIFO that this test writes
//! `fixtures/movie.wav` into at real-time pace, one 10 ms block (160 S16 samples) per 10 ms, so
//! that the capture is paced like a microphone (the null PCM alone delivers as fast as it is
//! read). `--period 160` makes every ALSA read one whole block: the plugin fills whatever a
//! short read of the FIFO leaves with silence, so reads and writes must line up.
//!
//! Chunking: the device path (16 kHz, period 160) and the `--input` path (16 kHz WAV, 10 ms
//! blocks) both give the recognizer (the default, `auto`: the acoustic model for the delay)
//! 160-sample chunks, so it sees the same calls and commits the same phones; that is asserted,
//! not assumed.
//!
//! What "match" means, asserted here:
//! - the phones committed on the device equal those committed from the file (`--input`), as
//!   text of the JSON cuts (`--cuts`);
//! - as many frames, numbered the same;
//! - every frame the device run emitted as *final* equals the offline frame: the committed
//!   phones through the batch engine (`xsheet animate --cuts`, as `bench latency` does);
//! - provisional and fallback frames may differ (they are guesses); their share and how many of
//!   them still equal the offline frame are printed. At D = 150 ms no frame of this file is
//!   final (the engine's lookahead and the probe's commit lag, 182.4 ms, do not fit), so the run
//!   is repeated at D = 400 ms, where at least half must be final (measured: 36 of 65 with the
//!   probe, 42 with allphone, the default before), all of them equal to offline.
//!
//! The environment variable goes to the child process only.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const PCM: &str = "xsheet_fixture_fifo";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The PCM samples of a 16-bit mono WAV, as little-endian bytes.
fn pcm_bytes(wav: &[u8]) -> Vec<u8> {
    let at = wav
        .windows(4)
        .position(|w| w == b"data")
        .expect("a data chunk");
    let len = u32::from_le_bytes([wav[at + 4], wav[at + 5], wav[at + 6], wav[at + 7]]) as usize;
    wav[at + 8..at + 8 + len].to_vec()
}

/// Writes `audio` into the FIFO in 10 ms blocks on absolute deadlines, then silence until
/// `done`. Every open of the PCM opens the FIFO (cpal opens it to look at it before the
/// stream); a reader that goes makes the next write fail, and the fixture starts over for the
/// next one.
fn source(fifo: PathBuf, audio: Vec<u8>, done: Arc<AtomicBool>) {
    'open: while !done.load(Ordering::Acquire) {
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) else {
            return;
        };
        let start = Instant::now();
        let silence = [0u8; 320];
        for j in 0u64.. {
            if done.load(Ordering::Acquire) {
                return;
            }
            let from = (j as usize) * 320;
            let block = if from + 320 <= audio.len() {
                &audio[from..from + 320]
            } else if from < audio.len() {
                // The last, partial block, padded.
                let mut b = [0u8; 320];
                b[..audio.len() - from].copy_from_slice(&audio[from..]);
                if f.write_all(&b).is_err() {
                    continue 'open;
                }
                std::thread::sleep(
                    (start + Duration::from_millis(10 * (j + 1)))
                        .saturating_duration_since(Instant::now()),
                );
                continue;
            } else {
                &silence[..]
            };
            if f.write_all(block).is_err() {
                continue 'open;
            }
            std::thread::sleep(
                (start + Duration::from_millis(10 * (j + 1)))
                    .saturating_duration_since(Instant::now()),
            );
        }
    }
}

fn frames_of(jsonl: &str) -> Vec<serde_json::Value> {
    jsonl
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect()
}

/// What makes a frame's image: the two keys, the offset between them, the phone.
fn image(f: &serde_json::Value) -> (u64, u64, u64, String) {
    (
        f["from"].as_u64().unwrap_or(0),
        f["to"].as_u64().unwrap_or(0),
        f["offset"].as_u64().unwrap_or(0),
        f["phone"].as_str().unwrap_or("").to_owned(),
    )
}

fn run_xsheet(args: &[&str], conf: Option<&Path>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xsheet"));
    c.args(args);
    if let Some(conf) = conf {
        c.env("ALSA_CONFIG_PATH", conf);
    }
    c.output().expect("run xsheet")
}

#[test]
fn live_on_an_alsa_device_gives_the_frames_of_the_file_offline() {
    let wav_path = root().join("fixtures/movie.wav");
    let wav = std::fs::read(&wav_path).expect("fixture");
    let audio = pcm_bytes(&wav);
    let samples = audio.len() / 2;
    let seconds = format!("{}", samples as f64 / 16_000.0);

    let dir = std::env::temp_dir().join(format!("xsheet-cli-alsa-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let fifo = dir.join("mic.fifo");
    let ok = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(ok.success());
    let conf = dir.join("asound.conf");
    std::fs::write(
        &conf,
        format!(
            "</usr/share/alsa/alsa.conf>\n\
             pcm.{PCM} {{\n\
             \x20   type file\n\
             \x20   slave.pcm \"null\"\n\
             \x20   file \"/dev/null\"\n\
             \x20   infile \"{}\"\n\
             \x20   format \"raw\"\n\
             \x20   hint {{ show on description \"xsheet test microphone\" }}\n\
             }}\n",
            fifo.display()
        ),
    )
    .expect("conf");

    // At D = 150 ms most frames are guesses; at 400 ms most are final.
    for delay_ms in ["150", "400"] {
        let done = Arc::new(AtomicBool::new(false));
        let writer = std::thread::spawn({
            let (f, d) = (fifo.clone(), Arc::clone(&done));
            let audio = audio.clone();
            move || source(f, audio, d)
        });
        let device_cuts = dir.join(format!("device{delay_ms}.json"));
        let device = run_xsheet(
            &[
                "live",
                "--device",
                PCM,
                "--period",
                "160",
                "--rate",
                "16000",
                "--channels",
                "1",
                "--sample-format",
                "i16",
                "--delay-ms",
                delay_ms,
                "--seconds",
                &seconds,
                "--cuts",
                &device_cuts.display().to_string(),
            ],
            Some(&conf),
        );
        done.store(true, Ordering::Release);
        // Unblock the source if it is waiting for a reader (non-blocking: it may be gone).
        {
            use std::os::unix::fs::OpenOptionsExt;
            let r = std::fs::OpenOptions::new()
                .read(true)
                .custom_flags(0o4000)
                .open(&fifo);
            let _ = writer.join();
            drop(r);
        }
        let stderr = String::from_utf8_lossy(&device.stderr);
        assert!(device.status.success(), "xsheet live --device: {stderr}");
        assert!(stderr.contains("0 overruns"), "{stderr}");

        let file_cuts = dir.join(format!("file{delay_ms}.json"));
        let file = run_xsheet(
            &[
                "live",
                "--input",
                &wav_path.display().to_string(),
                "--delay-ms",
                delay_ms,
                "--cuts",
                &file_cuts.display().to_string(),
            ],
            None,
        );
        assert!(
            file.status.success(),
            "{}",
            String::from_utf8_lossy(&file.stderr)
        );
        let offline = run_xsheet(
            &[
                "animate",
                "--cuts",
                &device_cuts.display().to_string(),
                "--format",
                "json",
            ],
            None,
        );
        assert!(
            offline.status.success(),
            "{}",
            String::from_utf8_lossy(&offline.stderr)
        );

        // The same phones committed from the device as from the file.
        let a = std::fs::read_to_string(&device_cuts).expect("device cuts");
        let b = std::fs::read_to_string(&file_cuts).expect("file cuts");
        assert_eq!(
            a, b,
            "committed phones differ between the device and the file"
        );

        let live = frames_of(&String::from_utf8_lossy(&device.stdout));
        let from_file = frames_of(&String::from_utf8_lossy(&file.stdout));
        let v: serde_json::Value =
            serde_json::from_slice(&offline.stdout).expect("animate writes JSON");
        let offline = v["frames"].as_array().expect("frames").clone();
        // movie.wav is 2.150 s: round(2.150 × 30) = 65 frames (rounding the offline duration the
        // same way).
        assert_eq!(live.len(), from_file.len());
        assert_eq!(live.len(), offline.len(), "frame counts");
        let (mut finals, mut final_same, mut guessed, mut guessed_same) = (0, 0, 0, 0);
        for (i, (f, g)) in live.iter().zip(&offline).enumerate() {
            assert_eq!(f["frame"].as_u64(), Some(i as u64));
            let same = image(f) == image(g);
            if f["provenance"] == "final" {
                finals += 1;
                final_same += usize::from(same);
                assert!(same, "final frame {i}: {f} against offline {g}");
            } else {
                guessed += 1;
                guessed_same += usize::from(same);
            }
        }
        let both_final_same = live
            .iter()
            .zip(&from_file)
            .filter(|(f, g)| f["provenance"] == "final" && g["provenance"] == "final")
            .all(|(f, g)| image(f) == image(g));
        assert!(both_final_same);
        if delay_ms == "400" {
            assert!(
                finals * 2 >= live.len(),
                "{finals} final frames at D = 400 ms"
            );
        }
        eprintln!(
            "live on ALSA, D = {delay_ms} ms: {} frames; {finals} final ({:.1}%), all {final_same} equal to offline; \
             {guessed} provisional or fallback, {guessed_same} of them equal to offline anyway",
            live.len(),
            100.0 * finals as f64 / live.len() as f64
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
