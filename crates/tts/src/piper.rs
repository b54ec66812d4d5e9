//! Piper, a neural voice (VITS, as ONNX): `en_US-joe-medium` by default, any Piper voice found
//! in the models folder's `piper/` (`$XSHEET_MODELS`, else `$XDG_DATA_HOME/xsheet/models`, else
//! `~/.local/share/xsheet/models`; `tools/install-piper` puts the voice and its runtime there).
//!
//! **Timings are the engine's own.** The graph's `/Ceil_output_0` tensor holds how many frames
//! of 256 samples each phoneme id lasts; it is taken as a second output, and the frames add up
//! exactly to the audio (checked on every sentence). Each phoneme owns its id and the pad after
//! it, as Piper's alignments count them.
//!
//! **Phonemes** are eSpeak NG's IPA, as Piper's voices were trained on: `espeak-ng -q --ipa=1`,
//! run as a program (GPL: never linked), whose `_` between phonemes groups the IPA characters
//! per phoneme (diphthongs, affricates, stress and length marks). The characters go through the
//! voice's `phoneme_id_map` with Piper's convention: `^`, then every symbol followed by the pad
//! `_`, then `$`; the text is cut into sentences and clauses at its punctuation, and each
//! clause's mark is appended (`.`, `?`, `!`; `,`, `:`, `;` and a space), one inference per
//! sentence. The groups become xsheet's phones through the IPA phone set of `xsheet_core`
//! ([`phoneset::lookup`](xsheet_core::phoneset::lookup); a group with no row of its own, such
//! as `əl`, is split into the longest pieces that have one, each keeping its characters' frames).
//!
//! **Words** come from the text. eSpeak's words are not always the text's (`with the` comes out
//! as one word, `wɪððə`; `42` as two), so each text word is also phonemised alone, and the
//! sentence's phones are aligned to the words' phones by edit distance: each phoneme goes to the
//! word its phones align with, and a word spans its phonemes. A space between words that lasts
//! at least [`GAP_PAUSE`] is a pause; a shorter one is split between its neighbours.
//!
//! **Inference** runs in onnxruntime (from PyPI, in a venv `tools/install-piper` makes), driven
//! by a small Python program ([`RUNNER`]) that stays up, like Festival's pipe, so that the voice
//! loads once (several seconds). It is given the model path and, per sentence, one JSON line of
//! ids; it answers one JSON line and the audio as little-endian `f32`. It adds the durations as
//! an output and replaces the graph's two random-normal nodes (the duration noise and the flow's
//! noise) by slices of noise it draws from a fixed seed per sentence: the same text always gives
//! the same speech and the same cuts, whatever was said before. The pure-Rust `tract-onnx` was
//! tried first (docs/VOICES.md says why it was not taken).
//!
//! The audio is peak-normalised per sentence as Piper does, and resampled from the voice's rate
//! (22.05 kHz) to 16 kHz like every engine's; [`Piper::speak_timed`] also gives the native
//! durations and sample counts.

mod config;
mod ipa;
mod runner;
mod timing;

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use xsheet_core::{Error, Phone};

use crate::{program, Engine, Speech, Timing, Voice};

use config::{installed, plain_name, read_config};
use ipa::{group_phones, ipa_words};
use runner::Runner;
use timing::{cuts_of, to_16k, Stretch};

/// The voice used when none is named.
pub const DEFAULT_VOICE: &str = "en_US-joe-medium";

/// Samples per duration frame (the VITS decoder's hop).
pub const HOP: u32 = 256;

/// A space between words at least this long (in seconds) is a pause.
pub const GAP_PAUSE: f64 = 0.04;

/// The Python program that runs a voice in onnxruntime: `python -c RUNNER MODEL THREADS`.
pub const RUNNER: &str = include_str!("piper/runner.py");

const INSTALL: &str = "tools/install-piper installs it";

/// Piper.
pub struct Piper {
    espeak: PathBuf,
    dir: PathBuf,
    runner: Option<Runner>,
    /// Each word alone, as phones: eSpeak's answers, kept.
    words: HashMap<(String, String), Vec<Phone>>,
}

/// One sentence as the engine timed it, at the voice's own rate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Durations {
    /// The phoneme ids given to the voice.
    pub ids: Vec<i64>,
    /// Frames of [`HOP`] samples per id (the graph's `/Ceil_output_0`).
    pub frames: Vec<u32>,
    /// The samples the voice made for the sentence.
    pub samples: usize,
    /// The voice's sample rate.
    pub rate: u32,
}

impl Piper {
    /// Finds `espeak-ng` and the models folder's `piper/`; fails, saying how to install it, when
    /// no voice or no runtime is there. The voice loads on first use.
    pub fn new() -> Result<Piper, Error> {
        Piper::in_dir(xsheet_core::models_dir().join("piper"))
    }

    /// The same, with the voices in `dir`.
    pub fn in_dir(dir: PathBuf) -> Result<Piper, Error> {
        let espeak = program::find("espeak-ng", "espeak-ng")?;
        if installed(&dir).is_empty() {
            return Err(Error::Model(format!(
                "no Piper voice is installed in {} ({INSTALL})",
                dir.display()
            )));
        }
        if !dir.join("venv/bin/python").is_file() {
            return Err(Error::Model(format!(
                "Piper's runtime (onnxruntime) is not installed in {} ({INSTALL})",
                dir.join("venv").display()
            )));
        }
        Ok(Piper {
            espeak,
            dir,
            runner: None,
            words: HashMap::new(),
        })
    }

    /// eSpeak's IPA for `text`, as words of phoneme groups.
    fn ipa(&self, text: &str, voice: &str) -> Result<Vec<Vec<String>>, Error> {
        let mut cmd = Command::new(&self.espeak);
        cmd.args(["-q", "--ipa=1", "-v", voice]);
        let out = program::output(
            cmd,
            text.as_bytes(),
            "espeak-ng --ipa",
            Duration::from_secs(30),
        )?;
        Ok(ipa_words(&String::from_utf8_lossy(&out)))
    }

    /// One word alone, as phones (kept for next time).
    fn word_phones(&mut self, word: &str, voice: &str) -> Result<Vec<Phone>, Error> {
        let key = (word.to_string(), voice.to_string());
        if let Some(p) = self.words.get(&key) {
            return Ok(p.clone());
        }
        let phones: Vec<Phone> = self
            .ipa(word, voice)?
            .iter()
            .flatten()
            .flat_map(|g| group_phones(g))
            .collect();
        self.words.insert(key, phones.clone());
        Ok(phones)
    }

    fn runner(&mut self, voice: &str) -> Result<&mut Runner, Error> {
        if self.runner.as_ref().is_some_and(|r| r.voice != voice) {
            self.runner = None;
        }
        if self.runner.is_none() {
            let config = read_config(&self.dir.join(format!("{voice}.onnx.json")))?;
            let python = self.dir.join("venv/bin/python");
            let model = self.dir.join(format!("{voice}.onnx"));
            self.runner = Some(Runner::start(&python, &model, voice, config)?);
        }
        self.runner
            .as_mut()
            .ok_or_else(|| Error::engine_message("piper did not start".to_string()))
    }

    /// Speaks `text` as [`Engine::speak`] does, and gives each sentence's durations too.
    pub fn speak_timed(
        &mut self,
        text: &str,
        voice: Option<&str>,
    ) -> Result<(Speech, Vec<Durations>), Error> {
        let plain = crate::spoken_text(text)?;
        let voice = voice.unwrap_or(DEFAULT_VOICE);
        let voices = installed(&self.dir);
        if !plain_name(voice) || !voices.iter().any(|v| v == voice) {
            return Err(Error::Config(format!(
                "Piper has no voice '{voice}' installed in {} (known: {})",
                self.dir.display(),
                voices.join(", ")
            )));
        }
        let config = self.runner(voice)?.config.clone();
        let mut warnings = Vec::new();
        let words: Vec<&str> = plain.split_whitespace().collect();
        let sentences = self.sentences(&words, &config, &mut warnings)?;
        let rate = f64::from(config.rate);
        let mut audio: Vec<f32> = Vec::new();
        let mut timed = Vec::new();
        let mut stretches: Vec<Stretch> = Vec::new();
        for sentence in &sentences {
            let (mut wave, frames) = match self.runner(voice)?.synthesize(&sentence.ids) {
                Ok(answer) => answer,
                Err(e) => {
                    // Whatever state it is in, the next sentence gets a new process.
                    self.runner = None;
                    return Err(e);
                }
            };
            if frames.len() != sentence.ids.len() {
                return Err(Error::engine_message(format!(
                    "piper gave {} durations for {} phoneme ids",
                    frames.len(),
                    sentence.ids.len()
                )));
            }
            let total: u64 = frames.iter().map(|&f| u64::from(f) * u64::from(HOP)).sum();
            if total != wave.len() as u64 {
                return Err(Error::engine_message(format!(
                    "piper's durations add up to {total} samples, its audio has {}",
                    wave.len()
                )));
            }
            // Peak-normalised, as Piper writes its audio.
            let peak = wave.iter().fold(0.0f32, |m, s| m.max(s.abs())).max(0.01);
            for s in &mut wave {
                *s = (*s / peak).clamp(-1.0, 1.0);
            }
            let offset = audio.len() as f64 / rate;
            self.stretches(sentence, &frames, offset, rate, &mut stretches);
            timed.push(Durations {
                ids: sentence.ids.clone(),
                frames,
                samples: wave.len(),
                rate: config.rate,
            });
            audio.extend_from_slice(&wave);
        }
        let cuts = cuts_of(&stretches, &words, audio.len() as f64 / rate, &mut warnings)?;
        let samples = to_16k(&audio, config.rate)?;
        let mut speech = Speech {
            samples,
            rate: xsheet_core::audio::SAMPLE_RATE,
            cuts,
            timing: Timing::Engine,
            warnings,
        };
        crate::tag_words(&mut speech.cuts, text, &mut speech.warnings)?;
        Ok((speech, timed))
    }
}

impl Engine for Piper {
    fn name(&self) -> &'static str {
        "piper"
    }

    fn default_voice(&self) -> &'static str {
        DEFAULT_VOICE
    }

    fn voices(&self) -> Result<Vec<Voice>, Error> {
        installed(&self.dir)
            .into_iter()
            .map(|name| {
                let config = read_config(&self.dir.join(format!("{name}.onnx.json")))?;
                let mut description = config.about;
                // A voice fine-tuned from lessac carries its data's research-only terms.
                let card = std::fs::read_to_string(self.dir.join(format!("{name}.MODEL_CARD")))
                    .unwrap_or_default();
                if card.to_lowercase().contains("lessac") {
                    description.push_str("; fine-tuned from lessac: research use (docs/VOICES.md)");
                }
                Ok(Voice {
                    engine: "piper",
                    language: config.espeak_voice.clone(),
                    description,
                    name,
                })
            })
            .collect()
    }

    fn speak(&mut self, text: &str, voice: Option<&str>) -> Result<Speech, Error> {
        self.speak_timed(text, voice).map(|(speech, _)| speech)
    }
}
