//! Phoneme sources: audio (and, where known, a transcript) in, phone and word cuts out.

pub mod align;
pub mod dict;
pub mod recognize;
