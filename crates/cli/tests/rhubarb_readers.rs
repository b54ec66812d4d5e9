//! Every output format of the Rhubarb drop-in read by readers that are not ours.
//!
//! 1. A third-party library's own importers:
//!    OpenFaceFX (PyPI `openfacefx` 0.24.0, MIT; installed in a venv of its own by
//!    tools/install-openfacefx, not vendored), whose `openfacefx.importers` parses Rhubarb's TSV,
//!    XML and JSON and Moho's switch data (.dat). tests/integrations/openfacefx_read.py (ours) calls
//!    them as its `import` command does (detect_format, then parse_rhubarb_tsv / _xml / _json or
//!    parse_moho_dat, then import_cues). This test checks what they read against our cues, read
//!    by us from our JSON: TSV, XML and JSON to the centisecond, DAT at its frame rate (frame
//!    `1 + trunc(fps × t)`, the earliest cue of a frame kept, the closed mouth at the end, as
//!    docs/RHUBARB.md §2.4 says of Rhubarb), in letters and in Preston Blair names.
//!
//!    Needs the venv's python: `$XSHEET_OPENFACEFX_PYTHON`, else
//!    `${XSHEET_TOOLS:-${XDG_DATA_HOME:-$HOME/.local/share}/xsheet}/openfacefx-venv/bin/python`
//!    (tools/setup runs tools/install-openfacefx).
//!
//! 2. The DAT files read by a Blender add-on made for them: "LipSync Importer & Blinker"
//!    (blender-addons-contrib, GPL-2.0-or-later; vendored unchanged in
//!    tests/integrations/blender_lipsync_importer), in Debian's Blender 3.4.1, headless, through
//!    tests/integrations/blender_lipsync_importer_drive.py (ours; it says what it has to work
//!    around: the add-on predates Blender 2.80's API). Needs `blender`.
//!
//! 3. The XML files read by Rhubarb's own "Import Rhubarb.cs", its script for Magix Vegas
//!    (extras/MagixVegas in Rhubarb 1.14.0, MIT; vendored unchanged in
//!    tests/integrations/rhubarb_vegas), compiled and run with Mono. Vegas itself is proprietary
//!    and Windows-only: tests/integrations/vegas_drive/ScriptPortal.Vegas.cs (ours) stands in for
//!    the few host calls the script makes and only records them; VegasDrive.cs (ours) fills the
//!    script's Config as its dialog would and calls its import. The script reads the XML with
//!    System.Xml (`//mouthCue`, invariant-culture `start`/`end`, `//soundFile`) and adds one
//!    video event per cue, showing the mouth image named after the cue's shape, and the sound on
//!    an audio track. Needs `mcs` and `mono` (Debian's mono-mcs, with the System.Windows.Forms
//!    and System.Design assemblies and libgdiplus that the script and its Bitmap use).
//!
//! Each test says so and passes without running when what it needs is missing (tools/setup
//! installs all of it). All read the same files, written once.

mod rhubarb_common;

use std::ffi::{OsStr, OsString};
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

use rhubarb_common::{have, json_cues, preston_blair, root, run_driver, Cue, SENTENCES};
use serde_json::Value;

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("XSHEET_OPENFACEFX_PYTHON") {
        return p.into();
    }
    let base = match std::env::var_os("XSHEET_TOOLS") {
        Some(t) => PathBuf::from(t),
        None => match std::env::var_os("XDG_DATA_HOME") {
            Some(d) => PathBuf::from(d).join("xsheet"),
            None => PathBuf::from(std::env::var_os("HOME").unwrap_or_default())
                .join(".local/share/xsheet"),
        },
    };
    base.join("openfacefx-venv/bin/python")
}

/// One file to write with `xsheet rhubarb` and read with OpenFaceFX.
struct Job {
    sound: usize,
    file: PathBuf,
    args: Vec<OsString>,
    /// For DAT: frame rate and whether the names are Preston Blair's.
    dat: Option<(f64, bool)>,
}

/// The switch rows (frame, shape) of Rhubarb's DAT for these cues (docs/RHUBARB.md §2.4).
fn dat_rows(cues: &[Cue], fps: f64) -> Vec<(i64, String)> {
    let frame = |t: f64| 1 + (fps * ((t * 100.0).round() / 100.0)).trunc() as i64;
    let mut rows: Vec<(i64, String)> = Vec::new();
    for cue in cues {
        let f = frame(cue.start);
        if rows.last().map(|r| r.0) != Some(f) {
            rows.push((f, cue.shape.clone()));
        }
    }
    let mut end = frame(cues.last().expect("a cue").end);
    if rows.last().map(|r| r.0) == Some(end) {
        end += 1;
    }
    rows.push((end, "X".to_string()));
    rows
}

/// The files both tests read, written once, and our cues per sound.
struct Outputs {
    dir: PathBuf,
    /// Per sound: the input and its options (`-d dialog`).
    sounds: Vec<Vec<OsString>>,
    jobs: Vec<Job>,
    cues: Vec<Vec<Cue>>,
}

/// Called by each test when it is done with the files: the last of the three removes them.
fn done() {
    static DONE: AtomicUsize = AtomicUsize::new(0);
    if DONE.fetch_add(1, Ordering::SeqCst) == 2 {
        if let Some(out) = OUTPUTS.get() {
            let _ = std::fs::remove_dir_all(&out.dir);
        }
    }
}

static OUTPUTS: OnceLock<Outputs> = OnceLock::new();

/// The three readers, on one set of our outputs: cargo-nextest runs each test in a process of
/// its own, where three tests would each write every output again.
#[test]
fn every_reader_reads_our_outputs() {
    openfacefx_reads_every_format();
    blender_lipsync_importer_reads_our_dat();
    vegas_script_reads_our_xml();
}

fn outputs() -> &'static Outputs {
    OUTPUTS.get_or_init(write_outputs)
}

fn write_outputs() -> Outputs {
    let dir = std::env::temp_dir().join(format!("xsheet-readers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("mkdir");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_xsheet"));
    let bin = dir.join("rhubarb");
    std::os::unix::fs::symlink(&exe, &bin).expect("link");

    // The sounds: each WAV with its dialog, and the Ogg Vorbis movie without.
    let mut sounds: Vec<Vec<OsString>> = Vec::new();
    for (name, sentence) in SENTENCES {
        let dialog = dir.join(format!("{name}.txt"));
        std::fs::write(&dialog, format!("{sentence}\n")).expect("dialog");
        sounds.push(vec![
            root().join(format!("fixtures/{name}.wav")).into(),
            "-d".into(),
            dialog.into(),
        ]);
    }
    sounds.push(vec![root().join("fixtures/movie.ogg").into()]);

    let mut jobs: Vec<Job> = Vec::new();
    for (i, _) in sounds.iter().enumerate() {
        for format in ["tsv", "xml", "json", "dat"] {
            jobs.push(Job {
                sound: i,
                file: dir.join(format!("s{i}.{format}")),
                args: vec!["-f".into(), format.into()],
                dat: (format == "dat").then_some((24.0, false)),
            });
        }
    }
    // Preston Blair names at another frame rate, for the movie.
    jobs.push(Job {
        sound: 2,
        file: dir.join("s2-pb30.dat"),
        args: vec![
            "-f".into(),
            "dat".into(),
            "--datUsePrestonBlair".into(),
            "--datFrameRate".into(),
            "30".into(),
        ],
        dat: Some((30.0, true)),
    });

    // Our runs, two at a time; and our cues, from our own JSON, once per sound.
    let cues: Vec<Mutex<Option<Vec<Cue>>>> = sounds.iter().map(|_| Mutex::new(None)).collect();
    let next = Mutex::new(0usize);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| loop {
                let n = {
                    let mut next = next.lock().expect("lock");
                    *next += 1;
                    *next - 1
                };
                if n < sounds.len() {
                    let args: Vec<&OsStr> = sounds[n].iter().map(OsString::as_os_str).collect();
                    *cues[n].lock().expect("lock") = Some(json_cues(&bin, &args));
                } else if let Some(job) = jobs.get(n - sounds.len()) {
                    let run = Command::new(&bin)
                        .args(&job.args)
                        .arg("-o")
                        .arg(&job.file)
                        .args(&sounds[job.sound])
                        .output()
                        .expect("run rhubarb");
                    assert!(
                        run.status.success(),
                        "{}",
                        String::from_utf8_lossy(&run.stderr)
                    );
                } else {
                    break;
                }
            });
        }
    });
    let cues: Vec<Vec<Cue>> = cues
        .into_iter()
        .map(|c| c.into_inner().expect("lock").expect("cues"))
        .collect();

    Outputs {
        dir,
        sounds,
        jobs,
        cues,
    }
}

fn openfacefx_reads_every_format() {
    let python = python();
    if !python.exists() {
        eprintln!(
            "SKIPPED: no OpenFaceFX venv at {} (tools/install-openfacefx makes it; tools/setup runs it)",
            python.display()
        );
        done();
        return;
    }
    let Outputs {
        dir, jobs, cues, ..
    } = outputs();
    let list = Value::from(
        jobs.iter()
            .map(|j| {
                serde_json::json!({
                    "path": j.file.display().to_string(),
                    "fps": j.dat.map(|d| d.0),
                })
            })
            .collect::<Vec<_>>(),
    );
    let jobs_path = dir.join("jobs.json");
    std::fs::write(&jobs_path, list.to_string()).expect("jobs");
    let result_path = dir.join("result.json");
    let (result, _) = run_driver(
        Command::new(&python)
            .arg(root().join("tests/integrations/openfacefx_read.py"))
            .arg(&jobs_path)
            .arg(&result_path),
        "python",
        &result_path,
        "exception",
    );
    let files = result["files"].as_array().expect("files");
    assert_eq!(files.len(), jobs.len());

    let mut compared = std::collections::BTreeMap::<String, usize>::new();
    for (job, got) in jobs.iter().zip(files) {
        let cues = &cues[job.sound];
        let what = job.file.display().to_string();
        let format = got["format"].as_str().expect("format");
        assert_eq!(
            Some(format),
            job.file.extension().and_then(|e| e.to_str()),
            "{what}"
        );
        // It remapped no shape it did not know.
        assert_eq!(got["warnings"], serde_json::json!([]), "{what}");
        let intervals: Vec<(f64, f64, String)> = got["intervals"]
            .as_array()
            .expect("intervals")
            .iter()
            .map(|i| {
                (
                    i[0].as_f64().expect("start"),
                    i[1].as_f64().expect("end"),
                    i[2].as_str().expect("shape").to_string(),
                )
            })
            .collect();
        let want: Vec<(f64, f64, String)> = match job.dat {
            None => cues
                .iter()
                .map(|c| (c.start, c.end, c.shape.clone()))
                .collect(),
            Some((fps, pb)) => {
                let rows = dat_rows(cues, fps);
                rows.windows(2)
                    .map(|w| {
                        let shape = if pb {
                            preston_blair(&w[0].1).to_string()
                        } else {
                            w[0].1.clone()
                        };
                        ((w[0].0 - 1) as f64 / fps, (w[1].0 - 1) as f64 / fps, shape)
                    })
                    .collect()
            }
        };
        assert_eq!(
            intervals.len(),
            want.len(),
            "{what}: {intervals:?}\nwant {want:?}"
        );
        for (g, w) in intervals.iter().zip(&want) {
            assert!(
                (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9 && g.2 == w.2,
                "{what}: {g:?} vs {w:?}"
            );
        }
        // Its duration: the recording's (TSV: the last line's time; DAT: that line's frame).
        let duration = got["duration"].as_f64().expect("duration");
        let want_duration = match job.dat {
            None => cues.last().expect("a cue").end,
            Some((fps, _)) => (dat_rows(cues, fps).last().expect("row").0 - 1) as f64 / fps,
        };
        assert!(
            (duration - want_duration).abs() < 1e-9,
            "{what}: {duration}"
        );
        let key = match job.dat {
            Some((_, true)) => "dat (Preston Blair, 30 fps)".to_string(),
            Some(_) => "dat (24 fps)".to_string(),
            None => format.to_string(),
        };
        *compared.entry(key).or_default() += intervals.len();
    }
    eprintln!("OpenFaceFX read, per format, cues compared: {compared:?}");
    done();
}

fn blender_lipsync_importer_reads_our_dat() {
    if !have("blender", "--version") {
        eprintln!("SKIPPED: blender is not installed (apt-get install blender; tools/setup does)");
        done();
        return;
    }
    let Outputs {
        dir, jobs, cues, ..
    } = outputs();
    let dat: Vec<&Job> = jobs.iter().filter(|j| j.dat.is_some()).collect();
    // One shape key per name the file may hold.
    let letters = ["A", "B", "C", "D", "E", "F", "G", "H", "X"];
    let list = Value::from(
        dat.iter()
            .map(|j| {
                let pb = j.dat.is_some_and(|d| d.1);
                let shapes: Vec<&str> = letters
                    .iter()
                    .map(|l| if pb { preston_blair(l) } else { l })
                    .collect();
                serde_json::json!({ "path": j.file.display().to_string(), "shapes": shapes })
            })
            .collect::<Vec<_>>(),
    );
    let result_path = dir.join("blender-result.json");
    let (result, _) = run_driver(
        Command::new("blender")
            .args(["-b", "--factory-startup", "--python"])
            .arg(root().join("tests/integrations/blender_lipsync_importer_drive.py"))
            .env(
                "XSHEET_ADDON_DIR",
                root().join("tests/integrations/blender_lipsync_importer"),
            )
            .env("XSHEET_JOBS", list.to_string())
            .env("XSHEET_RESULT", &result_path)
            .current_dir(dir),
        "Blender",
        &result_path,
        "exception",
    );
    eprintln!("LipSync Importer: {}", result["register"]);
    let got = result["jobs"].as_array().expect("jobs");
    assert_eq!(got.len(), dat.len());
    let mut compared = 0;
    for (job, got) in dat.iter().zip(got) {
        let (fps, pb) = job.dat.expect("dat");
        let what = job.file.display().to_string();
        assert_eq!(got["operator"], serde_json::json!(["FINISHED"]), "{what}");
        if let Some(e) = got.get("keying_error") {
            eprintln!("LipSync Importer: {what}: its keying failed: {e}");
        }
        // What its reader took from the file: every switch row, frame and name.
        let read = got["read"].as_array().expect("read");
        let want = dat_rows(&cues[job.sound], fps);
        assert_eq!(read.len(), want.len(), "{what}: {read:?}\nwant {want:?}");
        for (r, (frame, shape)) in read.iter().zip(&want) {
            let name = if pb { preston_blair(shape) } else { shape };
            assert_eq!(
                r[0].as_i64(),
                Some(*frame),
                "{what}: {r:?} vs {frame} {name}"
            );
            assert_eq!(r[1].as_str(), Some(name), "{what}: {r:?} vs {frame} {name}");
        }
        compared += read.len();
    }
    eprintln!(
        "LipSync Importer: {compared} DAT rows of {} files read",
        dat.len()
    );
    done();
}

fn vegas_script_reads_our_xml() {
    if !have("mcs", "--version") || !have("mono", "--version") {
        eprintln!("SKIPPED: mcs or mono is not installed (apt-get install mono-mcs libmono-system-windows-forms4.0-cil libmono-system-design4.0-cil libgdiplus; tools/setup does)");
        done();
        return;
    }
    let Outputs {
        dir,
        sounds,
        jobs,
        cues,
    } = outputs();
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

    let images = dir.join("images");
    let mut compared = 0;
    let xml: Vec<&Job> = jobs
        .iter()
        .filter(|j| j.file.extension().is_some_and(|e| e == "xml"))
        .collect();
    for job in &xml {
        let args = &sounds[job.sound];
        let want = &cues[job.sound];
        let import = Command::new("mono")
            .arg(&exe_cs)
            .arg(&job.file)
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
        for (event, cue) in video.iter().zip(want) {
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
        xml.len()
    );
    done();
}
