//! The Python classes over xsheet's data: cuts, frames, animations and a sync's result.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use xsheet::core::{Alphabet, Animation, Cuts, MapOptions};
use xsheet::cuts::ReadOptions;
use xsheet::export::{exporter_for, ExportOptions};
use xsheet::rules::{Config, Rounding, Rules};

use crate::errors::{detached, guard, to_py};

/// Phoneme cuts: the timed phones (and words) of a recording.
///
/// Made by `xsheet.cuts()`, read with `Cuts.read()` / `Cuts.parse()`, turned into frames by
/// `xsheet.animate()`.
#[pyclass(frozen, name = "Cuts", module = "xsheet")]
#[derive(Clone)]
pub struct PyCuts {
    pub(crate) inner: Arc<Cuts>,
}

impl PyCuts {
    pub(crate) fn new(cuts: Cuts) -> Self {
        PyCuts {
            inner: Arc::new(cuts),
        }
    }
}

fn read_options(alphabet: Option<&str>, lenient: bool) -> PyResult<ReadOptions> {
    let alphabet = alphabet
        .map(str::parse::<Alphabet>)
        .transpose()
        .map_err(to_py)?;
    Ok(ReadOptions {
        map: MapOptions { alphabet, lenient },
        ..ReadOptions::default()
    })
}

#[pymethods]
impl PyCuts {
    /// Reads a cut file (TextGrid, TIMIT, HTK, Festival, MBROLA, Sphinx, JSON, TSV), the format
    /// told by `format`, else the extension, else the content.
    #[staticmethod]
    #[pyo3(signature = (path, format=None, *, alphabet=None, lenient=false))]
    fn read(
        py: Python<'_>,
        path: PathBuf,
        format: Option<String>,
        alphabet: Option<String>,
        lenient: bool,
    ) -> PyResult<PyCuts> {
        let options = read_options(alphabet.as_deref(), lenient)?;
        let read = detached(py, || {
            xsheet::cuts::read_file(&path, format.as_deref(), &options)
        })?;
        let shown = path.display().to_string();
        let warnings: Vec<String> = read
            .warnings
            .iter()
            .map(|w| format!("{shown}: {w}"))
            .collect();
        crate::warn_all(py, &warnings)?;
        Ok(PyCuts::new(read.cuts))
    }

    /// Reads cuts from text (as `Cuts.read` reads a file).
    #[staticmethod]
    #[pyo3(signature = (text, format=None, *, alphabet=None, lenient=false))]
    fn parse(
        py: Python<'_>,
        text: &str,
        format: Option<String>,
        alphabet: Option<String>,
        lenient: bool,
    ) -> PyResult<PyCuts> {
        let options = read_options(alphabet.as_deref(), lenient)?;
        let read = guard(|| {
            let reader = xsheet::cuts::reader_for(format.as_deref(), None, text)?;
            xsheet::cuts::read_str(reader, text, &options)
        })
        .into_py()?;
        let warnings: Vec<String> = read.warnings.iter().map(|w| w.to_string()).collect();
        crate::warn_all(py, &warnings)?;
        Ok(PyCuts::new(read.cuts))
    }

    /// The phones: `(phone, start, end)`, phone in lower-case ARPAbet, times in seconds.
    #[getter]
    fn phones(&self) -> Vec<(String, f64, f64)> {
        self.inner
            .phones
            .iter()
            .map(|c| (c.phone.to_string(), c.start, c.end))
            .collect()
    }

    /// The words: `(word, start, end)`.
    #[getter]
    fn words(&self) -> Vec<(String, f64, f64)> {
        self.inner
            .words
            .iter()
            .map(|w| (w.word.clone(), w.start, w.end))
            .collect()
    }

    /// The alphabet the labels were written in (`arpabet`, `timit`, `ipa`...).
    #[getter]
    fn alphabet(&self) -> String {
        self.inner.alphabet.to_string()
    }

    /// The cuts as a cut file: `tsv` (default), `json`, `textgrid`, `timit`, `htk`,
    /// `festival`, `mbrola`, `sphinx`; the same text as `xsheet cuts --format`.
    #[pyo3(signature = (format="tsv"))]
    fn export(&self, format: &str) -> PyResult<String> {
        let cuts = &self.inner;
        let bytes = guard(|| {
            let writer = xsheet::cuts::writer_for(format)?;
            let mut out = Vec::new();
            writer.write(cuts, &mut out)?;
            Ok(out)
        })
        .into_py()?;
        text(bytes)
    }

    fn __len__(&self) -> usize {
        self.inner.phones.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<xsheet.Cuts: {} phones, {} words, {:.3} s>",
            self.inner.phones.len(),
            self.inner.words.len(),
            self.inner.phones.last().map_or(0.0, |c| c.end)
        )
    }
}

/// Exported bytes as text (every export format is UTF-8 text).
pub(crate) fn text(bytes: Vec<u8>) -> PyResult<String> {
    String::from_utf8(bytes)
        .map_err(|e| crate::errors::Error::new_err(format!("an export is not UTF-8: {e}")))
}

/// One video frame: the strip it shows (from one key toward another, at an offset), the phone
/// it belongs to, and the eyes and emotion layers.
#[pyclass(frozen, get_all, name = "Frame", module = "xsheet")]
#[derive(Clone)]
pub struct PyFrame {
    /// Frame number from 0.
    pub index: u32,
    /// Its start in seconds (index / fps).
    pub time: f64,
    /// The keyframe blended from (1 to 8).
    pub from_key: u8,
    /// The keyframe blended toward (equal to `from_key` for a hold).
    pub to_key: u8,
    /// The position in the strip, 0 to 4 (0 is `from_key` itself).
    pub offset: u8,
    /// The keyframe nearest to what the frame shows.
    pub nearest_key: u8,
    /// The phone, lower-case ARPAbet (`pau` for a pause).
    pub phone: String,
    /// The phone's index in the animation's phone sequence.
    pub phone_index: u32,
    /// `open`, `half` or `blink`.
    pub eyes: String,
    /// The emotion overlay (`love`, `question`...), or None.
    pub emotion: Option<String>,
}

impl PyFrame {
    pub(crate) fn new(frame: &xsheet::core::Frame, fps: f64) -> Self {
        PyFrame {
            index: frame.index,
            time: frame.time(fps),
            from_key: frame.from.get(),
            to_key: frame.to.get(),
            offset: frame.offset,
            nearest_key: frame.nearest_key().get(),
            phone: frame.phone.to_string(),
            phone_index: frame.phone_index,
            eyes: frame.eyes.to_string(),
            emotion: frame.emotion.map(|e| e.to_string()),
        }
    }
}

#[pymethods]
impl PyFrame {
    /// The frame as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("index", self.index)?;
        d.set_item("time", self.time)?;
        d.set_item("from_key", self.from_key)?;
        d.set_item("to_key", self.to_key)?;
        d.set_item("offset", self.offset)?;
        d.set_item("nearest_key", self.nearest_key)?;
        d.set_item("phone", &self.phone)?;
        d.set_item("phone_index", self.phone_index)?;
        d.set_item("eyes", &self.eyes)?;
        d.set_item("emotion", &self.emotion)?;
        Ok(d)
    }

    fn __eq__(&self, other: &PyFrame) -> bool {
        self.index == other.index
            && self.time == other.time
            && (self.from_key, self.to_key, self.offset)
                == (other.from_key, other.to_key, other.offset)
            && self.phone == other.phone
            && self.phone_index == other.phone_index
            && self.eyes == other.eyes
            && self.emotion == other.emotion
    }

    fn __repr__(&self) -> String {
        format!(
            "<xsheet.Frame {} at {:.3} s: {}>{} +{} {} eyes {}{}>",
            self.index,
            self.time,
            self.from_key,
            self.to_key,
            self.offset,
            self.phone,
            self.eyes,
            self.emotion
                .as_deref()
                .map(|e| format!(" {e}"))
                .unwrap_or_default()
        )
    }
}

/// The rules' settings from the Python keywords, checked.
pub fn config(fps: f64, rounding: &str, rules: &str) -> PyResult<Config> {
    let config = guard(|| {
        let config = Config {
            fps,
            rounding: rounding.parse::<Rounding>()?,
            rules: rules.parse::<Rules>()?,
            ..Config::default()
        };
        config.validate()?;
        Ok(config)
    })
    .into_py()?;
    Ok(config)
}

/// Frames of a mouth animation, with the phones and words they came from.
#[pyclass(frozen, name = "Animation", module = "xsheet")]
#[derive(Clone)]
pub struct PyAnimation {
    pub(crate) inner: Arc<Animation>,
    /// The sound file the Rhubarb exports name by default.
    pub(crate) sound_file: Option<String>,
}

impl PyAnimation {
    pub(crate) fn export_bytes(
        &self,
        format: &str,
        preston_blair: bool,
        sound_file: Option<String>,
    ) -> PyResult<Vec<u8>> {
        let animation = &self.inner;
        let options = ExportOptions {
            preston_blair,
            sound_file: sound_file.or_else(|| self.sound_file.clone()),
        };
        guard(|| {
            let exporter = exporter_for(format)?;
            let mut out = Vec::new();
            exporter.write(animation, &options, &mut out)?;
            Ok(out)
        })
        .into_py()
    }
}

#[pymethods]
impl PyAnimation {
    /// Frames per second.
    #[getter]
    fn fps(&self) -> f64 {
        self.inner.fps
    }

    /// Length in seconds (the end of the last cut).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Every frame, in order.
    #[getter]
    fn frames(&self) -> Vec<PyFrame> {
        let fps = self.inner.fps;
        self.inner
            .frames
            .iter()
            .map(|f| PyFrame::new(f, fps))
            .collect()
    }

    /// Every phone the rules saw (pauses filled into gaps included): `(phone, start, end,
    /// first_frame, frames, keys)`, keys as written in the X-sheet (`8>3`).
    #[getter]
    fn phones(&self) -> Vec<(String, f64, f64, u32, u32, String)> {
        self.inner
            .phones
            .iter()
            .map(|p| {
                (
                    p.phone.to_string(),
                    p.start,
                    p.end,
                    p.first_frame,
                    p.frames,
                    p.keys.to_string(),
                )
            })
            .collect()
    }

    /// The frames in an output format: `json`, `xsheet`, `tsv`, `rhubarb-tsv`,
    /// `rhubarb-json`, `rhubarb-xml`, `dat` (also `formats()`); the text `xsheet animate` /
    /// `xsheet sync --format` writes. `sound_file` is the name the Rhubarb formats write
    /// (default: the recording's path, as given).
    #[pyo3(signature = (format="json", *, preston_blair=false, sound_file=None))]
    fn export(
        &self,
        format: &str,
        preston_blair: bool,
        sound_file: Option<String>,
    ) -> PyResult<String> {
        text(self.export_bytes(format, preston_blair, sound_file)?)
    }

    fn __len__(&self) -> usize {
        self.inner.frames.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<xsheet.Animation: {} frames at {} fps, {:.3} s>",
            self.inner.frames.len(),
            self.inner.fps,
            self.inner.duration
        )
    }
}

/// What `sync` gives: the cuts, the animation (its frames) and what was said about the file.
#[pyclass(frozen, name = "Result", module = "xsheet")]
pub struct SyncResult {
    /// The phoneme cuts.
    #[pyo3(get)]
    pub cuts: Py<PyCuts>,
    /// The animation.
    #[pyo3(get)]
    pub animation: Py<PyAnimation>,
    /// Warnings about this file (also issued through Python's `warnings`).
    #[pyo3(get)]
    pub warnings: Vec<String>,
}

#[pymethods]
impl SyncResult {
    /// The animation's frames (`result.animation.frames`).
    #[getter]
    fn frames(&self) -> Vec<PyFrame> {
        self.animation.get().frames()
    }

    /// The frames in an output format (as `Animation.export`): byte for byte what
    /// `xsheet sync AUDIO --format FORMAT` writes with the same settings.
    #[pyo3(signature = (format="json", *, preston_blair=false, sound_file=None))]
    fn export(
        &self,
        format: &str,
        preston_blair: bool,
        sound_file: Option<String>,
    ) -> PyResult<String> {
        self.animation
            .get()
            .export(format, preston_blair, sound_file)
    }

    fn __repr__(&self) -> String {
        let a = &self.animation.get().inner;
        format!(
            "<xsheet.Result: {} phones, {} frames at {} fps, {} warnings>",
            self.cuts.get().inner.phones.len(),
            a.frames.len(),
            a.fps,
            self.warnings.len()
        )
    }
}

/// Runs the rules over cuts: `xsheet.animate`.
pub fn animate(
    py: Python<'_>,
    cuts: &PyCuts,
    config: Config,
    sound_file: Option<String>,
) -> PyResult<PyAnimation> {
    let inner = Arc::clone(&cuts.inner);
    let animation = detached(py, move || xsheet::rules::animate(&inner, &config))?;
    Ok(PyAnimation {
        inner: Arc::new(animation),
        sound_file,
    })
}
