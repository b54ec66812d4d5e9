//! WAV capture for xsheet: read any PCM or float WAV file, or an Ogg Vorbis file, in bounded
//! memory, as 16 kHz mono `f32` samples in [-1, 1] — what a recogniser such as pocketsphinx wants
//! (see [`to_i16`]).
//!
//! - **Ogg Vorbis** (`.ogg`, as Rhubarb's integrations hand over) is told from WAV by its first
//!   bytes (`OggS`, `RIFF`), whatever the file is called, and decoded in pure Rust by symphonia's
//!   Ogg demuxer and Vorbis decoder, gapless (the encoder's priming and padding are trimmed, so
//!   the length is the encoded one), then averaged and resampled like a WAV. Every reader here
//!   ([`WavSource`], [`read_all_16k`], [`read_bytes_16k`] for a file in memory) takes both;
//!   anything else is refused with an error that says what it starts with.
//! - **Writing**: [`encode_wav_16bit`] gives 16-bit mono samples as a WAV file in memory.
//! - **Formats**: 8-, 16-, 24- and 32-bit integer PCM and 32-bit float, plain or
//!   WAVE_FORMAT_EXTENSIBLE (valid bits fewer than the container, such as 20 bits in 24 or 24 in
//!   32, are left-justified as the format says), any sample rate from [`MIN_RATE`] to
//!   [`MAX_RATE`], any number of channels, averaged to mono.
//! - **Resampling** to 16 kHz with [`Resampler16k`], a band-limited FFT resampler (rubato's
//!   [`Fft`](rubato::Fft)) whose delay is compensated, so output sample `k` is time `k / 16000` s
//!   of the input and the output has `round(frames × 16000 / rate)` samples. 16 kHz input passes
//!   through untouched. The same stage takes live input in chunks of any size.
//! - **Streaming**: [`WavSource`] decodes 4096 frames at a time, so memory stays the same for a
//!   file of any length; [`read_all_16k`] reads a whole (utterance-length) file.
//! - **Damaged files** give an error naming the file and what was wrong (`not a WAV file (no RIFF
//!   header ...)`, `unsupported format: 12-bit integer PCM ...`); a data chunk cut short is decoded
//!   as far as it goes, with a warning in [`WavInfo::warnings`]. An empty data chunk reads as zero
//!   samples; silence reads as it is ([`is_silent`] tells).
//!
//! ```
//! # let dir = std::env::temp_dir().join(format!("xsheet-decode-doc-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir)?;
//! # let path = dir.join("tone.wav");
//! # let spec = hound::WavSpec { channels: 2, sample_rate: 44_100, bits_per_sample: 16,
//! #     sample_format: hound::SampleFormat::Int };
//! # let mut w = hound::WavWriter::create(&path, spec).map_err(std::io::Error::other)?;
//! # for n in 0..44_100 {
//! #     let s = (8000.0 * (n as f32 * 440.0 * std::f32::consts::TAU / 44_100.0).sin()) as i16;
//! #     w.write_sample(s).map_err(std::io::Error::other)?;
//! #     w.write_sample(s).map_err(std::io::Error::other)?;
//! # }
//! # w.finalize().map_err(std::io::Error::other)?;
//! // One second of 44.1 kHz stereo becomes 16000 mono samples at 16 kHz.
//! let audio = xsheet_decode::read_all_16k(&path)?;
//! assert_eq!(audio.rate, 16_000);
//! assert_eq!(audio.samples.len(), 16_000);
//! assert_eq!(audio.source.channels, 2);
//! assert!(!audio.is_silent());
//! let for_sphinx: Vec<i16> = xsheet_decode::to_i16(&audio.samples);
//!
//! // The same, streamed: memory stays bounded whatever the file's length.
//! let mut source = xsheet_decode::WavSource::open(&path)?;
//! let mut chunk = Vec::new();
//! let mut total = 0;
//! loop {
//!     chunk.clear();
//!     let n = source.read_chunk(&mut chunk)?;
//!     if n == 0 {
//!         break;
//!     }
//!     total += n;
//! }
//! assert_eq!(total, for_sphinx.len());
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod encode;
mod header;
mod level;
mod ogg;
mod resample;
mod source;

pub use encode::encode_wav_16bit;
pub use level::{is_silent, peak, peak_dbfs, to_i16, SILENCE_DBFS};
pub use resample::{Resampler16k, DEFAULT_CHUNK};
pub use source::{
    read_all_16k, read_bytes_16k, Container, Recording, WavInfo, WavSource, READ_FRAMES,
};

/// The rate every file is resampled to: [`xsheet_core::audio::SAMPLE_RATE`], 16 kHz.
pub use xsheet_core::audio::SAMPLE_RATE;

/// The lowest input rate read, in Hz.
pub const MIN_RATE: u32 = 8_000;

/// The highest input rate read, in Hz.
pub const MAX_RATE: u32 = 192_000;

/// How the samples of a WAV file are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SampleFormat {
    /// Integers: unsigned 8-bit, or signed little-endian 16-, 24- or 32-bit.
    Int,
    /// 32-bit IEEE floats, full scale ±1.
    Float,
}
