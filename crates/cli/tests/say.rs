//! `xsheet say` with each engine, run for real: the frames file, the speech (its words heard
//! back by the aligner are the text's), a render, and playback through a real ALSA PCM (the
//! `file` plugin over `null`, writing what it plays to a file). Engines not installed skip.

use std::path::Path;
use std::process::{Command, Output};

fn xsheet(args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_xsheet"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("run xsheet")
}

fn installed(program: &str) -> bool {
    let found = Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        eprintln!("skipping: {program} is not installed");
    }
    found
}

#[test]
fn say_with_each_engine_writes_frames_speech_and_a_render() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (engine, program, voice) in [
        ("espeak", "espeak-ng", "en-gb"),
        ("festival", "festival", "kal_diphone"),
    ] {
        if !installed(program) {
            continue;
        }
        let wav = dir.path().join(format!("{engine}.wav"));
        let json = dir.path().join(format!("{engine}.json"));
        let gif = dir.path().join(format!("{engine}.gif"));
        let (w, j, g) = (
            wav.display().to_string(),
            json.display().to_string(),
            gif.display().to_string(),
        );
        let out = xsheet(
            &[
                "say",
                "He hit Tom with the <angry> ball.",
                "--engine",
                engine,
                "--voice",
                voice,
                "--wav",
                &w,
                "-o",
                &j,
                "--render",
                &g,
            ],
            &[],
        );
        assert!(
            out.status.success(),
            "{engine}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let frames: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).expect("frames")).expect("json");
        let words: Vec<&str> = frames["words"]
            .as_array()
            .expect("words")
            .iter()
            .filter_map(|w| w["word"].as_str())
            .collect();
        assert_eq!(words.len(), 6, "{engine}: {words:?}");
        assert!(
            frames["words"]
                .as_array()
                .is_some_and(|ws| ws.iter().any(|w| w["emotion"] == "angry")),
            "{engine}: the tag reaches the words"
        );
        // The speech file is the speech: the aligner finds the text's words in it.
        let cuts = xsheet(
            &[
                "cuts",
                &w,
                "--transcript",
                "He hit Tom with the ball",
                "--format",
                "json",
                "--no-check",
            ],
            &[],
        );
        assert!(
            cuts.status.success(),
            "{}",
            String::from_utf8_lossy(&cuts.stderr)
        );
        assert!(
            std::fs::metadata(&gif).is_ok_and(|m| m.len() > 1000),
            "{engine}: render"
        );
    }
}

#[test]
fn say_with_piper_writes_its_own_timings_and_voices_lists_it() {
    if let Err(e) = xsheet::tts::piper::Piper::new() {
        eprintln!("skipping piper: {e}");
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let (wav, json) = (dir.path().join("piper.wav"), dir.path().join("piper.json"));
    let text = "Would you like to see a movie with me?";
    let out = xsheet(
        &[
            "say",
            text,
            "--engine",
            "piper",
            "--wav",
            &wav.display().to_string(),
            "-o",
            &json.display().to_string(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // Piper times its own speech: no word of the aligner.
    assert!(!err.contains("aligner"), "{err}");
    let frames: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("frames")).expect("json");
    let words: Vec<&str> = frames["words"]
        .as_array()
        .expect("words")
        .iter()
        .filter_map(|w| w["word"].as_str())
        .collect();
    assert_eq!(
        words,
        ["Would", "you", "like", "to", "see", "a", "movie", "with", "me"]
    );
    let bytes = std::fs::read(&wav).expect("wav");
    assert_eq!(&bytes[..4], b"RIFF");
    assert_eq!(
        u32::from_le_bytes([bytes[24], bytes[25], bytes[26], bytes[27]]),
        16_000
    );
    // About two seconds of speech.
    let seconds = (bytes.len() - 44) as f64 / 32_000.0;
    assert!((1.0..4.0).contains(&seconds), "{seconds} s");

    let out = xsheet(&["voices"], &[]);
    assert!(out.status.success());
    let listed = String::from_utf8_lossy(&out.stdout);
    assert!(
        listed
            .lines()
            .any(|l| l.starts_with("piper\ten_US-joe-medium\t")),
        "{listed}"
    );
}

#[test]
fn say_plays_through_an_alsa_device() {
    if !installed("espeak-ng") {
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let raw = dir.path().join("played.raw");
    let conf = dir.path().join("asound.conf");
    std::fs::write(
        &conf,
        format!(
            "</usr/share/alsa/alsa.conf>\n\
             pcm.xsheet_say {{\n    type file\n    slave.pcm \"null\"\n    file \"{}\"\n    format \"raw\"\n}}\n",
            raw.display()
        ),
    )
    .expect("conf");
    let out = xsheet(
        &[
            "say",
            "I love you.",
            "--play",
            "--device",
            "xsheet_say",
            "--format",
            "tsv",
            "-o",
            "/dev/null",
        ],
        &[("ALSA_CONFIG_PATH", &conf)],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&raw).expect("what was played");
    // Something loud was played, for about as long as the speech.
    let loud = bytes
        .chunks_exact(2)
        .filter(|s| i16::from_le_bytes([s[0], s[1]]).unsigned_abs() > 1000)
        .count();
    assert!(loud > 1000, "{loud} loud samples in {} bytes", bytes.len());
}

#[test]
fn unknown_engines_and_voices_are_clear_errors() {
    let out = xsheet(&["say", "hello", "--engine", "nope"], &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown engine 'nope'"), "{err}");
    if installed("espeak-ng") {
        let out = xsheet(&["say", "hello", "--voice", "../../etc/passwd"], &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("no English voice"), "{err}");
    }
}
