//! xsheet's errors as Python exceptions, and the boundary that turns a panic into one.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    xsheet,
    Error,
    PyException,
    "Every error xsheet raises. Its message is the one the `xsheet` command prints after \
     `xsheet: error: `."
);
create_exception!(
    xsheet,
    IoError,
    Error,
    "A file could not be read or written (the message names it)."
);
create_exception!(
    xsheet,
    ParseError,
    Error,
    "The input is not in the format it claims to be, or is damaged (file and line named)."
);
create_exception!(
    xsheet,
    UnknownPhoneError,
    ParseError,
    "A phone label that the alphabet does not have (`lenient=True` maps it instead)."
);
create_exception!(
    xsheet,
    InvalidCutsError,
    Error,
    "Cuts that are well-formed one by one but not together: overlapping, unsorted, negative."
);
create_exception!(
    xsheet,
    ConfigError,
    Error,
    "A setting that cannot be used: an fps of zero, an unknown rule, format or recognizer."
);
create_exception!(
    xsheet,
    ModelError,
    Error,
    "A model that is not installed or cannot be loaded; the message says how to install it."
);
create_exception!(
    xsheet,
    RecognizerError,
    Error,
    "A recogniser failed on the audio it was given."
);
create_exception!(
    xsheet,
    DeviceError,
    Error,
    "An audio device that cannot be found, opened or kept running (the message names it)."
);
create_exception!(
    xsheet,
    EngineError,
    Error,
    "An engine xsheet runs failed: a resampler, an encoder, a speech engine, a program."
);
create_exception!(
    xsheet,
    StateError,
    Error,
    "A call out of turn: samples pushed after the input was finished, say."
);
create_exception!(
    xsheet,
    InternalError,
    Error,
    "A bug in xsheet (a Rust panic caught at the boundary): the interpreter goes on."
);

/// The message the CLI prints for this error: the error, then each source not already part
/// of it.
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    xsheet::core::Error::report(e)
}

/// The Python exception for an xsheet error.
pub fn to_py(e: xsheet::core::Error) -> PyErr {
    use xsheet::core::Error as E;
    let text = message(&e);
    match e {
        E::Io { .. } => IoError::new_err(text),
        E::Parse { .. } => ParseError::new_err(text),
        E::UnknownPhone { .. } => UnknownPhoneError::new_err(text),
        E::InvalidCuts { .. } => InvalidCutsError::new_err(text),
        E::Config(_) => ConfigError::new_err(text),
        E::Model(_) | E::ModelLoad { .. } => ModelError::new_err(text),
        E::Device { .. } => DeviceError::new_err(text),
        E::Engine { .. } => EngineError::new_err(text),
        E::State(_) => StateError::new_err(text),
        E::Recognizer(_) => RecognizerError::new_err(text),
        _ => Error::new_err(text),
    }
}

/// An error raised by this module itself (a setting it checks before calling the library).
pub fn config(text: impl Into<String>) -> PyErr {
    ConfigError::new_err(text.into())
}

/// What a Rust-side computation gives back: its value, an xsheet error, or a panic's message.
pub enum Outcome<T> {
    /// It worked.
    Done(T),
    /// The library said no.
    Failed(xsheet::core::Error),
    /// It panicked (a bug); the message says where.
    Panicked(String),
}

impl<T> Outcome<T> {
    /// As a Python result.
    pub fn into_py(self) -> PyResult<T> {
        match self {
            Outcome::Done(v) => Ok(v),
            Outcome::Failed(e) => Err(to_py(e)),
            Outcome::Panicked(m) => Err(InternalError::new_err(format!(
                "internal error (please report it): {m}"
            ))),
        }
    }
}

/// Runs `f`, catching a panic so that it becomes an exception instead of unwinding into Python.
pub fn guard<T>(f: impl FnOnce() -> Result<T, xsheet::core::Error>) -> Outcome<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Outcome::Done(v),
        Ok(Err(e)) => Outcome::Failed(e),
        Err(payload) => Outcome::Panicked(
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".to_string()),
        ),
    }
}

/// Runs `f` with the GIL released (other Python threads run meanwhile), panics caught.
pub fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, xsheet::core::Error> + Send,
) -> PyResult<T> {
    py.detach(|| guard(f)).into_py()
}

/// Runs `f` on what `m` holds (a Syncer, a live session, shared between Python threads), with
/// the GIL released and `m` locked: an error naming `what` if a call on it panicked in another
/// thread while holding it.
pub fn detached_locked<S: Send, T: Send>(
    py: Python<'_>,
    m: &Mutex<S>,
    what: &str,
    f: impl FnOnce(&mut S) -> Result<T, xsheet::core::Error> + Send,
) -> PyResult<T> {
    detached(py, move || {
        let mut guard = m
            .lock()
            .map_err(|_| xsheet::core::Error::Config(format!("{what} failed in another thread")))?;
        f(&mut guard)
    })
}

/// Adds the exceptions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("IoError", py.get_type::<IoError>())?;
    m.add("ParseError", py.get_type::<ParseError>())?;
    m.add("UnknownPhoneError", py.get_type::<UnknownPhoneError>())?;
    m.add("InvalidCutsError", py.get_type::<InvalidCutsError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("RecognizerError", py.get_type::<RecognizerError>())?;
    m.add("DeviceError", py.get_type::<DeviceError>())?;
    m.add("EngineError", py.get_type::<EngineError>())?;
    m.add("StateError", py.get_type::<StateError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}
