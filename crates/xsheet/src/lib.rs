//! # xsheet
//!
//! Keyframe lip-sync for natural voice, after W. Pechter, *Synchronizing Keyframe Facial
//! Animation to Multiple Text-to-Speech Engines and Natural Voice with Fast Response Time*
//! (Dartmouth, 2004). Phoneme cuts go in; a mouth animation on 8 keyframes and their strips of
//! in-betweens comes out, at any fps, synchronised to the audio.
//!
//! The data flows one way, one crate per stage, all re-exported here. Without default features
//! only pure Rust is built (the first rows); each backend is a Cargo feature:
//!
//! | stage | module | feature | what it does |
//! |---|---|---|---|
//! | types | [`core`] | | phones, phone sets, keyframes, cuts, frames, the source traits, the one [`Error`] |
//! | audio in | [`decode`] | | WAV and Ogg in, any rate, depth and channel count, resampled to 16 kHz |
//! | cuts | [`cuts`] | | read and write TextGrid, TIMIT, HTK, Festival, MBROLA, Sphinx, JSON, TSV |
//! | rules | [`rules`] | | the X-sheet, the master structure and the one streaming rule engine |
//! | frames out | [`export`] | | JSON, X-sheets, TSV, Rhubarb-compatible cues, Moho `.dat` |
//! | avatars, pictures | [`avatar`], [`render`] | | avatar packages; frames drawn to PNGs, sheets, GIF, APNG, video |
//! | phoneme cuts | `pocketsphinx` | `pocketsphinx` | forced alignment and recognition (PocketSphinx), files, external programs |
//! | words | `whisper`, `whisper_model` | `whisper` | Whisper's words (whisper.cpp); its model files (pure Rust) |
//! | streaming ears | `acoustic` | `acoustic` | the acoustic models trained here, over Whisper's encoder in Rust |
//! | speech | `tts` | `tts` | eSpeak NG, Festival and Piper, with their phone timings |
//! | devices | `device` | `device` | audio capture and playback (cpal) |
//! | pipelines | `pipeline` | `pipeline` | sync, live and eval as library calls; the recogniser registry |
//! | services | `view`, `chat`, `rhubarb` | `view`, `chat`, `rhubarb` | the live view, the chat, the Rhubarb drop-in |
//!
//! ## From cuts to frames
//!
//! Read cuts in any supported format, run the rules, and look at the frames:
//!
//! ```
//! use xsheet::{cuts, rules, Key};
//!
//! // "I love you": start, end and phone, one per line (our TSV cut format).
//! let text = "start\tend\tphone\n\
//!             0.0000\t0.1333\tay\n\
//!             0.1333\t0.2333\tl\n\
//!             0.2333\t0.4000\tah\n\
//!             0.4000\t0.4667\tv\n\
//!             0.4667\t0.5333\ty\n\
//!             0.5333\t0.7333\tuw\n";
//! let read = cuts::read_str(cuts::reader_for(Some("tsv"), None, text)?, text, &Default::default())?;
//! let animation = rules::animate(&read.cuts, &rules::Config::default())?;
//!
//! // round(0.7333 s × 30 fps) frames, each showing a strip position between two keys.
//! assert_eq!(animation.frames.len(), 22);
//! let keys: Vec<u8> = animation.phones.iter().map(|p| p.keys.first().get()).collect();
//! assert_eq!(keys, [8, 7, 5, 4, 3, 6]); // thesis Table 6.1
//! // "ay" has 4 frames, enough to show both of its keys (8, then 3).
//! assert_eq!(animation.phones[0].keys.to_string(), "8>3");
//! let first = animation.frames[0];
//! assert_eq!((first.from, first.offset), (Key::new(8).unwrap(), 0));
//! # Ok::<(), xsheet::Error>(())
//! ```
//!
//! ## Choosing the rules, the rounding and the fps
//!
//! Every rule of METHOD.md section 6 can be switched off; `simple` is the thesis's chapter 6.
//!
//! ```
//! use xsheet::rules::{animate, Config, Rounding, Rules};
//! use xsheet::{Cuts, Phone, PhoneCut};
//!
//! // "hit tom": the two t's share keyframe 2, so the first keeps one frame (6.4).
//! let mut t = 0.0;
//! let phones = [("hh", 2), ("ih", 3), ("t", 3), ("t", 2), ("aa", 5), ("m", 3)]
//!     .iter()
//!     .map(|&(p, n)| {
//!         let cut = PhoneCut::new(Phone::from_arpabet(p).unwrap(), t, t + n as f64 / 30.0);
//!         t += n as f64 / 30.0;
//!         cut
//!     })
//!     .collect();
//! let cuts = Cuts { phones, ..Cuts::default() };
//!
//! let all = animate(&cuts, &Config::default())?;
//! let frames: Vec<u32> = all.phones.iter().map(|p| p.frames).collect();
//! assert_eq!(frames, [2, 3, 1, 4, 5, 3]);
//!
//! let simple = Config { rules: Rules::simple(), ..Config::default() };
//! let frames: Vec<u32> = animate(&cuts, &simple)?.phones.iter().map(|p| p.frames).collect();
//! assert_eq!(frames, [2, 3, 3, 2, 5, 3]);
//!
//! // The thesis's per-phone rounding, at 24 fps.
//! let thesis = Config { fps: 24.0, rounding: Rounding::Thesis, ..Config::default() };
//! assert!(animate(&cuts, &thesis)?.frames.len() >= 1);
//! # Ok::<(), xsheet::Error>(())
//! ```
//!
//! ## Streaming
//!
//! Batch [`rules::animate`] is the streaming [`rules::Engine`] fed a whole utterance and flushed.
//! Fed one cut at a time, the engine emits each frame as soon as its rules are decided, two phones
//! behind the newest cut:
//!
//! ```
//! use xsheet::rules::{Config, Engine, Event};
//! use xsheet::{Phone, PhoneCut};
//!
//! let mut engine = Engine::new(Config::default())?;
//! assert_eq!(engine.lookahead_phones(), 2);
//! let mut frames = 0;
//! let mut sink = |e: Event| if let Event::Frame(_) = e { frames += 1 };
//! engine.push_phone(PhoneCut::new(Phone::Pau, 0.0, 0.3), &mut sink)?;
//! engine.push_phone(PhoneCut::new(Phone::M, 0.3, 0.4), &mut sink)?;
//! engine.push_phone(PhoneCut::new(Phone::Aa, 0.4, 0.6), &mut sink)?;
//! // The pause is out: its frames no longer depend on anything to come.
//! engine.finish(&mut sink)?;
//! assert_eq!(frames, 18);
//! # Ok::<(), xsheet::Error>(())
//! ```
//!
//! ## From a recording
//!
//! With a transcript the phones are force-aligned; without, they are recognised:
//!
//! ```
//! # #[cfg(feature = "pocketsphinx")] {
//! use xsheet::pocketsphinx::{PocketSphinx, Recognizer};
//! use xsheet::{Audio, PhonemeSource};
//!
//! let audio = xsheet::decode::read_all_16k("../../fixtures/love.wav")?;
//! let samples = audio.quantized();
//! let mut sphinx = PocketSphinx::new(Recognizer::Words)?;
//! let cuts = sphinx.cuts(Audio { samples: &samples, path: None }, Some("I love <love> you."))?;
//! let words: Vec<&str> = cuts.words.iter().map(|w| w.word.as_str()).collect();
//! assert_eq!(words, ["I", "love", "you"]);
//! let animation = xsheet::rules::animate(&cuts, &Default::default())?;
//! assert!(animation.frames.iter().any(|f| f.emotion == Some(xsheet::Emotion::Love)));
//! # }
//! # Ok::<(), xsheet::Error>(())
//! ```
//!
//! ## Writing files
//!
//! ```
//! use xsheet::export::{exporter_for, ExportOptions};
//! use xsheet::rules::{animate, Config};
//! use xsheet::{Cuts, Phone, PhoneCut};
//!
//! let cuts = Cuts {
//!     phones: vec![PhoneCut::new(Phone::M, 0.0, 0.1), PhoneCut::new(Phone::Aa, 0.1, 0.4)],
//!     ..Cuts::default()
//! };
//! let animation = animate(&cuts, &Config::default())?;
//! let mut out = Vec::new();
//! exporter_for("rhubarb-tsv")?.write(&animation, &ExportOptions::default(), &mut out)?;
//! let text = String::from_utf8(out).unwrap();
//! assert!(text.starts_with("0.00\tA")); // lips together for the m
//! # Ok::<(), xsheet::Error>(())
//! ```

pub use xsheet_avatar as avatar;
pub use xsheet_core as core;
pub use xsheet_cuts as cuts;
pub use xsheet_decode as decode;
pub use xsheet_export as export;
pub use xsheet_render as render;
pub use xsheet_rules as rules;

#[cfg(feature = "acoustic")]
pub use xsheet_acoustic as acoustic;
#[cfg(feature = "chat")]
pub use xsheet_chat as chat;
#[cfg(feature = "device")]
pub use xsheet_device as device;
#[cfg(feature = "eval")]
pub use xsheet_eval as eval;
#[cfg(feature = "pipeline")]
pub use xsheet_pipeline as pipeline;
#[cfg(feature = "pocketsphinx")]
pub use xsheet_pocketsphinx as pocketsphinx;
#[cfg(feature = "rhubarb")]
pub use xsheet_rhubarb as rhubarb;
#[cfg(feature = "tts")]
pub use xsheet_tts as tts;
#[cfg(feature = "view")]
pub use xsheet_view as view;
#[cfg(feature = "whisper")]
pub use xsheet_whisper as whisper;
#[cfg(any(feature = "whisper", feature = "acoustic"))]
pub use xsheet_whisper_model as whisper_model;

pub use xsheet_core::{
    Alphabet, Animation, Audio, Cuts, Emotion, Error, Eyes, Frame, Key, KeyMap, Keys, Phone,
    PhoneCut, PhoneRecord, PhonemeSource, StreamingSource, WordCut, WordRecord,
};
