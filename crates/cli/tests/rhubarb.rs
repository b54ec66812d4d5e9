//! `rhubarb` (this binary by that name) against Rhubarb's documented contract: the
//! `--machineReadable` events of Rhubarb's README, recorded below; the four formats; launched
//! from another working directory with a bare environment; Ogg and WAV of one recording.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Rhubarb 1.14.0's README.adoc, "Machine-readable status messages": a successful run and a
/// failed one, as printed there (older releases quoted paths; 1.14 prints them bare, see
/// docs/RHUBARB.md §4.3, so the quotes are dropped when comparing).
const README_SUCCESS: &str = r#"{ "type": "start", "file": "hi.wav", "log": { "level": "Info", "message": "Application startup. Input file: \"hi.wav\"." } }
{ "type": "progress", "value": 0.00, "log": { "level": "Trace", "message": "Progress: 0%" } }
{ "type": "progress", "value": 0.01, "log": { "level": "Trace", "message": "Progress: 1%" } }
{ "type": "progress", "value": 0.03, "log": { "level": "Trace", "message": "Progress: 3%" } }
{ "type": "progress", "value": 0.06, "log": { "level": "Trace", "message": "Progress: 6%" } }
{ "type": "progress", "value": 0.69, "log": { "level": "Trace", "message": "Progress: 68%" } }
{ "type": "progress", "value": 1.00, "log": { "level": "Trace", "message": "Progress: 100%" } }
{ "type": "success", "log": { "level": "Info", "message": "Application terminating normally." } }"#;
const README_FAILURE: &str = r#"{ "type": "start", "file": "no-such-file.wav", "log": { "level": "Info", "message": "Application startup. Input file: \"no-such-file.wav\"." } }
{ "type": "failure", "reason": "Error processing file \"no-such-file.wav\".\nCould not open sound file \"no-such-file.wav\".\nNo such file or directory", "log": { "level": "Fatal", "message": "Application terminating with error: Error processing file \"no-such-file.wav\".\nCould not open sound file \"no-such-file.wav\".\nNo such file or directory" } }"#;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A directory with `rhubarb`, a link to this binary.
fn rhubarb_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xsheet-rhubarb-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("mkdir");
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_xsheet"), dir.join("rhubarb")).expect("link");
    dir
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(dir.join("rhubarb"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run")
}

/// A line with its numbers made `#` and the README's quoted names unquoted.
fn shape(line: &str) -> String {
    let line = line.replace("\\\"", "");
    let mut out = String::new();
    let mut digits = false;
    for c in line.chars() {
        if c.is_ascii_digit() {
            if !digits {
                out.push('#');
            }
            digits = true;
        } else {
            digits = false;
            out.push(c);
        }
    }
    out
}

#[test]
fn machine_readable_events_are_rhubarbs() {
    let dir = rhubarb_dir("events");
    std::fs::copy(root().join("fixtures/love.wav"), dir.join("hi.wav")).expect("copy");
    let out = run(&dir, &["--machineReadable", "-f", "json", "hi.wav"]);
    assert!(out.status.success());
    let stderr = String::from_utf8(out.stderr).expect("utf-8");
    let ours: Vec<&str> = stderr.lines().collect();
    let reference: Vec<&str> = README_SUCCESS.lines().collect();
    // start first, success last, progress between: each line shaped as the README's line of its
    // type, the percentages rising.
    assert_eq!(shape(ours[0]), shape(reference[0]), "{stderr}");
    assert_eq!(ours.last().map(|l| shape(l)), Some(shape(reference[7])));
    let mut last = -1i64;
    for line in &ours[1..ours.len() - 1] {
        assert_eq!(shape(line), shape(reference[1]), "{line}");
        let v: serde_json::Value = serde_json::from_str(line).expect("JSON");
        let value = v["value"].as_f64().expect("value");
        let percent = (value * 100.0) as i64;
        assert!(percent > last, "{stderr}");
        assert!(
            line.ends_with(&format!("Progress: {percent}%\" }} }}")),
            "{line}"
        );
        assert!(
            line.contains(&format!("\"value\": {value:.2},")),
            "two decimals: {line}"
        );
        last = percent;
    }
    assert_eq!(ours[1], reference[1], "starts at 0");
    assert_eq!(ours[ours.len() - 2], reference[6], "ends at 100 %");

    let out = run(&dir, &["--machineReadable", "no-such-file.wav"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).expect("utf-8");
    let expected = README_FAILURE.replace("\\\"no-such-file.wav\\\"", "no-such-file.wav");
    assert_eq!(stderr.trim_end(), expected);
    assert!(out.stdout.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn version_and_parse_errors() {
    let dir = rhubarb_dir("version");
    let out = run(&dir, &["--version"]);
    assert_eq!(out.stdout, b"\nRhubarb Lip Sync version 1.14.0\n\n");
    let out = Command::new(env!("CARGO_BIN_EXE_xsheet"))
        .args(["rhubarb", "--version"])
        .output()
        .expect("xsheet rhubarb");
    assert_eq!(out.stdout, b"\nRhubarb Lip Sync version 1.14.0\n\n");
    let out = run(&dir, &["-f", "csv", "x.wav"]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "[Fatal] Application terminating with error: csv is not a valid ExportFormat value.\n"
    );
    // A parse error is plain text even with --machineReadable, as in Rhubarb.
    let out = run(&dir, &["--machineReadable", "-o"]);
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(text.starts_with("Invalid command-line arguments. Argument: -o (--output)\nMissing a value for this argument!\n"), "{text}");
    assert!(
        text.ends_with("[Fatal] Application terminating with error: Invalid command line.\n"),
        "{text}"
    );
    // Checks after parsing fail as JSON without a start.
    let out = run(&dir, &["--machineReadable", "--threads", "0", "x.wav"]);
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "{ \"type\": \"failure\", \"reason\": \"Thread count must be 1 or higher.\", \"log\": { \"level\": \"Fatal\", \"message\": \"Application terminating with error: Thread count must be 1 or higher.\" } }\n"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every format, from another working directory and a bare environment (no HOME: the models must
/// still be found), with a relative input path and -o.
#[test]
fn every_format_from_elsewhere() {
    let dir = rhubarb_dir("formats");
    std::fs::copy(root().join("fixtures/movie.ogg"), dir.join("talk.ogg")).expect("copy");
    let mut all = Vec::new();
    for (format, extra) in [
        ("tsv", ""),
        ("json", ""),
        ("xml", ""),
        ("dat", ""),
        ("dat", "--datUsePrestonBlair"),
    ] {
        let mut args = vec!["-q", "-f", format, "-o", "out.txt"];
        if !extra.is_empty() {
            args.push(extra);
        }
        args.push("talk.ogg");
        let out = Command::new(dir.join("rhubarb"))
            .args(&args)
            .current_dir(&dir)
            .env_clear()
            .env("PATH", std::env::var_os("PATH").unwrap_or_default())
            .output()
            .expect("run");
        let said = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{format}: {said}");
        assert!(out.stdout.is_empty(), "-o: nothing on stdout");
        all.push((
            format,
            extra,
            std::fs::read_to_string(dir.join("out.txt")).expect("out"),
        ));
    }
    let abs = dir.join("talk.ogg").display().to_string();
    let (tsv, json, xml, dat, dat_pb) = (&all[0].2, &all[1].2, &all[2].2, &all[3].2, &all[4].2);
    // TSV: start, TAB, one shape letter; the last line is the end of the recording (2.15 s,
    // 34401 samples at 16 kHz, truncated to centiseconds) with a closed mouth.
    let lines: Vec<&str> = tsv.lines().collect();
    assert_eq!(lines.first(), Some(&"0.00\tX"));
    assert_eq!(lines.last(), Some(&"2.15\tX"));
    for l in &lines {
        let (t, s) = l.split_once('\t').expect("tab");
        assert!(
            t.parse::<f64>().is_ok() && s.len() == 1 && "ABCDEFGHX".contains(s),
            "{l}"
        );
    }
    // JSON: the soundFile is the input made absolute against the working directory.
    let v: serde_json::Value = serde_json::from_str(json).expect("json");
    assert_eq!(v["metadata"]["soundFile"], abs.as_str());
    assert_eq!(v["metadata"]["duration"], 2.15);
    let cues = v["mouthCues"].as_array().expect("cues");
    assert_eq!(
        cues.len(),
        lines.len() - 1,
        "one TSV line per cue, and the last"
    );
    // XML: the same cues in Rhubarb's layout.
    assert!(xml.starts_with(&format!(
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<rhubarbResult>\n  <metadata>\n    <soundFile>{abs}</soundFile>\n    <duration>2.15</duration>\n  </metadata>\n  <mouthCues>\n"
    )), "{xml}");
    assert_eq!(xml.matches("<mouthCue ").count(), cues.len());
    // DAT at 24 fps: frames from 1, the closed mouth at frame 1 + trunc(24 × 2.15) = 52.
    assert!(dat.starts_with("MohoSwitch1\n1 X\n"), "{dat}");
    assert!(dat.ends_with("\n52 X\n"), "{dat}");
    assert!(
        dat_pb.starts_with("MohoSwitch1\n1 rest\n") && dat_pb.ends_with("\n52 rest\n"),
        "{dat_pb}"
    );
    // No partial file left behind.
    assert!(!dir.join(".out.txt.partial").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Ogg made from movie.wav gives nearly the cues of the WAV: Vorbis is lossy, so the
/// recogniser may place a boundary a frame apart or hear one phone differently; at least 90 % of
/// the recording's centiseconds show the same shape.
#[test]
fn ogg_and_wav_give_the_same_cues() {
    let dir = rhubarb_dir("ogg-wav");
    let cues = |name: &str| {
        let out = run(
            &dir,
            &[
                "-q",
                root().join("fixtures").join(name).to_str().expect("path"),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).expect("utf-8")
    };
    // The shape shown at each centisecond, from the TSV lines.
    let ticks = |tsv: String| -> Vec<String> {
        let cues: Vec<(u32, String)> = tsv
            .lines()
            .map(|l| {
                let (t, s) = l.split_once('\t').expect("tab");
                (
                    (t.parse::<f64>().expect("time") * 100.0).round() as u32,
                    s.to_string(),
                )
            })
            .collect();
        let mut out = Vec::new();
        for pair in cues.windows(2) {
            for _ in pair[0].0..pair[1].0 {
                out.push(pair[0].1.clone());
            }
        }
        out
    };
    let (ogg, wav) = (ticks(cues("movie.ogg")), ticks(cues("movie.wav")));
    assert_eq!(ogg.len(), wav.len());
    let same = ogg.iter().zip(&wav).filter(|(a, b)| a == b).count();
    assert!(
        same * 10 >= wav.len() * 9,
        "{same} of {} centiseconds agree",
        wav.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `-o` through a link writes the link's target (the link stays a link), and `-o` naming
/// something that is not a regular file (here a FIFO, as `/dev/stdout` is) is written into,
/// never replaced by a file: integrations hand over both.
#[test]
fn output_through_a_link_and_into_a_fifo() {
    let dir = rhubarb_dir("links");
    std::fs::copy(root().join("fixtures/love.wav"), dir.join("love.wav")).expect("copy");
    std::fs::write(dir.join("real.tsv"), "old").expect("write");
    std::os::unix::fs::symlink("real.tsv", dir.join("link.tsv")).expect("link");
    let out = run(&dir, &["-q", "-o", "link.tsv", "love.wav"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta = std::fs::symlink_metadata(dir.join("link.tsv")).expect("link");
    assert!(meta.file_type().is_symlink(), "the link was replaced");
    let written = std::fs::read_to_string(dir.join("real.tsv")).expect("target");
    assert!(written.starts_with("0.00\tX\n"), "{written}");

    let fifo = dir.join("cues.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).expect("read the FIFO"))
    };
    let out = run(&dir, &["-q", "-o", "cues.fifo", "love.wav"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let through_fifo = reader.join().expect("reader");
    assert_eq!(through_fifo, written, "the FIFO got the cues the file got");
    let meta = std::fs::symlink_metadata(&fifo).expect("fifo");
    assert!(
        meta.file_type().is_fifo(),
        "the FIFO was replaced by a file"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
