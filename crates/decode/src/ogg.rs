//! Ogg Vorbis, decoded in pure Rust by symphonia (its `ogg` demuxer and `vorbis` decoder only), a
//! packet at a time, averaged to mono. Gapless: the encoder's priming and padding are trimmed (by
//! symphonia's decoder) as the granule positions say, so a file decodes to as many frames as were
//! encoded.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Mutex;

use symphonia::core::audio::SampleBuffer;
use symphonia::core::codecs::{Decoder as _, DecoderOptions, CODEC_TYPE_NULL, CODEC_TYPE_VORBIS};
use symphonia::core::errors::Error as SymError;
use symphonia::core::formats::{FormatOptions, FormatReader as _};
use symphonia::core::io::{MediaSource, MediaSourceStream, MediaSourceStreamOptions};
use symphonia::default::codecs::VorbisDecoder;
use symphonia::default::formats::OggReader;
use xsheet_core::{Error, Result};

/// The most frames one Vorbis packet decodes to (half the largest block, 8192).
const MAX_PACKET_FRAMES: usize = 4096;

/// The four bytes every Ogg page starts with.
pub(crate) const MAGIC: &[u8; 4] = b"OggS";

/// A seekable reader handed to symphonia, which wants `Sync` sources. `Mutex::get_mut` gives the
/// reader without ever locking.
struct Source<R> {
    reader: Mutex<R>,
    len: u64,
}

fn inner<R>(m: &mut Mutex<R>) -> &mut R {
    // Only poisoned if a panic happened while it was held, and it is never held: get_mut takes
    // no lock. Either way the reader itself is fine to use.
    match m.get_mut() {
        Ok(r) => r,
        Err(poisoned) => poisoned.into_inner(),
    }
}

impl<R: Read> Read for Source<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        inner(&mut self.reader).read(buf)
    }
}

impl<R: Seek> Seek for Source<R> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        inner(&mut self.reader).seek(pos)
    }
}

impl<R: Read + Seek + Send> MediaSource for Source<R> {
    fn is_seekable(&self) -> bool {
        true
    }

    fn byte_len(&self) -> Option<u64> {
        Some(self.len)
    }
}

/// What the stream header says.
pub(crate) struct OggInfo {
    pub(crate) rate: u32,
    pub(crate) channels: u16,
    /// Frames after gapless trimming, from the last page's granule position.
    pub(crate) frames: u64,
}

/// An Ogg Vorbis stream being decoded.
pub(crate) struct OggDecoder {
    reader: OggReader,
    decoder: VorbisDecoder,
    track: u32,
    channels: usize,
    buffer: Option<SampleBuffer<f32>>,
    /// Mono frames decoded but not yet given out, from `at` on: at most one packet's worth.
    pending: Vec<f32>,
    at: usize,
    ended: bool,
}

fn sym_error(path: &Path, e: SymError) -> Error {
    match e {
        SymError::IoError(source) => Error::Io {
            at: xsheet_core::Location::default().in_file(path),
            source,
        },
        other => crate::source::parse_error(path, format!("invalid Ogg Vorbis: {other}")),
    }
}

impl OggDecoder {
    /// Reads the stream headers of an Ogg file (`reader` at its start, `len` bytes long).
    pub(crate) fn open<R>(reader: R, len: u64, path: &Path) -> Result<(OggDecoder, OggInfo)>
    where
        R: Read + Seek + Send + 'static,
    {
        let source = Source {
            reader: Mutex::new(reader),
            len,
        };
        let stream = MediaSourceStream::new(Box::new(source), MediaSourceStreamOptions::default());
        let options = FormatOptions {
            enable_gapless: true,
            ..FormatOptions::default()
        };
        let reader = OggReader::try_new(stream, &options).map_err(|e| match e {
            SymError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                crate::source::parse_error(
                    path,
                    "invalid Ogg Vorbis: the file ends before its stream headers are complete",
                )
            }
            e => sym_error(path, e),
        })?;
        let Some(track) = reader
            .tracks()
            .iter()
            .find(|t| t.codec_params.codec != CODEC_TYPE_NULL)
        else {
            return Err(crate::source::parse_error(
                path,
                "an Ogg file with no audio stream that can be decoded (only Vorbis is read)",
            ));
        };
        let params = track.codec_params.clone();
        if params.codec != CODEC_TYPE_VORBIS {
            return Err(crate::source::parse_error(
                path,
                "an Ogg file whose audio is not Vorbis (Opus, FLAC, Speex...): only Ogg Vorbis is read",
            ));
        }
        let rate = params
            .sample_rate
            .ok_or_else(|| crate::source::parse_error(path, "Ogg Vorbis without a sample rate"))?;
        let channels = params.channels.map_or(0, |c| c.count());
        if channels == 0 {
            return Err(crate::source::parse_error(
                path,
                "Ogg Vorbis without channels",
            ));
        }
        let decoder = VorbisDecoder::try_new(&params, &DecoderOptions::default())
            .map_err(|e| sym_error(path, e))?;
        let info = OggInfo {
            rate,
            channels: u16::try_from(channels).unwrap_or(u16::MAX),
            frames: params.n_frames.ok_or_else(|| {
                crate::source::parse_error(
                    path,
                    "invalid Ogg Vorbis: its length cannot be read (no final granule position)",
                )
            })?,
        };
        let track = track.id;
        Ok((
            OggDecoder {
                reader,
                decoder,
                track,
                channels,
                buffer: None,
                pending: Vec::with_capacity(MAX_PACKET_FRAMES),
                at: 0,
                ended: false,
            },
            info,
        ))
    }

    /// Pushes exactly `want` mono frames onto `mono`, fewer only when the stream ends; returns
    /// whether it has ended (nothing more will come). Values outside [-1, 1] are clipped and
    /// counted in `clipped`.
    pub(crate) fn decode(
        &mut self,
        mono: &mut Vec<f32>,
        want: usize,
        clipped: &mut u64,
        path: &Path,
    ) -> Result<bool> {
        let goal = mono.len() + want;
        loop {
            let take = (goal - mono.len()).min(self.pending.len() - self.at);
            mono.extend_from_slice(&self.pending[self.at..self.at + take]);
            self.at += take;
            if self.at == self.pending.len() {
                self.pending.clear();
                self.at = 0;
            }
            if mono.len() >= goal {
                return Ok(false);
            }
            if self.ended {
                return Ok(true);
            }
            self.next_packet(clipped, path)?;
        }
    }

    /// Decodes the next packet of the track into `pending`; sets `ended` at the end.
    fn next_packet(&mut self, clipped: &mut u64, path: &Path) -> Result<()> {
        let packet = match self.reader.next_packet() {
            Ok(p) => p,
            // The end of the last page: the end of the stream.
            Err(SymError::IoError(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                self.ended = true;
                return Ok(());
            }
            Err(e) => return Err(sym_error(path, e)),
        };
        if packet.track_id() != self.track {
            return Ok(());
        }
        let decoded = self
            .decoder
            .decode(&packet)
            .map_err(|e| sym_error(path, e))?;
        let frames = decoded.frames();
        if frames == 0 {
            return Ok(());
        }
        let spec = *decoded.spec();
        let buffer = match &mut self.buffer {
            Some(b) if b.capacity() >= frames * self.channels => b,
            slot => slot.insert(SampleBuffer::new(decoded.capacity() as u64, spec)),
        };
        buffer.copy_interleaved_ref(decoded);
        // The decoder has trimmed the packet's priming or padding (`trim_start`, `trim_end`).
        let scale = 1.0 / self.channels as f64;
        for frame in buffer.samples().chunks_exact(self.channels).take(frames) {
            let sum: f64 = frame
                .iter()
                .filter(|v| v.is_finite())
                .map(|&v| f64::from(v))
                .sum();
            let mean = sum * scale;
            if !(-1.0..=1.0).contains(&mean) {
                *clipped += 1;
            }
            self.pending.push(mean.clamp(-1.0, 1.0) as f32);
        }
        Ok(())
    }
}
