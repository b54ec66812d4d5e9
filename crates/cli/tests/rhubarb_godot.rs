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

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn copy_dir(from: &Path, to: &Path) {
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

/// (time, shape) of each TSV line.
fn tsv_lines(text: &str) -> Vec<(f64, String)> {
    text.lines()
        .map(|line| {
            let (time, shape) = line.split_once('\t').expect("time TAB shape");
            (time.parse().expect("time"), shape.to_string())
        })
        .collect()
}

/// The mouth texture the plugin picks for a Rhubarb shape: the Preston Blair name of its
/// `get_prestonblair_mouthtexture` (and of Rhubarb's README table).
fn preston_blair(shape: &str) -> &'static str {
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

#[test]
fn godot_plugin_runs_xsheet_and_reads_its_tsv() {
    if Command::new("godot3-server")
        .arg("--version")
        .output()
        .is_err()
    {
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
    let run = Command::new("godot3-server")
        .args(["-e", "--path"])
        .arg(&project)
        .env("XSHEET_EXE", &exe)
        .env("XSHEET_JOBS", jobs_json.to_string())
        .env("XSHEET_RESULT", &result_path)
        .current_dir(&dir)
        .output()
        .expect("run godot3-server");
    let log =
        String::from_utf8_lossy(&run.stdout).into_owned() + &String::from_utf8_lossy(&run.stderr);
    let result: Value = serde_json::from_str(
        &std::fs::read_to_string(&result_path)
            .unwrap_or_else(|_| panic!("no result; Godot said:\n{log}")),
    )
    .expect("result JSON");
    assert!(
        run.status.success() && result.get("error").is_none(),
        "{}\n{log}",
        result["error"]
    );
    let results = result["jobs"].as_array().expect("jobs");
    assert_eq!(results.len(), jobs.len(), "{log}");

    let mut compared = 0;
    for ((sound, out), got) in jobs.iter().zip(results) {
        let stem = sound.file_stem().expect("stem").to_string_lossy();
        // The TSV the plugin's run of our binary left, complete (it appears only when written).
        let tsv = std::fs::read_to_string(out.join(format!("{stem}.tsv"))).expect("plugin's TSV");
        // Our own run with the plugin's arguments gives the same file.
        let ours = Command::new(&exe)
            .args(["-o", "/dev/stdout"])
            .arg(sound)
            .args(["-r", "pocketSphinx", "-f", "tsv", "--extendedShapes", "GHX"])
            .output()
            .expect("run rhubarb");
        assert!(ours.status.success());
        assert_eq!(
            String::from_utf8_lossy(&ours.stdout),
            tsv,
            "{}",
            sound.display()
        );
        let want = tsv_lines(&tsv);
        assert!(want.len() > 2, "{tsv}");
        // The plugin keyed every line (the last one, the closed mouth at the end, included).
        let keys = got["keys"].as_array().expect("keys");
        assert_eq!(keys.len(), want.len(), "{}: {keys:?}", sound.display());
        for (key, (time, shape)) in keys.iter().zip(&want) {
            let key_time = key[0].as_f64().expect("key time");
            // Animation key times are 32-bit floats in Godot 3.
            assert!((key_time - time).abs() < 1e-4, "{key:?} vs {time} {shape}");
            assert_eq!(key[1].as_str(), Some(preston_blair(shape)), "{key:?} vs {shape}");
        }
        compared += keys.len();
    }
    eprintln!(
        "Godot plugin: {compared} TSV lines of {} sounds read as animation keys",
        jobs.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
