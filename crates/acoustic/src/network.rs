//! The network: a model file (`NAME.json` + `NAME.bin`, the contract's `xsheet-acoustic-1`
//! format) loaded and checked, then run frame by frame.
//!
//! Each layer keeps what it needs of the past: a conv1d a ring of its last
//! `(kernel - 1) * dilation + 1` input frames, a GRU its hidden state. A conv1d with `right`
//! frames of right context gives its output for frame `t` when its input for `t + right`
//! arrives, so the network's logits for frame `t` come out with the features of frame
//! `t + R` ([`Network::right_context`]). At the end of the input, [`Network::finish`] feeds each
//! conv1d the zero frames after the last that its right context looks at (as before the first),
//! so every frame gets its logits. Nothing is allocated after loading.

use std::path::Path;

use serde::Deserialize;
use sha2::{Digest, Sha256};
use xsheet_core::Phone;

use crate::decoder::DecoderConfig;
use crate::error::Error;
use crate::frontend::{self, N_MELS};

/// The format name in a model description.
pub const FORMAT: &str = "xsheet-acoustic-1";

/// The most right context a model may have, in frames (R × 10 ms + 12.5 ms ≤ 50 ms).
pub const MAX_RIGHT_CONTEXT: usize = 3;

const LAYERNORM_EPS: f32 = 1e-5;

/// The largest width a layer may have (values per frame).
const MAX_DIM: usize = 1 << 14;

/// The largest kernel, and the largest dilation, of a conv1d.
const MAX_KERNEL: usize = 64;

#[derive(Deserialize)]
#[serde(untagged)]
enum FrontEndDesc {
    Whisper(WhisperDesc),
    Mel(MelDesc),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WhisperDesc {
    kind: String,
    model: String,
    window: usize,
    hop: usize,
    lookahead: usize,
    layers: usize,
    dim: usize,
}

/// What a model's input frames are.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Input {
    /// The log-mel of [`crate::frontend`], one frame per 10 ms.
    LogMel,
    /// Whisper's encoder on a sliding window (`crate::encoder`), one frame per 20 ms.
    Whisper(WhisperFront),
}

/// A Whisper encoder front end, as a model file names it (mel frames of 10 ms).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WhisperFront {
    /// The Whisper model (`tiny.en`), installed by `tools/setup`.
    pub model: String,
    /// Mel frames encoded at a time.
    pub window: usize,
    /// Mel frames between encodings.
    pub hop: usize,
    /// Mel frames heard past the newest encoder frame kept.
    pub lookahead: usize,
    /// Encoder blocks run.
    pub layers: usize,
    /// Values per encoder frame.
    pub dim: usize,
}

/// The `kind` of a Whisper front end in a model file.
pub const WHISPER_KIND: &str = "whisper-encoder";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MelDesc {
    sample_rate: u32,
    window: usize,
    hop: usize,
    n_fft: usize,
    n_mels: usize,
    f_min: f64,
    f_max: f64,
    log_floor: f64,
}

#[derive(Deserialize)]
struct ParamDesc {
    offset: usize,
    shape: Vec<usize>,
}

#[derive(Deserialize)]
struct LayerDesc {
    #[serde(rename = "type")]
    kind: String,
    #[serde(rename = "in")]
    input: Option<usize>,
    out: Option<usize>,
    kernel: Option<usize>,
    dilation: Option<usize>,
    right: Option<usize>,
    dim: Option<usize>,
    hidden: Option<usize>,
    #[serde(default)]
    params: std::collections::BTreeMap<String, ParamDesc>,
}

#[derive(Deserialize)]
struct ModelDesc {
    format: String,
    name: String,
    classes: Vec<String>,
    front_end: FrontEndDesc,
    mean: Vec<f32>,
    std: Vec<f32>,
    right_context: usize,
    layers: Vec<LayerDesc>,
    weights_file: String,
    weights_sha256: String,
    #[serde(default)]
    trained: serde_json::Value,
    /// The decoder settings the model was made for (any left out are the decoder's defaults).
    #[serde(default)]
    decoder: Option<DecoderDesc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DecoderDesc {
    lag: Option<usize>,
    min: Option<usize>,
    penalty: Option<f32>,
    scale: Option<f32>,
}

/// One layer, with its weights and its streaming state.
#[derive(Debug, Clone)]
enum Layer {
    Conv {
        input: usize,
        out: usize,
        kernel: usize,
        dilation: usize,
        right: usize,
        /// `[out][kernel][in]` (rearranged from the file's `[out][in][kernel]`).
        weight: Vec<f32>,
        bias: Vec<f32>,
        /// The last `span` input frames, `[span][in]`, frame `u` at row `u % span`.
        ring: Vec<f32>,
        /// Input frames seen.
        seen: u64,
    },
    Relu {
        dim: usize,
    },
    Norm {
        dim: usize,
        gain: Vec<f32>,
        bias: Vec<f32>,
    },
    Gru {
        input: usize,
        hidden: usize,
        w_ih: Vec<f32>,
        w_hh: Vec<f32>,
        b_ih: Vec<f32>,
        b_hh: Vec<f32>,
        h: Vec<f32>,
        gi: Vec<f32>,
        gh: Vec<f32>,
    },
    Linear {
        input: usize,
        out: usize,
        weight: Vec<f32>,
        bias: Vec<f32>,
    },
}

fn matvec(w: &[f32], bias: &[f32], x: &[f32], y: &mut [f32]) {
    let n = x.len();
    for ((row, b), o) in w.chunks_exact(n).zip(bias).zip(y.iter_mut()) {
        *o = b + dot(row, x);
    }
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    // Four partial sums: lets the compiler vectorise without reassociating one long sum.
    let mut s = [0.0f32; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

impl Layer {
    fn dims(&self) -> (usize, usize) {
        match self {
            Layer::Conv { input, out, .. } | Layer::Linear { input, out, .. } => (*input, *out),
            Layer::Relu { dim } | Layer::Norm { dim, .. } => (*dim, *dim),
            Layer::Gru { input, hidden, .. } => (*input, *hidden),
        }
    }

    fn right(&self) -> usize {
        match self {
            Layer::Conv { right, .. } => *right,
            _ => 0,
        }
    }

    fn reset(&mut self) {
        match self {
            Layer::Conv { ring, seen, .. } => {
                ring.fill(0.0);
                *seen = 0;
            }
            Layer::Gru { h, .. } => h.fill(0.0),
            _ => {}
        }
    }

    /// One input frame in; `true` when an output frame came out into `y`.
    fn step(&mut self, x: &[f32], y: &mut [f32]) -> bool {
        match self {
            Layer::Conv {
                input,
                kernel,
                dilation,
                right,
                weight,
                bias,
                ring,
                seen,
                ..
            } => {
                let (n_in, k, d) = (*input, *kernel, *dilation);
                let span = (k - 1) * d + 1;
                let u = *seen;
                let row = (u % span as u64) as usize;
                ring[row * n_in..(row + 1) * n_in].copy_from_slice(x);
                *seen += 1;
                if u < *right as u64 {
                    return false;
                }
                // Output frame u - right uses inputs u - (k-1) d + j d, j = 0..k; those before
                // the start are the ring's zeros.
                for (o, (wo, b)) in y
                    .iter_mut()
                    .zip(weight.chunks_exact(k * n_in).zip(bias.iter()))
                {
                    let mut acc = *b;
                    for j in 0..k {
                        let back = ((k - 1 - j) * d) as u64;
                        let r = ((u + span as u64 - back) % span as u64) as usize;
                        acc += dot(
                            &wo[j * n_in..(j + 1) * n_in],
                            &ring[r * n_in..(r + 1) * n_in],
                        );
                    }
                    *o = acc;
                }
                true
            }
            Layer::Relu { .. } => {
                for (o, &v) in y.iter_mut().zip(x) {
                    *o = v.max(0.0);
                }
                true
            }
            Layer::Norm { dim, gain, bias } => {
                let n = *dim as f32;
                let mean = x.iter().sum::<f32>() / n;
                let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / n;
                let inv = 1.0 / (var + LAYERNORM_EPS).sqrt();
                for ((o, &v), (g, b)) in y.iter_mut().zip(x).zip(gain.iter().zip(bias.iter())) {
                    *o = (v - mean) * inv * g + b;
                }
                true
            }
            Layer::Gru {
                hidden,
                w_ih,
                w_hh,
                b_ih,
                b_hh,
                h,
                gi,
                gh,
                ..
            } => {
                let hn = *hidden;
                matvec(w_ih, b_ih, x, gi);
                matvec(w_hh, b_hh, h, gh);
                for i in 0..hn {
                    let r = sigmoid(gi[i] + gh[i]);
                    let z = sigmoid(gi[hn + i] + gh[hn + i]);
                    let n = (gi[2 * hn + i] + r * gh[2 * hn + i]).tanh();
                    h[i] = (1.0 - z) * n + z * h[i];
                }
                y.copy_from_slice(h);
                true
            }
            Layer::Linear { weight, bias, .. } => {
                matvec(weight, bias, x, y);
                true
            }
        }
    }
}

/// A loaded acoustic model, ready to run from the start of a stream.
#[derive(Debug, Clone)]
pub struct Network {
    name: String,
    decoder: DecoderConfig,
    input: Input,
    input_dim: usize,
    classes: Vec<Phone>,
    mean: Vec<f32>,
    inv_std: Vec<f32>,
    layers: Vec<Layer>,
    right_context: usize,
    a: Vec<f32>,
    b: Vec<f32>,
    zeros: Vec<f32>,
    trained: serde_json::Value,
    frames_in: u64,
    frames_out: u64,
}

/// The raw floats of a weights file and where they came from, for [`Network`]'s checks.
struct Weights<'a> {
    floats: &'a [f32],
    json: &'a Path,
}

impl Weights<'_> {
    fn take(
        &self,
        layer: usize,
        desc: &LayerDesc,
        param: &str,
        shape: &[usize],
    ) -> Result<Vec<f32>, Error> {
        let invalid = |message: String| Error::Invalid {
            path: self.json.to_path_buf(),
            message: format!("layer {layer} ({}): {message}", desc.kind),
        };
        let p = desc
            .params
            .get(param)
            .ok_or_else(|| invalid(format!("no parameter '{param}'")))?;
        if p.shape != shape {
            return Err(invalid(format!(
                "parameter '{param}' has shape {:?}; its layer needs {shape:?}",
                p.shape
            )));
        }
        // A layer's sizes are bounded (MAX_DIM, MAX_KERNEL): the product cannot overflow.
        let len: usize = shape.iter().product();
        let end = p
            .offset
            .checked_add(len)
            .filter(|&e| e <= self.floats.len());
        match end {
            Some(end) => Ok(self.floats[p.offset..end].to_vec()),
            None => Err(invalid(format!(
                "parameter '{param}' ({len} floats at offset {}) runs past the end of the \
                 weights file ({} floats)",
                p.offset,
                self.floats.len()
            ))),
        }
    }
}

fn read(path: &Path, what: &'static str) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|source| {
        if source.kind() == std::io::ErrorKind::NotFound {
            Error::Missing {
                path: path.to_path_buf(),
                what,
            }
        } else {
            Error::Io {
                path: path.to_path_buf(),
                source,
            }
        }
    })
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl Network {
    /// Loads `NAME.json` and the weights file it names (beside it), checking the weights'
    /// SHA-256, every shape, and that the front end is the one implemented here.
    pub fn load(json: &Path) -> Result<Network, Error> {
        let text = read(json, "an acoustic model description, NAME.json")?;
        Network::from_bytes(json, &text, |bin| {
            read(bin, "the model's weights, little-endian f32")
        })
    }

    /// A model from the text of its description (`json` names it in messages and is where
    /// the weights file is looked for beside) and `weights`, which reads the weights file the
    /// description names. Every check of [`Network::load`] is made.
    pub fn from_bytes(
        json: &Path,
        text: &[u8],
        weights: impl FnOnce(&Path) -> Result<Vec<u8>, Error>,
    ) -> Result<Network, Error> {
        let desc: ModelDesc = serde_json::from_slice(text).map_err(|e| Error::Json {
            path: json.to_path_buf(),
            message: e.to_string(),
        })?;
        let invalid = |message: String| Error::Invalid {
            path: json.to_path_buf(),
            message,
        };
        if desc.format != FORMAT {
            return Err(invalid(format!("format '{}', not '{FORMAT}'", desc.format)));
        }
        let (input, input_dim) = match &desc.front_end {
            FrontEndDesc::Mel(fe) => {
                let same = fe.sample_rate == frontend::SAMPLE_RATE
                    && fe.window == frontend::WINDOW
                    && fe.hop == frontend::HOP
                    && fe.n_fft == frontend::N_FFT
                    && fe.n_mels == N_MELS
                    && fe.f_min == frontend::F_MIN
                    && fe.f_max == frontend::F_MAX
                    && fe.log_floor == frontend::LOG_FLOOR;
                if !same {
                    return Err(invalid(
                        "its front_end is not the one implemented here (16000 Hz, window 400, \
                         hop 160, n_fft 512, 40 mels, 20-7600 Hz, log floor 1e-10)"
                            .into(),
                    ));
                }
                (Input::LogMel, N_MELS)
            }
            FrontEndDesc::Whisper(w) => {
                if w.kind != WHISPER_KIND {
                    return Err(invalid(format!(
                        "front_end kind '{}', not '{WHISPER_KIND}'",
                        w.kind
                    )));
                }
                if w.dim == 0 || w.dim > MAX_DIM {
                    return Err(invalid(format!("front_end dim {} (1 to {MAX_DIM})", w.dim)));
                }
                (
                    Input::Whisper(WhisperFront {
                        model: w.model.clone(),
                        window: w.window,
                        hop: w.hop,
                        lookahead: w.lookahead,
                        layers: w.layers,
                        dim: w.dim,
                    }),
                    w.dim,
                )
            }
        };
        let mut classes = Vec::with_capacity(desc.classes.len());
        for (i, c) in desc.classes.iter().enumerate() {
            let p = Phone::from_arpabet(c)
                .filter(|p| p.name() == c.as_str())
                .ok_or_else(|| {
                    invalid(format!(
                        "class {i} is '{c}', not one of xsheet's phones (lower-case ARPAbet)"
                    ))
                })?;
            if classes.contains(&p) {
                return Err(invalid(format!("class '{c}' is listed twice")));
            }
            classes.push(p);
        }
        if classes.is_empty() {
            return Err(invalid("no classes".into()));
        }
        if desc.mean.len() != input_dim || desc.std.len() != input_dim {
            return Err(invalid(format!(
                "mean and std must have {input_dim} values each, not {} and {}",
                desc.mean.len(),
                desc.std.len()
            )));
        }
        if let Some(i) = (0..input_dim)
            .find(|&i| !(desc.mean[i].is_finite() && desc.std[i].is_finite() && desc.std[i] > 0.0))
        {
            return Err(invalid(format!(
                "input {i}: mean {} and std {} (a positive, finite std is needed)",
                desc.mean[i], desc.std[i]
            )));
        }
        if desc.weights_file.contains('/') || desc.weights_file.contains('\\') {
            return Err(invalid(format!(
                "weights_file '{}' must be a file name beside the description",
                desc.weights_file
            )));
        }
        let bin_path = json
            .parent()
            .unwrap_or(Path::new("."))
            .join(&desc.weights_file);
        let bytes = weights(&bin_path)?;
        let found = hex(&Sha256::digest(&bytes));
        if !found.eq_ignore_ascii_case(desc.weights_sha256.trim()) {
            return Err(Error::Checksum {
                path: bin_path,
                json: json.to_path_buf(),
                expected: desc.weights_sha256.clone(),
                found,
            });
        }
        if bytes.len() % 4 != 0 {
            return Err(Error::Invalid {
                path: bin_path,
                message: format!("{} bytes: not a whole number of f32", bytes.len()),
            });
        }
        let floats: Vec<f32> = bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        if let Some(i) = floats.iter().position(|v| !v.is_finite()) {
            return Err(Error::Invalid {
                path: bin_path,
                message: format!("float {i} is {} (weights must be finite)", floats[i]),
            });
        }
        let weights = Weights {
            floats: &floats,
            json,
        };
        let mut layers = Vec::with_capacity(desc.layers.len());
        let mut dim = input_dim;
        for (i, l) in desc.layers.iter().enumerate() {
            let need = |field: Option<usize>, name: &str| {
                let most = if matches!(name, "kernel" | "dilation") {
                    MAX_KERNEL
                } else {
                    MAX_DIM
                };
                field.filter(|&v| v > 0 && v <= most).ok_or_else(|| {
                    invalid(format!(
                        "layer {i} ({}): '{name}' must be given, an integer from 1 to {most}",
                        l.kind
                    ))
                })
            };
            let layer = match l.kind.as_str() {
                "conv1d" => {
                    let (input, out, kernel) = (
                        need(l.input, "in")?,
                        need(l.out, "out")?,
                        need(l.kernel, "kernel")?,
                    );
                    let dilation = need(l.dilation.or(Some(1)), "dilation")?;
                    let right = l.right.unwrap_or(0);
                    if right > (kernel - 1) * dilation {
                        return Err(invalid(format!(
                            "layer {i} (conv1d): right context {right} is more than the \
                             kernel spans ((kernel - 1) * dilation = {})",
                            (kernel - 1) * dilation
                        )));
                    }
                    let w = weights.take(i, l, "weight", &[out, input, kernel])?;
                    let mut weight = vec![0.0; w.len()];
                    for o in 0..out {
                        for c in 0..input {
                            for j in 0..kernel {
                                weight[(o * kernel + j) * input + c] =
                                    w[(o * input + c) * kernel + j];
                            }
                        }
                    }
                    let span = (kernel - 1) * dilation + 1;
                    Layer::Conv {
                        input,
                        out,
                        kernel,
                        dilation,
                        right,
                        weight,
                        bias: weights.take(i, l, "bias", &[out])?,
                        ring: vec![0.0; span * input],
                        seen: 0,
                    }
                }
                "relu" => Layer::Relu { dim },
                "layernorm" => {
                    let d = need(l.dim, "dim")?;
                    Layer::Norm {
                        dim: d,
                        gain: weights.take(i, l, "gain", &[d])?,
                        bias: weights.take(i, l, "bias", &[d])?,
                    }
                }
                "gru" => {
                    let (input, hidden) = (need(l.input, "in")?, need(l.hidden, "hidden")?);
                    Layer::Gru {
                        input,
                        hidden,
                        w_ih: weights.take(i, l, "w_ih", &[3 * hidden, input])?,
                        w_hh: weights.take(i, l, "w_hh", &[3 * hidden, hidden])?,
                        b_ih: weights.take(i, l, "b_ih", &[3 * hidden])?,
                        b_hh: weights.take(i, l, "b_hh", &[3 * hidden])?,
                        h: vec![0.0; hidden],
                        gi: vec![0.0; 3 * hidden],
                        gh: vec![0.0; 3 * hidden],
                    }
                }
                "linear" => {
                    let (input, out) = (need(l.input, "in")?, need(l.out, "out")?);
                    Layer::Linear {
                        input,
                        out,
                        weight: weights.take(i, l, "weight", &[out, input])?,
                        bias: weights.take(i, l, "bias", &[out])?,
                    }
                }
                other => {
                    return Err(invalid(format!(
                        "layer {i}: unknown type '{other}' (known: conv1d, relu, layernorm, gru, \
                         linear)"
                    )))
                }
            };
            let (lin, lout) = layer.dims();
            if lin != dim {
                return Err(invalid(format!(
                    "layer {i} ({}) takes {lin} values per frame, but {} gives {dim}",
                    l.kind,
                    if i == 0 {
                        "the front end".to_string()
                    } else {
                        format!("layer {}", i - 1)
                    }
                )));
            }
            dim = lout;
            layers.push(layer);
        }
        if dim != classes.len() {
            return Err(invalid(format!(
                "the last layer gives {dim} values per frame, but there are {} classes",
                classes.len()
            )));
        }
        let right_context: usize = layers.iter().map(Layer::right).sum();
        if right_context != desc.right_context {
            return Err(invalid(format!(
                "right_context says {}, but the layers' right contexts add up to {right_context}",
                desc.right_context
            )));
        }
        if right_context > MAX_RIGHT_CONTEXT {
            return Err(invalid(format!(
                "right context {right_context} frames is more than {MAX_RIGHT_CONTEXT} (the \
                 lookahead would pass 50 ms)"
            )));
        }
        let widest = layers
            .iter()
            .map(|l| {
                let (a, b) = l.dims();
                a.max(b)
            })
            .max()
            .unwrap_or(input_dim)
            .max(input_dim);
        let mut decoder = DecoderConfig::default();
        if let Some(d) = &desc.decoder {
            decoder.lag = d.lag.unwrap_or(decoder.lag);
            decoder.min_frames = d.min.unwrap_or(decoder.min_frames);
            decoder.switch_penalty = d.penalty.unwrap_or(decoder.switch_penalty);
            decoder.scale = d.scale.unwrap_or(decoder.scale);
            crate::decoder::Decoder::new(&classes, decoder)
                .map_err(|e| invalid(format!("its decoder settings: {e}")))?;
        }
        Ok(Network {
            name: desc.name,
            decoder,
            input,
            input_dim,
            classes,
            inv_std: desc.std.iter().map(|s| 1.0 / s).collect(),
            mean: desc.mean,
            layers,
            right_context,
            a: vec![0.0; widest],
            b: vec![0.0; widest],
            zeros: vec![0.0; widest],
            trained: desc.trained,
            frames_in: 0,
            frames_out: 0,
        })
    }

    /// The model's name (from its description).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The decoder settings the model file asks for (the decoder's defaults where it is
    /// silent).
    pub fn decoder_config(&self) -> DecoderConfig {
        self.decoder
    }

    /// What its input frames are.
    pub fn input(&self) -> &Input {
        &self.input
    }

    /// Values per input frame.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// The phones its outputs stand for, in output order.
    pub fn classes(&self) -> &[Phone] {
        &self.classes
    }

    /// Frames of right context R: frame `t`'s logits need the features of frame `t + R`.
    pub fn right_context(&self) -> usize {
        self.right_context
    }

    /// The description's provenance block (`trained`), as written.
    pub fn provenance(&self) -> &serde_json::Value {
        &self.trained
    }

    /// Back to the start of a stream (zero history, zero GRU state).
    pub fn reset(&mut self) {
        self.layers.iter_mut().for_each(Layer::reset);
        self.frames_in = 0;
        self.frames_out = 0;
    }

    /// Frames whose logits have come out.
    pub fn frames_out(&self) -> u64 {
        self.frames_out
    }

    /// One input frame (unnormalised, as the front end gives it: [`Network::input_dim`]
    /// values; missing ones read as the mean) in; `logits` is called with the logits of the
    /// frame `R` before it, once there is one.
    pub fn push(&mut self, features: &[f32], logits: impl FnMut(&[f32])) {
        self.a[..self.input_dim].fill(0.0);
        for ((a, &x), (m, s)) in self
            .a
            .iter_mut()
            .zip(features)
            .zip(self.mean.iter().zip(&self.inv_std))
        {
            *a = (x - m) * s;
        }
        self.frames_in += 1;
        self.run_from(0, logits);
    }

    /// The input has ended: the logits of the last R frames come out, each conv1d's right
    /// context past the end read as zeros.
    pub fn finish(&mut self, mut logits: impl FnMut(&[f32])) {
        for i in 0..self.layers.len() {
            for _ in 0..self.layers[i].right() {
                let n = self.layers[i].dims().0;
                self.a[..n].copy_from_slice(&self.zeros[..n]);
                self.run_from(i, &mut logits);
            }
        }
    }

    /// Runs `self.a` (the input of layer `start`) through the layers from `start`.
    fn run_from(&mut self, start: usize, mut logits: impl FnMut(&[f32])) {
        let mut dim = self.layers.get(start).map_or(0, |l| l.dims().0);
        for layer in &mut self.layers[start..] {
            let (lin, lout) = layer.dims();
            debug_assert_eq!(lin, dim);
            if !layer.step(&self.a[..lin], &mut self.b[..lout]) {
                return;
            }
            std::mem::swap(&mut self.a, &mut self.b);
            dim = lout;
        }
        self.frames_out += 1;
        logits(&self.a[..dim]);
    }
}
