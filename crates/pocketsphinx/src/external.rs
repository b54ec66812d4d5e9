//! A phoneme source that runs any program printing cuts in one of xsheet's formats: MFA, Gentle,
//! Allosaurus or a cloud speech-to-text script plug in here.

use std::process::{Command, Stdio};

use xsheet_core::{Cuts, Error};
use xsheet_cuts::{read_str, reader_for, ReadOptions};

use crate::source::{Audio, PhonemeSource};

/// Runs `program args...` with `{audio}` replaced by the audio file's path and `{text}` by the
/// transcript (or an empty string), and reads what it prints on standard output as cuts.
#[derive(Debug, Clone)]
pub struct External {
    /// The program.
    pub program: String,
    /// Its arguments, with `{audio}` and `{text}` placeholders.
    pub args: Vec<String>,
    /// The format of its output, or `None` to detect it.
    pub format: Option<String>,
    /// How to read its output.
    pub options: ReadOptions,
}

impl External {
    /// Parses a command line such as `my-aligner --wav {audio} --text {text}` (split at white
    /// space; quote nothing).
    pub fn from_command_line(line: &str, format: Option<String>) -> Result<External, Error> {
        let mut parts = line.split_whitespace().map(String::from);
        let program = parts
            .next()
            .ok_or_else(|| Error::Config("the external command is empty".into()))?;
        Ok(External {
            program,
            args: parts.collect(),
            format,
            options: ReadOptions::default(),
        })
    }
}

impl PhonemeSource for External {
    fn name(&self) -> &str {
        "external"
    }

    fn cuts(&mut self, audio: Audio<'_>, transcript: Option<&str>) -> Result<Cuts, Error> {
        let path = audio.path.ok_or_else(|| {
            Error::Config("an external phoneme source needs the audio as a file".into())
        })?;
        let path = path.display().to_string();
        let text = transcript.unwrap_or("");
        let args: Vec<String> = self
            .args
            .iter()
            .map(|a| a.replace("{audio}", &path).replace("{text}", text))
            .collect();
        let out = Command::new(&self.program)
            .args(&args)
            .stdin(Stdio::null())
            .output()
            .map_err(|e| Error::engine(format!("cannot run '{}'", self.program), e))?;
        if !out.status.success() {
            return Err(Error::engine_message(format!(
                "'{}' failed ({}): {}",
                self.program,
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let stdout = xsheet_cuts::decode_text(&out.stdout)
            .map_err(|e| e.in_file(format!("output of {}", self.program)))?;
        let reader = reader_for(self.format.as_deref(), None, &stdout)
            .map_err(|e| e.in_file(format!("output of {}", self.program)))?;
        let mut cuts = read_str(reader, &stdout, &self.options)
            .map_err(|e| e.in_file(format!("output of {}", self.program)))?
            .cuts;
        if let Some(text) = transcript {
            if !cuts.words.is_empty() {
                xsheet_cuts::transcript::apply_transcript(&mut cuts.words, text)?;
            }
        }
        Ok(cuts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_a_program_and_reads_its_cuts() {
        // `printf` stands in for an aligner: it prints TSV cuts naming the audio it was given.
        let mut ext = External::from_command_line(
            "printf 0\\t0.5\\tpau\\n0.5\\t0.9\\taa\\n",
            Some("tsv".into()),
        )
        .expect("parses");
        let samples = [0.0f32; 16];
        let audio = Audio {
            samples: &samples,
            path: Some(std::path::Path::new("/tmp/x.wav")),
        };
        let cuts = ext.cuts(audio, None).expect("runs");
        assert_eq!(cuts.phones.len(), 2);
        let mut bad = External::from_command_line("false", None).expect("parses");
        let e = bad.cuts(audio, None).unwrap_err();
        assert!(e.to_string().contains("'false' failed"), "{e}");
        let mut missing = External::from_command_line("no-such-program-xsheet", None).expect("p");
        assert!(missing
            .cuts(audio, None)
            .unwrap_err()
            .to_string()
            .contains("cannot run"));
    }
}
