//! The small core that every stage of xsheet shares: phones and phone sets, keyframes and the
//! phone→keyframe table, cuts, frames, and the one error type.
//!
//! The data flows one way through the stages built on it: capture → cuts → rules → frames → sinks.

pub mod audio;
pub mod cut;
pub mod error;
pub mod frame;
pub mod fs;
pub mod keymap;
pub mod models;
pub mod phone;
pub mod phoneset;
pub mod source;
pub mod streaming;
pub mod words;

pub use cut::{Alphabet, Cuts, Emotion, EmotionScope, PhoneCut, WordCut, TIME_EPSILON};
pub use error::{Error, Location, Result};
pub use frame::{
    strip_image, Animation, Eyes, Frame, Image, Keys, PhoneRecord, WordRecord, STRIP_LEN,
};
pub use keymap::{Key, KeyMap, KeySpec};
pub use models::models_dir;
pub use phone::{Manner, Phone};
pub use phoneset::{LabelSpan, MapOptions, Mapped, Mapping, Warning};
pub use source::{Audio, Heard, PhonemeSource, Transcriber, Utterance};
pub use streaming::StreamingSource;
