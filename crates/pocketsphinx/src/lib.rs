//! Phoneme sources: audio (and, where known, a transcript) in, phone and word cuts out.
//!
//! Each source is one module behind the [`PhonemeSource`] trait: [`pocketsphinx::PocketSphinx`]
//! (forced alignment, and recognition, with the embedded CMU PocketSphinx), and
//! [`external::External`] (any program that prints cuts). Cuts read from a file are
//! `xsheet_cuts::source::CutFile`.

pub mod align;
pub mod dict;
pub mod external;
pub mod g2p;
pub mod pocketsphinx;
pub mod recognize;
pub mod samples;
pub mod source;
pub mod stream;
pub mod streaming;
pub mod vad;

pub use pocketsphinx::{Input, InputSource, PocketSphinx, Recognizer};
pub use source::{Audio, Heard, PhonemeSource, Transcriber, Utterance};
