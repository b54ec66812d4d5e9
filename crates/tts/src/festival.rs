//! Festival, run as a program, with its own phone and word timings (`utt.save.segs`,
//! `utt.save.words`).
//!
//! One `festival --pipe` process stays up and is given a Scheme form per sentence on its
//! standard input: a voice loads once (the HTS voice takes most of a second), not once per
//! sentence as `festival --batch` would. Festival's server mode (`--server`) would do the same
//! over TCP, but it listens on a port any local user can reach; a pipe is ours alone. A process
//! that dies or hangs is stopped and a new one started for the next sentence.

use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::time::{Duration, Instant};

use xsheet_core::{Cuts, Error};
use xsheet_cuts::{ReadOptions, ReadResult};

use crate::{program, Engine, Speech, Timing, Voice};

/// How long one sentence may take.
const LIMIT: Duration = Duration::from_secs(60);

/// The voices Festival may have, as `(voice_NAME)` calls them, with the Debian package of each.
const KNOWN: &[(&str, &str, &str)] = &[
    (
        "cmu_us_slt_arctic_hts",
        "festvox-us-slt-hts",
        "US English, female (CMU ARCTIC slt, HTS)",
    ),
    (
        "kal_diphone",
        "festvox-kallpc16k",
        "US English, male (CMU kal, diphone)",
    ),
    (
        "ked_diphone",
        "festvox-kdlpc16k",
        "US English, male (CMU ked, diphone)",
    ),
];

/// Festival.
pub struct Festival {
    program: PathBuf,
    process: Option<Running>,
}

struct Running {
    child: Child,
    stdin: ChildStdin,
    voice: Option<String>,
}

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Festival {
    /// Finds `festival`; the process starts on first use.
    pub fn new() -> Result<Festival, Error> {
        Ok(Festival {
            program: program::find("festival", "festival")?,
            process: None,
        })
    }

    fn start(&self) -> Result<Running, Error> {
        let mut child = Command::new(&self.program)
            .arg("--pipe")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| Error::engine_message(format!("cannot run festival: {e}")))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(Error::engine_message("festival: no pipes".to_string()));
        };
        // What it prints is not read (a pipe's output is block-buffered, so it cannot mark the
        // end of a sentence), only drained, so that it never blocks on a full pipe.
        std::thread::spawn(move || {
            let _ = std::io::copy(&mut BufReader::new(stdout), &mut std::io::sink());
        });
        Ok(Running {
            child,
            stdin,
            voice: None,
        })
    }

    /// Runs Scheme forms, then waits for the file `done` their last form creates.
    fn run(&mut self, scheme: &str, done: &Path) -> Result<(), Error> {
        if self.process.is_none() {
            self.process = Some(self.start()?);
        }
        let result = match self.process.as_mut() {
            Some(p) => talk(p, scheme, done),
            None => Err(Error::engine_message("festival did not start".to_string())),
        };
        if result.is_err() {
            // Whatever state it is in, the next sentence gets a new process.
            self.process = None;
        }
        result
    }
}

fn talk(p: &mut Running, scheme: &str, done: &Path) -> Result<(), Error> {
    let marker = scheme_string(&done.to_string_lossy());
    let mut write = || -> std::io::Result<()> {
        p.stdin.write_all(scheme.as_bytes())?;
        writeln!(p.stdin, "(let ((fd (fopen {marker} \"w\"))) (fclose fd))")?;
        p.stdin.flush()
    };
    write().map_err(|e| Error::engine_message(format!("festival: {e}")))?;
    let started = Instant::now();
    while !done.exists() {
        if let Ok(Some(status)) = p.child.try_wait() {
            return Err(Error::engine_message(format!(
                "festival stopped ({status})"
            )));
        }
        if started.elapsed() > LIMIT {
            return Err(Error::engine_message(format!(
                "festival did not answer within {} s, and was stopped",
                LIMIT.as_secs()
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}

/// The text as a Scheme string literal.
fn scheme_string(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' | '\\' => {
                out.push('\\');
                out.push(c);
            }
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn installed_voices() -> Vec<&'static (&'static str, &'static str, &'static str)> {
    let roots = [
        "/usr/share/festival/voices",
        "/usr/local/share/festival/voices",
    ];
    KNOWN
        .iter()
        .filter(|(name, _, _)| {
            roots.iter().any(|root| {
                std::fs::read_dir(root)
                    .is_ok_and(|langs| langs.flatten().any(|lang| lang.path().join(name).is_dir()))
            })
        })
        .collect()
}

fn read_segs(dir: &Path) -> Result<Cuts, Error> {
    let segs = dir.join("s.segs");
    let ReadResult { cuts, .. } =
        xsheet_cuts::read_file(&segs, Some("festival"), &ReadOptions::default())?;
    let mut cuts = cuts;
    let mut words = xsheet_cuts::read_words_file(&dir.join("s.words"), Some("festival"))?;
    xsheet_cuts::festival::snap_word_starts(&mut words, &cuts.phones);
    cuts.words = words;
    Ok(cuts)
}

impl Engine for Festival {
    fn name(&self) -> &'static str {
        "festival"
    }

    fn default_voice(&self) -> &'static str {
        "cmu_us_slt_arctic_hts"
    }

    fn voices(&self) -> Result<Vec<Voice>, Error> {
        Ok(installed_voices()
            .into_iter()
            .map(|(name, _, about)| Voice {
                engine: "festival",
                name: (*name).to_string(),
                language: "en-us".to_string(),
                description: (*about).to_string(),
            })
            .collect())
    }

    fn speak(&mut self, text: &str, voice: Option<&str>) -> Result<Speech, Error> {
        let plain = crate::spoken_text(text)?;
        let voice = voice.unwrap_or(self.default_voice());
        let Some((name, _, _)) = KNOWN.iter().find(|(n, _, _)| *n == voice) else {
            return Err(Error::Config(format!(
                "Festival has no voice '{voice}' (known: {})",
                KNOWN.iter().map(|k| k.0).collect::<Vec<_>>().join(", ")
            )));
        };
        if !installed_voices().iter().any(|(n, _, _)| n == name) {
            let package = KNOWN.iter().find(|k| k.0 == *name).map_or("", |k| k.1);
            return Err(Error::Model(format!(
                "Festival's voice {name} is not installed (Debian: apt-get install {package})"
            )));
        }
        let dir = tempfile::tempdir()
            .map_err(|e| Error::engine_message(format!("festival: no temporary folder: {e}")))?;
        let path = |f: &str| scheme_string(&dir.path().join(f).to_string_lossy());
        let mut scheme = String::new();
        let current = self.process.as_ref().and_then(|p| p.voice.clone());
        if current.as_deref() != Some(*name) {
            scheme.push_str(&format!("(voice_{name})\n"));
        }
        scheme.push_str(&format!(
            "(let ((utt (SynthText {}))) (utt.save.segs utt {}) (utt.save.words utt {}) (utt.wave.resample utt 16000) (utt.save.wave utt {} 'riff))\n",
            scheme_string(&plain),
            path("s.segs"),
            path("s.words"),
            path("s.wav"),
        ));
        self.run(&scheme, &dir.path().join("done"))?;
        if let Some(p) = self.process.as_mut() {
            p.voice = Some((*name).to_string());
        }
        let wav = std::fs::read(dir.path().join("s.wav")).map_err(|e| {
            Error::engine_message(format!("festival made no wave for {plain:?}: {e}"))
        })?;
        let (samples, mut warnings) = crate::wav_to_16k(wav, "festival's wave")?;
        let mut cuts = read_segs(dir.path())?;
        crate::tag_words(&mut cuts, text, &mut warnings)?;
        Ok(Speech {
            samples,
            rate: xsheet_core::audio::SAMPLE_RATE,
            cuts,
            timing: Timing::Engine,
            warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_cannot_leave_its_scheme_string() {
        assert_eq!(scheme_string(r#"a "b" \c"#), r#""a \"b\" \\c""#);
        assert_eq!(scheme_string("x\n(quit)"), "\"x (quit)\"");
    }
}
