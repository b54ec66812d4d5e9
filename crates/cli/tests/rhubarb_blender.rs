//! The Rhubarb drop-in run by a real integration: Rhubarb Lip Sync NG, the Blender add-on
//! (vendored in tests/integrations/blender_rhubarb_lipsync_ng, MIT), in headless Blender, with
//! this binary as the add-on's `bin/rhubarb`. tests/integrations/blender_drive.py drives the
//! add-on's own operators and readers; this test checks what they left against our cues.
//!
//! Needs `blender` on PATH (Debian's 3.4.1, installed by tools/setup); without it the test says
//! so and passes without running.

use std::process::Command;

use serde_json::Value;

mod rhubarb_common;

use rhubarb_common::{copy_dir, root, run_driver};

/// (shape, start, end) of each cue in Rhubarb JSON.
fn cues_of(json: &Value) -> Vec<(String, f64, f64)> {
    json.as_array()
        .expect("cue list")
        .iter()
        .map(|c| {
            let c = c.as_array().expect("cue");
            (
                c[0].as_str().expect("shape").to_string(),
                c[1].as_f64().expect("start"),
                c[2].as_f64().expect("end"),
            )
        })
        .collect()
}

fn assert_same_cues(what: &str, got: &[(String, f64, f64)], want: &[(String, f64, f64)]) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?}");
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g.0, w.0, "{what}");
        // The add-on keeps cue times in 32-bit float properties.
        assert!(
            (g.1 - w.1).abs() < 1e-4 && (g.2 - w.2).abs() < 1e-4,
            "{what}: {g:?} vs {w:?}"
        );
    }
}

#[test]
fn blender_add_on_runs_xsheet_as_rhubarb() {
    if Command::new("blender").arg("--version").output().is_err() {
        eprintln!("SKIPPED: blender is not installed (apt-get install blender; tools/setup does)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("xsheet-blender-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let addon = dir.join("addon");
    copy_dir(
        &root().join("tests/integrations/blender_rhubarb_lipsync_ng/rhubarb_lipsync"),
        &addon.join("rhubarb_lipsync"),
    );
    // Where a release of the add-on has Rhubarb and its res/.
    let bin = addon.join("rhubarb_lipsync/bin");
    std::fs::create_dir_all(bin.join("res")).expect("bin");
    let exe = bin.join("rhubarb");
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_xsheet"), &exe).expect("link");

    let audio = root().join("fixtures/movie.ogg");
    // Our own JSON and machine-readable stderr, run from another working directory.
    let ours = Command::new(&exe)
        .args(["-f", "json", "--machineReadable"])
        .arg(&audio)
        .current_dir(&dir)
        .output()
        .expect("run rhubarb");
    assert!(
        ours.status.success(),
        "{}",
        String::from_utf8_lossy(&ours.stderr)
    );
    std::fs::write(dir.join("movie.json"), &ours.stdout).expect("write");
    std::fs::write(dir.join("movie.stderr"), &ours.stderr).expect("write");
    let json: Value = serde_json::from_slice(&ours.stdout).expect("our JSON");
    let want: Vec<(String, f64, f64)> = json["mouthCues"]
        .as_array()
        .expect("cues")
        .iter()
        .map(|c| {
            (
                c["value"].as_str().expect("value").to_string(),
                c["start"].as_f64().expect("start"),
                c["end"].as_f64().expect("end"),
            )
        })
        .collect();

    let outputs = serde_json::json!({
        "json": { "movie": dir.join("movie.json") },
        "stderr": { "movie": dir.join("movie.stderr") },
        "import": dir.join("movie.json"),
    });
    let result_path = dir.join("result.json");
    let (result, _) = run_driver(
        Command::new("blender")
            .args(["-b", "--factory-startup", "--python"])
            .arg(root().join("tests/integrations/blender_drive.py"))
            .env("XSHEET_ADDON_DIR", &addon)
            .env("XSHEET_AUDIO", &audio)
            .env("XSHEET_RESULT", &result_path)
            .env("XSHEET_OUTPUTS", outputs.to_string())
            .current_dir(&dir),
        "Blender",
        &result_path,
        "exception",
    );
    assert_eq!(
        result["steps"],
        serde_json::json!([
            "registered",
            "version",
            "readers",
            "capture",
            "import",
            "bake"
        ])
    );

    // Its version check, through its regex.
    assert_eq!(result["version"], "1.14.0");
    // Its JSON reader reads our cues.
    assert_same_cues("parsed", &cues_of(&result["parsed_json"]["movie"]), &want);
    // Its stderr reader reads every event line as JSON: start, progress, success.
    let status = result["parsed_status"]["movie"].as_array().expect("status");
    let types: Vec<&str> = status
        .iter()
        .map(|s| s["type"].as_str().expect("type"))
        .collect();
    assert_eq!(types.first(), Some(&"start"));
    assert_eq!(types.last(), Some(&"success"));
    assert!(
        types[1..types.len() - 1].iter().all(|t| *t == "progress"),
        "{types:?}"
    );
    // Its capture operator ran our binary end to end and filled the cue list with our cues.
    assert_eq!(
        result["capture_status"], "Done",
        "{}",
        result["capture_error"]
    );
    assert_same_cues("captured", &cues_of(&result["captured"]), &want);
    assert_eq!(
        result["capture_progress"].as_array().and_then(|p| p.last()),
        Some(&Value::from(100))
    );
    // Its import operator reads our file.
    assert_same_cues("imported", &cues_of(&result["imported"]), &want);
    // Its bake left one NLA strip per cue, of that cue's shape, starting at the cue's frame
    // (the add-on places strips up to 2 frames early, to blend into them).
    let fps = result["fps"].as_f64().expect("fps");
    let first = result["capture_start_frame"].as_f64().expect("start frame");
    let baked = result["baked"].as_array().expect("baked");
    assert_eq!(baked.len(), want.len(), "{baked:?}");
    for (strip, cue) in baked.iter().zip(&want) {
        assert_eq!(
            strip[0].as_str(),
            Some(format!("shape_{}", cue.0).as_str()),
            "{strip:?}"
        );
        let at = first + cue.1 * fps;
        let start = strip[1].as_f64().expect("frame");
        assert!(
            start <= at + 0.01 && start >= at - 2.0,
            "strip {strip:?} for cue {cue:?} at frame {at}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
