//! Loading a model file: the description parsed and checked piece by piece, the weights read
//! and checked against their SHA-256, and each layer built.

use std::path::Path;

use sha2::{Digest, Sha256};
use xsheet_core::Phone;

use super::desc::{
    DecoderDesc, FrontEndDesc, Input, LayerDesc, ModelDesc, WhisperFront, FORMAT, MAX_DIM,
    MAX_KERNEL, MAX_RIGHT_CONTEXT, WHISPER_KIND,
};
use super::layer::Layer;
use super::Network;
use crate::decoder::DecoderConfig;
use crate::error::Error;
use crate::frontend::{self, N_MELS};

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
        let desc = parse_desc(json, text)?;
        let (input, input_dim) = front_end(json, &desc.front_end)?;
        let classes = classes(json, &desc.classes)?;
        check_norm(json, &desc, input_dim)?;
        let floats = load_weights(json, &desc, weights)?;
        let weights = Weights {
            floats: &floats,
            json,
        };
        let layers = build_layers(&desc.layers, input_dim, &weights)?;
        let right_context = check_stack(json, &desc, &layers, input_dim, classes.len())?;
        let widest = widest(&layers, input_dim);
        let decoder = decoder_settings(json, desc.decoder.as_ref(), &classes)?;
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
}

/// An error in the description `json`.
fn invalid(json: &Path, message: String) -> Error {
    Error::Invalid {
        path: json.to_path_buf(),
        message,
    }
}

/// The description, in the format read here.
fn parse_desc(json: &Path, text: &[u8]) -> Result<ModelDesc, Error> {
    let desc: ModelDesc = serde_json::from_slice(text).map_err(|e| Error::Json {
        path: json.to_path_buf(),
        message: e.to_string(),
    })?;
    if desc.format != FORMAT {
        return Err(invalid(
            json,
            format!("format '{}', not '{FORMAT}'", desc.format),
        ));
    }
    Ok(desc)
}

/// The model's input and its values per frame: the front end implemented here, or a Whisper
/// encoder.
fn front_end(json: &Path, front_end: &FrontEndDesc) -> Result<(Input, usize), Error> {
    Ok(match front_end {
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
                    json,
                    "its front_end is not the one implemented here (16000 Hz, window 400, \
                     hop 160, n_fft 512, 40 mels, 20-7600 Hz, log floor 1e-10)"
                        .into(),
                ));
            }
            (Input::LogMel, N_MELS)
        }
        FrontEndDesc::Whisper(w) => {
            if w.kind != WHISPER_KIND {
                return Err(invalid(
                    json,
                    format!("front_end kind '{}', not '{WHISPER_KIND}'", w.kind),
                ));
            }
            if w.dim == 0 || w.dim > MAX_DIM {
                return Err(invalid(
                    json,
                    format!("front_end dim {} (1 to {MAX_DIM})", w.dim),
                ));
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
    })
}

/// The phones the outputs stand for: xsheet's, each once, at least one.
fn classes(json: &Path, names: &[String]) -> Result<Vec<Phone>, Error> {
    let mut classes = Vec::with_capacity(names.len());
    for (i, c) in names.iter().enumerate() {
        let p = Phone::from_arpabet(c)
            .filter(|p| p.name() == c.as_str())
            .ok_or_else(|| {
                invalid(
                    json,
                    format!("class {i} is '{c}', not one of xsheet's phones (lower-case ARPAbet)"),
                )
            })?;
        if classes.contains(&p) {
            return Err(invalid(json, format!("class '{c}' is listed twice")));
        }
        classes.push(p);
    }
    if classes.is_empty() {
        return Err(invalid(json, "no classes".into()));
    }
    Ok(classes)
}

/// The input normalisation: a finite mean and a positive, finite std for each input value.
fn check_norm(json: &Path, desc: &ModelDesc, input_dim: usize) -> Result<(), Error> {
    if desc.mean.len() != input_dim || desc.std.len() != input_dim {
        return Err(invalid(
            json,
            format!(
                "mean and std must have {input_dim} values each, not {} and {}",
                desc.mean.len(),
                desc.std.len()
            ),
        ));
    }
    if let Some(i) = (0..input_dim)
        .find(|&i| !(desc.mean[i].is_finite() && desc.std[i].is_finite() && desc.std[i] > 0.0))
    {
        return Err(invalid(
            json,
            format!(
                "input {i}: mean {} and std {} (a positive, finite std is needed)",
                desc.mean[i], desc.std[i]
            ),
        ));
    }
    Ok(())
}

/// The weights file beside the description, read with `weights`: its SHA-256 the one the
/// description gives, a whole number of little-endian f32, every one finite.
fn load_weights(
    json: &Path,
    desc: &ModelDesc,
    weights: impl FnOnce(&Path) -> Result<Vec<u8>, Error>,
) -> Result<Vec<f32>, Error> {
    if desc.weights_file.contains('/') || desc.weights_file.contains('\\') {
        return Err(invalid(
            json,
            format!(
                "weights_file '{}' must be a file name beside the description",
                desc.weights_file
            ),
        ));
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
    Ok(floats)
}

/// The layers in order, each taking what the one before gives (the first, the front end's
/// `input_dim` values per frame).
fn build_layers(
    descs: &[LayerDesc],
    input_dim: usize,
    weights: &Weights<'_>,
) -> Result<Vec<Layer>, Error> {
    let mut layers = Vec::with_capacity(descs.len());
    let mut dim = input_dim;
    for (i, desc) in descs.iter().enumerate() {
        let l = LayerIn { i, desc, weights };
        let layer = match desc.kind.as_str() {
            "conv1d" => conv1d(&l)?,
            "relu" => Layer::Relu { dim },
            "layernorm" => layernorm(&l)?,
            "gru" => gru(&l)?,
            "linear" => linear(&l)?,
            other => {
                return Err(l.invalid(format!(
                    "layer {i}: unknown type '{other}' (known: conv1d, relu, layernorm, gru, \
                     linear)"
                )))
            }
        };
        let (lin, lout) = layer.dims();
        if lin != dim {
            return Err(l.invalid(format!(
                "layer {i} ({}) takes {lin} values per frame, but {} gives {dim}",
                desc.kind,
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
    Ok(layers)
}

/// Layer `i`'s description, with the weights its parameters are taken from.
struct LayerIn<'a> {
    i: usize,
    desc: &'a LayerDesc,
    weights: &'a Weights<'a>,
}

impl LayerIn<'_> {
    fn invalid(&self, message: String) -> Error {
        invalid(self.weights.json, message)
    }

    /// A size the layer must give: from 1 to [`MAX_KERNEL`] for a kernel or a dilation, to
    /// [`MAX_DIM`] for a width.
    fn need(&self, field: Option<usize>, name: &str) -> Result<usize, Error> {
        let most = if matches!(name, "kernel" | "dilation") {
            MAX_KERNEL
        } else {
            MAX_DIM
        };
        field.filter(|&v| v > 0 && v <= most).ok_or_else(|| {
            self.invalid(format!(
                "layer {} ({}): '{name}' must be given, an integer from 1 to {most}",
                self.i, self.desc.kind
            ))
        })
    }

    /// A parameter of the layer's, of the shape given.
    fn take(&self, param: &str, shape: &[usize]) -> Result<Vec<f32>, Error> {
        self.weights.take(self.i, self.desc, param, shape)
    }
}

fn conv1d(l: &LayerIn<'_>) -> Result<Layer, Error> {
    let d = l.desc;
    let (input, out, kernel) = (
        l.need(d.input, "in")?,
        l.need(d.out, "out")?,
        l.need(d.kernel, "kernel")?,
    );
    let dilation = l.need(d.dilation.or(Some(1)), "dilation")?;
    let right = d.right.unwrap_or(0);
    if right > (kernel - 1) * dilation {
        return Err(l.invalid(format!(
            "layer {} (conv1d): right context {right} is more than the kernel spans \
             ((kernel - 1) * dilation = {})",
            l.i,
            (kernel - 1) * dilation
        )));
    }
    let w = l.take("weight", &[out, input, kernel])?;
    let mut weight = vec![0.0; w.len()];
    for o in 0..out {
        for c in 0..input {
            for j in 0..kernel {
                weight[(o * kernel + j) * input + c] = w[(o * input + c) * kernel + j];
            }
        }
    }
    let span = (kernel - 1) * dilation + 1;
    Ok(Layer::Conv {
        input,
        out,
        kernel,
        dilation,
        right,
        weight,
        bias: l.take("bias", &[out])?,
        ring: vec![0.0; span * input],
        seen: 0,
    })
}

fn layernorm(l: &LayerIn<'_>) -> Result<Layer, Error> {
    let d = l.need(l.desc.dim, "dim")?;
    Ok(Layer::Norm {
        dim: d,
        gain: l.take("gain", &[d])?,
        bias: l.take("bias", &[d])?,
    })
}

fn gru(l: &LayerIn<'_>) -> Result<Layer, Error> {
    let (input, hidden) = (
        l.need(l.desc.input, "in")?,
        l.need(l.desc.hidden, "hidden")?,
    );
    Ok(Layer::Gru {
        input,
        hidden,
        w_ih: l.take("w_ih", &[3 * hidden, input])?,
        w_hh: l.take("w_hh", &[3 * hidden, hidden])?,
        b_ih: l.take("b_ih", &[3 * hidden])?,
        b_hh: l.take("b_hh", &[3 * hidden])?,
        h: vec![0.0; hidden],
        gi: vec![0.0; 3 * hidden],
        gh: vec![0.0; 3 * hidden],
    })
}

fn linear(l: &LayerIn<'_>) -> Result<Layer, Error> {
    let (input, out) = (l.need(l.desc.input, "in")?, l.need(l.desc.out, "out")?);
    Ok(Layer::Linear {
        input,
        out,
        weight: l.take("weight", &[out, input])?,
        bias: l.take("bias", &[out])?,
    })
}

/// The stack as a whole: one output per class, and the right context the description gives,
/// at most [`MAX_RIGHT_CONTEXT`]. Returns the right context.
fn check_stack(
    json: &Path,
    desc: &ModelDesc,
    layers: &[Layer],
    input_dim: usize,
    classes: usize,
) -> Result<usize, Error> {
    let dim = layers.last().map_or(input_dim, |l| l.dims().1);
    if dim != classes {
        return Err(invalid(
            json,
            format!("the last layer gives {dim} values per frame, but there are {classes} classes"),
        ));
    }
    let right_context: usize = layers.iter().map(Layer::right).sum();
    if right_context != desc.right_context {
        return Err(invalid(
            json,
            format!(
                "right_context says {}, but the layers' right contexts add up to {right_context}",
                desc.right_context
            ),
        ));
    }
    if right_context > MAX_RIGHT_CONTEXT {
        return Err(invalid(
            json,
            format!(
                "right context {right_context} frames is more than {MAX_RIGHT_CONTEXT} (the \
                 lookahead would pass 50 ms)"
            ),
        ));
    }
    Ok(right_context)
}

/// The widest frame anywhere in the stack, its input included.
fn widest(layers: &[Layer], input_dim: usize) -> usize {
    layers
        .iter()
        .map(|l| {
            let (a, b) = l.dims();
            a.max(b)
        })
        .max()
        .unwrap_or(input_dim)
        .max(input_dim)
}

/// The decoder settings the model was made for (the decoder's defaults where it is silent),
/// checked by making a decoder for its classes.
fn decoder_settings(
    json: &Path,
    desc: Option<&DecoderDesc>,
    classes: &[Phone],
) -> Result<DecoderConfig, Error> {
    let mut decoder = DecoderConfig::default();
    if let Some(d) = desc {
        decoder.lag = d.lag.unwrap_or(decoder.lag);
        decoder.min_frames = d.min.unwrap_or(decoder.min_frames);
        decoder.switch_penalty = d.penalty.unwrap_or(decoder.switch_penalty);
        decoder.scale = d.scale.unwrap_or(decoder.scale);
        crate::decoder::Decoder::new(classes, decoder)
            .map_err(|e| invalid(json, format!("its decoder settings: {e}")))?;
    }
    Ok(decoder)
}
