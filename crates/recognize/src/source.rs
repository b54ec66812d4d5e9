//! The adapter trait for phoneme sources: audio (and, where known, a transcript) in, phone and
//! word cuts out. Adding a recognizer, an aligner or a TTS engine means one new module with one
//! implementation of [`PhonemeSource`].

use xsheet_core::{Cuts, Error};

/// 16 kHz mono audio, as every source takes it.
#[derive(Debug, Clone, Copy)]
pub struct Audio<'a> {
    /// Samples at 16 kHz.
    pub samples: &'a [i16],
    /// The file it came from, if any (external programs are given this path).
    pub path: Option<&'a std::path::Path>,
}

impl Audio<'_> {
    /// Length in seconds.
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / 16_000.0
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
