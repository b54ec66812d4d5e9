//! eSpeak NG, run as a program (`espeak-ng`; GPL, never linked). It gives no phone timings, so
//! the offline aligner times its wave against the words.
//!
//! Voices are eSpeak's English languages and accents (`en-us`, `en-gb`, `en-gb-scotland`, …),
//! each with any of its voice variants after a `+` (`en-us+f3`, `en-gb+Alicia`); only names in
//! eSpeak's own lists are passed on.

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use xsheet_core::Error;

use crate::{program, Aligner, Engine, MakeAligner, Speech, Timing, Voice};

/// eSpeak NG.
pub struct Espeak {
    program: PathBuf,
    aligner: Aligner,
}

impl Espeak {
    /// Finds `espeak-ng`; `aligner` times its speech (made on first use).
    pub fn new(aligner: Option<MakeAligner>) -> Result<Espeak, Error> {
        Ok(Espeak {
            program: program::find("espeak-ng", "espeak-ng")?,
            aligner: Aligner::new(aligner),
        })
    }

    /// eSpeak's list (`--voices=LANG`): (language, voice name, file) per line.
    fn list(&self, which: &str) -> Result<Vec<(String, String, String)>, Error> {
        let mut cmd = Command::new(&self.program);
        cmd.arg(format!("--voices={which}"));
        let out = program::output(cmd, b"", "espeak-ng --voices", Duration::from_secs(10))?;
        let text = String::from_utf8_lossy(&out);
        Ok(text
            .lines()
            .skip(1)
            .filter_map(|line| {
                let f: Vec<&str> = line.split_whitespace().collect();
                (f.len() >= 5).then(|| (f[1].to_string(), f[3].to_string(), f[4].to_string()))
            })
            .collect())
    }

    /// Checks a voice name against eSpeak's lists.
    fn check_voice(&self, voice: &str) -> Result<(), Error> {
        let (language, variant) = match voice.split_once('+') {
            Some((l, v)) => (l, Some(v)),
            None => (voice, None),
        };
        let voices = self.voices()?;
        if !voices.iter().any(|v| v.name == language) {
            return Err(Error::Config(format!(
                "eSpeak NG has no English voice '{language}' (known: {})",
                voices
                    .iter()
                    .map(|v| v.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        if let Some(variant) = variant {
            let variants = self.list("variant")?;
            let known = variants.iter().any(|(_, name, file)| {
                name.eq_ignore_ascii_case(variant)
                    || file
                        .rsplit('/')
                        .next()
                        .is_some_and(|f| f.eq_ignore_ascii_case(variant))
            });
            if !known {
                return Err(Error::Config(format!(
                    "eSpeak NG has no voice variant '{variant}' (see espeak-ng --voices=variant)"
                )));
            }
        }
        Ok(())
    }
}

impl Engine for Espeak {
    fn name(&self) -> &'static str {
        "espeak"
    }

    fn default_voice(&self) -> &'static str {
        "en-us"
    }

    fn voices(&self) -> Result<Vec<Voice>, Error> {
        let mut voices: Vec<Voice> = self
            .list("en")?
            .into_iter()
            // MBROLA voices need the mbrola program and its data, not installed here.
            .filter(|(_, _, file)| !file.starts_with("mb/"))
            .filter(|(language, _, _)| language.starts_with("en"))
            .map(|(language, name, _)| Voice {
                engine: "espeak",
                name: language.clone(),
                language,
                description: name.replace('_', " "),
            })
            .collect();
        voices.sort_by(|a, b| a.name.cmp(&b.name));
        voices.dedup_by(|a, b| a.name == b.name);
        Ok(voices)
    }

    fn speak(&mut self, text: &str, voice: Option<&str>) -> Result<Speech, Error> {
        let plain = crate::spoken_text(text)?;
        let voice = voice.unwrap_or(self.default_voice());
        self.check_voice(voice)?;
        let mut cmd = Command::new(&self.program);
        // The text on standard input: nothing in it is read as an option.
        cmd.args(["-v", voice, "--stdout"]);
        let wav = program::output(cmd, plain.as_bytes(), "espeak-ng", Duration::from_secs(60))?;
        let (samples, mut warnings) = crate::wav_to_16k(wav, "espeak-ng's output")?;
        // eSpeak streams its WAV to a pipe with an open-ended length in the header, which the
        // reader calls truncated: not worth a warning here.
        warnings.retain(|w| !w.contains("truncated"));
        let mut cuts = self.aligner.align("espeak-ng", &samples, &plain)?;
        crate::tag_words(&mut cuts, text, &mut warnings)?;
        Ok(Speech {
            samples,
            rate: xsheet_core::audio::SAMPLE_RATE,
            cuts,
            timing: Timing::Aligned,
            warnings,
        })
    }
}
