//! The embedded default phoneme source: CMU PocketSphinx.
//!
//! - With a transcript: forced alignment by phone grammar ([`crate::align`]), long audio split at
//!   pauses into utterances of at most 20 s, words given to each utterance in proportion to its
//!   speech with a few more allowed at its end. Words the dictionary lacks are spelled by eSpeak
//!   NG. An utterance that does not align, even with wide beams, falls back to recognition.
//! - Without: word decoding with the English language model, then phone alignment of the words
//!   heard ([`Recognizer::Words`], the default), or allphone decoding ([`Recognizer::Phones`]).

use std::collections::HashMap;
use std::str::FromStr;

use xsheet_core::{Alphabet, Cuts, Error, Phone, PhoneCut, WordCut};
use xsheet_sphinx::Model;

use crate::align::{Aligner, Alignment, Pronounced};
use crate::dict::Dictionary;
use crate::g2p;
use crate::recognize::{PhoneRecognizer, WordRecognizer};
use crate::samples::Samples;
use crate::source::{Audio, PhonemeSource};
use crate::vad;

/// How to find phones when there is no transcript.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Recognizer {
    /// Word decoding with the language model, then phone alignment of the words: the default,
    /// far more accurate on real speech.
    #[default]
    Words,
    /// Context-independent phone decoding (`-allphone`): about 50% phone error on real speech.
    Phones,
}

impl FromStr for Recognizer {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "words" => Ok(Recognizer::Words),
            "phones" => Ok(Recognizer::Phones),
            _ => Err(Error::Config(format!(
                "unknown recognizer '{s}' (known: words, phones)"
            ))),
        }
    }
}

/// How many words beyond its share an utterance may take from the transcript.
const SLACK_WORDS: usize = 4;

/// The PocketSphinx phoneme source.
pub struct PocketSphinx {
    model: Model,
    dict: Dictionary,
    aligner: Aligner,
    words: Option<WordRecognizer>,
    phones: Option<PhoneRecognizer>,
    spelled: HashMap<String, Vec<Phone>>,
    progress: Option<Progress>,
    /// The recognizer used without a transcript, and as the fallback.
    pub recognizer: Recognizer,
}

/// Called after each utterance with the seconds done and the seconds in all.
pub type Progress = Box<dyn FnMut(f64, f64)>;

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
            recognizer,
        })
    }

    /// The model PocketSphinx sources use ([`Model::find`]).
    pub fn model() -> Result<Model, Error> {
        Model::find()
    }

    /// Reports progress after each utterance of a long recording.
    pub fn set_progress(&mut self, progress: impl FnMut(f64, f64) + 'static) {
        self.progress = Some(Box::new(progress));
    }

    fn report(&mut self, done: usize, total: usize) {
        if let Some(p) = self.progress.as_mut() {
            p(done as f64 / 16_000.0, total as f64 / 16_000.0);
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

    /// Aligns a transcript (emotion tags allowed; they are kept on the words).
    pub fn align(&mut self, audio: Audio<'_>, transcript: &str) -> Result<Cuts, Error> {
        self.align_samples(&mut Samples::Memory(audio.samples), transcript)
    }

    /// The cuts of a WAV file, read in chunks: with a transcript aligned, without recognised.
    /// Memory is one utterance (at most 20 s) whatever the file's length.
    pub fn cuts_of_file(
        &mut self,
        path: &std::path::Path,
        transcript: Option<&str>,
    ) -> Result<Cuts, Error> {
        let mut samples = Samples::file(path)?;
        match transcript {
            Some(text) if !text.trim().is_empty() => self.align_samples(&mut samples, text),
            _ => self.recognize_samples(&mut samples),
        }
    }

    /// [`PocketSphinx::align`] on samples from memory or a file.
    pub fn align_samples(
        &mut self,
        samples: &mut Samples<'_>,
        transcript: &str,
    ) -> Result<Cuts, Error> {
        let script = xsheet_cuts::transcript::parse_transcript(transcript)?;
        let mut words = Vec::with_capacity(script.len());
        for w in &script {
            if crate::dict::normalize(&w.word).is_empty() {
                continue;
            }
            words.push(self.pronounce(&w.word)?);
        }
        let levels = samples.levels()?;
        if levels.len == 0 {
            return Ok(Cuts::default());
        }
        if levels.is_silent() {
            return Ok(Cuts {
                phones: silence(0.0, levels.len).phones,
                ..Cuts::default()
            });
        }
        let parts = vad::split_levels(&levels.energies, levels.len, vad::MAX_UTTERANCE);
        let speech: Vec<usize> = parts
            .iter()
            .map(|r| vad::speech_frames_levels(levels.frames(r)).max(1))
            .collect();
        let mut cuts = Cuts {
            alphabet: Alphabet::Arpabet,
            ..Cuts::default()
        };
        let mut next = 0usize;
        for (k, range) in parts.iter().enumerate() {
            let offset = range.start as f64 / 16_000.0;
            let chunk = samples.read(range.clone())?;
            let chunk: &[i16] = &chunk;
            let rest = &words[next..];
            let last = k + 1 == parts.len();
            let left: usize = speech[k..].iter().sum();
            let share = if last {
                rest.len()
            } else {
                ((rest.len() * speech[k]) as f64 / left as f64).round() as usize
            };
            let (required, take) = if last {
                (rest.len(), rest.len())
            } else {
                (
                    share.saturating_sub(SLACK_WORDS),
                    (share + SLACK_WORDS).min(rest.len()),
                )
            };
            let aligned = self
                .aligner
                .align_prefix(chunk, &rest[..take], required, offset)?;
            if std::env::var_os("XSHEET_DEBUG").is_some() {
                eprintln!(
                    "xsheet: utterance {k}: {:.2}-{:.2} s, words {next}+{required}..{take}: {}",
                    offset,
                    offset + chunk.len() as f64 / 16_000.0,
                    aligned
                        .as_ref()
                        .map_or("not aligned".to_string(), |a| format!(
                            "{} words aligned",
                            a.words.len()
                        ))
                );
            }
            let piece = match aligned {
                Some(mut a) => {
                    next += a.words.len();
                    vad::snap_pauses(&mut a.phones, chunk, offset, SNAP_REACH);
                    a
                }
                None => {
                    next += share.min(rest.len());
                    self.recognize_chunk(chunk, offset)?
                }
            };
            append(
                &mut cuts,
                piece,
                offset,
                offset + chunk.len() as f64 / 16_000.0,
            );
            self.report(range.end, levels.len);
        }
        // Tags and sentence ends onto the timed words.
        if !cuts.words.is_empty() {
            xsheet_cuts::transcript::apply_transcript(&mut cuts.words, transcript)?;
        }
        Ok(cuts)
    }

    /// Recognises speech with no transcript.
    pub fn recognize(&mut self, audio: Audio<'_>) -> Result<Cuts, Error> {
        self.recognize_samples(&mut Samples::Memory(audio.samples))
    }

    /// [`PocketSphinx::recognize`] on samples from memory or a file.
    pub fn recognize_samples(&mut self, samples: &mut Samples<'_>) -> Result<Cuts, Error> {
        let levels = samples.levels()?;
        if levels.len == 0 {
            return Ok(Cuts::default());
        }
        let mut cuts = Cuts {
            alphabet: Alphabet::Arpabet,
            ..Cuts::default()
        };
        for range in vad::split_levels(&levels.energies, levels.len, vad::MAX_UTTERANCE) {
            let offset = range.start as f64 / 16_000.0;
            let chunk = samples.read(range.clone())?;
            let chunk: &[i16] = &chunk;
            let piece = self.recognize_chunk(chunk, offset)?;
            append(
                &mut cuts,
                piece,
                offset,
                offset + chunk.len() as f64 / 16_000.0,
            );
            self.report(range.end, levels.len);
        }
        Ok(cuts)
    }

    fn recognize_chunk(&mut self, chunk: &[i16], offset: f64) -> Result<Alignment, Error> {
        // Below -60 dBFS nothing is said; a decoder would still find words in it.
        if is_silent(chunk) {
            return Ok(silence(offset, chunk.len()));
        }
        if self.recognizer == Recognizer::Words {
            if self.words.is_none() {
                self.words = Some(WordRecognizer::new(&self.model, true)?);
            }
            let heard = match self.words.as_mut() {
                Some(rec) => rec.words(chunk)?,
                None => Vec::new(),
            };
            let mut words = Vec::with_capacity(heard.len());
            for w in &heard {
                words.push(self.pronounce(&w.word)?);
            }
            if words.is_empty() {
                return Ok(silence(offset, chunk.len()));
            }
            if let Some(mut a) = self.aligner.align(chunk, &words, offset)? {
                vad::snap_pauses(&mut a.phones, chunk, offset, SNAP_REACH);
                return Ok(a);
            }
            if std::env::var_os("XSHEET_DEBUG").is_some() {
                eprintln!(
                    "xsheet: the {} words heard at {offset:.2} s did not align; allphone instead",
                    words.len()
                );
            }
        }
        if self.phones.is_none() {
            self.phones = Some(PhoneRecognizer::new(&self.model)?);
        }
        let phones = match self.phones.as_mut() {
            Some(rec) => rec.phones(chunk, offset)?,
            None => Vec::new(),
        };
        Ok(Alignment {
            phones,
            words: Vec::new(),
        })
    }
}

/// How far a boundary between a pause and speech may move to meet the audio's level (60 ms,
/// measured best on the dev set: none 79.1% keyframe accuracy, 40 ms 79.7%, 60 ms 80.0%).
const SNAP_REACH: f64 = 0.060;

/// Peak below -60 dBFS.
fn is_silent(samples: &[i16]) -> bool {
    samples.iter().all(|&s| s.unsigned_abs() < 33)
}

fn silence(offset: f64, samples: usize) -> Alignment {
    Alignment {
        phones: vec![PhoneCut::new(
            Phone::Pau,
            offset,
            offset + samples as f64 / 16_000.0,
        )],
        words: Vec::new(),
    }
}

/// Appends one utterance's cuts, so that the whole stays contiguous from `start` to `end`.
fn append(cuts: &mut Cuts, piece: Alignment, start: f64, end: f64) {
    let mut t = start;
    for mut p in piece.phones {
        p.start = t;
        p.end = p.end.clamp(t, end);
        t = p.end;
        match cuts.phones.last_mut() {
            Some(last) if last.phone == Phone::Pau && p.phone == Phone::Pau => last.end = p.end,
            _ => cuts.phones.push(p),
        }
    }
    if t < end {
        match cuts.phones.last_mut() {
            Some(last) if last.phone == Phone::Pau => last.end = end,
            _ => cuts.phones.push(PhoneCut::new(Phone::Pau, t, end)),
        }
    }
    cuts.words
        .extend(piece.words.into_iter().map(|w: WordCut| w));
}

impl PhonemeSource for PocketSphinx {
    fn name(&self) -> &str {
        match self.recognizer {
            Recognizer::Words => "pocketsphinx",
            Recognizer::Phones => "pocketsphinx-allphone",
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
