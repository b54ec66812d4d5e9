//! Where a recording's 16 kHz samples come from: memory, or a WAV file read in two chunked
//! passes (first the level of every 10 ms frame, then each utterance in turn), so that a long file
//! is never held in memory whole.
//!
//! Reading a file, memory is one utterance of samples (at most [`vad::MAX_UTTERANCE`], 20 s,
//! 640 kB) plus the level track (4 bytes per 10 ms: 1.4 MB an hour), instead of the whole signal
//! (115 MB an hour as 16-bit samples).

use std::borrow::Cow;
use std::ops::Range;
use std::path::{Path, PathBuf};

use xsheet_core::{Error, Result};
use xsheet_decode::WavSource;

use crate::vad;

/// The level of a recording, from the first pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Levels {
    /// Log energy of each 10 ms frame (see [`vad::frame_energy`]); the last may be partial.
    pub energies: Vec<f32>,
    /// The largest absolute sample.
    pub peak: u16,
    /// Samples in all.
    pub len: usize,
}

impl Levels {
    /// The levels of samples in memory.
    pub fn of(samples: &[i16]) -> Levels {
        Levels {
            energies: samples.chunks(vad::FRAME).map(vad::frame_energy).collect(),
            peak: samples.iter().map(|s| s.unsigned_abs()).max().unwrap_or(0),
            len: samples.len(),
        }
    }

    /// Whether the peak is below -60 dBFS: nothing is said.
    pub fn is_silent(&self) -> bool {
        self.peak < 33
    }

    /// The frame levels of a sample range that starts on a frame boundary.
    pub fn frames(&self, range: &Range<usize>) -> &[f32] {
        let first = (range.start / vad::FRAME).min(self.energies.len());
        let last = range
            .end
            .div_ceil(vad::FRAME)
            .clamp(first, self.energies.len());
        &self.energies[first..last]
    }
}

/// A recording's 16 kHz samples.
#[derive(Debug)]
pub enum Samples<'a> {
    /// All in memory.
    Memory(&'a [i16]),
    /// A WAV file (any rate, depth and channels), decoded and resampled as it is read.
    File(Box<FileSamples>),
}

impl Samples<'_> {
    /// A WAV file, read when asked. Its header is read now, so a file that is no WAV fails here.
    pub fn file(path: impl AsRef<Path>) -> Result<Samples<'static>> {
        Ok(Samples::File(Box::new(FileSamples::open(path.as_ref())?)))
    }

    /// The first pass: every frame's level.
    pub fn levels(&mut self) -> Result<Levels> {
        match self {
            Samples::Memory(s) => Ok(Levels::of(s)),
            Samples::File(f) => f.levels(),
        }
    }

    /// What the header said that is worth a warning (a truncated file), each naming the file;
    /// none for samples in memory. Read before the first pass.
    pub fn warnings(&self) -> Vec<String> {
        match self {
            Samples::Memory(_) => Vec::new(),
            Samples::File(f) => f
                .first
                .as_ref()
                .map(|s| s.warnings().iter().map(|w| w.to_string()).collect())
                .unwrap_or_default(),
        }
    }

    /// The samples of `range`. Ranges are asked for in order, each starting at or after the end
    /// of the one before.
    pub fn read(&mut self, range: Range<usize>) -> Result<Cow<'_, [i16]>> {
        match self {
            Samples::Memory(s) => {
                let end = range.end.min(s.len());
                Ok(Cow::Borrowed(&s[range.start.min(end)..end]))
            }
            Samples::File(f) => f.read(range).map(Cow::Borrowed),
        }
    }
}

/// A WAV file read in chunks.
#[derive(Debug)]
pub struct FileSamples {
    path: PathBuf,
    /// The reader opened to check the header, taken by the first pass.
    first: Option<WavSource>,
    /// The open reader of the second pass.
    source: Option<WavSource>,
    /// Decoded 16 kHz samples, from `held_start` on.
    held: Vec<i16>,
    held_start: usize,
    chunk: Vec<f32>,
}

impl FileSamples {
    fn open(path: &Path) -> Result<FileSamples> {
        // Reads the header: a file that is no WAV, or not a readable one, fails here.
        let first = WavSource::open(path)?;
        Ok(FileSamples {
            path: path.to_path_buf(),
            first: Some(first),
            source: None,
            held: Vec::new(),
            held_start: 0,
            chunk: Vec::new(),
        })
    }

    fn levels(&mut self) -> Result<Levels> {
        let mut source = match self.first.take() {
            Some(source) => source,
            None => WavSource::open(&self.path)?,
        };
        let mut levels = Levels {
            energies: Vec::with_capacity(source.info().output_len().div_ceil(160) as usize),
            peak: 0,
            len: 0,
        };
        let mut frame: Vec<i16> = Vec::with_capacity(vad::FRAME);
        let mut chunk = Vec::new();
        loop {
            chunk.clear();
            if source.read_chunk(&mut chunk)? == 0 {
                break;
            }
            for s in xsheet_decode::to_i16(&chunk) {
                levels.peak = levels.peak.max(s.unsigned_abs());
                frame.push(s);
                if frame.len() == vad::FRAME {
                    levels.energies.push(vad::frame_energy(&frame));
                    frame.clear();
                }
            }
            levels.len += chunk.len();
        }
        if !frame.is_empty() {
            levels.energies.push(vad::frame_energy(&frame));
        }
        Ok(levels)
    }

    fn read(&mut self, range: Range<usize>) -> Result<&[i16]> {
        if range.start < self.held_start {
            return Err(Error::Config(format!(
                "{}: samples {}.. asked for after {}..",
                self.path.display(),
                range.start,
                self.held_start
            )));
        }
        if self.source.is_none() {
            self.source = Some(WavSource::open(&self.path)?);
        }
        // Drop what lies before the range.
        let drop = (range.start - self.held_start).min(self.held.len());
        self.held.drain(..drop);
        self.held_start += drop;
        while self.held_start + self.held.len() < range.end {
            self.chunk.clear();
            let got = match self.source.as_mut() {
                Some(source) => source.read_chunk(&mut self.chunk)?,
                None => 0,
            };
            if got == 0 {
                break;
            }
            let skip = range
                .start
                .saturating_sub(self.held_start + self.held.len());
            let samples = xsheet_decode::to_i16(&self.chunk);
            let skip = skip.min(samples.len());
            if self.held.is_empty() {
                self.held_start += skip;
            }
            self.held.extend_from_slice(&samples[skip..]);
        }
        let from = range.start - self.held_start;
        let to = (range.end - self.held_start).min(self.held.len());
        Ok(&self.held[from.min(to)..to])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fixtures")
            .join(name)
    }

    #[test]
    fn a_file_reads_as_the_same_samples_and_levels_as_memory() {
        let path = fixture("movie.wav");
        let whole = xsheet_decode::read_all_16k(&path).expect("wav").to_i16();
        let mut file = Samples::file(&path).expect("open");
        let levels = file.levels().expect("levels");
        assert_eq!(levels, Levels::of(&whole));
        // Ranges in order, with gaps, one past the end.
        let n = whole.len();
        for range in [
            0..1000,
            1000..1000,
            1600..5000,
            20_000..20_001,
            n - 10..n + 50,
        ] {
            let got = file.read(range.clone()).expect("read").into_owned();
            let want = &whole[range.start.min(n)..range.end.min(n)];
            assert_eq!(got, want, "{range:?}");
        }
        // Going back is an error, not wrong samples.
        assert!(file.read(0..10).is_err());
    }

    #[test]
    fn a_file_that_is_no_wav_fails_when_opened() {
        let path = fixture("movie.phn");
        let err = Samples::file(&path).expect_err("not a wav");
        assert!(err.to_string().contains("movie.phn"), "{err}");
    }
}
