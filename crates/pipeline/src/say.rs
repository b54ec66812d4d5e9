//! `say` as a library call: text (with emotion tags) in, through a speech engine; the speech,
//! its cuts, the frames the rules make of them and the speech as a WAV file out. `xsheet say`
//! and the chat's speech workers both go through it; rendering and playing are the caller's.
//!
//! ```no_run
//! use xsheet_pipeline::say::{engine, say, SayOptions};
//!
//! let mut engine = engine("espeak")?;
//! let said = say(engine.as_mut(), "I <love> you", None, &SayOptions::default())?;
//! assert_eq!(said.cuts.words.len(), 3);
//! assert!(!said.animation.frames.is_empty());
//! assert!(said.wav.starts_with(b"RIFF"));
//! # Ok::<(), xsheet_core::Error>(())
//! ```

use std::collections::hash_map::Entry;
use std::collections::HashMap;

use xsheet_core::{Animation, Cuts, Error, KeyMap, Phone, PhoneCut};
use xsheet_rules::engine::EMOTION_TAIL;
use xsheet_rules::Config;
use xsheet_tts::{Engine, Speech};

/// The speech engine of this name ([`xsheet_tts::engine`]), with PocketSphinx's aligner to time
/// the speech of an engine that gives no timings (eSpeak NG).
pub fn engine(name: &str) -> Result<Box<dyn Engine>, Error> {
    xsheet_tts::engine(name, Some(sphinx_aligner))
}

/// PocketSphinx's forced aligner, as a phoneme source ([`xsheet_tts::MakeAligner`]).
pub fn sphinx_aligner() -> Result<Box<dyn xsheet_core::PhonemeSource + Send>, Error> {
    Ok(Box::new(xsheet_pocketsphinx::PocketSphinx::new(
        xsheet_pocketsphinx::Recognizer::Words,
    )?))
}

/// How the speech becomes frames.
#[derive(Debug, Clone, Default)]
pub struct SayOptions {
    /// The rule engine's settings (fps, rounding, rules, keymap) of [`Said::animation`].
    pub config: Config,
    /// An avatar's keymap: the frames are made with it too, for drawing that avatar
    /// ([`Said::drawn`]).
    pub keymap: Option<KeyMap>,
    /// End the cuts with a pause that lasts [`EMOTION_TAIL`] past the last word
    /// ([`with_tail`]), so an emotion at the sentence's end shows after the speech.
    pub tail: bool,
}

/// What saying something gave.
#[derive(Debug, Clone)]
pub struct Said {
    /// The engine's speech: the wave, its cuts as the engine (or the aligner) timed them, where
    /// the times come from, and its warnings.
    pub speech: Speech,
    /// The cuts the frames are made of: the speech's, with the tail when
    /// [`SayOptions::tail`] asks for it.
    pub cuts: Cuts,
    /// The frames, with [`SayOptions::config`].
    pub animation: Animation,
    /// The frames with the avatar's keymap of [`SayOptions::keymap`], when it names one.
    pub drawn: Option<Animation>,
    /// The speech as a 16-bit mono WAV file.
    pub wav: Vec<u8>,
}

impl Said {
    /// The cuts, frames and WAV file of a speech: what [`say`] does once the engine has
    /// spoken, and what a recording timed elsewhere (a chat's voice message, its cuts from the
    /// ears) goes through too.
    pub fn of(speech: Speech, options: &SayOptions) -> Result<Said, Error> {
        let cuts = if options.tail {
            with_tail(speech.cuts.clone())
        } else {
            speech.cuts.clone()
        };
        let animation = xsheet_rules::animate(&cuts, &options.config)?;
        let drawn = match &options.keymap {
            Some(keymap) => Some(xsheet_rules::animate(
                &cuts,
                &options.config.clone().with_keymap(keymap.clone()),
            )?),
            None => None,
        };
        let wav = speech.wav_bytes()?;
        Ok(Said {
            speech,
            cuts,
            animation,
            drawn,
            wav,
        })
    }
}

/// Says `text` (emotion tags allowed) with `engine` and `voice` (`None`: the engine's default),
/// and makes the frames of it.
pub fn say(
    engine: &mut dyn Engine,
    text: &str,
    voice: Option<&str>,
    options: &SayOptions,
) -> Result<Said, Error> {
    let speech = engine.speak(text, voice)?;
    Said::of(speech, options)
}

/// Speech engines by name, each loaded the first time it is asked for and kept: one saying
/// after another, with any of them.
#[derive(Default)]
pub struct Say {
    engines: HashMap<String, Box<dyn Engine>>,
}

impl std::fmt::Debug for Say {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut loaded: Vec<&String> = self.engines.keys().collect();
        loaded.sort();
        f.debug_struct("Say").field("loaded", &loaded).finish()
    }
}

impl Say {
    /// No engine loaded yet.
    pub fn new() -> Say {
        Say::default()
    }

    /// The engine of this name ([`xsheet_tts::engine`]), loaded now if it is not yet.
    pub fn engine(&mut self, name: &str) -> Result<&mut dyn Engine, Error> {
        let engine = match self.engines.entry(name.to_string()) {
            Entry::Occupied(e) => e.into_mut(),
            Entry::Vacant(e) => e.insert(engine(name)?),
        };
        Ok(engine.as_mut())
    }

    /// [`say`] with the engine of this name.
    pub fn say(
        &mut self,
        engine: &str,
        text: &str,
        voice: Option<&str>,
        options: &SayOptions,
    ) -> Result<Said, Error> {
        say(self.engine(engine)?, text, voice, options)
    }
}

/// The cuts with a closing pause that lasts [`EMOTION_TAIL`] past the last word, so an emotion
/// at the sentence's end shows after the speech, as the rules play it. A closing pause is
/// lengthened, not doubled.
pub fn with_tail(mut cuts: Cuts) -> Cuts {
    let end = cuts.duration();
    let want = cuts.words.last().map_or(end, |w| w.end + EMOTION_TAIL);
    if want > end {
        match cuts.phones.last_mut() {
            Some(last) if last.phone.is_pause() => last.end = want,
            _ => cuts.phones.push(PhoneCut::new(Phone::Pau, end, want)),
        }
    }
    cuts
}

#[cfg(test)]
mod tests {
    use super::*;
    use xsheet_core::WordCut;
    use xsheet_tts::Timing;

    fn ah() -> Cuts {
        let p = |s, e| PhoneCut::new(Phone::from_arpabet("aa").expect("aa"), s, e);
        Cuts {
            phones: vec![p(0.0, 0.5)],
            words: vec![WordCut::new("ah", 0.0, 0.5)],
            alphabet: Default::default(),
        }
    }

    #[test]
    fn the_tail_outlasts_the_last_word() {
        let t = with_tail(ah());
        assert_eq!(t.phones.len(), 2);
        assert!((t.duration() - (0.5 + EMOTION_TAIL)).abs() < 1e-9);
        let again = with_tail(t.clone());
        assert_eq!(
            again.phones.len(),
            2,
            "a closing pause is lengthened, not added"
        );
    }

    #[test]
    fn a_speech_gives_its_frames_with_and_without_the_avatars_keymap() {
        let speech = Speech {
            samples: vec![0; 8000],
            rate: 16_000,
            cuts: ah(),
            timing: Timing::Engine,
            warnings: vec!["a warning".to_string()],
        };
        let plain = Said::of(speech.clone(), &SayOptions::default()).expect("said");
        assert_eq!(plain.cuts, speech.cuts, "no tail unless asked");
        assert!(plain.drawn.is_none());
        assert_eq!(plain.wav, speech.wav_bytes().expect("wav"));
        assert_eq!(plain.speech.warnings, ["a warning"]);
        let mut keymap = KeyMap::default();
        keymap
            .set(
                Phone::from_arpabet("aa").expect("aa"),
                xsheet_core::KeySpec::Single(xsheet_core::Key::REST),
            )
            .expect("set");
        let options = SayOptions {
            keymap: Some(keymap.clone()),
            tail: true,
            ..SayOptions::default()
        };
        let said = Said::of(speech, &options).expect("said");
        assert_eq!(said.cuts, with_tail(ah()));
        assert_eq!(
            said.animation,
            xsheet_rules::animate(&said.cuts, &Config::default()).expect("animate")
        );
        let drawn = said.drawn.expect("drawn");
        assert_eq!(
            drawn,
            xsheet_rules::animate(&said.cuts, &Config::default().with_keymap(keymap))
                .expect("animate")
        );
        assert_ne!(drawn, said.animation, "the keymap shows");
    }
}
