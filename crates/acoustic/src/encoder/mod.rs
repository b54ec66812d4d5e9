//! Whisper's audio encoder in Rust, run on a short sliding window: natural-speech features for a
//! streaming phone classifier (`xsheet-acoustic`'s Whisper-probe models, issue 11).
//!
//! whisper.cpp always encodes 30 s; a streaming ear cannot wait for that. [`Encoder`] runs the
//! encoder of a ggml Whisper file (the one `tools/setup` installs) on a window of a few hundred
//! milliseconds: the first positions of the positional embedding, as whisper.cpp does with a
//! reduced `audio_ctx`. [`WhisperMel`] is Whisper's log-mel, made causal; [`StreamingEncoder`]
//! joins them: 16 kHz samples in, one 384-value encoder frame per 20 ms out, each a fixed number
//! of milliseconds after its centre ([`StreamConfig::delay`]).
//!
//! Everything is allocated when these are made; feeding samples allocates nothing.
//!
//! The computation is Whisper's (`model.py` of openai/whisper): conv1d(k3) + GELU, conv1d(k3,
//! stride 2) + GELU, + positional embedding, pre-norm blocks of 6-head self-attention and a
//! 4x GELU MLP, a final layer norm. The reference it is tested against is CTranslate2's
//! encoder on the CTranslate2 model the installed file was converted from
//! (`tests/encoder_ct2.rs`).

use std::path::Path;

use crate::gemm::{self, Packed};
use stem::Stem;
use xsheet_whisper_model::ggml::GgmlModel;
use xsheet_whisper_model::Error;

mod mel;
mod stem;

pub use mel::{scale_window, WhisperMel, SILENCE};

/// Whisper's sample rate: xsheet's one rate.
pub use xsheet_core::audio::SAMPLE_RATE;
/// Samples between mel frames (10 ms).
pub const HOP: usize = 160;
/// Samples per mel frame's window (25 ms), centred on the frame's time.
pub const N_FFT: usize = 400;
const BINS: usize = N_FFT / 2 + 1;
const LN_EPS: f32 = 1e-5;

/// erf by Abramowitz and Stegun 7.1.26 (absolute error below 1.5e-7): one `exp`, where
/// libm's `erff` took a sixth of the encoder's time.
fn erf(x: f32) -> f32 {
    let a = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * a);
    let poly = ((((1.061_405_4 * t - 1.453_152_1) * t + 1.421_413_8) * t - 0.284_496_72) * t
        + 0.254_829_6)
        * t;
    (1.0 - poly * (-a * a).exp()).copysign(x)
}

/// `Σ a[i] b[i]` in 16 lanes (summed in a fixed order at the end), so that it vectorises: a
/// single running sum cannot be, its additions being in order.
fn dot(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = 16;
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0f32; LANES];
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// GELU as Whisper's (the erf form, not the tanh approximation).
fn gelu(x: f32) -> f32 {
    0.5 * x * (1.0 + erf(x * std::f32::consts::FRAC_1_SQRT_2))
}

#[derive(Clone)]
struct Norm {
    gain: Vec<f32>,
    bias: Vec<f32>,
}

impl Norm {
    /// Each row of `x` (rows of `gain.len()` values) normalised into `out`.
    fn apply(&self, x: &[f32], out: &mut [f32]) {
        let d = self.gain.len();
        let n = d as f32;
        for (row, o) in x.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            let mean = row.iter().sum::<f32>() / n;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
            let inv = 1.0 / (var + LN_EPS).sqrt();
            for (((o, v), g), b) in o.iter_mut().zip(row).zip(&self.gain).zip(&self.bias) {
                *o = (v - mean) * inv * g + b;
            }
        }
    }
}

#[derive(Clone)]
struct Block {
    attn_ln: Norm,
    /// [n_state][3 n_state]: query, key, value side by side.
    qkv: Packed,
    qkv_bias: Vec<f32>,
    out: Packed,
    out_bias: Vec<f32>,
    mlp_ln: Norm,
    mlp0: Packed,
    mlp0_bias: Vec<f32>,
    mlp2: Packed,
    mlp2_bias: Vec<f32>,
}

/// Whisper's encoder, on windows of up to `max_frames` mel frames.
#[derive(Clone)]
pub struct Encoder {
    n_state: usize,
    n_head: usize,
    n_mels: usize,
    max_frames: usize,
    /// The two convolutions.
    stem: Stem,
    /// [n_audio_ctx][n_state].
    positions: Vec<f32>,
    /// The first blocks of the model (all of them, unless fewer were asked for at load).
    blocks: Vec<Block>,
    /// The model's number of blocks: `ln_post` follows only the last of them.
    model_layers: usize,
    ln_post: Norm,
    filters: Vec<f32>,
    // Scratch, for the largest window.
    x: Vec<f32>,
    normed: Vec<f32>,
    qkv: Vec<f32>,
    scores: Vec<f32>,
    att: Vec<f32>,
    hidden: Vec<f32>,
    out: Vec<f32>,
}

impl std::fmt::Debug for Encoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Encoder")
            .field("n_state", &self.n_state)
            .field("n_head", &self.n_head)
            .field("layers", &self.blocks.len())
            .field("model_layers", &self.model_layers)
            .field("max_frames", &self.max_frames)
            .finish_non_exhaustive()
    }
}

/// `[rows][cols]` stored as `[cols][rows]` (a linear layer's `[out][in]`), transposed.
fn transpose(v: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut t = vec![0.0; v.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[r * cols + c] = v[c * rows + r];
        }
    }
    t
}

impl Encoder {
    /// The encoder of a ggml Whisper file, for windows of up to `max_frames` mel frames (an even
    /// number, at most twice the model's audio context).
    pub fn load(path: &Path, max_frames: usize) -> Result<Encoder, Error> {
        Self::load_blocks(path, max_frames, usize::MAX)
    }

    /// [`Encoder::load`] keeping only the first `layers` blocks (all, if more): a streaming
    /// probe that reads an earlier block need not hold, nor dequantise, the rest.
    pub fn load_blocks(path: &Path, max_frames: usize, layers: usize) -> Result<Encoder, Error> {
        Self::from_model_blocks(&GgmlModel::read(path)?, max_frames, layers)
            .map_err(|e| Error::Invalid(format!("{}: {e}", path.display())))
    }

    /// The encoder of a parsed model file.
    pub fn from_model(model: &GgmlModel, max_frames: usize) -> Result<Encoder, Error> {
        Self::from_model_blocks(model, max_frames, usize::MAX)
    }

    /// [`Encoder::from_model`] keeping only the first `layers` blocks (all, if more).
    pub fn from_model_blocks(
        model: &GgmlModel,
        max_frames: usize,
        layers: usize,
    ) -> Result<Encoder, Error> {
        let hp = model.hparams;
        let (n, heads, mels) = (hp.n_audio_state, hp.n_audio_head, hp.n_mels);
        if n == 0 || heads == 0 || !n.is_multiple_of(heads) {
            return Err(Error::Invalid(format!(
                "an encoder of width {n} cannot have {heads} heads"
            )));
        }
        if max_frames < 2 || !max_frames.is_multiple_of(2) || max_frames > 2 * hp.n_audio_ctx {
            return Err(Error::Invalid(format!(
                "a window of {max_frames} mel frames (it must be even, 2 to {})",
                2 * hp.n_audio_ctx
            )));
        }
        let get = |name: &str, shape: &[usize]| -> Result<Vec<f32>, Error> {
            let t = model
                .tensor(name)
                .ok_or_else(|| Error::Invalid(format!("the model has no tensor {name}")))?;
            // ggml lists extents innermost first; whisper.cpp keeps biases as [d, 1].
            let ne: Vec<usize> = t.ne.iter().copied().filter(|&d| d != 1).collect();
            let want: Vec<usize> = shape.iter().rev().copied().filter(|&d| d != 1).collect();
            if ne != want {
                return Err(Error::Invalid(format!(
                    "tensor {name} has extents {:?}, not {:?}",
                    t.ne,
                    shape.iter().rev().collect::<Vec<_>>()
                )));
            }
            Ok(t.to_f32())
        };
        // A linear layer's [out][in], kept as [in][out] for x · W.
        let matrix = |name: &str, inputs: usize, outputs: usize| -> Result<Vec<f32>, Error> {
            Ok(transpose(&get(name, &[outputs, inputs])?, inputs, outputs))
        };
        let packed = |name: &str, inputs: usize, outputs: usize| -> Result<Packed, Error> {
            Ok(Packed::new(
                &matrix(name, inputs, outputs)?,
                inputs,
                outputs,
            ))
        };
        let norm = |prefix: &str| -> Result<Norm, Error> {
            Ok(Norm {
                gain: get(&format!("{prefix}.weight"), &[n])?,
                bias: get(&format!("{prefix}.bias"), &[n])?,
            })
        };
        let conv = |name: &str, inputs: usize| -> Result<Packed, Error> {
            let w = get(name, &[n, inputs, 3])?;
            let mut m = vec![0.0; 3 * inputs * n];
            for c in 0..n {
                for i in 0..inputs {
                    for k in 0..3 {
                        m[(k * inputs + i) * n + c] = w[(c * inputs + i) * 3 + k];
                    }
                }
            }
            Ok(Packed::new(&m, 3 * inputs, n))
        };
        let kept = layers.min(hp.n_audio_layer);
        let mut blocks = Vec::with_capacity(kept);
        for l in 0..kept {
            let p = format!("{}.{l}", "encoder.blocks");
            let q = matrix(&format!("{p}.attn.query.weight"), n, n)?;
            let k = matrix(&format!("{p}.attn.key.weight"), n, n)?;
            let v = matrix(&format!("{p}.attn.value.weight"), n, n)?;
            let mut qkv = Vec::with_capacity(3 * n * n);
            for r in 0..n {
                for m in [&q, &k, &v] {
                    qkv.extend_from_slice(&m[r * n..(r + 1) * n]);
                }
            }
            let mut qkv_bias = get(&format!("{p}.attn.query.bias"), &[n])?;
            qkv_bias.extend(std::iter::repeat_n(0.0, n));
            qkv_bias.extend(get(&format!("{p}.attn.value.bias"), &[n])?);
            blocks.push(Block {
                attn_ln: norm(&format!("{p}.attn_ln"))?,
                qkv: Packed::new(&qkv, n, 3 * n),
                qkv_bias,
                out: packed(&format!("{p}.attn.out.weight"), n, n)?,
                out_bias: get(&format!("{p}.attn.out.bias"), &[n])?,
                mlp_ln: norm(&format!("{p}.mlp_ln"))?,
                mlp0: packed(&format!("{p}.mlp.0.weight"), n, 4 * n)?,
                mlp0_bias: get(&format!("{p}.mlp.0.bias"), &[4 * n])?,
                mlp2: packed(&format!("{p}.mlp.2.weight"), 4 * n, n)?,
                mlp2_bias: get(&format!("{p}.mlp.2.bias"), &[n])?,
            });
        }
        if model.n_fft != BINS || model.filters.len() != mels * BINS {
            return Err(Error::Invalid(format!(
                "the mel filter bank is {} bands of {} bins, not {mels} of {BINS}",
                model.n_mel, model.n_fft
            )));
        }
        let t = max_frames / 2;
        Ok(Encoder {
            n_state: n,
            n_head: heads,
            n_mels: mels,
            max_frames,
            stem: Stem::new(
                (
                    conv("encoder.conv1.weight", mels)?,
                    get("encoder.conv1.bias", &[n])?,
                ),
                (
                    conv("encoder.conv2.weight", n)?,
                    get("encoder.conv2.bias", &[n])?,
                ),
                mels,
                n,
                max_frames,
            ),
            positions: get("encoder.positional_embedding", &[hp.n_audio_ctx, n])?,
            blocks,
            model_layers: hp.n_audio_layer,
            ln_post: norm("encoder.ln_post")?,
            filters: model.filters.clone(),
            x: vec![0.0; t * n],
            normed: vec![0.0; t * n],
            qkv: vec![0.0; t * 3 * n],
            scores: vec![0.0; t],
            att: vec![0.0; t * n],
            hidden: vec![0.0; t * 4 * n],
            out: vec![0.0; t * n],
        })
    }

    /// Width of an encoder frame (384 for tiny).
    pub fn n_state(&self) -> usize {
        self.n_state
    }

    /// Mel bands the encoder takes.
    pub fn n_mels(&self) -> usize {
        self.n_mels
    }

    /// Encoder blocks held: the model's, or as many of them as were asked for at load.
    pub fn n_layers(&self) -> usize {
        self.blocks.len()
    }

    /// The largest window, in mel frames.
    pub fn max_frames(&self) -> usize {
        self.max_frames
    }

    /// A log-mel front end with the model's filter bank.
    pub fn mel(&self) -> Result<WhisperMel, Error> {
        WhisperMel::new(&self.filters, self.n_mels)
    }

    /// Encodes `mel` (frames of `n_mels` values, row after row, Whisper-scaled; an even number
    /// of frames, at most `max_frames`) through the first `layers` blocks (all, if more):
    /// `frames / 2` rows of `n_state` values. The final layer norm follows only the last block.
    pub fn encode(&mut self, mel: &[f32], layers: usize) -> Result<&[f32], Error> {
        let rows = mel.len() / self.n_mels.max(1) / 2;
        self.encode_rows(mel, layers, 0..rows)
    }

    /// [`encode`](Self::encode), but only the rows `keep` come out (`keep.len()` rows of
    /// `n_state` values), computed exactly as `encode` computes them: every block before the last
    /// runs on every row (its keys and values are all needed), the last block's attention output
    /// and MLP only on `keep`. A streaming window keeps the few rows it settles, which saves about
    /// a fifth of the work.
    pub fn encode_rows(
        &mut self,
        mel: &[f32],
        layers: usize,
        keep: std::ops::Range<usize>,
    ) -> Result<&[f32], Error> {
        let m = self.n_mels;
        let w = mel.len() / m;
        if mel.len() != w * m || w < 2 || !w.is_multiple_of(2) || w > self.max_frames {
            return Err(Error::Invalid(format!(
                "a window of {} mel values (the encoder takes an even number of frames up to \
                 {}, of {m} bands each)",
                mel.len(),
                self.max_frames
            )));
        }
        let (n, t) = (self.n_state, w / 2);
        if keep.start >= keep.end || keep.end > t {
            return Err(Error::Invalid(format!(
                "rows {}..{} of a window of {t} encoder rows",
                keep.start, keep.end
            )));
        }
        // conv1 and conv2, each with its GELU; then the positions.
        let stem = self.stem.run(mel, w);
        let x = &mut self.x[..t * n];
        for ((v, s), p) in x.iter_mut().zip(stem).zip(&self.positions) {
            *v = s + p;
        }

        let d = n / self.n_head;
        let scale = 1.0 / (d as f32).sqrt();
        let used = layers.min(self.blocks.len());
        let normed = &mut self.normed[..t * n];
        let qkv = &mut self.qkv[..t * 3 * n];
        let att = &mut self.att[..t * n];
        let scores = &mut self.scores[..t];
        let out = &mut self.out[..t * n];
        let hidden = &mut self.hidden[..t * 4 * n];
        for (b, block) in self.blocks[..used].iter().enumerate() {
            // The rows this block's output is needed for: all, but in the last block.
            let rows = if b + 1 == used { keep.clone() } else { 0..t };
            let (lo, hi) = (rows.start * n, rows.end * n);
            block.attn_ln.apply(x, normed);
            gemm::affine(normed, &block.qkv, &block.qkv_bias, qkv);
            for h in 0..self.n_head {
                let (qo, ko, vo) = (h * d, n + h * d, 2 * n + h * d);
                for i in rows.clone() {
                    let q = &qkv[i * 3 * n + qo..i * 3 * n + qo + d];
                    let mut top = f32::NEG_INFINITY;
                    for (j, s) in scores.iter_mut().enumerate() {
                        let k = &qkv[j * 3 * n + ko..j * 3 * n + ko + d];
                        *s = dot(q, k) * scale;
                        top = top.max(*s);
                    }
                    let mut sum = 0.0;
                    for s in scores.iter_mut() {
                        *s = (*s - top).exp();
                        sum += *s;
                    }
                    let o = &mut att[i * n + h * d..i * n + (h + 1) * d];
                    o.fill(0.0);
                    for (j, s) in scores.iter().enumerate() {
                        let p = s / sum;
                        let v = &qkv[j * 3 * n + vo..j * 3 * n + vo + d];
                        for (o, v) in o.iter_mut().zip(v) {
                            *o += p * v;
                        }
                    }
                }
            }
            let (x, out, normed) = (&mut x[lo..hi], &mut out[lo..hi], &mut normed[lo..hi]);
            let hidden = &mut hidden[..rows.len() * 4 * n];
            gemm::affine(&att[lo..hi], &block.out, &block.out_bias, out);
            x.iter_mut().zip(out.iter()).for_each(|(x, o)| *x += o);
            block.mlp_ln.apply(x, normed);
            gemm::affine(normed, &block.mlp0, &block.mlp0_bias, hidden);
            hidden.iter_mut().for_each(|v| *v = gelu(*v));
            gemm::affine(hidden, &block.mlp2, &block.mlp2_bias, out);
            x.iter_mut().zip(out.iter()).for_each(|(x, o)| *x += o);
        }
        let (lo, hi) = (keep.start * n, keep.end * n);
        if used == self.model_layers {
            self.ln_post.apply(&x[lo..hi], &mut out[lo..hi]);
        } else {
            out[lo..hi].copy_from_slice(&x[lo..hi]);
        }
        Ok(&self.out[lo..hi])
    }
}

/// How a [`StreamingEncoder`] slides its window, in mel frames (10 ms).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamConfig {
    /// Frames encoded at a time (even).
    pub window: usize,
    /// Frames between encodings (even).
    pub hop: usize,
    /// Frames heard past the newest encoder frame kept from a window (even, at least 2: an
    /// encoder frame reads the mel frame after its centre).
    pub lookahead: usize,
    /// Encoder blocks run (the rest are skipped).
    pub layers: usize,
}

impl StreamConfig {
    /// Checks the numbers against an encoder.
    pub fn check(&self, encoder: &Encoder) -> Result<(), Error> {
        let even = |v: usize| v.is_multiple_of(2);
        if !(even(self.window) && even(self.hop) && even(self.lookahead))
            || self.hop == 0
            || self.lookahead < 2
            || self.window < self.hop + self.lookahead
            || self.window > encoder.max_frames()
            || self.layers == 0
            || self.layers > encoder.n_layers()
        {
            return Err(Error::Invalid(format!(
                "window {}, hop {}, lookahead {} mel frames, {} layers: the three must be even, \
                 hop > 0, lookahead >= 2, hop + lookahead <= window <= {}, layers 1 to {}",
                self.window,
                self.hop,
                self.lookahead,
                self.layers,
                encoder.max_frames(),
                encoder.n_layers()
            )));
        }
        Ok(())
    }

    /// The most an encoder frame waits after its centre before it comes out: (hop +
    /// lookahead) mel frames, and the 199 samples the last mel frame reads past its centre.
    pub fn delay(&self) -> f64 {
        ((self.hop + self.lookahead) * HOP + N_FFT / 2 - 1) as f64 / f64::from(SAMPLE_RATE)
    }
}

/// Samples in, encoder frames out: every `hop` mel frames, the last `window` are encoded and
/// the encoder frames centred in the `hop` frames before the last `lookahead` come out. Encoder
/// frame `k` is centred on mel frame `2 k`, sample `320 k`. Before the first sample the window
/// holds digital silence; Whisper's floor is 8 below the loudest value heard so far.
#[derive(Clone)]
pub struct StreamingEncoder {
    encoder: Encoder,
    mel: WhisperMel,
    config: StreamConfig,
    /// The last `window` mel frames (log10), oldest first.
    raw: Vec<f32>,
    /// The same, scaled as Whisper's encoder takes them.
    scaled: Vec<f32>,
    loudest: f32,
    /// Mel frames heard (real ones, not the padding of `finish`).
    heard: u64,
    /// Mel frames in the window so far, padding included.
    total: u64,
    /// The next encoder frame to give out.
    next: u64,
}

impl std::fmt::Debug for StreamingEncoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamingEncoder")
            .field("config", &self.config)
            .field("heard", &self.heard)
            .field("next", &self.next)
            .finish_non_exhaustive()
    }
}

/// The state [`StreamingEncoder::take`] works on (all but the front end).
struct Window<'a> {
    encoder: &'a mut Encoder,
    config: StreamConfig,
    raw: &'a mut [f32],
    scaled: &'a mut [f32],
    loudest: &'a mut f32,
    total: &'a mut u64,
    next: &'a mut u64,
}

impl Window<'_> {
    /// One more mel frame (log10); encodes when a hop is complete and gives out the encoder
    /// frames it settles, up to (not including) `limit`.
    fn take(
        &mut self,
        frame: &[f32],
        limit: u64,
        out: &mut impl FnMut(u64, &[f32]),
    ) -> Result<(), Error> {
        let w = self.config.window;
        let m = frame.len();
        self.raw.copy_within(m.., 0);
        self.raw[(w - 1) * m..].copy_from_slice(frame);
        *self.loudest = frame.iter().fold(*self.loudest, |a, &b| a.max(b));
        *self.total += 1;
        let (hop, look) = (self.config.hop as i64, self.config.lookahead as i64);
        let end = *self.total as i64;
        if end < hop + look || (end - look) % hop != 0 {
            return Ok(());
        }
        scale_window(self.raw, *self.loudest, self.scaled);
        let n = self.encoder.n_state();
        // Row j is centred on mel frame end − w + 2 j; those in [end − look − hop, end − look)
        // are settled: rows (w − look − hop) / 2 up to (w − look) / 2, the only ones encoded in
        // full.
        let first = (w - self.config.lookahead - self.config.hop) / 2;
        let settled = first..(w - self.config.lookahead) / 2;
        let enc = self
            .encoder
            .encode_rows(self.scaled, self.config.layers, settled)?;
        for (j, row) in enc.chunks_exact(n).enumerate() {
            let j = first + j;
            let centre = end - w as i64 + 2 * j as i64;
            if centre < 0 || centre < end - look - hop || centre >= end - look {
                continue;
            }
            let k = (centre / 2) as u64;
            if k != *self.next || k >= limit {
                continue;
            }
            out(k, row);
            *self.next += 1;
        }
        Ok(())
    }
}

impl StreamingEncoder {
    /// A streaming encoder over `encoder`.
    pub fn new(encoder: Encoder, config: StreamConfig) -> Result<StreamingEncoder, Error> {
        config.check(&encoder)?;
        let mel = encoder.mel()?;
        let m = encoder.n_mels();
        let mut s = StreamingEncoder {
            raw: vec![0.0; config.window * m],
            scaled: vec![0.0; config.window * m],
            encoder,
            mel,
            config,
            loudest: SILENCE,
            heard: 0,
            total: 0,
            next: 0,
        };
        s.reset();
        Ok(s)
    }

    /// The configuration.
    pub fn config(&self) -> StreamConfig {
        self.config
    }

    /// The encoder.
    pub fn encoder(&self) -> &Encoder {
        &self.encoder
    }

    /// Encoder frames given out so far.
    pub fn frames_out(&self) -> u64 {
        self.next
    }

    /// Back to the start of a stream.
    pub fn reset(&mut self) {
        self.mel.reset();
        self.raw.fill(SILENCE);
        self.loudest = SILENCE;
        self.heard = 0;
        self.total = 0;
        self.next = 0;
    }

    fn window(&mut self) -> (&mut WhisperMel, &mut u64, Window<'_>) {
        (
            &mut self.mel,
            &mut self.heard,
            Window {
                encoder: &mut self.encoder,
                config: self.config,
                raw: &mut self.raw,
                scaled: &mut self.scaled,
                loudest: &mut self.loudest,
                total: &mut self.total,
                next: &mut self.next,
            },
        )
    }

    /// Feeds 16 kHz samples; `out(k, frame)` gets each encoder frame settled, in order.
    pub fn push(&mut self, samples: &[f32], mut out: impl FnMut(u64, &[f32])) -> Result<(), Error> {
        let mut result = Ok(());
        let (mel, heard, mut window) = self.window();
        mel.push(samples, |f| {
            *heard += 1;
            if result.is_ok() {
                result = window.take(f, u64::MAX, &mut out);
            }
        });
        result
    }

    /// The end of the stream: pads with digital silence until every encoder frame of the audio
    /// heard has come out (frame k for each mel frame 2 k heard).
    pub fn finish(&mut self, mut out: impl FnMut(u64, &[f32])) -> Result<(), Error> {
        let last = self.heard.div_ceil(2);
        let pad = [SILENCE; 128];
        let m = self.encoder.n_mels().min(pad.len());
        let (_, _, mut window) = self.window();
        while *window.next < last {
            window.take(&pad[..m], last, &mut out)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// erf against values from a table (Abramowitz and Stegun, table 7.1).
    #[test]
    fn erf_matches_the_table() {
        for (x, want) in [
            (0.0f32, 0.0f32),
            (0.1, 0.112_462_92),
            (0.5, 0.520_499_9),
            (1.0, 0.842_700_8),
            (1.5, 0.966_105_1),
            (2.0, 0.995_322_3),
            (-1.0, -0.842_700_8),
        ] {
            assert!(
                (erf(x) - want).abs() < 3e-7,
                "erf({x}) = {}, not {want}",
                erf(x)
            );
        }
    }
}
