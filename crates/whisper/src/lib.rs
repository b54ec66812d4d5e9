//! OpenAI's Whisper as xsheet's ears: it recognises the words, and the PocketSphinx phone
//! aligner times them.
//!
//! - [`Whisper`] is a [`Transcriber`](xsheet_pocketsphinx::Transcriber): utterances of 16 kHz
//!   audio in, the words heard in each out, with Whisper's confidence per word. Short
//!   utterances, from one file or many, are packed into one 30 s window (Whisper always encodes
//!   30 s), separated by a second of silence, and the words are given back to their utterances
//!   by their timestamps.
//! - A phoneme source is PocketSphinx's aligner with Whisper as its
//!   [`Transcriber`](xsheet_core::Transcriber) (`xsheet-pipeline` puts the two together).
//! - [`models`] finds installed models; [`convert`] turns a CTranslate2 Whisper model (as PyPI
//!   packages ship it) into whisper.cpp's file, as `tools/setup` installs it (both from
//!   `xsheet-whisper-model`, pure Rust).
//!
//! The runtime is whisper.cpp 1.8 (MIT) through `whisper-rs` (Unlicense), built from source
//! with cmake.

pub mod transcribe;

pub use transcribe::{Whisper, WhisperOptions, Window};
/// The model files, their conversion and where they are installed: `xsheet-whisper-model`.
pub use xsheet_whisper_model::{convert, ct2, ggml, models, Error, ModelName, INSTALL_HINT};
