//! Just enough of a RIFF WAVE reader to know how long a recording is, for the real-time factor.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use serde::Serialize;
use xsheet_core::{Error, Location, Result};

/// What a WAVE file's header says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WavInfo {
    /// Samples per second.
    pub sample_rate: u32,
    /// Channels.
    pub channels: u16,
    /// Bits per sample.
    pub bits_per_sample: u16,
    /// Sample frames (one sample of every channel) in the data chunk.
    pub frames: u64,
}

impl WavInfo {
    /// The length of the audio, in seconds.
    pub fn seconds(&self) -> f64 {
        self.frames as f64 / f64::from(self.sample_rate)
    }
}

/// Reads a WAVE file's header (the `fmt ` and `data` chunks; the samples are not read). Errors
/// name the file and say what was wrong.
pub fn wav_info(path: &Path) -> Result<WavInfo> {
    let bad = |message: String| Error::Parse {
        at: Location::default().in_file(path),
        message,
    };
    let io = |e: std::io::Error| Error::from(e).in_file(path);
    let mut file = File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let mut head = [0u8; 12];
    file.read_exact(&mut head)
        .map_err(|_| bad("not a WAVE file: shorter than a RIFF header".into()))?;
    if &head[0..4] != b"RIFF" || &head[8..12] != b"WAVE" {
        return Err(bad("not a RIFF WAVE file".into()));
    }
    let mut format: Option<(u16, u32, u16, u16)> = None;
    let mut pos = 12u64;
    loop {
        let mut chunk = [0u8; 8];
        if file.read_exact(&mut chunk).is_err() {
            return Err(bad("no 'data' chunk".into()));
        }
        pos += 8;
        let size = u64::from(u32::from_le_bytes([chunk[4], chunk[5], chunk[6], chunk[7]]));
        match &chunk[0..4] {
            b"fmt " => {
                if size < 16 {
                    return Err(bad(format!("'fmt ' chunk of {size} bytes (at least 16)")));
                }
                let mut f = [0u8; 16];
                file.read_exact(&mut f)
                    .map_err(|_| bad("truncated 'fmt ' chunk".into()))?;
                let channels = u16::from_le_bytes([f[2], f[3]]);
                let rate = u32::from_le_bytes([f[4], f[5], f[6], f[7]]);
                let align = u16::from_le_bytes([f[12], f[13]]);
                let bits = u16::from_le_bytes([f[14], f[15]]);
                if channels == 0 || rate == 0 || align == 0 {
                    return Err(bad(format!(
                        "'fmt ' chunk says {channels} channels, {rate} Hz, {align} bytes a frame"
                    )));
                }
                format = Some((channels, rate, align, bits));
                // Skip the rest of the chunk and its pad byte.
                pos += size + (size & 1);
                file.seek(SeekFrom::Start(pos)).map_err(io)?;
            }
            b"data" => {
                let (channels, sample_rate, align, bits_per_sample) =
                    format.ok_or_else(|| bad("'data' chunk before any 'fmt ' chunk".into()))?;
                // Streamed files may leave the size unset (0 or 0xFFFFFFFF): take the rest.
                let available = len.saturating_sub(pos);
                let bytes = if size == 0 || size == u64::from(u32::MAX) {
                    available
                } else {
                    size.min(available)
                };
                return Ok(WavInfo {
                    sample_rate,
                    channels,
                    bits_per_sample,
                    frames: bytes / u64::from(align),
                });
            }
            _ => {
                pos += size + (size & 1);
                if pos > len {
                    return Err(bad("truncated chunk before the 'data' chunk".into()));
                }
                file.seek(SeekFrom::Start(pos)).map_err(io)?;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let path = std::env::temp_dir().join(format!("xsheet-eval-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).expect("write temp file");
        path
    }

    fn wave(rate: u32, samples: u32, extra_chunk: bool) -> Vec<u8> {
        let mut v = Vec::new();
        v.extend_from_slice(b"RIFF\0\0\0\0WAVE");
        if extra_chunk {
            v.extend_from_slice(b"LIST\x03\0\0\0abc\0");
        }
        v.extend_from_slice(b"fmt \x10\0\0\0");
        v.extend_from_slice(&1u16.to_le_bytes());
        v.extend_from_slice(&1u16.to_le_bytes());
        v.extend_from_slice(&rate.to_le_bytes());
        v.extend_from_slice(&(rate * 2).to_le_bytes());
        v.extend_from_slice(&2u16.to_le_bytes());
        v.extend_from_slice(&16u16.to_le_bytes());
        v.extend_from_slice(b"data");
        v.extend_from_slice(&(samples * 2).to_le_bytes());
        v.extend(vec![0u8; samples as usize * 2]);
        v
    }

    #[test]
    fn reads_rate_and_length() {
        let path = temp("ok.wav", &wave(16_000, 8_000, true));
        let info = wav_info(&path).expect("reads");
        assert_eq!(
            (info.sample_rate, info.channels, info.frames),
            (16_000, 1, 8_000)
        );
        assert!((info.seconds() - 0.5).abs() < 1e-12);
        let _ = std::fs::remove_file(path);
    }

    #[test]
    fn damaged_files_are_errors_naming_the_file() {
        let path = temp("bad.wav", b"RIFF\0\0\0\0WAVEdata\0\0\0\0");
        let e = wav_info(&path).expect_err("no fmt");
        assert!(e.to_string().contains("bad.wav"), "{e}");
        assert!(e.to_string().contains("before any 'fmt '"), "{e}");
        std::fs::write(&path, b"hello").expect("write");
        assert!(wav_info(&path).is_err());
        let _ = std::fs::remove_file(path);
    }
}
