//! Shared by the integration tests: a test signal, WAV files made with hound (and re-laid to
//! other header forms), a temporary directory and an SNR measure.
#![allow(dead_code)]

use std::f64::consts::TAU;
use std::io::Cursor;
use std::path::{Path, PathBuf};

pub mod drain;

/// The test signal's length in seconds.
pub const DUR: f64 = 1.5;
/// Raised-cosine fades at both ends, so that the signal is smooth (nearly band-limited) where it
/// starts and stops and the comparison is not dominated by the edges.
pub const FADE: f64 = 0.010;

fn envelope(t: f64) -> f64 {
    if !(0.0..=DUR).contains(&t) {
        return 0.0;
    }
    let edge = t.min(DUR - t);
    if edge >= FADE {
        1.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * edge / FADE).cos()
    }
}

/// The reference: 300 Hz and 1 kHz sines plus a linear chirp from 100 Hz to 3 kHz, peak < 0.7.
pub fn reference(t: f64) -> f64 {
    let chirp = 100.0 * t + (3000.0 - 100.0) * t * t / (2.0 * DUR);
    envelope(t)
        * (0.3 * (TAU * 300.0 * t).sin()
            + 0.2 * (TAU * 1000.0 * t).sin()
            + 0.2 * (TAU * chirp).sin())
}

/// What the channels differ by: each channel is `reference + c_i × side`, with the `c_i` summing
/// to 0, so the channel average is the reference.
pub fn side(t: f64) -> f64 {
    envelope(t) * 0.2 * (TAU * 500.0 * t + 0.3).sin()
}

/// The side-signal weights of each channel layout.
pub fn layout(channels: usize) -> &'static [f64] {
    match channels {
        1 => &[0.0],
        2 => &[1.0, -1.0],
        6 => &[1.0, -1.0, 0.5, -0.5, 0.25, -0.25],
        _ => panic!("no layout for {channels} channels"),
    }
}

/// Sample encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Enc {
    I8,
    I16,
    I24,
    I32,
    F32,
}

impl Enc {
    pub const ALL: [Enc; 5] = [Enc::I8, Enc::I16, Enc::I24, Enc::I32, Enc::F32];

    pub fn bits(self) -> u16 {
        match self {
            Enc::I8 => 8,
            Enc::I16 => 16,
            Enc::I24 => 24,
            Enc::I32 => 32,
            Enc::F32 => 32,
        }
    }

    pub fn is_float(self) -> bool {
        self == Enc::F32
    }
}

/// Header forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// WAVE_FORMAT_PCM / WAVE_FORMAT_IEEE_FLOAT (16- or 18-byte fmt chunk).
    Plain,
    /// WAVE_FORMAT_EXTENSIBLE (40-byte fmt chunk).
    Extensible,
}

/// The number of frames of the test signal at `rate`.
pub fn frames_at(rate: u32) -> usize {
    (DUR * f64::from(rate)).round() as usize
}

/// `round(frames × 16000 / rate)`.
pub fn expected_len(frames: usize, rate: u32) -> usize {
    ((frames as u128 * 16000 + u128::from(rate) / 2) / u128::from(rate)) as usize
}

/// Interleaved samples of `f(t, channel)` at `rate`, `frames` long.
pub fn synth(rate: u32, channels: usize, frames: usize, f: impl Fn(f64, usize) -> f64) -> Vec<f64> {
    let mut v = Vec::with_capacity(frames * channels);
    for n in 0..frames {
        let t = n as f64 / f64::from(rate);
        for c in 0..channels {
            v.push(f(t, c));
        }
    }
    v
}

/// The test signal, `channels` wide.
pub fn test_signal(rate: u32, channels: usize) -> Vec<f64> {
    let w = layout(channels);
    let frames = frames_at(rate);
    let mut v = Vec::with_capacity(frames * channels);
    for n in 0..frames {
        let t = n as f64 / f64::from(rate);
        let (r, d) = (reference(t), side(t));
        v.extend(w.iter().map(|c| r + c * d));
    }
    v
}

/// A WAV file's bytes, written by hound, from interleaved samples in [-1, 1], then re-laid to
/// `form` when hound wrote the other one (hound picks EXTENSIBLE itself for more than two
/// channels or more than 16 bits).
pub fn wav_bytes(rate: u32, channels: u16, enc: Enc, form: Form, samples: &[f64]) -> Vec<u8> {
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: enc.bits(),
        sample_format: if enc.is_float() {
            hound::SampleFormat::Float
        } else {
            hound::SampleFormat::Int
        },
    };
    let mut cursor = Cursor::new(Vec::new());
    {
        let mut w = hound::WavWriter::new(&mut cursor, spec).expect("hound writer");
        for &x in samples {
            match enc {
                Enc::F32 => w.write_sample(x as f32),
                Enc::I8 => w.write_sample(quantize(x, 8) as i8),
                Enc::I16 => w.write_sample(quantize(x, 16) as i16),
                Enc::I24 => w.write_sample(quantize(x, 24) as i32),
                Enc::I32 => w.write_sample(quantize(x, 32) as i32),
            }
            .expect("hound write");
        }
        w.finalize().expect("hound finalize");
    }
    let bytes = cursor.into_inner();
    let hound_ext = channels > 2 || enc.bits() > 16;
    match (form, hound_ext) {
        (Form::Extensible, true) | (Form::Plain, false) => bytes,
        _ => {
            let data = data_of(&bytes);
            let container = enc.bits();
            build_wav(
                &WavHeader {
                    form,
                    float: enc.is_float(),
                    channels,
                    rate,
                    container_bits: container,
                    valid_bits: container,
                    ..WavHeader::default()
                },
                data,
            )
        }
    }
}

/// Rounds `x` to a signed `bits`-bit integer, clamped.
pub fn quantize(x: f64, bits: u32) -> i64 {
    let full = (1i64 << (bits - 1)) as f64;
    (x * full).round().clamp(-full, full - 1.0) as i64
}

/// The data chunk's bytes of a simple WAV.
pub fn data_of(bytes: &[u8]) -> &[u8] {
    let mut pos = 12;
    while pos + 8 <= bytes.len() {
        let size =
            u32::from_le_bytes(bytes[pos + 4..pos + 8].try_into().expect("4 bytes")) as usize;
        if &bytes[pos..pos + 4] == b"data" {
            return &bytes[pos + 8..(pos + 8 + size).min(bytes.len())];
        }
        pos += 8 + size + (size & 1);
    }
    panic!("no data chunk");
}

/// A hand-made header, for what hound will not write.
#[derive(Debug, Clone)]
pub struct WavHeader {
    pub form: Form,
    pub float: bool,
    /// Overrides the format tag (plain) or the sub-format (extensible).
    pub tag: Option<u16>,
    pub channels: u16,
    pub rate: u32,
    pub container_bits: u16,
    pub valid_bits: u16,
    /// Overrides the block align.
    pub block_align: Option<u16>,
    /// Overrides the data chunk's size field.
    pub data_size: Option<u32>,
    /// Chunks put between fmt and data.
    pub extra_chunks: Vec<u8>,
}

impl Default for WavHeader {
    fn default() -> Self {
        WavHeader {
            form: Form::Plain,
            float: false,
            tag: None,
            channels: 1,
            rate: 16000,
            container_bits: 16,
            valid_bits: 16,
            block_align: None,
            data_size: None,
            extra_chunks: Vec::new(),
        }
    }
}

/// A WAV file from a header description and the data bytes.
pub fn build_wav(h: &WavHeader, data: &[u8]) -> Vec<u8> {
    let block_align = h
        .block_align
        .unwrap_or(h.channels.wrapping_mul(h.container_bits / 8));
    let byte_rate = u32::from(block_align).wrapping_mul(h.rate);
    let base_tag = h.tag.unwrap_or(if h.float { 3 } else { 1 });
    let mut fmt = Vec::new();
    let tag = match h.form {
        Form::Plain => base_tag,
        Form::Extensible => 0xfffe,
    };
    fmt.extend_from_slice(&tag.to_le_bytes());
    fmt.extend_from_slice(&h.channels.to_le_bytes());
    fmt.extend_from_slice(&h.rate.to_le_bytes());
    fmt.extend_from_slice(&byte_rate.to_le_bytes());
    fmt.extend_from_slice(&block_align.to_le_bytes());
    fmt.extend_from_slice(&h.container_bits.to_le_bytes());
    match h.form {
        Form::Plain => {
            if h.float {
                fmt.extend_from_slice(&0u16.to_le_bytes()); // cbSize: an 18-byte WAVEFORMATEX
            }
        }
        Form::Extensible => {
            fmt.extend_from_slice(&22u16.to_le_bytes());
            fmt.extend_from_slice(&h.valid_bits.to_le_bytes());
            let mask: u32 = match h.channels {
                1 => 0x4,
                2 => 0x3,
                6 => 0x3f,
                _ => 0,
            };
            fmt.extend_from_slice(&mask.to_le_bytes());
            fmt.extend_from_slice(&base_tag.to_le_bytes());
            fmt.extend_from_slice(&[
                0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71,
            ]);
        }
    }
    let mut v = Vec::new();
    v.extend_from_slice(b"RIFF");
    let riff_len = 4 + 8 + fmt.len() + h.extra_chunks.len() + 8 + data.len() + (data.len() & 1);
    v.extend_from_slice(&(riff_len as u32).to_le_bytes());
    v.extend_from_slice(b"WAVEfmt ");
    v.extend_from_slice(&(fmt.len() as u32).to_le_bytes());
    v.extend_from_slice(&fmt);
    v.extend_from_slice(&h.extra_chunks);
    v.extend_from_slice(b"data");
    v.extend_from_slice(&h.data_size.unwrap_or(data.len() as u32).to_le_bytes());
    v.extend_from_slice(data);
    if data.len() % 2 == 1 {
        v.push(0);
    }
    v
}

/// 16-bit little-endian data bytes from samples in [-1, 1].
pub fn pcm16(samples: &[f64]) -> Vec<u8> {
    samples
        .iter()
        .flat_map(|&x| (quantize(x, 16) as i16).to_le_bytes())
        .collect()
}

/// A directory under the system's temporary directory, removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("xsheet-decode-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("make temp dir");
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    /// Writes `bytes` to `name` in the directory and returns the path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, bytes).expect("write temp file");
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The reference sampled at 16 kHz, `len` samples.
pub fn reference_16k(len: usize) -> Vec<f64> {
    (0..len).map(|k| reference(k as f64 / 16000.0)).collect()
}

/// Signal-to-noise ratio of `got` against `want` in dB, over all but `skip` samples at each end.
pub fn snr_db(got: &[f32], want: &[f64], skip: usize) -> f64 {
    assert_eq!(got.len(), want.len());
    let (mut s, mut e) = (0.0f64, 0.0f64);
    for k in skip..got.len().saturating_sub(skip) {
        s += want[k] * want[k];
        let d = f64::from(got[k]) - want[k];
        e += d * d;
    }
    10.0 * (s / e.max(1e-300)).log10()
}

/// The lag (in samples, fractional) at which `got` best matches `want`, by cross-correlation
/// over lags -`max`..=`max` and a parabola through the peak.
pub fn best_lag(got: &[f32], want: &[f64], max: isize) -> f64 {
    let n = got.len().min(want.len()) as isize;
    let corr = |lag: isize| -> f64 {
        let mut c = 0.0;
        for k in 0..n {
            let j = k + lag;
            if (0..n).contains(&j) {
                c += f64::from(got[j as usize]) * want[k as usize];
            }
        }
        c
    };
    let lags: Vec<(isize, f64)> = (-max..=max).map(|l| (l, corr(l))).collect();
    let (i, _) = lags
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .expect("some lags");
    if i == 0 || i == lags.len() - 1 {
        return lags[i].0 as f64;
    }
    let (ym, y0, yp) = (lags[i - 1].1, lags[i].1, lags[i + 1].1);
    lags[i].0 as f64 + 0.5 * (ym - yp) / (ym - 2.0 * y0 + yp)
}
