//! The embedded default phoneme source: CMU PocketSphinx.
//!
//! - With a transcript: forced alignment by phone grammar ([`crate::align`]), long audio split at
//!   pauses into utterances of at most 20 s, words given to each utterance in proportion to its
//!   speech with a few more allowed at its end. Words the dictionary lacks are spelled by eSpeak
//!   NG. An utterance that does not align, even with wide beams, falls back to recognition.
//! - Without: word decoding with the English language model, then phone alignment of the words
//!   heard ([`Recognizer::Words`], the default), or allphone decoding ([`Recognizer::Phones`]).

mod batch;
mod heard;
mod transcript;

pub use batch::{Input, InputSource};

use std::collections::HashMap;

use xsheet_core::{Cuts, Error, Phone};
use xsheet_pocketsphinx_sys::Model;

use crate::align::{Aligner, Pronounced};
use crate::dict::Dictionary;
use crate::g2p;
use crate::recognize::{PhoneRecognizer, WordRecognizer};
use crate::source::{Audio, PhonemeSource, Transcriber};

/// How to find phones when there is no transcript (an internal switch: the names users give are
/// the pipeline's registry's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Recognizer {
    /// Word decoding with the language model, then phone alignment of the words: the default,
    /// far more accurate on real speech.
    #[default]
    Words,
    /// Context-independent phone decoding (`-allphone`): about 50% phone error on real speech.
    Phones,
}

/// The PocketSphinx phoneme source.
pub struct PocketSphinx {
    model: Model,
    dict: Dictionary,
    aligner: Aligner,
    words: Option<WordRecognizer>,
    phones: Option<PhoneRecognizer>,
    spelled: HashMap<String, Vec<Phone>>,
    progress: Option<ProgressFn>,
    transcriber: Option<Box<dyn Transcriber + Send>>,
    /// Warnings, with the input they concern (in [`PocketSphinx::cuts_of_many`]).
    warnings: Vec<(Option<usize>, String)>,
    current: Option<usize>,
    timing: (f64, f64),
    /// The recognizer used without a transcript, and as the fallback.
    pub recognizer: Recognizer,
    /// A transcript that does not fit its audio is an error, not a warning and recognition.
    pub strict: bool,
    /// With a transcriber, check each aligned utterance's words against what it hears alone
    /// (on by default).
    pub check: bool,
}

/// Called after each utterance with the seconds done and the seconds in all.
pub type ProgressFn = Box<dyn FnMut(f64, f64) + Send>;

impl std::fmt::Debug for PocketSphinx {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PocketSphinx")
            .field("model", &self.model)
            .field("recognizer", &self.recognizer)
            .finish_non_exhaustive()
    }
}

impl PocketSphinx {
    /// Loads the model found by [`Model::find`]. The recognizers load when first needed.
    pub fn new(recognizer: Recognizer) -> Result<PocketSphinx, Error> {
        let model = Model::find()?;
        let dict = Dictionary::load(&model.dict)?;
        let aligner = Aligner::new(model.clone())?;
        Ok(PocketSphinx {
            model,
            dict,
            aligner,
            words: None,
            phones: None,
            spelled: HashMap::new(),
            progress: None,
            transcriber: None,
            warnings: Vec::new(),
            current: None,
            timing: (0.0, 0.0),
            recognizer,
            strict: false,
            check: true,
        })
    }

    /// The model PocketSphinx sources use ([`Model::find`]).
    pub fn model() -> Result<Model, Error> {
        Model::find()
    }

    /// Hears words with this transcriber (Whisper, say) instead of PocketSphinx's word decoder;
    /// the phone aligner still times them. Used with [`Recognizer::Words`].
    pub fn set_transcriber(&mut self, transcriber: Box<dyn Transcriber + Send>) {
        self.transcriber = Some(transcriber);
    }

    /// Reports progress after each utterance of a long recording.
    pub fn set_progress(&mut self, progress: impl FnMut(f64, f64) + Send + 'static) {
        self.progress = Some(Box::new(progress));
    }

    fn report(&mut self, done: usize, total: usize) {
        if let Some(p) = self.progress.as_mut() {
            p(
                done as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
                total as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
            );
        }
    }

    fn pronounce(&mut self, word: &str) -> Result<Pronounced, Error> {
        if let Some(prons) = self.dict.get(word) {
            return Ok(Pronounced {
                word: word.to_string(),
                prons: prons.to_vec(),
            });
        }
        let key = crate::dict::normalize(word);
        if !self.spelled.contains_key(&key) {
            let pron = g2p::espeak(&key)?;
            self.spelled.insert(key.clone(), pron);
        }
        let pron = self.spelled.get(&key).cloned().unwrap_or_default();
        Ok(Pronounced {
            word: word.to_string(),
            prons: vec![pron],
        })
    }

    /// A word's most likely phones (none for a word of punctuation alone).
    fn first_pronunciation(&mut self, word: &str) -> Result<Vec<Phone>, Error> {
        if crate::dict::normalize(word).is_empty() {
            return Ok(Vec::new());
        }
        Ok(self
            .pronounce(word)?
            .prons
            .into_iter()
            .next()
            .unwrap_or_default())
    }

    /// Seconds spent so far hearing words (the transcriber) and aligning them.
    pub fn timing(&self) -> (f64, f64) {
        self.timing
    }

    fn warn(&mut self, message: String) {
        self.warnings.push((self.current, message));
    }

    /// The warnings since the last call: utterances whose transcript did not fit, words heard
    /// that did not align. Each names the utterance by its times.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
            .into_iter()
            .map(|(_, w)| w)
            .collect()
    }

    fn take_warnings_of(&mut self, index: usize) -> Vec<String> {
        let (mine, rest): (Vec<_>, Vec<_>) = std::mem::take(&mut self.warnings)
            .into_iter()
            .partition(|(i, _)| *i == Some(index));
        self.warnings = rest;
        mine.into_iter().map(|(_, w)| w).collect()
    }
}

impl PhonemeSource for PocketSphinx {
    fn name(&self) -> &str {
        match (self.recognizer, &self.transcriber) {
            (Recognizer::Words, Some(t)) => t.name(),
            (Recognizer::Words, None) => "pocketsphinx",
            (Recognizer::Phones, _) => "pocketsphinx-allphone",
        }
    }

    fn cuts(&mut self, audio: Audio<'_>, transcript: Option<&str>) -> Result<Cuts, Error> {
        if audio.samples.is_empty() {
            return Ok(Cuts::default());
        }
        match transcript {
            Some(text) if !text.trim().is_empty() => self.align(audio, text),
            _ => self.recognize(audio),
        }
    }
}
