//! What the tests that feed `xsheet rhubarb` output to real integrations share.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Copies a folder tree.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for entry in std::fs::read_dir(from).expect("read_dir") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

/// Whether `program` can be started (`program arg` runs at all).
pub fn have(program: &str, arg: &str) -> bool {
    Command::new(program).arg(arg).output().is_ok()
}

/// The fixtures' sounds and their sentences (fixtures/README.md).
pub const SENTENCES: [(&str, &str); 4] = [
    ("apple", "Hide the apple"),
    ("love", "I love you"),
    ("movie", "Would you like to see a movie with me"),
    ("tom", "He hit tom with the ball"),
];

/// One mouth cue: shape letter, start and end in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Cue {
    pub shape: String,
    pub start: f64,
    pub end: f64,
}

/// Our cues for `args` (input and options, no format): a run of `rhubarb -f json` with them,
/// its `mouthCues` read.
pub fn json_cues(exe: &Path, args: &[&std::ffi::OsStr]) -> Vec<Cue> {
    let out = Command::new(exe)
        .args(["-f", "json"])
        .args(args)
        .output()
        .expect("run rhubarb");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).expect("our JSON");
    json["mouthCues"]
        .as_array()
        .expect("cues")
        .iter()
        .map(|c| Cue {
            shape: c["value"].as_str().expect("value").to_string(),
            start: c["start"].as_f64().expect("start"),
            end: c["end"].as_f64().expect("end"),
        })
        .collect()
}

/// The Preston Blair name Rhubarb gives each shape (its README's table; `--datUsePrestonBlair`).
pub fn preston_blair(shape: &str) -> &'static str {
    match shape {
        "A" => "MBP",
        "B" => "etc",
        "C" => "E",
        "D" => "AI",
        "E" => "O",
        "F" => "U",
        "G" => "FV",
        "H" => "L",
        "X" => "rest",
        other => panic!("not a Rhubarb shape: {other}"),
    }
}

/// Runs a driver program (`cmd`, named `who` in messages) that writes what it found as JSON to
/// `result`: that JSON and everything the program printed, after checking that it succeeded
/// and that the JSON has no `error_key` (the driver's report of an exception).
pub fn run_driver(cmd: &mut Command, who: &str, result: &Path, error_key: &str) -> (Value, String) {
    let run = cmd
        .output()
        .unwrap_or_else(|e| panic!("{who} does not start: {e}"));
    let log =
        String::from_utf8_lossy(&run.stdout).into_owned() + &String::from_utf8_lossy(&run.stderr);
    let found: Value = serde_json::from_str(
        &std::fs::read_to_string(result)
            .unwrap_or_else(|_| panic!("no result; {who} said:\n{log}")),
    )
    .expect("result JSON");
    assert!(
        run.status.success() && found.get(error_key).is_none(),
        "{}\n{log}",
        found[error_key]
    );
    (found, log)
}
