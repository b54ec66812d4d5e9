//! The streaming log-mel front end, exactly as the model contract (`docs/ACOUSTIC.md`) says:
//! 25 ms periodic-Hann frames every 10 ms, a 512-point FFT, 40 HTK-mel triangles from 20 to
//! 7600 Hz (librosa's `filters.mel(..., htk=True, norm=None)`), natural log floored at 1e-10.
//!
//! Frame `t` covers samples `[160 t, 160 t + 400)` and comes out as soon as sample
//! `160 t + 399` has been pushed. Nothing is allocated after [`FrontEnd::new`].

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// The sample rate the front end takes: xsheet's one rate.
pub use xsheet_core::audio::SAMPLE_RATE;
/// Samples per frame (25 ms).
pub const WINDOW: usize = 400;
/// Samples between frames (10 ms).
pub const HOP: usize = 160;
/// FFT size.
pub const N_FFT: usize = 512;
/// Mel bands.
pub const N_MELS: usize = 40;
/// Lowest mel edge, Hz.
pub const F_MIN: f64 = 20.0;
/// Highest mel edge, Hz.
pub const F_MAX: f64 = 7600.0;
/// The floor under the mel energies before the log.
pub const LOG_FLOOR: f64 = 1e-10;

const BINS: usize = N_FFT / 2 + 1;

fn hz_to_mel(f: f64) -> f64 {
    2595.0 * (1.0 + f / 700.0).log10()
}

fn mel_to_hz(m: f64) -> f64 {
    700.0 * (10f64.powf(m / 2595.0) - 1.0)
}

/// One mel triangle: its first FFT bin and its weights from there.
#[derive(Debug, Clone, Copy)]
struct Band {
    /// The first FFT bin with a weight above 0.
    bin: usize,
    /// Where its weights start in `FrontEnd::weights`.
    first: usize,
    len: usize,
}

/// Streaming log-mel features (unnormalised: the network normalises with its own statistics).
#[derive(Clone)]
pub struct FrontEnd {
    fft: Arc<dyn Fft<f64>>,
    window: Vec<f64>,
    bands: [Band; N_MELS],
    weights: Vec<f64>,
    /// The samples of the frame being filled.
    pending: Vec<f32>,
    filled: usize,
    spectrum: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    power: Vec<f64>,
    out: [f32; N_MELS],
    frames: u64,
}

impl std::fmt::Debug for FrontEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrontEnd")
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl Default for FrontEnd {
    fn default() -> Self {
        FrontEnd::new()
    }
}

/// librosa's `filters.mel(sr=16000, n_fft=512, n_mels=40, fmin=20, fmax=7600, htk=True,
/// norm=None)`, as `[mel][bin]`.
pub fn mel_filters() -> Vec<[f64; BINS]> {
    let (lo, hi) = (hz_to_mel(F_MIN), hz_to_mel(F_MAX));
    let edges: Vec<f64> = (0..N_MELS + 2)
        .map(|i| mel_to_hz(lo + (hi - lo) * i as f64 / (N_MELS + 1) as f64))
        .collect();
    let freq = |k: usize| k as f64 * f64::from(SAMPLE_RATE) / N_FFT as f64;
    (0..N_MELS)
        .map(|m| {
            let mut row = [0.0; BINS];
            let (l, c, r) = (edges[m], edges[m + 1], edges[m + 2]);
            for (k, w) in row.iter_mut().enumerate() {
                let f = freq(k);
                let lower = (f - l) / (c - l);
                let upper = (r - f) / (r - c);
                *w = lower.min(upper).max(0.0);
            }
            row
        })
        .collect()
}

impl FrontEnd {
    /// A front end at the start of a stream.
    pub fn new() -> FrontEnd {
        let fft = FftPlanner::<f64>::new().plan_fft_forward(N_FFT);
        let window = (0..WINDOW)
            .map(|n| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * n as f64 / WINDOW as f64).cos())
            .collect();
        let filters = mel_filters();
        let mut bands = [Band {
            bin: 0,
            first: 0,
            len: 0,
        }; N_MELS];
        let mut weights = Vec::new();
        for (band, row) in bands.iter_mut().zip(&filters) {
            let first = row.iter().position(|&w| w > 0.0).unwrap_or(0);
            let last = row.iter().rposition(|&w| w > 0.0).unwrap_or(first);
            *band = Band {
                bin: first,
                first: weights.len(),
                len: last + 1 - first,
            };
            weights.extend_from_slice(&row[first..=last]);
        }
        let scratch_len = fft.get_inplace_scratch_len();
        FrontEnd {
            fft,
            window,
            bands,
            weights,
            pending: vec![0.0; WINDOW],
            filled: 0,
            spectrum: vec![Complex::new(0.0, 0.0); N_FFT],
            scratch: vec![Complex::new(0.0, 0.0); scratch_len],
            power: vec![0.0; BINS],
            out: [0.0; N_MELS],
            frames: 0,
        }
    }

    /// Frames made so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Back to the start of a stream.
    pub fn reset(&mut self) {
        self.filled = 0;
        self.frames = 0;
    }

    /// Pushes samples; `frame` is called with the log-mel energies of every frame they
    /// complete, in order.
    pub fn push(&mut self, mut samples: &[f32], mut frame: impl FnMut(&[f32; N_MELS])) {
        while !samples.is_empty() {
            let take = (WINDOW - self.filled).min(samples.len());
            self.pending[self.filled..self.filled + take].copy_from_slice(&samples[..take]);
            self.filled += take;
            samples = &samples[take..];
            if self.filled == WINDOW {
                self.compute();
                frame(&self.out);
                self.pending.copy_within(HOP.., 0);
                self.filled = WINDOW - HOP;
            }
        }
    }

    fn compute(&mut self) {
        for (i, c) in self.spectrum.iter_mut().enumerate() {
            let x = if i < WINDOW {
                f64::from(self.pending[i]) * self.window[i]
            } else {
                0.0
            };
            *c = Complex::new(x, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.spectrum, &mut self.scratch);
        for (p, c) in self.power.iter_mut().zip(&self.spectrum) {
            *p = c.norm_sqr();
        }
        for (o, band) in self.out.iter_mut().zip(&self.bands) {
            let bin = band.bin;
            let w = &self.weights[band.first..band.first + band.len];
            let e: f64 = w
                .iter()
                .zip(&self.power[bin..bin + band.len])
                .map(|(a, b)| a * b)
                .sum();
            *o = e.max(LOG_FLOOR).ln() as f32;
        }
        self.frames += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_peak_between_their_edges_and_cover_the_band() {
        let f = mel_filters();
        assert_eq!(f.len(), N_MELS);
        for row in &f {
            let peak = row.iter().cloned().fold(0.0, f64::max);
            assert!(peak > 0.3 && peak <= 1.0, "{peak}");
        }
        // Nothing below 20 Hz (bin 0) or above 7600 Hz (bin 243.2).
        assert!(f
            .iter()
            .all(|r| r[0] == 0.0 && r[244..].iter().all(|&w| w == 0.0)));
    }

    #[test]
    fn a_sine_lands_in_its_band_and_frames_come_when_complete() {
        let mut fe = FrontEnd::new();
        let tone: Vec<f32> = (0..1000)
            .map(|n| (2.0 * std::f32::consts::PI * 1000.0 * n as f32 / 16000.0).sin() * 0.5)
            .collect();
        let mut got = Vec::new();
        // 399 samples: no frame yet; the 400th completes frame 0; then one every 160.
        fe.push(&tone[..399], |f| got.push(*f));
        assert!(got.is_empty());
        fe.push(&tone[399..400], |f| got.push(*f));
        assert_eq!(got.len(), 1);
        fe.push(&tone[400..], |f| got.push(*f));
        assert_eq!(got.len(), 1 + (1000 - 400) / 160);
        let m = hz_to_mel(1000.0);
        let (lo, hi) = (hz_to_mel(F_MIN), hz_to_mel(F_MAX));
        let expect = ((m - lo) / (hi - lo) * (N_MELS + 1) as f64).round() as usize - 1;
        let best = got[0]
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i);
        assert!(
            best.is_some_and(|b| b.abs_diff(expect) <= 1),
            "{best:?} {expect}"
        );
        // Silence is the floor.
        let mut fe = FrontEnd::new();
        let mut s = Vec::new();
        fe.push(&[0.0; 400], |f| s.push(*f));
        assert!(s[0]
            .iter()
            .all(|&x| (f64::from(x) - LOG_FLOOR.ln()).abs() < 1e-3));
    }
}
