//! What a model file says: the description's types as read from `NAME.json`, the limits
//! they are checked against, and the input they name.

use serde::Deserialize;

/// The format name in a model description.
pub const FORMAT: &str = "xsheet-acoustic-1";

/// The most right context a model may have, in frames (R × 10 ms + 12.5 ms ≤ 50 ms).
pub const MAX_RIGHT_CONTEXT: usize = 3;

/// The largest width a layer may have (values per frame).
pub(super) const MAX_DIM: usize = 1 << 14;

/// The largest kernel, and the largest dilation, of a conv1d.
pub(super) const MAX_KERNEL: usize = 64;

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum FrontEndDesc {
    Whisper(WhisperDesc),
    Mel(MelDesc),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WhisperDesc {
    pub(super) kind: String,
    pub(super) model: String,
    pub(super) window: usize,
    pub(super) hop: usize,
    pub(super) lookahead: usize,
    pub(super) layers: usize,
    pub(super) dim: usize,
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
pub(super) struct MelDesc {
    pub(super) sample_rate: u32,
    pub(super) window: usize,
    pub(super) hop: usize,
    pub(super) n_fft: usize,
    pub(super) n_mels: usize,
    pub(super) f_min: f64,
    pub(super) f_max: f64,
    pub(super) log_floor: f64,
}

#[derive(Deserialize)]
pub(super) struct ParamDesc {
    pub(super) offset: usize,
    pub(super) shape: Vec<usize>,
}

#[derive(Deserialize)]
pub(super) struct LayerDesc {
    #[serde(rename = "type")]
    pub(super) kind: String,
    #[serde(rename = "in")]
    pub(super) input: Option<usize>,
    pub(super) out: Option<usize>,
    pub(super) kernel: Option<usize>,
    pub(super) dilation: Option<usize>,
    pub(super) right: Option<usize>,
    pub(super) dim: Option<usize>,
    pub(super) hidden: Option<usize>,
    #[serde(default)]
    pub(super) params: std::collections::BTreeMap<String, ParamDesc>,
}

#[derive(Deserialize)]
pub(super) struct ModelDesc {
    pub(super) format: String,
    pub(super) name: String,
    pub(super) classes: Vec<String>,
    pub(super) front_end: FrontEndDesc,
    pub(super) mean: Vec<f32>,
    pub(super) std: Vec<f32>,
    pub(super) right_context: usize,
    pub(super) layers: Vec<LayerDesc>,
    pub(super) weights_file: String,
    pub(super) weights_sha256: String,
    #[serde(default)]
    pub(super) trained: serde_json::Value,
    /// The decoder settings the model was made for (any left out are the decoder's defaults).
    #[serde(default)]
    pub(super) decoder: Option<DecoderDesc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DecoderDesc {
    pub(super) lag: Option<usize>,
    pub(super) min: Option<usize>,
    pub(super) penalty: Option<f32>,
    pub(super) scale: Option<f32>,
}
