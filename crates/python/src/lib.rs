//! xsheet for Python: the module `xsheet._xsheet`, re-exported by the package `xsheet`
//! (crates/python/python/xsheet). Every call goes to the same library functions the `xsheet`
//! command calls, so the same input gives the same bytes; errors become exceptions of the
//! `xsheet.Error` family carrying the command's messages; a panic is caught at the boundary and
//! raised as `xsheet.InternalError`; the GIL is released while audio is heard or frames made.
//!
//! Built into an abi3 wheel by `tools/build-python`; tested by pytest (crates/python/tests)
//! from `tools/test`.

use std::path::PathBuf;

use pyo3::prelude::*;

mod errors;
mod live;
mod sync;
mod types;

use types::{PyAnimation, PyCuts, PyFrame, SyncResult};

pyo3::create_exception!(
    xsheet,
    Warning,
    pyo3::exceptions::PyUserWarning,
    "What xsheet says about an input it could still use (a truncated WAV, a transcript that \
     does not fit, a fallback it took): the command's `xsheet: warning:` lines."
);

/// Issues an xsheet warning through Python's `warnings` (the CLI prints it on stderr).
pub(crate) fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    let category = py.get_type::<Warning>();
    let text = std::ffi::CString::new(message.replace('\0', " "))
        .map_err(|e| errors::Error::new_err(e.to_string()))?;
    PyErr::warn(py, &category, &text, 2)
}

/// Issues each of `warnings` (see [`warn`]).
pub(crate) fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    for w in warnings {
        warn(py, w)?;
    }
    Ok(())
}

/// Runs the rules over cuts: the frames of the mouth animation.
///
/// Same settings as `xsheet animate`: `fps`, `rounding` (`cumulative` or `thesis`), `rules`
/// (`all`, `simple`, `none`, or a list such as `all,-steal`). `transcript` (text with emotion
/// tags such as `<love>`) is matched to the cuts' words.
#[pyfunction]
#[pyo3(signature = (cuts, *, fps=30.0, rounding="cumulative", rules="all", transcript=None))]
fn animate(
    py: Python<'_>,
    cuts: &PyCuts,
    fps: f64,
    rounding: &str,
    rules: &str,
    transcript: Option<&str>,
) -> PyResult<PyAnimation> {
    let config = types::config(fps, rounding, rules)?;
    let cuts = match transcript {
        None => cuts.clone(),
        Some(text) => {
            let mut owned = (*cuts.inner).clone();
            if owned.words.is_empty() {
                return Err(errors::config(
                    "the transcript's tags need word timings: give cuts that carry words",
                ));
            }
            let warnings = errors::guard(|| {
                xsheet::cuts::transcript::apply_transcript(&mut owned.words, text)
            })
            .into_py()?;
            for w in warnings {
                warn(py, &w.to_string())?;
            }
            PyCuts::new(owned)
        }
    };
    types::animate(py, &cuts, config, None)
}

/// The frames of an animation in an output format (`animation.export(format)`).
#[pyfunction]
#[pyo3(signature = (animation, format="json", *, preston_blair=false, sound_file=None))]
fn export(
    animation: &PyAnimation,
    format: &str,
    preston_blair: bool,
    sound_file: Option<String>,
) -> PyResult<String> {
    types::text(animation.export_bytes(format, preston_blair, sound_file)?)
}

/// The output formats: `(name, description)` for each.
#[pyfunction]
fn formats() -> Vec<(&'static str, &'static str)> {
    xsheet::export::exporters()
        .iter()
        .map(|e| (e.name(), e.description()))
        .collect()
}

/// The cut formats `Cuts.export` writes.
#[pyfunction]
fn cut_formats() -> Vec<&'static str> {
    xsheet::cuts::writers().iter().map(|w| w.name()).collect()
}

/// Raises `xsheet.InternalError` from a Rust panic: shows that a bug in xsheet becomes an
/// exception, never a crash of the interpreter (used by the tests).
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    errors::detached(py, || -> Result<(), xsheet::core::Error> {
        let empty: Vec<u8> = Vec::new();
        let i = empty.len() + 1;
        // An out-of-bounds index: a panic inside the library boundary.
        Err(xsheet::core::Error::Config(format!("{}", empty[i])))
    })
}

/// Reads a WAV header the way `xsheet sync` does first (a file that is no WAV fails here):
/// its length in seconds at 16 kHz.
#[pyfunction]
fn duration(py: Python<'_>, audio: PathBuf) -> PyResult<f64> {
    errors::detached(py, move || {
        let source = xsheet::decode::WavSource::open(&audio)?;
        Ok(source.info().output_len() as f64 / xsheet::core::audio::SAMPLE_RATE_F64)
    })
}

/// The module.
#[pymodule]
fn _xsheet(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add("Warning", m.py().get_type::<Warning>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyCuts>()?;
    m.add_class::<PyFrame>()?;
    m.add_class::<PyAnimation>()?;
    m.add_class::<SyncResult>()?;
    m.add_function(wrap_pyfunction!(animate, m)?)?;
    m.add_function(wrap_pyfunction!(export, m)?)?;
    m.add_function(wrap_pyfunction!(formats, m)?)?;
    m.add_function(wrap_pyfunction!(cut_formats, m)?)?;
    m.add_function(wrap_pyfunction!(duration, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    sync::register(m)?;
    live::register(m)?;
    Ok(())
}
