//! The one error type that every stage shares.

use std::fmt;
use std::path::PathBuf;

/// Where in the input a problem was found: a file and a line, either of which may be unknown.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Location {
    /// The file, when the input came from one.
    pub file: Option<PathBuf>,
    /// The 1-based line, when the format has lines.
    pub line: Option<usize>,
}

impl Location {
    /// A location at a line of an unnamed input.
    pub fn line(line: usize) -> Self {
        Location {
            file: None,
            line: Some(line),
        }
    }

    /// The same location, in the named file (kept when a file is already set).
    pub fn in_file(mut self, file: impl Into<PathBuf>) -> Self {
        if self.file.is_none() {
            self.file = Some(file.into());
        }
        self
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, self.line) {
            (Some(file), Some(line)) => write!(f, "{}:{line}: ", file.display()),
            (Some(file), None) => write!(f, "{}: ", file.display()),
            (None, Some(line)) => write!(f, "line {line}: "),
            (None, None) => Ok(()),
        }
    }
}

/// Everything that can go wrong in xsheet, from reading cuts to writing frames.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{at}{source}")]
    Io {
        /// Where.
        at: Location,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The input is not in the format it claims to be, or is damaged.
    #[error("{at}{message}")]
    Parse {
        /// Where.
        at: Location,
        /// What was wrong, in words.
        message: String,
    },
    /// A phone label that the chosen alphabet does not have.
    #[error("{at}unknown {alphabet} phone '{label}' (use --lenient to map unknown labels)")]
    UnknownPhone {
        /// The label as written.
        label: String,
        /// The alphabet it was looked up in.
        alphabet: &'static str,
        /// Where.
        at: Location,
    },
    /// Cuts that are well-formed one by one but not together: overlapping, unsorted, negative or
    /// not finite.
    #[error("{at}{message}")]
    InvalidCuts {
        /// Where.
        at: Location,
        /// What was wrong, in words.
        message: String,
    },
    /// A setting that cannot be used (an fps of zero, an unknown rule name).
    #[error("{0}")]
    Config(String),
    /// A model that is not installed or cannot be loaded; the message says how to install it.
    #[error("{0}")]
    Model(String),
    /// A recogniser failed on the audio it was given.
    #[error("{0}")]
    Recognizer(String),
    /// A model file that is there but cannot be loaded: `source` says why (a damaged file, a
    /// checksum that does not match, a description that does not add up).
    #[error("{message}: {source}")]
    ModelLoad {
        /// What was being loaded.
        message: String,
        /// Why it failed.
        #[source]
        source: BoxError,
    },
    /// An audio device that cannot be found, opened or kept running.
    #[error("{message}{}", cause(source))]
    Device {
        /// Which device, and what was being done.
        message: String,
        /// The audio layer's own error, when there is one.
        #[source]
        source: Option<BoxError>,
    },
    /// An engine xsheet runs failed: a resampler, an image or video encoder, a speech engine, a
    /// program it starts, a thread.
    #[error("{message}{}", cause(source))]
    Engine {
        /// Which engine, and what was being done.
        message: String,
        /// The engine's own error, when there is one.
        #[source]
        source: Option<BoxError>,
    },
    /// A call out of turn: samples pushed after the input was finished, two threads pushing
    /// at once.
    #[error("{0}")]
    State(String),
}

/// `": "` and the cause, when there is one. Like [`Error::Io`], the errors with a cause print
/// it (so that a message alone says everything) and also give it as their `source()`;
/// [`Error::report`] prints each cause once.
fn cause(source: &Option<BoxError>) -> String {
    source
        .as_ref()
        .map(|s| format!(": {s}"))
        .unwrap_or_default()
}

/// Any error, as the cause of one of xsheet's.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

impl Error {
    /// A device error: `message`, caused by `source`.
    pub fn device(message: impl Into<String>, source: impl Into<BoxError>) -> Self {
        Error::Device {
            message: message.into(),
            source: Some(source.into()),
        }
    }

    /// An engine error: `message`, caused by `source`.
    pub fn engine(message: impl Into<String>, source: impl Into<BoxError>) -> Self {
        Error::Engine {
            message: message.into(),
            source: Some(source.into()),
        }
    }

    /// An engine error with no cause but its message.
    pub fn engine_message(message: impl Into<String>) -> Self {
        Error::Engine {
            message: message.into(),
            source: None,
        }
    }

    /// The error's message followed by each cause that it does not already contain, joined
    /// by ": " (what `xsheet` prints).
    pub fn report(e: &(dyn std::error::Error + 'static)) -> String {
        let mut text = e.to_string();
        let mut source = e.source();
        while let Some(s) = source {
            let part = s.to_string();
            if !text.contains(&part) {
                text.push_str(": ");
                text.push_str(&part);
            }
            source = s.source();
        }
        text
    }

    /// A parse error at a line.
    pub fn parse(line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            at: Location::line(line),
            message: message.into(),
        }
    }

    /// Attaches a file name to the error's location, keeping one that is already set.
    pub fn in_file(self, file: impl Into<PathBuf>) -> Self {
        let file = file.into();
        match self {
            Error::Io { at, source } => Error::Io {
                at: at.in_file(file),
                source,
            },
            Error::Parse { at, message } => Error::Parse {
                at: at.in_file(file),
                message,
            },
            Error::UnknownPhone {
                label,
                alphabet,
                at,
            } => Error::UnknownPhone {
                label,
                alphabet,
                at: at.in_file(file),
            },
            Error::InvalidCuts { at, message } => Error::InvalidCuts {
                at: at.in_file(file),
                message,
            },
            other => other,
        }
    }

    /// The location of the problem, if it has one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Error::Io { at, .. }
            | Error::Parse { at, .. }
            | Error::UnknownPhone { at, .. }
            | Error::InvalidCuts { at, .. } => Some(at),
            _ => None,
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(source: std::io::Error) -> Self {
        Error::Io {
            at: Location::default(),
            source,
        }
    }
}

/// The result type of every xsheet library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_and_line() {
        let e = Error::parse(7, "expected three fields").in_file("a.lab");
        assert_eq!(e.to_string(), "a.lab:7: expected three fields");
        let e = Error::UnknownPhone {
            label: "qq".into(),
            alphabet: "TIMIT",
            at: Location::line(3),
        };
        assert!(e
            .to_string()
            .starts_with("line 3: unknown TIMIT phone 'qq'"));
    }
}
