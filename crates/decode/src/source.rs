//! Streaming a WAV or Ogg Vorbis file as 16 kHz mono.

use std::fmt;
use std::fs::File;
use std::io::{BufReader, Cursor, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::time::Duration;

use xsheet_core::{Error, Location, Result, Warning};

use crate::header::{self, HeaderError, Layout};
use crate::ogg::{self, OggDecoder};
use crate::resample::{output_len_for, plan};
use crate::{Resampler16k, SampleFormat, SAMPLE_RATE};

/// The frames decoded at a time by [`WavSource::read_chunk`].
pub const READ_FRAMES: usize = 4096;

/// The input chunk, in frames, that a file's resampler aims for.
const FILE_CHUNK: usize = 4096;

/// Bytes of read buffer between the file and the decoder.
const IO_BUFFER: usize = 64 * 1024;

/// What kind of file the audio came in, told by its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Container {
    /// RIFF/WAVE, PCM or float.
    #[default]
    Wav,
    /// Ogg Vorbis (decoded by symphonia; the samples are floats).
    OggVorbis,
}

/// What an audio file (WAV or Ogg Vorbis) holds, from its header.
#[derive(Debug, Clone, PartialEq)]
pub struct WavInfo {
    /// The file (or the name given to [`WavSource::from_reader`]).
    pub path: PathBuf,
    /// WAV or Ogg Vorbis.
    pub container: Container,
    /// Frames a second.
    pub sample_rate: u32,
    /// Channels (mixed down to mono by averaging).
    pub channels: u16,
    /// Integer or float samples.
    pub format: SampleFormat,
    /// Bits each sample is stored in: 8, 16, 24 or 32.
    pub bits_per_sample: u16,
    /// Bits of each sample that carry signal (fewer than `bits_per_sample` only in
    /// WAVE_FORMAT_EXTENSIBLE files, such as 20 in 24).
    pub valid_bits: u16,
    /// Whether the fmt chunk is WAVE_FORMAT_EXTENSIBLE.
    pub extensible: bool,
    /// The frames that will be decoded: the whole frames that are in the file.
    pub frames: u64,
    /// The frames the data chunk's header claims (more than `frames` when the file is truncated).
    pub declared_frames: u64,
    /// Whether the data chunk is cut short (it is decoded as far as it goes, and `warnings`
    /// says by how much).
    pub truncated: bool,
    /// What was not right but could be read past, and what was done about it.
    pub warnings: Vec<Warning>,
}

impl WavInfo {
    /// The length of the audio in seconds.
    pub fn duration_secs(&self) -> f64 {
        self.frames as f64 / f64::from(self.sample_rate.max(1))
    }

    /// The length of the audio.
    pub fn duration(&self) -> Duration {
        Duration::from_secs_f64(self.duration_secs())
    }

    /// The number of 16 kHz samples it decodes to: `round(frames × 16000 / sample_rate)`.
    pub fn output_len(&self) -> u64 {
        output_len_for(self.frames, self.sample_rate)
    }

    /// The format in words, such as "16-bit integer PCM" or "24-bit integer in 32-bit
    /// containers (WAVE_FORMAT_EXTENSIBLE)".
    pub fn format_name(&self) -> String {
        if self.container == Container::OggVorbis {
            return "Ogg Vorbis".to_string();
        }
        let kind = match self.format {
            SampleFormat::Int => "integer",
            SampleFormat::Float => "float",
        };
        let mut s = if self.valid_bits == self.bits_per_sample {
            format!("{}-bit {kind}", self.bits_per_sample)
        } else {
            format!(
                "{}-bit {kind} in {}-bit containers",
                self.valid_bits, self.bits_per_sample
            )
        };
        if self.format == SampleFormat::Int && self.valid_bits == self.bits_per_sample {
            s.push_str(" PCM");
        }
        if self.extensible {
            s.push_str(" (WAVE_FORMAT_EXTENSIBLE)");
        }
        s
    }
}

impl fmt::Display for WavInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} Hz, {} channel{}, {}, {:.3} s",
            self.path.display(),
            self.sample_rate,
            self.channels,
            if self.channels == 1 { "" } else { "s" },
            self.format_name(),
            self.duration_secs()
        )?;
        if self.truncated {
            write!(f, " (truncated)")?;
        }
        Ok(())
    }
}

/// A whole file at 16 kHz mono, from [`read_all_16k`].
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The samples, in [-1, 1].
    pub samples: Vec<f32>,
    /// Always [`SAMPLE_RATE`], 16000 Hz.
    pub rate: u32,
    /// What the file was.
    pub source: WavInfo,
}

impl Recording {
    /// The length in seconds.
    pub fn duration_secs(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.rate.max(1))
    }

    /// Whether the peak is below -60 dBFS (see [`crate::is_silent`]).
    pub fn is_silent(&self) -> bool {
        crate::is_silent(&self.samples)
    }

    /// The peak level in dBFS (see [`crate::peak_dbfs`]).
    pub fn peak_dbfs(&self) -> f32 {
        crate::peak_dbfs(&self.samples)
    }

    /// The samples as 16-bit integers (see [`crate::to_i16`]).
    pub fn to_i16(&self) -> Vec<i16> {
        crate::to_i16(&self.samples)
    }

    /// The samples rounded to the 16-bit grid, as the phoneme sources hear them (see
    /// [`xsheet_core::audio::quantize_16`]).
    pub fn quantized(&self) -> Vec<f32> {
        xsheet_core::audio::quantize_16(&self.samples)
    }

    /// What was not right in the file but could be read past (a truncated data chunk, say),
    /// each naming the file: [`WavInfo::warnings`] of [`Recording::source`].
    pub fn warnings(&self) -> &[Warning] {
        &self.source.warnings
    }
}

/// Reads a whole WAV file as 16 kHz mono. Fine for utterance-length files; for long ones, stream
/// with [`WavSource`].
pub fn read_all_16k(path: impl AsRef<Path>) -> Result<Recording> {
    read_all(WavSource::open(path)?)
}

/// Reads a whole WAV or Ogg Vorbis file held in memory (a speech engine's output, an upload) as
/// 16 kHz mono; `name` is what errors and warnings call it.
pub fn read_bytes_16k(bytes: Vec<u8>, name: impl Into<PathBuf>) -> Result<Recording> {
    read_all(WavSource::from_reader(Cursor::new(bytes), name)?)
}

fn read_all(mut source: WavSource) -> Result<Recording> {
    let len = usize::try_from(source.info().output_len()).unwrap_or(usize::MAX);
    // A WAV's length is bounded by its bytes; an Ogg file's comes from a granule position that
    // a damaged file can make huge, so for it the room reserved is at most ten minutes.
    let cap = match source.info().container {
        Container::Wav => 1 << 30,
        _ => SAMPLE_RATE as usize * 600,
    };
    let mut samples = Vec::with_capacity(len.saturating_add(16).min(cap));
    while source.read_chunk(&mut samples)? > 0 {}
    Ok(Recording {
        samples,
        rate: SAMPLE_RATE,
        source: source.info,
    })
}

/// A WAV file being read as 16 kHz mono, a chunk at a time.
///
/// Memory is fixed when the first chunk is read (one [`READ_FRAMES`] block of decoded samples,
/// the resampler's two chunks and a 64 KiB read buffer), whatever the file's length.
pub struct WavSource {
    info: WavInfo,
    decoder: Decoder,
    resampler: Option<Resampler16k>,
    done: bool,
}

impl fmt::Debug for WavSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("WavSource")
            .field("info", &self.info)
            .field("frames_left", &self.decoder.frames_left)
            .field("resampler", &self.resampler)
            .field("done", &self.done)
            .finish()
    }
}

enum Kind {
    Wav {
        reader: hound::WavReader<Box<dyn Read + Send>>,
        format: SampleFormat,
        channels: usize,
        /// 1 / full scale of the integer container, over the channel count.
        scale: f64,
    },
    Ogg(Box<OggDecoder>),
}

struct Decoder {
    kind: Kind,
    frames_left: u64,
    mono: Vec<f32>,
    clipped: u64,
    path: PathBuf,
}

fn at(path: &Path) -> Location {
    Location::default().in_file(path)
}

pub(crate) fn parse_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Parse {
        at: at(path),
        message: message.into(),
    }
}

fn io_error(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        at: at(path),
        source,
    }
}

fn hound_error(path: &Path, e: hound::Error) -> Error {
    match e {
        hound::Error::IoError(source) => io_error(path, source),
        hound::Error::FormatError(m) => parse_error(path, format!("invalid WAV: {m}")),
        other => parse_error(path, format!("cannot decode: {other}")),
    }
}

impl WavSource {
    /// Opens a WAV or Ogg Vorbis file (told apart by their first bytes, `RIFF` or `OggS`) and
    /// reads its header. Nothing is decoded yet.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|e| io_error(path, e))?;
        Self::from_reader(BufReader::with_capacity(IO_BUFFER, file), path)
    }

    /// Reads a WAV or Ogg Vorbis file from any seekable reader (a `Cursor` over bytes in
    /// memory, say); `name` is what errors and warnings call it.
    pub fn from_reader<R>(mut reader: R, name: impl Into<PathBuf>) -> Result<Self>
    where
        R: Read + Seek + Send + 'static,
    {
        let path: PathBuf = name.into();
        let file_len = reader
            .seek(SeekFrom::End(0))
            .map_err(|e| io_error(&path, e))?;
        let mut magic = [0u8; 4];
        reader
            .seek(SeekFrom::Start(0))
            .map_err(|e| io_error(&path, e))?;
        let n = header::read_full(&mut reader, &mut magic).map_err(|e| io_error(&path, e))?;
        if n == 4 && &magic == ogg::MAGIC {
            reader
                .seek(SeekFrom::Start(0))
                .map_err(|e| io_error(&path, e))?;
            return Self::ogg(reader, file_len, path);
        }
        let layout = header::walk(&mut reader, file_len).map_err(|e| match e {
            HeaderError::Io(e) => io_error(&path, e),
            HeaderError::Bad(m) => parse_error(&path, m),
        })?;
        let Layout {
            fmt,
            data_offset,
            declared_len,
            usable_len,
            warnings,
        } = layout;
        reader
            .seek(SeekFrom::Start(data_offset))
            .map_err(|e| io_error(&path, e))?;
        // The walk capped the data at 4 GiB, so this always fits.
        let data_len = u32::try_from(usable_len).unwrap_or(u32::MAX);
        let canonical = header::canonical_header(&fmt, data_len);
        let stream: Box<dyn Read + Send> =
            Box::new(Cursor::new(canonical).chain(reader.take(u64::from(data_len))));
        let hound_reader = hound::WavReader::new(stream).map_err(|e| hound_error(&path, e))?;

        let block = u64::from(fmt.block_align);
        let frames = u64::from(data_len) / block;
        let declared_frames = declared_len / block;
        let info = WavInfo {
            path: path.clone(),
            container: Container::Wav,
            sample_rate: fmt.rate,
            channels: fmt.channels,
            format: fmt.format,
            bits_per_sample: fmt.container_bits,
            valid_bits: fmt.valid_bits,
            extensible: fmt.extensible,
            frames,
            declared_frames,
            truncated: declared_frames > frames,
            warnings: warnings
                .into_iter()
                .map(|message| Warning {
                    at: at(&path),
                    message,
                })
                .collect(),
        };
        let full_scale = match fmt.format {
            SampleFormat::Int => (1u64 << (fmt.container_bits - 1)) as f64,
            SampleFormat::Float => 1.0,
        };
        let kind = Kind::Wav {
            reader: hound_reader,
            format: fmt.format,
            channels: usize::from(fmt.channels),
            scale: 1.0 / (full_scale * f64::from(fmt.channels)),
        };
        Ok(WavSource::start(info, kind, frames, path))
    }

    fn ogg<R>(reader: R, file_len: u64, path: PathBuf) -> Result<Self>
    where
        R: Read + Seek + Send + 'static,
    {
        let (decoder, found) = OggDecoder::open(reader, file_len, &path)?;
        let info = WavInfo {
            path: path.clone(),
            container: Container::OggVorbis,
            sample_rate: found.rate,
            channels: found.channels,
            format: SampleFormat::Float,
            bits_per_sample: 32,
            valid_bits: 32,
            extensible: false,
            frames: found.frames,
            declared_frames: found.frames,
            truncated: false,
            warnings: Vec::new(),
        };
        Ok(WavSource::start(
            info,
            Kind::Ogg(Box::new(decoder)),
            found.frames,
            path,
        ))
    }

    /// A source at its first frame: `frames` frames to decode through `kind`, nothing read yet.
    fn start(info: WavInfo, kind: Kind, frames: u64, path: PathBuf) -> Self {
        WavSource {
            info,
            decoder: Decoder {
                kind,
                frames_left: frames,
                mono: Vec::with_capacity(READ_FRAMES),
                clipped: 0,
                path,
            },
            resampler: None,
            done: false,
        }
    }

    /// What the file holds.
    pub fn info(&self) -> &WavInfo {
        &self.info
    }

    /// What was not right in the file but could be read past, known once it is opened, each
    /// naming the file ([`WavInfo::warnings`]). A data chunk cut short is one: its warning gives
    /// the length the header promises and the length the file holds, in bytes, samples and
    /// seconds, and [`WavInfo::truncated`] is set; what is there is decoded.
    pub fn warnings(&self) -> &[Warning] {
        &self.info.warnings
    }

    /// The delay the resampler adds and this reader removes, in seconds (0 at 16 kHz in).
    pub fn resampler_delay(&self) -> f64 {
        xsheet_core::audio::seconds(self.resampler_delay_samples() as u64)
    }

    /// [`resampler_delay`](Self::resampler_delay) in 16 kHz samples.
    pub fn resampler_delay_samples(&self) -> usize {
        if self.info.sample_rate == SAMPLE_RATE {
            0
        } else {
            plan(self.info.sample_rate, FILE_CHUNK).1 / 2
        }
    }

    /// The 16 kHz samples given out so far.
    pub fn position(&self) -> u64 {
        self.resampler.as_ref().map_or(0, Resampler16k::samples_out)
    }

    /// Float samples whose channel average was outside [-1, 1] and was clipped, so far.
    pub fn clipped_samples(&self) -> u64 {
        self.decoder.clipped
    }

    /// The `f32` samples the internal buffers have room for (the decoded block and the
    /// resampler's chunks). It is fixed once the first chunk is read.
    pub fn buffer_capacity(&self) -> usize {
        self.decoder.mono.capacity()
            + self
                .resampler
                .as_ref()
                .map_or(0, Resampler16k::buffer_capacity)
    }

    /// Decodes the next block and pushes the 16 kHz mono samples it gives onto `out` (appending;
    /// clear `out` between calls to keep memory bounded). Returns how many were pushed: 0 only at
    /// the end of the file, when the whole output has been given. After an error, returns 0.
    pub fn read_chunk(&mut self, out: &mut Vec<f32>) -> Result<usize> {
        if self.done {
            return Ok(0);
        }
        let before = out.len();
        let result = self.fill(out);
        if result.is_err() {
            self.done = true;
        }
        result.map(|()| out.len() - before)
    }

    fn fill(&mut self, out: &mut Vec<f32>) -> Result<()> {
        let before = out.len();
        if self.resampler.is_none() {
            let r = Resampler16k::with_chunk(self.info.sample_rate, 1, FILE_CHUNK)
                .map_err(|e| parse_error(&self.info.path, e.to_string()))?;
            self.resampler = Some(r);
        }
        let Some(resampler) = self.resampler.as_mut() else {
            return Ok(());
        };
        loop {
            if self.decoder.frames_left == 0 {
                resampler.finish(out)?;
                self.done = true;
                return Ok(());
            }
            self.decoder.decode_block()?;
            resampler.process(&self.decoder.mono, out)?;
            if out.len() > before {
                return Ok(());
            }
        }
    }
}

impl Decoder {
    /// Decodes up to [`READ_FRAMES`] frames into `mono`, averaging the channels.
    fn decode_block(&mut self) -> Result<()> {
        self.mono.clear();
        let frames = self.frames_left.min(READ_FRAMES as u64) as usize;
        let (reader, format, ch, scale) = match &mut self.kind {
            Kind::Wav {
                reader,
                format,
                channels,
                scale,
            } => (reader, *format, *channels, *scale),
            Kind::Ogg(ogg) => {
                ogg.decode(&mut self.mono, frames, &mut self.clipped, &self.path)?;
                // The length the last page gives is the length read: a stream that ends
                // early ends the file, frames past that length are not read.
                self.frames_left = if self.mono.len() < frames {
                    0
                } else {
                    self.frames_left - frames as u64
                };
                return Ok(());
            }
        };
        let mut ended = false;
        match format {
            SampleFormat::Int => {
                let mut samples = reader.samples::<i32>();
                'frames: for _ in 0..frames {
                    let mut sum: i64 = 0;
                    for _ in 0..ch {
                        match samples.next() {
                            Some(Ok(v)) => sum += i64::from(v),
                            Some(Err(e)) => return Err(hound_error(&self.path, e)),
                            None => {
                                ended = true;
                                break 'frames;
                            }
                        }
                    }
                    self.mono.push((sum as f64 * scale) as f32);
                }
            }
            SampleFormat::Float => {
                let mut samples = reader.samples::<f32>();
                'frames: for _ in 0..frames {
                    let mut sum: f64 = 0.0;
                    for _ in 0..ch {
                        match samples.next() {
                            Some(Ok(v)) if v.is_finite() => sum += f64::from(v),
                            Some(Ok(_)) => {}
                            Some(Err(e)) => return Err(hound_error(&self.path, e)),
                            None => {
                                ended = true;
                                break 'frames;
                            }
                        }
                    }
                    let mean = sum * scale;
                    if !(-1.0..=1.0).contains(&mean) {
                        self.clipped += 1;
                    }
                    self.mono.push(mean.clamp(-1.0, 1.0) as f32);
                }
            }
        }
        self.frames_left = if ended {
            0
        } else {
            self.frames_left - frames as u64
        };
        Ok(())
    }
}
