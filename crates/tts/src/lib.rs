//! Text-to-speech engines as phoneme sources: text, with emotion tags (`"I <love> you"`), in;
//! the wave, its phone cuts and its words out.
//!
//! Each engine is one module with one [`Engine`]. Where the engine knows its own timings
//! (Festival's `utt.save.segs`), the cuts are the engine's; where it does not (eSpeak NG), an
//! aligner the caller gives ([`MakeAligner`]: `xsheet-pipeline` gives PocketSphinx's) times the
//! wave against the words, and [`Speech::timing`] says which. Engines run as programs: eSpeak NG
//! is GPL and is never linked.
//!
//! ```no_run
//! # fn aligner() -> Result<Box<dyn xsheet_core::PhonemeSource + Send>, xsheet_core::Error> { todo!() }
//! let mut engine = xsheet_tts::engine("espeak", Some(aligner))?;
//! let speech = engine.speak("Would you like to see a <love> movie with me?", Some("en-us"))?;
//! assert_eq!(speech.cuts.words.len(), 8);
//! # Ok::<(), xsheet_core::Error>(())
//! ```

pub mod espeak;
pub mod festival;
pub mod piper;
mod program;

use xsheet_core::{Audio, Cuts, Error, PhonemeSource};

/// Makes the aligner that times the wave of an engine without timings of its own (eSpeak NG)
/// against its words: a phoneme source that aligns a transcript. Called once, when first needed.
pub type MakeAligner = fn() -> Result<Box<dyn PhonemeSource + Send>, Error>;

/// A speech engine.
pub trait Engine: Send {
    /// The name `--engine` takes (`espeak`, `festival`, `piper`).
    fn name(&self) -> &'static str;
    /// The voices installed for it.
    fn voices(&self) -> Result<Vec<Voice>, Error>;
    /// The voice used when none is named.
    fn default_voice(&self) -> &'static str;
    /// Speaks `text` (emotion tags allowed; they are not spoken, and go onto the words) with
    /// `voice` (`None`: the default).
    fn speak(&mut self, text: &str, voice: Option<&str>) -> Result<Speech, Error>;
}

/// One installed voice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Voice {
    /// The engine's name.
    pub engine: &'static str,
    /// The name `--voice` takes.
    pub name: String,
    /// Its language or accent (`en-us`, `en-gb-scotland`).
    pub language: String,
    /// A few words about it.
    pub description: String,
}

/// Where the cuts' times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// The engine's own: the durations it synthesised.
    Engine,
    /// The offline aligner's, of the wave against the words.
    Aligned,
}

/// What an engine said.
#[derive(Debug, Clone)]
pub struct Speech {
    /// The wave, mono 16-bit, at [`Speech::rate`].
    pub samples: Vec<i16>,
    /// Its sample rate (16 kHz for every engine here).
    pub rate: u32,
    /// Its phones and words, the words carrying the text's emotion tags.
    pub cuts: Cuts,
    /// Where the times come from.
    pub timing: Timing,
    /// What was not quite right, and what was done.
    pub warnings: Vec<String>,
}

impl Speech {
    /// The wave as a 16-bit mono WAV file.
    pub fn wav_bytes(&self) -> Result<Vec<u8>, Error> {
        xsheet_decode::encode_wav_16bit(&self.samples, self.rate)
            .map_err(|e| Error::engine("cannot write the speech as WAV", e))
    }

    /// Length in seconds.
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.rate.max(1))
    }
}

/// The engines' names, for `--engine`.
pub const ENGINES: &[&str] = &["espeak", "festival", "piper"];

/// The engine of this name; `aligner` times the speech of an engine that gives no timings
/// (without one, such an engine lists its voices but cannot speak).
pub fn engine(name: &str, aligner: Option<MakeAligner>) -> Result<Box<dyn Engine>, Error> {
    match name {
        "espeak" | "espeak-ng" => Ok(Box::new(espeak::Espeak::new(aligner)?)),
        "festival" => Ok(Box::new(festival::Festival::new()?)),
        "piper" => Ok(Box::new(piper::Piper::new()?)),
        other => Err(Error::Config(format!(
            "unknown engine '{other}' (known: {})",
            ENGINES.join(", ")
        ))),
    }
}

/// Every installed voice of every engine that is installed, and for an engine that is not,
/// why.
pub fn voices() -> (Vec<Voice>, Vec<String>) {
    let (mut all, mut missing) = (Vec::new(), Vec::new());
    for name in ENGINES {
        match engine(name, None).and_then(|e| e.voices()) {
            Ok(v) => all.extend(v),
            Err(e) => missing.push(format!("{name}: {e}")),
        }
    }
    (all, missing)
}

/// The text to give the engine: tags removed, and nothing a program could take for an option
/// or a command.
pub(crate) fn spoken_text(text: &str) -> Result<String, Error> {
    let plain = xsheet_cuts::transcript::strip_tags(text)?;
    let plain: String = plain
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let plain = plain.split_whitespace().collect::<Vec<_>>().join(" ");
    if plain.is_empty() {
        return Err(Error::Config("there is nothing to say".to_string()));
    }
    Ok(plain)
}

/// Puts the text's emotion tags onto the words (their times are the engine's or the aligner's).
pub(crate) fn tag_words(
    cuts: &mut Cuts,
    text: &str,
    warnings: &mut Vec<String>,
) -> Result<(), Error> {
    for w in xsheet_cuts::transcript::apply_transcript(&mut cuts.words, text)? {
        warnings.push(w.to_string());
    }
    Ok(())
}

/// The wave (any WAV) at 16 kHz mono.
pub(crate) fn wav_to_16k(bytes: Vec<u8>, name: &str) -> Result<(Vec<i16>, Vec<String>), Error> {
    let audio = xsheet_decode::read_bytes_16k(bytes, name)?;
    let warnings = audio.warnings().iter().map(ToString::to_string).collect();
    Ok((audio.to_i16(), warnings))
}

/// An aligner, made when first needed.
pub(crate) struct Aligner {
    make: Option<MakeAligner>,
    made: Option<Box<dyn PhonemeSource + Send>>,
}

impl Aligner {
    pub(crate) fn new(make: Option<MakeAligner>) -> Aligner {
        Aligner { make, made: None }
    }

    /// Times the wave against the words, by `engine`'s aligner.
    pub(crate) fn align(
        &mut self,
        engine: &str,
        samples: &[i16],
        text: &str,
    ) -> Result<Cuts, Error> {
        if self.made.is_none() {
            let Some(make) = self.make else {
                return Err(Error::Config(format!(
                    "{engine} gives no phone timings, and no aligner was given to time its \
                     speech (xsheet_pipeline::say::engine gives PocketSphinx's)"
                )));
            };
            self.made = Some(make()?);
        }
        let Some(aligner) = self.made.as_mut() else {
            return Err(Error::engine_message(
                "the aligner did not load".to_string(),
            ));
        };
        aligner.cuts(
            Audio {
                samples: &xsheet_core::audio::from_i16(samples),
                path: None,
            },
            Some(text),
        )
    }
}
