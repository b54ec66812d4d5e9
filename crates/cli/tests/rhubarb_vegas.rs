//! The Rhubarb drop-in's XML read by a real integration's own reader: Rhubarb's "Import
//! Rhubarb.cs", its script for Magix Vegas (extras/MagixVegas in Rhubarb 1.14.0, MIT; vendored
//! unchanged in tests/integrations/rhubarb_vegas), compiled and run with Mono. Vegas itself is
//! proprietary and Windows-only: tests/integrations/vegas_drive/ScriptPortal.Vegas.cs (ours)
//! stands in for the few host calls the script makes and only records them; VegasDrive.cs (ours)
//! fills the script's Config as its dialog would and calls its import. The script reads the XML
//! with System.Xml (`//mouthCue`, invariant-culture `start`/`end`, `//soundFile`) and adds one
//! video event per cue, showing the mouth image named after the cue's shape, and the sound on an
//! audio track. This test checks those events against our cues, read from our JSON.
//!
//! Needs `mcs` and `mono` (Debian's mono-mcs, with the System.Windows.Forms and System.Design
//! assemblies and libgdiplus the script and its Bitmap use; installed by tools/setup); without
//! them the test says so and passes without running.

mod rhubarb_common;

use std::ffi::{OsStr, OsString};
use std::process::Command;

use rhubarb_common::{have, json_cues, root, SENTENCES};

#[test]
fn vegas_script_reads_our_xml() {
    if !have("mcs", "--version") || !have("mono", "--version") {
        eprintln!("SKIPPED: mcs or mono is not installed (apt-get install mono-mcs libmono-system-windows-forms4.0-cil libmono-system-design4.0-cil libgdiplus; tools/setup does)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("xsheet-vegas-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("images")).expect("mkdir");
    let integrations = root().join("tests/integrations");
    let exe_cs = dir.join("VegasDrive.exe");
    let compile = Command::new("mcs")
        .arg(format!("-out:{}", exe_cs.display()))
        .args([
            "-r:System.Xml.dll",
            "-r:System.Drawing.dll",
            "-r:System.Windows.Forms.dll",
            // The script's own reference (Import Rhubarb.cs.config).
            "-r:System.Design.dll",
        ])
        .arg(integrations.join("vegas_drive/ScriptPortal.Vegas.cs"))
        .arg(integrations.join("vegas_drive/VegasDrive.cs"))
        .arg(integrations.join("rhubarb_vegas/Import Rhubarb.cs"))
        .output()
        .expect("run mcs");
    assert!(
        compile.status.success(),
        "{}{}",
        String::from_utf8_lossy(&compile.stdout),
        String::from_utf8_lossy(&compile.stderr)
    );

    let exe = env!("CARGO_BIN_EXE_xsheet");
    let bin = dir.join("rhubarb");
    std::os::unix::fs::symlink(exe, &bin).expect("link");
    // Each WAV with its dialog, and the Ogg Vorbis movie without.
    let mut jobs: Vec<Vec<OsString>> = Vec::new();
    for (name, sentence) in SENTENCES {
        let dialog = dir.join(format!("{name}.txt"));
        std::fs::write(&dialog, format!("{sentence}\n")).expect("dialog");
        jobs.push(vec![
            root().join(format!("fixtures/{name}.wav")).into(),
            "-d".into(),
            dialog.into(),
        ]);
    }
    jobs.push(vec![root().join("fixtures/movie.ogg").into()]);

    let images = dir.join("images");
    let mut compared = 0;
    for (i, args) in jobs.iter().enumerate() {
        let args: Vec<&OsStr> = args.iter().map(OsString::as_os_str).collect();
        let xml = dir.join(format!("job{i}.xml"));
        let run = Command::new(&bin)
            .args(["-f", "xml", "-o"])
            .arg(&xml)
            .args(&args)
            .output()
            .expect("run rhubarb");
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let want = json_cues(&bin, &args);
        assert!(want.len() > 2, "{want:?}");

        let import = Command::new("mono")
            .arg(&exe_cs)
            .arg(&xml)
            .arg(&images)
            .output()
            .expect("run mono");
        let said = String::from_utf8_lossy(&import.stdout).into_owned();
        assert!(
            import.status.success(),
            "{said}{}",
            String::from_utf8_lossy(&import.stderr)
        );
        let lines: Vec<Vec<&str>> = said.lines().map(|l| l.splitn(4, ' ').collect()).collect();
        let video: Vec<&Vec<&str>> = lines.iter().filter(|l| l[0] == "video").collect();
        assert_eq!(video.len(), want.len(), "{args:?}: {said}");
        for (event, cue) in video.iter().zip(&want) {
            let start: f64 = event[1].parse().expect("start");
            let length: f64 = event[2].parse().expect("length");
            assert!((start - cue.start).abs() < 1e-9, "{event:?} vs {cue:?}");
            assert!(
                (start + length - cue.end).abs() < 1e-9,
                "{event:?} vs {cue:?}"
            );
            let image = images.join(format!("mouth-{}.png", cue.shape));
            assert_eq!(event[3], image.display().to_string(), "{cue:?}");
        }
        compared += video.len();
        // The sound track holds the recording named by the XML's soundFile: the input, as given
        // (it is absolute here).
        let audio: Vec<&Vec<&str>> = lines.iter().filter(|l| l[0] == "audio").collect();
        assert_eq!(audio.len(), 1, "{said}");
        assert_eq!(audio[0][1], "0");
        assert_eq!(audio[0][2..].join(" "), args[0].to_string_lossy(), "{said}");
        assert!(said.contains("size 4 3 100\n"), "{said}");
    }
    eprintln!(
        "Vegas script: {compared} XML cues of {} runs read as video events",
        jobs.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
