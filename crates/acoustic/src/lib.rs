//! Streaming ears: a small acoustic model, trained in this repository (`tools/train`), run frame
//! by frame in Rust.
//!
//! ```text
//! 16 kHz ──▶ FrontEnd ──log-mel / 10 ms──▶ Network ──logits, R frames later──▶ Decoder ──▶ phones
//!            (25 ms Hann,                  (conv1d, relu, layernorm,          (phone loop, fixed-
//!             512 FFT, 40 mels)             gru, linear; ring buffers)          lag Viterbi)
//! ```
//!
//! [`AcousticSource`] is a [`StreamingSource`](xsheet_core::StreamingSource)
//! (`xsheet live --recognizer acoustic`); [`AcousticRecognizer`] runs the same over a whole
//! recording as a [`PhonemeSource`](xsheet_core::PhonemeSource)
//! (`xsheet cuts --recognizer acoustic`). The model files and the front end follow the contract
//! in `docs/ACOUSTIC.md`: `models/acoustic/NAME.json` and `NAME.bin`. The delay a phone's
//! commitment adds is [`AcousticSource::commit_delay`]: (lag + R) × 10 ms + 17.5 ms.
//! Nothing is allocated per frame once a source is made.
//!
//! [`encoder`] is Whisper's encoder in Rust, on a sliding window (the probes' front end), with its
//! weights from the installed Whisper model (`xsheet-whisper-model`): no whisper.cpp, no
//! PocketSphinx.

pub mod decoder;
pub mod encoder;
pub mod error;
pub mod find;
pub mod frontend;
mod gemm;
pub mod network;
pub mod source;

pub use decoder::{Decoder, DecoderConfig};
pub use error::Error;
pub use find::{
    find_model, is_acoustic, model_dirs, model_for_delay, model_names, source_by_name, Spec,
    DEFAULT_MODEL, LONG_DELAY, SHORT_DELAY, SHORT_DELAY_MODEL,
};
pub use frontend::FrontEnd;
pub use network::{Input, Network, WhisperFront};
pub use source::{AcousticRecognizer, AcousticSource};
