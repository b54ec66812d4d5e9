//! The `xsheet` binary end to end: real files in, real files out, errors on stderr.

use std::path::PathBuf;
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixture(rel: &str) -> String {
    root().join("fixtures").join(rel).display().to_string()
}

fn xsheet(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xsheet"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run xsheet: {e}"))
}

fn stdout(out: &Output) -> String {
    assert!(
        out.status.success(),
        "xsheet failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn movie(extra: &[&str]) -> Output {
    let phones = fixture("thesis/movie.phones");
    let words = fixture("thesis/movie.words");
    let text = fixture("thesis/movie.txt");
    let mut args = vec![
        "animate",
        "--cuts",
        &phones,
        "--cut-format",
        "festival",
        "--words",
        &words,
        "--text",
        &text,
    ];
    args.extend_from_slice(extra);
    xsheet(&args)
}

#[test]
fn xsheet_format_reproduces_table_5_1() {
    let out = stdout(&movie(&[
        "--format",
        "xsheet",
        "--rounding",
        "thesis",
        "--rules",
        "simple",
    ]));
    let mut sections = out.split("\n\n");
    let sheet1 = sections.next().unwrap_or_default();
    let sheet2 = sections.next().unwrap_or_default();
    let rows: Vec<Vec<&str>> = sheet1.lines().map(|l| l.split('\t').collect()).collect();
    assert_eq!(
        rows[0],
        ["alphabet", "phone", "end", "duration", "frames", "keyframe"]
    );
    // Table 5.1's frames and keyframes (final pau 13, not 14).
    let frames: Vec<&str> = rows[1..].iter().map(|r| r[4]).collect();
    assert_eq!(
        frames.join(" "),
        "7 2 2 2 2 4 2 4 2 2 2 4 4 1 3 4 1 3 2 1 1 2 6 13"
    );
    let keys: Vec<&str> = rows[1..].iter().map(|r| r[5]).collect();
    assert_eq!(
        keys.join(" "),
        "blink 3 3 4 3 6 7 8 4 2 6 4 4 6 2 6 4 4 3 6 7 2 4 blink"
    );
    assert_eq!(rows[1][0], "ARPAbet");
    let words: Vec<Vec<&str>> = sheet2.lines().map(|l| l.split('\t').collect()).collect();
    assert_eq!(words[0], ["word", "end", "duration", "frames", "emotion"]);
    assert_eq!(words.len(), 10);
    assert_eq!(words[9][0], "me");
    assert_eq!(words[9][4], "question");
}

#[test]
fn json_has_the_documented_fields() {
    let out = stdout(&movie(&["--format", "json"]));
    let v: serde_json::Value = serde_json::from_str(&out).expect("valid JSON");
    assert_eq!(v["fps"].as_f64(), Some(30.0));
    assert_eq!(v["frames"].as_array().map(Vec::len), Some(74));
    let f = &v["frames"][0];
    for key in [
        "frame", "time", "from", "to", "offset", "phone", "eyes", "emotion",
    ] {
        assert!(f.get(key).is_some(), "frame has {key}");
    }
    let p = &v["phones"][7];
    assert_eq!(p["phone"], "ay");
    assert_eq!(p["keys"], serde_json::json!([8, 3]));
    for key in ["phone", "start", "end", "first_frame", "frames", "keys"] {
        assert!(p.get(key).is_some(), "phone has {key}");
    }
    let w = &v["words"][8];
    for key in ["word", "start", "end", "first_phone", "phones", "emotion"] {
        assert!(w.get(key).is_some(), "word has {key}");
    }
    assert_eq!(w["emotion"], "question");
}

#[test]
fn every_output_format_writes_something() {
    for format in [
        "json",
        "xsheet",
        "tsv",
        "rhubarb-tsv",
        "rhubarb-json",
        "rhubarb-xml",
        "dat",
    ] {
        let out = stdout(&movie(&["--format", format]));
        assert!(!out.trim().is_empty(), "{format}");
    }
    let dat = stdout(&movie(&["--format", "dat", "--preston-blair"]));
    assert!(dat.starts_with("MohoSwitch1"));
    assert!(dat.contains("MBP"));
}

#[test]
fn output_to_a_file() {
    let dir = std::env::temp_dir().join(format!("xsheet-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("movie.tsv");
    let path_s = path.display().to_string();
    let out = movie(&["--format", "tsv", "-o", &path_s]);
    assert!(out.status.success());
    let text = std::fs::read_to_string(&path).expect("written");
    assert_eq!(text.lines().count(), 75, "header and 74 frames");
    assert!(text.starts_with("frame\ttime\tfrom\tto\toffset\tphone"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn output_through_a_link_or_into_a_fifo_replaces_neither() {
    // Writing is atomic (a temporary file renamed into place) only for regular files: `-o
    // /dev/null` once replaced /dev/null with a regular file. A FIFO stands in for it here.
    use std::os::unix::fs::FileTypeExt;
    let dir = std::env::temp_dir().join(format!("xsheet-cli-special-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let fifo = dir.join("out.fifo");
    let ok = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(ok.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).expect("read the fifo"))
    };
    let out = movie(&["--format", "tsv", "-o", &fifo.display().to_string()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = reader.join().expect("reader");
    assert_eq!(
        text.lines().count(),
        75,
        "header and 74 frames through the fifo"
    );
    let kind = std::fs::symlink_metadata(&fifo)
        .expect("still there")
        .file_type();
    assert!(kind.is_fifo(), "the fifo was replaced: {kind:?}");

    // A link is written through: the file it points to gets the output, the link stays.
    let target = dir.join("target.tsv");
    std::fs::write(&target, "old").expect("target");
    let link = dir.join("link.tsv");
    std::os::unix::fs::symlink(&target, &link).expect("symlink");
    let out = movie(&["--format", "tsv", "-o", &link.display().to_string()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::symlink_metadata(&link)
        .expect("link")
        .file_type()
        .is_symlink());
    let text = std::fs::read_to_string(&target).expect("target written");
    assert_eq!(text.lines().count(), 75);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn conversion_round_trips_through_the_cli() {
    let dir = std::env::temp_dir().join(format!("xsheet-conv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let phones = fixture("thesis/movie.phones");
    let words = fixture("thesis/movie.words");
    let mut previous: Option<String> = None;
    for format in ["textgrid", "json", "tsv"] {
        let path = dir.join(format!("movie.{format}"));
        let path_s = path.display().to_string();
        let out = xsheet(&[
            "cuts",
            "--convert",
            &phones,
            "--cut-format",
            "festival",
            "--words",
            &words,
            "--format",
            format,
            "-o",
            &path_s,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Read back and write as TSV: every format must carry the same cuts.
        let back = stdout(&xsheet(&[
            "cuts",
            "--convert",
            &path_s,
            "--cut-format",
            format,
            "--format",
            "tsv",
        ]));
        if let Some(p) = &previous {
            assert_eq!(p, &back, "{format}");
        }
        previous = Some(back);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_go_to_stderr_with_file_and_line() {
    let dir = std::env::temp_dir().join(format!("xsheet-err-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("bad.tsv");
    std::fs::write(&bad, "0.0\t0.5\taa\n0.5\t0.9\tqq\n").expect("write");
    let bad_s = bad.display().to_string();
    let out = xsheet(&["animate", "--cuts", &bad_s, "--cut-format", "tsv"]);
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.tsv:2"), "{err}");
    assert!(err.contains("'qq'"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // --lenient maps it with a warning instead.
    let out = xsheet(&[
        "animate",
        "--cuts",
        &bad_s,
        "--cut-format",
        "tsv",
        "--lenient",
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("warning"));
    // A missing file, a bad fps, an unknown format.
    let out = xsheet(&["animate", "--cuts", "/nonexistent/cuts.tsv"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/cuts.tsv"));
    let out = xsheet(&["animate", "--cuts", &bad_s, "--fps", "0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("fps"));
    let out = xsheet(&["animate", "--cuts", &bad_s, "--format", "gif"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown output format"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_lists_formats_and_rules() {
    let out = stdout(&xsheet(&["animate", "--help"]));
    for word in [
        "--cuts",
        "--words",
        "--text",
        "--fps",
        "--rounding",
        "--rules",
        "--format",
        "rhubarb-xml",
        "dat",
        "textgrid",
        "steal",
    ] {
        assert!(out.contains(word), "--help mentions {word}");
    }
}

#[test]
fn cuts_and_sync_from_audio() {
    let wav = fixture("love.wav");
    let out = stdout(&xsheet(&[
        "cuts",
        &wav,
        "--transcript",
        "I love you",
        "--format",
        "tsv",
    ]));
    let (phones, words) = out.split_once("\n\n").expect("phones, then words");
    assert!(phones.starts_with("start\tend\tphone"));
    let words: Vec<&str> = words
        .lines()
        .skip(1)
        .filter_map(|l| l.split('\t').nth(2))
        .collect();
    assert_eq!(words, ["I", "love", "you"]);
    let out = xsheet(&[
        "sync",
        &wav,
        "--transcript",
        "I love <love> you.",
        "--format",
        "json",
        "--progress",
        "json",
    ]);
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("json");
    assert!(json["frames"].as_array().is_some_and(|f| f.len() > 20));
    assert!(json["frames"]
        .as_array()
        .is_some_and(|f| f.iter().any(|x| x["emotion"] == "love")));
    let progress = String::from_utf8_lossy(&out.stderr);
    let line = progress.lines().next().unwrap_or_default();
    let p: serde_json::Value = serde_json::from_str(line).expect("progress is JSON lines");
    assert_eq!(p["stage"], "cuts");
}

#[test]
fn audio_errors_are_clear() {
    let not_wav = fixture("love.tsv");
    let out = xsheet(&["sync", &not_wav]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("love.tsv") && err.contains("not a WAV"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
}

#[test]
fn eval_scores_a_corpus() {
    // A corpus made of the Festival fixtures: their .phn hold Festival's exact timings.
    let dir = std::env::temp_dir().join(format!("xsheet-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for (name, text) in [("love", "I love you"), ("apple", "Hide the apple")] {
        for ext in ["wav", "phn", "wrd"] {
            std::fs::copy(
                fixture(&format!("{name}.{ext}")),
                dir.join(format!("spk_{name}.{ext}")),
            )
            .expect("copy");
        }
        std::fs::write(dir.join(format!("spk_{name}.txt")), text).expect("txt");
    }
    let dir_s = dir.display().to_string();
    let out = stdout(&xsheet(&["eval", "--corpus", &dir_s, "--mode", "align"]));
    let overall = out
        .lines()
        .find(|l| l.starts_with("overall"))
        .expect("an overall row");
    assert!(overall.split_whitespace().nth(1) == Some("2"), "{overall}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_a_sprite_sheet() {
    let dir = std::env::temp_dir().join(format!("xsheet-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let json = dir.join("love.json");
    let json_s = json.display().to_string();
    let segs = fixture("love.segs");
    assert!(
        xsheet(&["animate", "--cuts", &segs, "--format", "json", "-o", &json_s])
            .status
            .success()
    );
    let sheet = dir.join("love.png").display().to_string();
    let out = xsheet(&["render", "--frames", &json_s, "--render", &sheet]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = std::fs::read(&sheet).expect("sheet written");
    assert_eq!(&png[1..4], b"PNG");
    let out = xsheet(&[
        "render", "--frames", &json_s, "--avatar", "nobody", "--render", &sheet,
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no avatar 'nobody'"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn live_streams_a_file_at_a_fixed_delay() {
    let wav = fixture("love.wav");
    let out = stdout(&xsheet(&["live", "--input", &wav, "--delay-ms", "150"]));
    let frames: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    // love.wav is 0.975 s: round(0.975 × 30) frames, numbered in order, each with its latency.
    assert_eq!(frames.len(), 29);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f["frame"].as_u64(), Some(i as u64));
        for key in [
            "time",
            "from",
            "to",
            "offset",
            "phone",
            "eyes",
            "emotion",
            "latency_ms",
        ] {
            assert!(f.get(key).is_some(), "frame {i} has {key}");
        }
    }
    let bad = xsheet(&["live", "--input", &fixture("love.tsv")]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a WAV"));
}

/// What is wrong with a transcript is named as the transcript's (the option, or its file and
/// line), not as the audio's; an empty one is refused, not taken as no transcript; and a file
/// that does not exist is named as itself, once.
#[test]
fn a_bad_transcript_is_named_as_the_transcripts() {
    let wav = fixture("movie.wav");
    let stderr = |args: &[&str]| {
        let out = xsheet(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = stderr(&["cuts", &wav, "--transcript", "hello <happy> world"]);
    assert!(
        e.contains("--transcript:1: unknown emotion tag <happy>"),
        "{e}"
    );
    assert!(!e.contains("movie.wav:1"), "{e}");

    let dir = tempfile::tempdir().expect("temp dir");
    let text = dir.path().join("line.txt");
    std::fs::write(&text, "hello\n<happy> world\n").expect("write the transcript");
    let text = text.display().to_string();
    let e = stderr(&["cuts", &wav, "--text", &text]);
    assert!(
        e.contains(&format!("{text}:2: unknown emotion tag <happy>")),
        "{e}"
    );

    let e = stderr(&["cuts", &wav, "--transcript", ""]);
    assert!(
        e.contains("--transcript: the transcript has no words"),
        "{e}"
    );

    let e = stderr(&["cuts", "/no/such/take.wav"]);
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
}
