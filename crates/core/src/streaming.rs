//! The adapter trait for streaming phoneme sources: chunks of 16 kHz audio in, committed and
//! tentative phones out, the source's own lookahead reported (in seconds).
//!
//! A live pipeline feeds a [`StreamingSource`] whatever the capture delivers (10–20 ms chunks)
//! and hands what it commits to the delayed engine; what it only guesses so far (the tentative
//! phones) serves the frames whose deadline comes first.

use crate::{Error, PhoneCut};

/// Something that hears phones in audio as it arrives.
///
/// Committed phones never change: they are contiguous, in time order, each starting where the
/// one before ended (the first at 0), and after [`finish`](Self::finish) they cover all the audio
/// fed. The tentative phones are the current guess after them; they end at
/// [`time`](Self::time).
pub trait StreamingSource {
    /// A short name for messages and reports (`"pocketsphinx-allphone"`).
    fn name(&self) -> &str;
    /// How long after a phone's end it is committed, in seconds (the source's own lookahead):
    /// the delay it adds before a phone can be used as final.
    fn lookahead(&self) -> f64;
    /// Seconds of audio fed so far.
    fn time(&self) -> f64;
    /// Feeds 16 kHz mono samples in [-1, 1]. Appends newly committed phones to `committed`
    /// (without clearing it) and replaces `tentative` with the guess after them.
    fn feed(
        &mut self,
        samples: &[f32],
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error>;
    /// Ends the input: every phone left is committed, up to [`time`](Self::time).
    fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error>;
}

impl<S: StreamingSource + ?Sized> StreamingSource for Box<S> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn lookahead(&self) -> f64 {
        (**self).lookahead()
    }
    fn time(&self) -> f64 {
        (**self).time()
    }
    fn feed(
        &mut self,
        samples: &[f32],
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        (**self).feed(samples, committed, tentative)
    }
    fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        (**self).finish(committed)
    }
}
