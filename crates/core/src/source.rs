//! The adapter traits for phoneme sources: audio (and, where known, a transcript) in, phone and
//! word cuts out. Adding a recognizer, an aligner or a TTS engine means one new module with one
//! implementation of [`PhonemeSource`]; a word recogniser is a [`Transcriber`]; a live one a
//! [`StreamingSource`](crate::streaming::StreamingSource).
//!
//! Samples are mono `f32` in [-1, 1] at [`SAMPLE_RATE`](crate::audio::SAMPLE_RATE) everywhere.

use crate::audio::SAMPLE_RATE_F64;
use crate::{Cuts, Error};

/// 16 kHz mono audio, as every source takes it.
#[derive(Debug, Clone, Copy)]
pub struct Audio<'a> {
    /// Samples at 16 kHz, in [-1, 1].
    pub samples: &'a [f32],
    /// The file it came from, if any (external programs are given this path).
    pub path: Option<&'a std::path::Path>,
}

impl Audio<'_> {
    /// Length in seconds.
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / SAMPLE_RATE_F64
    }
}

/// Something that turns speech into phoneme cuts.
pub trait PhonemeSource {
    /// A short name for messages and reports (`"pocketsphinx-align"`).
    fn name(&self) -> &str;
    /// The cuts for one recording. With a transcript (emotion tags allowed), the words are
    /// aligned to it; without, they are recognised.
    fn cuts(&mut self, audio: Audio<'_>, transcript: Option<&str>) -> Result<Cuts, Error>;
}

/// A word heard in speech, without times: the phone aligner times it.
#[derive(Debug, Clone, PartialEq)]
pub struct Heard {
    /// The word as the recogniser wrote it, punctuation included (`"Hello,"`), so that
    /// sentence ends are kept.
    pub word: String,
    /// How sure the recogniser is, 0 to 1, where it says.
    pub confidence: Option<f32>,
}

/// Something that hears the words of utterances (a speech recogniser): the first half of
/// recognition without a transcript, before the phone aligner times the words.
///
/// Utterances come several at a time, so that a recogniser with a fixed window (Whisper's 30 s)
/// can pack short ones together; each gets its own words back, in order.
pub trait Transcriber {
    /// A short name for messages and reports (`"whisper-tiny.en"`).
    fn name(&self) -> &str;
    /// About how many seconds of speech to hand over at once (0: one utterance at a time).
    fn batch_seconds(&self) -> f64 {
        0.0
    }
    /// Seconds of silence the transcriber puts before each utterance it packs with others
    /// (counted against [`Transcriber::batch_seconds`]).
    fn gap_seconds(&self) -> f64 {
        0.0
    }
    /// The words of each utterance, one list per utterance.
    fn transcribe(&mut self, utterances: &[Utterance<'_>]) -> Result<Vec<Vec<Heard>>, Error>;
    /// The words of one utterance heard on its own, as fast as the recogniser can (used to
    /// check a transcript against the audio).
    fn hear_alone(&mut self, samples: &[f32]) -> Result<Vec<Heard>, Error> {
        let heard = self.transcribe(&[Utterance {
            samples,
            joined: false,
        }])?;
        Ok(heard.into_iter().next().unwrap_or_default())
    }
}

/// One utterance handed to a [`Transcriber`].
#[derive(Debug, Clone, Copy)]
pub struct Utterance<'a> {
    /// 16 kHz samples, in [-1, 1].
    pub samples: &'a [f32],
    /// True when it follows the utterance before it directly, in the same recording (a long
    /// file split at its pauses), so the two may be heard as one stretch of speech.
    pub joined: bool,
}
