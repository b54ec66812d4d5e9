//! Whisper's log-mel, computed as the audio comes (causal).

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use xsheet_whisper_model::Error;

use super::{BINS, HOP, N_FFT};

/// Whisper's log-mel, causal: frame `t` is centred on sample `160 t` (zeros before the first
/// sample), and comes out once sample `160 t + 199` is in. As Whisper: a 400-point periodic Hann
/// window, power spectrum, the model file's 80 Slaney mel filters, log10 floored at 1e-10.
/// Whisper's last step, the floor 8 below the largest value and (x + 4) / 4, is
/// [`scale_window`]'s: the largest value is not known frame by frame.
#[derive(Clone)]
pub struct WhisperMel {
    fft: Arc<dyn Fft<f32>>,
    window: Vec<f32>,
    filters: Vec<f32>,
    n_mels: usize,
    /// The last 400 samples, oldest first (zeros before the start).
    history: Vec<f32>,
    /// Samples still to come before the next frame.
    until: usize,
    buffer: Vec<Complex<f32>>,
    scratch: Vec<Complex<f32>>,
    power: Vec<f32>,
    frame: Vec<f32>,
    frames: u64,
}

/// The log10 value of digital silence (the floor under the mel energies).
pub const SILENCE: f32 = -10.0;

/// Whisper's scaling of log10 mel values: floored at `loudest − 8`, then (x + 4) / 4.
pub fn scale_window(raw: &[f32], loudest: f32, out: &mut [f32]) {
    let floor = loudest - 8.0;
    for (o, r) in out.iter_mut().zip(raw.iter()) {
        *o = (r.max(floor) + 4.0) / 4.0;
    }
}

impl std::fmt::Debug for WhisperMel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WhisperMel")
            .field("n_mels", &self.n_mels)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl WhisperMel {
    /// A front end with this filter bank (`n_mels` bands of 201 bins, band by band).
    pub fn new(filters: &[f32], n_mels: usize) -> Result<WhisperMel, Error> {
        if n_mels == 0 || filters.len() != n_mels * BINS {
            return Err(Error::Invalid(format!(
                "a mel filter bank of {} values is not {n_mels} bands of {BINS} bins",
                filters.len()
            )));
        }
        let fft = FftPlanner::new().plan_fft_forward(N_FFT);
        let scratch = vec![Complex::default(); fft.get_inplace_scratch_len()];
        let window = (0..N_FFT)
            .map(|n| {
                (0.5 - 0.5 * (2.0 * std::f64::consts::PI * n as f64 / N_FFT as f64).cos()) as f32
            })
            .collect();
        let mut mel = WhisperMel {
            fft,
            window,
            filters: filters.to_vec(),
            n_mels,
            history: vec![0.0; N_FFT],
            until: N_FFT / 2,
            buffer: vec![Complex::default(); N_FFT],
            scratch,
            power: vec![0.0; BINS],
            frame: vec![0.0; n_mels],
            frames: 0,
        };
        mel.reset();
        Ok(mel)
    }

    /// Mel bands per frame.
    pub fn n_mels(&self) -> usize {
        self.n_mels
    }

    /// Frames given out so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Back to the start of a stream.
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|v| *v = 0.0);
        // Frame 0 is centred on sample 0: it needs samples up to 199, 200 of them.
        self.until = N_FFT / 2;
        self.frames = 0;
    }

    /// Feeds samples; `frame` gets each finished frame, in order.
    pub fn push(&mut self, samples: &[f32], mut frame: impl FnMut(&[f32])) {
        for &x in samples {
            self.history.copy_within(1.., 0);
            self.history[N_FFT - 1] = if x.is_finite() { x } else { 0.0 };
            self.until -= 1;
            if self.until == 0 {
                self.until = HOP;
                self.compute();
                frame(&self.frame);
            }
        }
    }

    fn compute(&mut self) {
        for ((b, x), w) in self.buffer.iter_mut().zip(&self.history).zip(&self.window) {
            *b = Complex::new(x * w, 0.0);
        }
        self.fft
            .process_with_scratch(&mut self.buffer, &mut self.scratch);
        for (p, b) in self.power.iter_mut().zip(&self.buffer) {
            *p = b.norm_sqr();
        }
        for (m, out) in self.frame.iter_mut().enumerate() {
            let band = &self.filters[m * BINS..(m + 1) * BINS];
            let e: f32 = band.iter().zip(&self.power).map(|(f, p)| f * p).sum();
            *out = e.max(1e-10).log10();
        }
        self.frames += 1;
    }
}
