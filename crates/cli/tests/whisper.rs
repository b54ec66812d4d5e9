//! Whisper's ears end to end through the `xsheet` binary: a fixture recognised with its words
//! checked, several files in one run, a transcript that does not fit, a missing model. Tests
//! that need the installed model (tools/setup installs it; CI runs it) skip with a message
//! where it is absent.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixture(rel: &str) -> String {
    root().join("fixtures").join(rel).display().to_string()
}

fn xsheet(args: &[&str], env: &[(&str, &Path)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_xsheet"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output()
        .unwrap_or_else(|e| panic!("cannot run xsheet: {e}"))
}

fn have_model() -> bool {
    match xsheet::whisper::models::find(xsheet::whisper::ModelName::TinyEn) {
        Ok(_) => true,
        Err(e) => {
            eprintln!("skipped: {e}");
            false
        }
    }
}

/// The words of a fixture as Festival spoke them (its `.words` file: `end 100 word` lines).
fn spoken_words(name: &str) -> Vec<String> {
    let text = std::fs::read_to_string(fixture(&format!("{name}.words"))).expect("words file");
    text.lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .map(plain)
        .filter(|w| !w.is_empty() && w != "pau")
        .collect()
}

fn plain(w: &str) -> String {
    w.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(char::to_lowercase)
        .collect()
}

/// The words of a cuts JSON file, and their confidences.
fn json_words(text: &str) -> Vec<(String, Option<f64>)> {
    let v: serde_json::Value = serde_json::from_str(text).expect("JSON");
    v["words"]
        .as_array()
        .map(|ws| {
            ws.iter()
                .map(|w| {
                    (
                        plain(w["word"].as_str().unwrap_or("")),
                        w["confidence"].as_f64(),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_fixture_is_recognised_end_to_end() {
    if !have_model() {
        return;
    }
    let out = xsheet(
        &[
            "cuts",
            &fixture("movie.wav"),
            "--recognizer",
            "whisper",
            "--format",
            "json",
        ],
        &[],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let words = json_words(&String::from_utf8_lossy(&out.stdout));
    let heard: Vec<&str> = words.iter().map(|(w, _)| w.as_str()).collect();
    assert_eq!(heard, spoken_words("movie"));
    for (w, c) in &words {
        let c = c.unwrap_or_else(|| panic!("{w} has no confidence"));
        assert!(c > 0.0 && c <= 1.0, "{w}: {c}");
    }
}

#[test]
fn several_files_in_one_run_each_get_their_own_words() {
    if !have_model() {
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let out_dir = dir.path().join("out");
    let names = ["movie", "love", "apple", "tom"];
    let wavs: Vec<String> = names.iter().map(|n| fixture(&format!("{n}.wav"))).collect();
    let mut args = vec!["cuts"];
    args.extend(wavs.iter().map(String::as_str));
    let out_s = out_dir.display().to_string();
    args.extend([
        "--out-dir",
        &out_s,
        "--format",
        "json",
        "--recognizer",
        "whisper",
    ]);
    let out = xsheet(&args, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in names {
        let path = out_dir.join(format!("{name}.json"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        let heard: Vec<String> = json_words(&text).into_iter().map(|(w, _)| w).collect();
        // Each file its own words, in order: none lost, none from a neighbour in the window.
        assert_eq!(heard, spoken_words(name), "{name}");
    }
    // Formats get their usual extension.
    let out = xsheet(
        &[
            "cuts",
            &wavs[0],
            &wavs[1],
            "--out-dir",
            &out_s,
            "--format",
            "textgrid",
        ],
        &[],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out_dir.join("movie.TextGrid").is_file() && out_dir.join("love.TextGrid").is_file());
    // Several recordings need a folder.
    let out = xsheet(&["cuts", &wavs[0], &wavs[1]], &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out-dir"));
}

#[test]
fn a_transcript_that_does_not_fit_is_said_and_strict_refuses_it() {
    if !have_model() {
        return;
    }
    let movie = fixture("movie.wav");
    let args = [
        "sync",
        &movie,
        "--transcript",
        "the quick brown fox",
        "--format",
        "tsv",
    ];
    let out = xsheet(&args, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("movie.wav: utterance 1 (0.00-2.15 s): the transcript does not fit")
            && err.contains("\"the quick brown fox\"")
            && err.contains("heard \"Would you like to see a movie with me"),
        "{err}"
    );
    let mut strict = args.to_vec();
    strict.push("--strict");
    let out = xsheet(&strict, &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("movie.wav") && err.contains("--strict"),
        "{err}"
    );
    // The right transcript: no word.
    let out = xsheet(
        &[
            "sync",
            &movie,
            "--text",
            &fixture("thesis/movie.txt"),
            "--format",
            "tsv",
        ],
        &[],
    );
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn two_recordings_of_one_name_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().expect("temp dir");
    let other = dir.path().join("love.wav");
    std::fs::copy(fixture("love.wav"), &other).expect("copy");
    let out = dir.path().join("out");
    let out_s = out.display().to_string();
    let other_s = other.display().to_string();
    let result = xsheet(
        &["cuts", &fixture("love.wav"), &other_s, "--out-dir", &out_s],
        &[],
    );
    assert!(!result.status.success());
    let err = String::from_utf8_lossy(&result.stderr);
    assert!(err.contains("would both be written as love.tsv"), "{err}");
    assert!(!out.exists(), "nothing made or written");
}

#[test]
fn a_missing_model_says_how_to_install_it() {
    let empty = tempfile::tempdir().expect("temp dir");
    let movie = fixture("love.wav");
    let env = [("XSHEET_MODELS", empty.path())];
    let out = xsheet(&["cuts", &movie, "--recognizer", "whisper"], &env);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("the Whisper model tiny.en is not installed")
            && err.contains(&empty.path().display().to_string())
            && err.contains("tools/setup"),
        "{err}"
    );
    // The default falls back to PocketSphinx, and says so.
    let out = xsheet(&["cuts", &movie], &env);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("recognising with PocketSphinx's words, not Whisper"),
        "{err}"
    );
    // `xsheet models` lists nothing and says how to install.
    let out = xsheet(&["models"], &env);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("tiny.en: not installed") && text.contains("tools/setup"),
        "{text}"
    );
}
