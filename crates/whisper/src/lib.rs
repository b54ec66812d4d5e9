//! OpenAI's Whisper as xsheet's ears: it recognises the words, and the PocketSphinx phone
//! aligner times them.
//!
//! - [`Whisper`] is a [`Transcriber`](xsheet_recognize::Transcriber): utterances of 16 kHz
//!   audio in, the words heard in each out, with Whisper's confidence per word. Short
//!   utterances, from one file or many, are packed into one 30 s window (Whisper always encodes
//!   30 s), separated by a second of silence, and the words are given back to their utterances
//!   by their timestamps.
//! - [`source`] makes it a phoneme source: [`source::whisper_source`] is PocketSphinx's aligner
//!   and fallbacks with Whisper's words.
//! - [`models`] finds installed models; [`convert`] turns a CTranslate2 Whisper model (as PyPI
//!   packages ship it) into whisper.cpp's file, as `tools/setup` installs it.
//!
//! The runtime is whisper.cpp 1.8 (MIT) through `whisper-rs` (Unlicense), built from source
//! with cmake.

mod bytes;
pub mod convert;
pub mod ct2;
pub mod encoder;
mod gemm;
pub mod ggml;
pub mod models;
pub mod source;
pub mod transcribe;

use std::path::PathBuf;

pub use models::{ModelName, INSTALL_HINT};
pub use transcribe::{Whisper, WhisperOptions, Window};

/// What can go wrong with Whisper models and decoding.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Writing failed.
    #[error("{0}")]
    Write(#[from] std::io::Error),
    /// A model file that is damaged or of another kind.
    #[error("{}: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// A model whose content does not fit what Whisper needs, or a bad setting.
    #[error("{0}")]
    Invalid(String),
    /// The model is not installed; the message says how to install it.
    #[error("{0}")]
    Missing(String),
    /// whisper.cpp failed.
    #[error("whisper: {0}")]
    Whisper(String),
}

impl From<Error> for xsheet_core::Error {
    fn from(e: Error) -> Self {
        match e {
            Error::Io { path, source } => xsheet_core::Error::from(source).in_file(path),
            Error::Whisper(_) => xsheet_core::Error::Recognizer(e.to_string()),
            other => xsheet_core::Error::Model(other.to_string()),
        }
    }
}
