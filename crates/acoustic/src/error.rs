//! What can go wrong loading or running an acoustic model.

use std::path::PathBuf;

/// An acoustic model that cannot be loaded, each naming the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A model file is not there.
    #[error("{}: no such file ({what})", path.display())]
    Missing {
        /// The file looked for.
        path: PathBuf,
        /// What it should hold.
        what: &'static str,
    },
    /// A model file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The model description is not JSON of the expected form.
    #[error("{}: not an xsheet acoustic model description: {message}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde's message (with line and column).
        message: String,
    },
    /// The description is JSON of the right form, but what it says does not add up: a shape
    /// that does not chain, weights outside the weights file, an unknown class, a front end
    /// other than the one implemented here.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong, in words.
        message: String,
    },
    /// The weights file is not the one the description names.
    #[error(
        "{}: SHA-256 is {found}, but {} says {expected} (a damaged or mismatched weights file)",
        path.display(),
        json.display()
    )]
    Checksum {
        /// The weights file.
        path: PathBuf,
        /// The description.
        json: PathBuf,
        /// The checksum the description gives.
        expected: String,
        /// The weights file's.
        found: String,
    },
    /// No model of this name is installed.
    #[error("no acoustic model '{name}' in {searched} (known: {known})")]
    NotFound {
        /// The name asked for.
        name: String,
        /// The folders searched.
        searched: String,
        /// The models found there.
        known: String,
    },
    /// A decoder setting that cannot be used.
    #[error("{0}")]
    Config(String),
}

impl From<Error> for xsheet_core::Error {
    fn from(e: Error) -> Self {
        match e {
            Error::Config(m) => xsheet_core::Error::Config(m),
            // Not installed: the message says what to install.
            Error::Missing { .. } | Error::NotFound { .. } => {
                xsheet_core::Error::Model(e.to_string())
            }
            other => xsheet_core::Error::ModelLoad {
                message: "the acoustic model cannot be loaded".into(),
                source: Box::new(other),
            },
        }
    }
}
