//! The adapter traits for phoneme sources, from [`xsheet_core::source`] (where they live, free of
//! any backend).

pub use xsheet_core::source::{Audio, Heard, PhonemeSource, Transcriber, Utterance};
