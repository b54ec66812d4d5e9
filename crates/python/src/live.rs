//! `xsheet.live`: a live session (xsheet::pipeline::live::Session) as an iterator of frames.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Duration;

use pyo3::exceptions::PyStopIteration;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use xsheet::core::Error;
use xsheet::pipeline::live::{
    Fallback, LiveFrame, LiveOptions, LiveRecognizer, LiveSource, Session,
};

use crate::errors::{self, detached};
use crate::types::{self, PyFrame};

/// One frame as a live session sent it: the frame, how it was made, and its latency.
#[pyclass(frozen, get_all, name = "LiveFrame", module = "xsheet")]
pub struct PyLiveFrame {
    /// The frame (its picture, phone, eyes, emotion).
    pub frame: PyFrame,
    /// Frame number from 0.
    pub index: u32,
    /// Its start in seconds.
    pub time: f64,
    /// `final` (as offline), `provisional` (before its lookahead came) or `fallback`.
    pub provenance: String,
    /// Capture-to-emit latency in ms, or None when that sound is no longer known.
    pub latency_ms: Option<f64>,
}

#[pymethods]
impl PyLiveFrame {
    fn __repr__(&self) -> String {
        format!(
            "<xsheet.LiveFrame {} at {:.3} s: {}>{} +{} {} {} latency {}>",
            self.index,
            self.time,
            self.frame.from_key,
            self.frame.to_key,
            self.frame.offset,
            self.frame.phone,
            self.provenance,
            self.latency_ms
                .map_or("-".to_string(), |l| format!("{l:.1} ms"))
        )
    }
}

fn live_frame(f: &LiveFrame, fps: f64) -> PyLiveFrame {
    PyLiveFrame {
        frame: PyFrame::new(&f.frame, fps),
        index: f.frame.index,
        time: f.time(fps),
        provenance: f.provenance.name().to_string(),
        latency_ms: f.latency_ms,
    }
}

/// A live session: a WAV played at real-time pace, an input device, or samples pushed with
/// `push()`, heard by the streaming recogniser and turned into frames at the fixed delay D.
/// Iterate over it for its frames (`LiveFrame`), as they go out; `stop()` ends it and gives its
/// statistics. Made by `xsheet.live()`.
#[pyclass(frozen, name = "Live", module = "xsheet")]
pub struct PyLive {
    session: Mutex<Option<Session>>,
    fps: f64,
    delay: f64,
    recognizer: String,
}

fn closed() -> Error {
    Error::Config("the live session is stopped".into())
}

impl PyLive {
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Session) -> Result<T, Error> + Send,
    ) -> PyResult<T> {
        errors::detached_locked(py, &self.session, "the live session", |s| {
            f(s.as_mut().ok_or_else(closed)?)
        })
    }
}

#[pymethods]
impl PyLive {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next frame, waiting for it (the GIL released; Ctrl-C is heard every 100 ms).
    fn __next__(&self, py: Python<'_>) -> PyResult<PyLiveFrame> {
        let fps = self.fps;
        loop {
            let next = self.with(py, |s| {
                Ok(match s.next_frame(Duration::from_millis(100))? {
                    Some(f) => Some(Some(f)),
                    None if s.ended() => None,
                    None => Some(None),
                })
            })?;
            match next {
                Some(Some(f)) => return Ok(live_frame(&f, fps)),
                None => return Err(PyStopIteration::new_err(())),
                Some(None) => py.check_signals()?,
            }
        }
    }

    /// Gives mono samples in [-1, 1] at `rate` Hz to a session started with `pushed=True`.
    #[pyo3(signature = (samples, rate=16000))]
    fn push(&self, py: Python<'_>, samples: Vec<f32>, rate: u32) -> PyResult<()> {
        self.with(py, move |s| s.push(&samples, rate))
    }

    /// No more samples (`pushed=True`): the last frames go out and the iterator ends.
    fn finish_input(&self, py: Python<'_>) -> PyResult<()> {
        self.with(py, |s| {
            s.finish_input();
            Ok(())
        })
    }

    /// Stops the session cleanly and returns what it did: `frames`, `audio_seconds`,
    /// `overruns`, `latency_p50_ms`, `latency_p95_ms`, `latency_max_ms`, `late_decisions`,
    /// `ahead_of_audio` (frames the wall clock sent before their audio was heard), and `unread` (frames that went out but were not taken). A second call raises.
    fn stop<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        // Taken out first, so that the lock is not held while the session stops.
        let taken = errors::detached_locked(py, &self.session, "the live session", |s| {
            s.take().ok_or_else(closed)
        })?;
        let stats = detached(py, move || taken.stop())?;
        let d = PyDict::new(py);
        d.set_item("frames", stats.frames)?;
        d.set_item("audio_seconds", stats.audio_seconds)?;
        d.set_item("overruns", stats.overruns)?;
        d.set_item("device_xruns", stats.device_xruns)?;
        d.set_item("reconnects", stats.reconnects)?;
        d.set_item("latency_p50_ms", stats.latency_p50_ms)?;
        d.set_item("latency_p95_ms", stats.latency_p95_ms)?;
        d.set_item("latency_max_ms", stats.latency_max_ms)?;
        d.set_item("late_decisions", stats.late_decisions)?;
        d.set_item("ahead_of_audio", stats.ahead_of_audio)?;
        let unread: Vec<PyLiveFrame> = stats
            .unread
            .iter()
            .map(|f| live_frame(f, self.fps))
            .collect();
        d.set_item("unread", unread)?;
        Ok(d)
    }

    /// The fixed delay D in seconds: frame n goes out when its audio is D old.
    #[getter]
    fn output_delay(&self) -> f64 {
        self.delay
    }

    /// Frames per second.
    #[getter]
    fn fps(&self) -> f64 {
        self.fps
    }

    /// The streaming recogniser's name.
    #[getter]
    fn recognizer(&self) -> String {
        self.recognizer.clone()
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __exit__(
        &self,
        py: Python<'_>,
        _kind: Option<Bound<'_, PyAny>>,
        _value: Option<Bound<'_, PyAny>>,
        _traceback: Option<Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let running = self.session.lock().map(|s| s.is_some()).unwrap_or(false);
        if running {
            self.stop(py)?;
        }
        Ok(false)
    }
}

/// Starts a live session and returns it: iterate over it for its frames.
///
/// `audio`, a WAV file, is played at real-time pace through the same capture path as a
/// device (`xsheet live --input FILE`); without it, `device` names an input device (`""` for
/// the default one), or `pushed=True` takes samples from `push()`. `delay_ms` is D; `fallback`
/// is `hold` or `rest`; `fps`, `rounding` and `rules` are the engine's settings; `recognizer`
/// is `auto` (the acoustic model for the delay, allphone with a notice where it cannot load),
/// `pocketsphinx-allphone`, `acoustic` or `acoustic:NAME`.
///
///     for frame in xsheet.live("take.wav", delay_ms=150):
///         print(frame.index, frame.frame.from_key, frame.latency_ms)
#[pyfunction]
#[pyo3(signature = (audio=None, *, delay_ms=150.0, device=None, pushed=false, push_rate=16000,
    fps=30.0, rounding="cumulative", rules="all", fallback="hold",
    recognizer="auto", limit_seconds=None))]
#[allow(clippy::too_many_arguments)]
fn live(
    py: Python<'_>,
    audio: Option<PathBuf>,
    delay_ms: f64,
    device: Option<String>,
    pushed: bool,
    push_rate: u32,
    fps: f64,
    rounding: &str,
    rules: &str,
    fallback: &str,
    recognizer: &str,
    limit_seconds: Option<f64>,
) -> PyResult<PyLive> {
    let source = match (audio, device, pushed) {
        (Some(path), None, false) => LiveSource::File(path),
        (None, Some(name), false) => LiveSource::Device(Some(name).filter(|n| !n.is_empty())),
        (None, None, true) => LiveSource::Pushed,
        _ => {
            return Err(errors::config(
                "give one source: a WAV file, device=NAME, or pushed=True",
            ))
        }
    };
    let fallback = fallback.parse::<Fallback>().map_err(errors::to_py)?;
    let options = LiveOptions {
        source,
        config: types::config(fps, rounding, rules)?,
        delay: delay_ms / 1000.0,
        fallback,
        recognizer: LiveRecognizer::Named(recognizer.to_string()),
        limit_seconds,
        push_rate,
        ..LiveOptions::default()
    };
    let session = detached(py, move || Session::start(options))?;
    Ok(PyLive {
        fps: session.fps(),
        delay: session.output_delay(),
        recognizer: session.recognizer().to_string(),
        session: Mutex::new(Some(session)),
    })
}

/// Adds `live`, `Live` and `LiveFrame` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(live, m)?)?;
    m.add_class::<PyLive>()?;
    m.add_class::<PyLiveFrame>()?;
    Ok(())
}
