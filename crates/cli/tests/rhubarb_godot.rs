//! The Rhubarb drop-in's TSV read by a real integration: Rhubarb Lip Sync TPI for Godot 3
//! (AniMesuro, plugin 1.1, MIT; vendored in tests/integrations/godot_rhubarb_lipsync_tpi), in
//! Debian's headless Godot 3.2.3 editor (`godot3-server -e`), with this binary as its Rhubarb.
//! tests/integrations/godot_drive (ours) calls the plugin's documented code API: its
//! run_rhubarb_lipsync() starts the binary with `-o <out>.tsv <audio> -r pocketSphinx -f tsv
//! --extendedShapes GHX`, without waiting, and polls for the file; its import_deferred_lipsync()
//! then reads the TSV into an Animation, one Sprite:texture key per line. This test checks those
//! keys against the TSV and the TSV against our own run.
//!
//! Needs `godot3-server` on PATH (Debian's 3.2.3, installed by tools/setup); without it the test
//! says so and passes without running.

mod rhubarb_common;

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::Command;

use rhubarb_common::{copy_dir, have, json_cues, preston_blair, root, run_driver};
use serde_json::Value;

#[test]
fn godot_plugin_runs_xsheet_and_reads_its_tsv() {
    if !have("godot3-server", "--version") {
        eprintln!(
            "SKIPPED: godot3-server is not installed (apt-get install godot3-server; tools/setup does)"
        );
        return;
    }
    let dir = std::env::temp_dir().join(format!("xsheet-godot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // A Godot project with the plugin and our driver enabled.
    let project = dir.join("project");
    copy_dir(
        &root().join("tests/integrations/godot_rhubarb_lipsync_tpi/rhubarb_lipsync_integration"),
        &project.join("addons/rhubarb_lipsync_integration"),
    );
    copy_dir(
        &root().join("tests/integrations/godot_drive"),
        &project.join("addons/xsheet_drive"),
    );
    std::fs::write(
        project.join("project.godot"),
        "config_version=4\n\n[application]\n\nconfig/name=\"xsheet rhubarb\"\n\n\
         [editor_plugins]\n\n\
         enabled=PoolStringArray( \"rhubarb_lipsync_integration\", \"xsheet_drive\" )\n",
    )
    .expect("project.godot");
    // The plugin's Linux check wants a binary named rhubarb with a res/ folder beside it.
    let bin = dir.join("bin");
    std::fs::create_dir_all(bin.join("res")).expect("bin");
    let exe = bin.join("rhubarb");
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_xsheet"), &exe).expect("link");

    let sounds: Vec<PathBuf> = ["apple.wav", "love.wav", "movie.wav", "tom.wav", "movie.ogg"]
        .iter()
        .map(|name| root().join("fixtures").join(name))
        .collect();
    // One output folder per sound (the plugin names its TSV after the sound's stem).
    let jobs: Vec<(PathBuf, PathBuf)> = sounds
        .iter()
        .enumerate()
        .map(|(i, sound)| (sound.clone(), dir.join(format!("out{i}"))))
        .collect();
    let jobs_json = Value::from(
        jobs.iter()
            .map(|(s, o)| Value::from(vec![s.display().to_string(), o.display().to_string()]))
            .collect::<Vec<_>>(),
    );
    let result_path = dir.join("result.json");
    let (result, log) = run_driver(
        Command::new("godot3-server")
            .args(["-e", "--path"])
            .arg(&project)
            .env("XSHEET_EXE", &exe)
            .env("XSHEET_JOBS", jobs_json.to_string())
            .env("XSHEET_RESULT", &result_path)
            .current_dir(&dir),
        "Godot",
        &result_path,
        "error",
    );
    let results = result["jobs"].as_array().expect("jobs");
    assert_eq!(results.len(), jobs.len(), "{log}");

    let mut compared = 0;
    for ((sound, out), got) in jobs.iter().zip(results) {
        let stem = sound.file_stem().expect("stem").to_string_lossy();
        // The TSV the plugin's run of our binary left, complete (it appears only when written).
        let tsv = std::fs::read_to_string(out.join(format!("{stem}.tsv"))).expect("plugin's TSV");
        // Our cues, from our own run with the plugin's options, in JSON: the TSV's lines are
        // their starts, then the end of the last one with the closed mouth (X).
        let cues = json_cues(
            &exe,
            &[
                sound.as_os_str(),
                OsStr::new("-r"),
                OsStr::new("pocketSphinx"),
                OsStr::new("--extendedShapes"),
                OsStr::new("GHX"),
            ],
        );
        assert!(cues.len() > 2, "{cues:?}");
        let mut want: Vec<(f64, &str)> = cues.iter().map(|c| (c.start, c.shape.as_str())).collect();
        want.push((cues.last().expect("a cue").end, "X"));
        // The plugin keyed every line of the file (the closed mouth at the end included).
        let keys = got["keys"].as_array().expect("keys");
        assert_eq!(
            keys.len(),
            want.len(),
            "{}: {keys:?}\n{tsv}",
            sound.display()
        );
        for (key, (time, shape)) in keys.iter().zip(&want) {
            let key_time = key[0].as_f64().expect("key time");
            // Animation key times are 32-bit floats in Godot 3.
            assert!(
                (key_time - time).abs() < 1e-4,
                "{key:?} vs {time} {shape}\n{tsv}"
            );
            assert_eq!(
                key[1].as_str(),
                Some(preston_blair(shape)),
                "{key:?} vs {shape}"
            );
        }
        compared += keys.len();
    }
    eprintln!(
        "Godot plugin: {compared} TSV lines of {} sounds read as animation keys",
        jobs.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
