//! Whisper's model files, in pure Rust (no whisper.cpp): reading whisper.cpp's ggml files
//! ([`ggml`]), CTranslate2's ([`ct2`], as PyPI packages ship Whisper), converting one into the
//! other ([`convert`], as `tools/setup` installs the model), and finding the installed models
//! ([`models`]). Both Whisper backends use it: `xsheet-whisper` (whisper.cpp's words) and
//! `xsheet-acoustic` (Whisper's encoder in Rust, under the streaming acoustic models).

mod bytes;
pub mod convert;
pub mod ct2;
pub mod ggml;
pub mod models;

use std::path::PathBuf;

pub use models::{ModelName, INSTALL_HINT};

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
            // Not installed: the message says how to install it.
            Error::Missing(m) => xsheet_core::Error::Model(m),
            other => xsheet_core::Error::ModelLoad {
                message: "the Whisper model cannot be loaded".into(),
                source: Box::new(other),
            },
        }
    }
}
