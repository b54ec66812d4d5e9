//! Writing 16-bit mono WAV.

use std::io::{self, Cursor};

use xsheet_core::{Error, Location, Result};

/// 16-bit mono samples at `rate` Hz as a WAV file in memory: a 44-byte PCM header, then the
/// samples (what a speech engine's wave is given out as).
///
/// ```
/// let wav = xsheet_decode::encode_wav_16bit(&[0, 1000, -1000], 16_000)?;
/// assert_eq!(wav.len(), 44 + 6);
/// let audio = xsheet_decode::read_bytes_16k(wav, "three samples")?;
/// assert_eq!(audio.to_i16(), [0, 1000, -1000]);
/// # Ok::<(), xsheet_core::Error>(())
/// ```
pub fn encode_wav_16bit(samples: &[i16], rate: u32) -> Result<Vec<u8>> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut out = Cursor::new(Vec::with_capacity(44 + samples.len() * 2));
    let mut writer = hound::WavWriter::new(&mut out, spec).map_err(write_error)?;
    for &s in samples {
        writer.write_sample(s).map_err(write_error)?;
    }
    writer.finalize().map_err(write_error)?;
    Ok(out.into_inner())
}

/// hound's error as an I/O error (its own when it is one).
fn write_error(e: hound::Error) -> Error {
    let source = match e {
        hound::Error::IoError(source) => source,
        other => io::Error::other(other),
    };
    Error::Io {
        at: Location::default(),
        source,
    }
}
