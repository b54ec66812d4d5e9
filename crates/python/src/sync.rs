//! `xsheet.sync` and `xsheet.cuts`: a recording (and a transcript) in; cuts, frames and exports
//! out, through the pipeline library the `xsheet` command calls.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use pyo3::prelude::*;

use std::sync::Mutex;

use xsheet::core::Error;
use xsheet::pipeline::{EarsOptions, Job, SyncOptions, Synced, Syncer};
use xsheet::whisper::Window;

use crate::errors::{self, detached};
use crate::types::{self, PyAnimation, PyCuts, SyncResult};

/// The ears' settings from the Python keywords, checked (the names as the CLI's options).
#[allow(clippy::too_many_arguments)]
pub fn ears_options(
    recognizer: &str,
    model: Option<String>,
    threads: usize,
    window: &str,
    strict: bool,
    no_check: bool,
    external: Option<String>,
    external_format: Option<String>,
) -> PyResult<EarsOptions> {
    Ok(EarsOptions {
        recognizer: recognizer.parse().map_err(errors::to_py)?,
        model,
        threads,
        window: match window {
            "pack" => Window::Pack,
            "fit" => Window::Fit,
            "full" => Window::Full,
            other => {
                return Err(errors::config(format!(
                    "unknown window '{other}' (known: pack, fit, full)"
                )))
            }
        },
        strict,
        no_check,
        external,
        external_format,
    })
}

/// Lip-syncs one recording as `xsheet sync AUDIO` does: the WAV header first (a file that is no
/// WAV fails before the models work), then the file.
fn sync_one(syncer: &mut Syncer, audio: &Path, transcript: Option<&str>) -> Result<Synced, Error> {
    xsheet::decode::WavSource::open(audio)?;
    syncer.sync_file(audio, transcript)
}

/// The Python result of one recording (its warnings issued).
fn result(py: Python<'_>, synced: Synced, sound_file: Option<String>) -> PyResult<SyncResult> {
    crate::warn_all(py, &synced.warnings)?;
    Ok(SyncResult {
        cuts: Py::new(py, PyCuts::new(synced.cuts))?,
        animation: Py::new(
            py,
            PyAnimation {
                inner: Arc::new(synced.animation),
                sound_file,
            },
        )?,
        warnings: synced.warnings,
    })
}

/// Loads the ears (GIL released), issuing their notices (a fallback taken) as warnings.
fn load(py: Python<'_>, options: SyncOptions) -> PyResult<Syncer> {
    let syncer = detached(py, move || Syncer::new(&options))?;
    crate::warn_all(py, syncer.notices())?;
    Ok(syncer)
}

/// The ears loaded once, and the rules: lip-syncs one recording after another without loading
/// the models again (one per worker or thread; calls on one Syncer take turns).
///
/// The keywords are `xsheet.sync`'s.
#[pyclass(frozen, name = "Syncer", module = "xsheet")]
pub struct PySyncer {
    inner: Mutex<Syncer>,
}

impl PySyncer {
    fn run<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Syncer) -> Result<T, Error> + Send,
    ) -> PyResult<T> {
        errors::detached_locked(py, &self.inner, "this Syncer", f)
    }
}

#[pymethods]
impl PySyncer {
    #[new]
    #[pyo3(signature = (recognizer="auto", *, fps=30.0, rounding="cumulative", rules="all",
        model=None, threads=1, window="pack", strict=false, no_check=false, external=None,
        external_format=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        recognizer: &str,
        fps: f64,
        rounding: &str,
        rules: &str,
        model: Option<String>,
        threads: usize,
        window: &str,
        strict: bool,
        no_check: bool,
        external: Option<String>,
        external_format: Option<String>,
    ) -> PyResult<PySyncer> {
        let options = SyncOptions {
            config: types::config(fps, rounding, rules)?,
            ears: ears_options(
                recognizer,
                model,
                threads,
                window,
                strict,
                no_check,
                external,
                external_format,
            )?,
        };
        Ok(PySyncer {
            inner: Mutex::new(load(py, options)?),
        })
    }

    /// Lip-syncs one recording (as `xsheet.sync`), with the models already loaded.
    #[pyo3(signature = (audio, transcript=None))]
    fn sync(
        &self,
        py: Python<'_>,
        audio: PathBuf,
        transcript: Option<String>,
    ) -> PyResult<SyncResult> {
        let sound = audio.display().to_string();
        let synced = self.run(py, move |s| sync_one(s, &audio, transcript.as_deref()))?;
        result(py, synced, Some(sound))
    }

    /// The phoneme cuts of one recording (as `xsheet.cuts`).
    #[pyo3(signature = (audio, transcript=None))]
    fn cuts(&self, py: Python<'_>, audio: PathBuf, transcript: Option<String>) -> PyResult<PyCuts> {
        let synced = self.run(py, move |s| sync_one(s, &audio, transcript.as_deref()))?;
        crate::warn_all(py, &synced.warnings)?;
        Ok(PyCuts::new(synced.cuts))
    }

    /// Lip-syncs many recordings in one run (short clips share Whisper's window): a list in
    /// the order given, each a `Result` or, for a file that failed, the `xsheet.Error` it
    /// raised (the others go on).
    fn sync_files(&self, py: Python<'_>, audio: Vec<PathBuf>) -> PyResult<Vec<Py<PyAny>>> {
        let jobs: Vec<Job> = audio
            .iter()
            .map(|a| Job {
                audio: a.clone(),
                transcript: None,
            })
            .collect();
        let done = self.run(py, move |s| {
            let mut out: Vec<Option<Result<Synced, Error>>> =
                (0..jobs.len()).map(|_| None).collect();
            s.sync_files(&jobs, |i, r, _| out[i] = Some(r));
            Ok(out)
        })?;
        let mut list = Vec::with_capacity(done.len());
        for (path, r) in audio.iter().zip(done) {
            let item = match r {
                Some(Ok(synced)) => {
                    Py::new(py, result(py, synced, Some(path.display().to_string()))?)?.into_any()
                }
                Some(Err(e)) => errors::to_py(e).into_value(py).into_any(),
                None => errors::Error::new_err(format!("{}: no result", path.display()))
                    .into_value(py)
                    .into_any(),
            };
            list.push(item);
        }
        Ok(list)
    }

    /// The phoneme source's name (`whisper-tiny.en`, `pocketsphinx`...).
    #[getter]
    fn source_name(&self, py: Python<'_>) -> PyResult<String> {
        self.run(py, |s| Ok(s.source_name().to_string()))
    }

    /// What the ears said on loading (a fallback they took); also issued as warnings.
    #[getter]
    fn notices(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        self.run(py, |s| Ok(s.notices().to_vec()))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("<xsheet.Syncer {}>", self.source_name(py)?))
    }
}

/// Lip-syncs a recording: its cuts, the frames of the mouth animation, and the exports.
///
/// `audio` is a WAV file (any rate, depth or channel count). With `transcript` (text, emotion
/// tags such as `<love>` allowed) the phones are force-aligned; without, they are recognised
/// by `recognizer`: `auto` (Whisper when its model is installed, else PocketSphinx's words,
/// with a warning), `whisper`, `words` or `phones`. The other keywords are `xsheet sync`'s
/// options. The models load for this call: use a `Syncer` for many files. The GIL is released
/// while the audio is heard.
#[pyfunction]
#[pyo3(signature = (audio, transcript=None, *, recognizer="auto", fps=30.0, rounding="cumulative",
    rules="all", model=None, threads=1, window="pack", strict=false, no_check=false,
    external=None, external_format=None))]
#[allow(clippy::too_many_arguments)]
fn sync(
    py: Python<'_>,
    audio: PathBuf,
    transcript: Option<String>,
    recognizer: &str,
    fps: f64,
    rounding: &str,
    rules: &str,
    model: Option<String>,
    threads: usize,
    window: &str,
    strict: bool,
    no_check: bool,
    external: Option<String>,
    external_format: Option<String>,
) -> PyResult<SyncResult> {
    let syncer = PySyncer::new(
        py,
        recognizer,
        fps,
        rounding,
        rules,
        model,
        threads,
        window,
        strict,
        no_check,
        external,
        external_format,
    )?;
    syncer.sync(py, audio, transcript)
}

/// The phoneme cuts of a recording (`xsheet cuts AUDIO`): aligned to `transcript` when given,
/// else recognised. Same keywords as `sync`; the GIL is released while the audio is heard.
#[pyfunction]
#[pyo3(signature = (audio, transcript=None, *, recognizer="auto", model=None, threads=1,
    window="pack", strict=false, no_check=false, external=None, external_format=None))]
#[allow(clippy::too_many_arguments)]
fn cuts(
    py: Python<'_>,
    audio: PathBuf,
    transcript: Option<String>,
    recognizer: &str,
    model: Option<String>,
    threads: usize,
    window: &str,
    strict: bool,
    no_check: bool,
    external: Option<String>,
    external_format: Option<String>,
) -> PyResult<PyCuts> {
    let syncer = PySyncer::new(
        py,
        recognizer,
        30.0,
        "cumulative",
        "all",
        model,
        threads,
        window,
        strict,
        no_check,
        external,
        external_format,
    )?;
    syncer.cuts(py, audio, transcript)
}

/// Adds `sync` and `cuts` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sync, m)?)?;
    m.add_function(wrap_pyfunction!(cuts, m)?)?;
    m.add_class::<PySyncer>()?;
    Ok(())
}
