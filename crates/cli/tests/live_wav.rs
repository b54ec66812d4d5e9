//! The Rust example `crates/pipeline/examples/live_wav.rs` (a library session on a WAV at
//! real-time pace) prints the same frames as `xsheet live --input` on the same WAV.
//!
//! A frame goes out once the recogniser has heard the audio up to its deadline (the capture
//! clock is the audio heard), so everything a frame shows, and its provenance, depends on the
//! audio only: a paced file gives the recogniser the same 10 ms chunks every time (the ALSA
//! test asserts that too), and both runs print the same frames, compared exactly here, at
//! D = 150 ms and at D = 400 ms (where most frames are final).
//!
//! The one exception is the wall clock's backstop: a frame whose audio is more than one frame
//! late (a machine too loaded to keep up) goes out without it, and then is made from whatever
//! had been heard. Both programs print how many frames they sent so; when either did, the
//! frames are compared only where both are final, and the count is printed.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `cmd` (`what` says what it is), which must succeed: its standard output.
fn stdout_of(cmd: &mut Command, what: &str) -> String {
    output_of(cmd, what).0
}

/// Runs `cmd`, which must succeed: its standard output and standard error.
fn output_of(cmd: &mut Command, what: &str) -> (String, String) {
    let out = cmd.output().expect(what);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    (String::from_utf8_lossy(&out.stdout).into_owned(), err)
}

/// The frames a run says it sent ahead of their audio (from its summary on standard error).
fn ahead(stderr: &str) -> u64 {
    stderr
        .lines()
        .find_map(|l| {
            let (before, _) = l.split_once(" frames sent ahead of their audio")?;
            before.rsplit(' ').next()?.parse().ok()
        })
        .unwrap_or_else(|| panic!("no count of frames sent ahead in: {stderr}"))
}

/// Builds the example (same profile as this test) and returns its path.
fn example() -> PathBuf {
    let mut cmd = Command::new(env!("CARGO"));
    cmd.current_dir(root()).args([
        "build",
        "--locked",
        "-p",
        "xsheet-pipeline",
        "--example",
        "live_wav",
        "--message-format=json",
    ]);
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    stdout_of(&mut cmd, "cargo runs")
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|m| m["target"]["name"] == "live_wav")
        .find_map(|m| m["executable"].as_str().map(PathBuf::from))
        .expect("cargo names the example's executable")
}

#[derive(Debug, PartialEq)]
struct Line {
    frame: u64,
    time: f64,
    picture: (u64, u64, u64, String, String, Option<String>),
    provenance: String,
}

fn from_cli(wav: &str, delay_ms: &str) -> (Vec<Line>, u64) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_xsheet"));
    cmd.args(["live", "--input", wav, "--delay-ms", delay_ms]);
    let (out, err) = output_of(&mut cmd, "xsheet runs");
    let lines = out
        .lines()
        .map(|l| {
            let f: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            let n = |k: &str| f[k].as_u64().expect("a number");
            let s = |k: &str| f[k].as_str().expect("a string").to_owned();
            assert!(f["latency_ms"].is_number());
            Line {
                frame: n("frame"),
                time: f["time"].as_f64().expect("time"),
                picture: (
                    n("from"),
                    n("to"),
                    n("offset"),
                    s("phone"),
                    s("eyes"),
                    f["emotion"].as_str().map(str::to_owned),
                ),
                provenance: s("provenance"),
            }
        })
        .collect();
    (lines, ahead(&err))
}

fn from_example(exe: &PathBuf, wav: &str, delay_ms: &str) -> (Vec<Line>, u64) {
    let (text, err) = output_of(Command::new(exe).args([wav, delay_ms]), "the example runs");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("frame\ttime\tfrom\tto\toffset\tphone\teyes\temotion\tprovenance\tlatency_ms")
    );
    let frames = lines
        .map(|l| {
            let c: Vec<&str> = l.split('\t').collect();
            assert_eq!(c.len(), 10, "{l}");
            let n = |i: usize| c[i].parse::<u64>().expect("a number");
            assert!(c[9].parse::<f64>().is_ok(), "a latency: {l}");
            Line {
                frame: n(0),
                time: c[1].parse().expect("time"),
                picture: (
                    n(2),
                    n(3),
                    n(4),
                    c[5].to_owned(),
                    c[6].to_owned(),
                    (c[7] != "-").then(|| c[7].to_owned()),
                ),
                provenance: c[8].to_owned(),
            }
        })
        .collect();
    (frames, ahead(&err))
}

#[test]
fn the_library_example_prints_the_frames_of_xsheet_live() {
    let exe = example();
    let wav = root().join("fixtures/movie.wav").display().to_string();
    for (delay, min_final) in [("150", 0), ("400", 30)] {
        let (cli, cli_ahead) = from_cli(&wav, delay);
        let (lib, lib_ahead) = from_example(&exe, &wav, delay);
        // movie.wav is 2.17 s: 65 frames at 30 fps.
        assert_eq!(cli.len(), 65, "D = {delay} ms");
        assert_eq!(lib.len(), cli.len(), "D = {delay} ms");
        let finals = cli
            .iter()
            .zip(&lib)
            .filter(|(a, b)| a.provenance == "final" && b.provenance == "final")
            .count();
        let same = cli.iter().zip(&lib).filter(|(a, b)| a == b).count();
        eprintln!(
            "D = {delay} ms: {same} of 65 frames the same, {finals} final in both; frames sent \
             ahead of their audio: xsheet live {cli_ahead}, the example {lib_ahead}"
        );
        for (i, (a, b)) in cli.iter().zip(&lib).enumerate() {
            assert_eq!((a.frame, b.frame), (i as u64, i as u64));
            assert!((a.time - b.time).abs() < 1e-6, "{a:?} {b:?}");
            if cli_ahead == 0 && lib_ahead == 0
                || a.provenance == "final" && b.provenance == "final"
            {
                assert_eq!(a, b, "D = {delay} ms: frame {i} differs");
            }
        }
        assert!(finals >= min_final, "D = {delay} ms: {finals} final");
    }
}
