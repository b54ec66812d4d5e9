//! The X-sheet, the master structure and the rule engine of Pechter (2004), as
//! `../shared/design/METHOD.md` restates it.
//!
//! There is one engine, [`Engine`], built to stream: it takes cuts one at a time and emits each
//! frame as soon as its rules are decided. [`animate`] is that engine fed a whole utterance and
//! flushed.

pub mod blend;
pub mod config;
pub mod engine;
pub mod stream;

pub use config::{Config, Rounding, Rule, Rules};
pub use engine::{Engine, Event};
pub use stream::{DelayedStream, Fallback, Provenance};

use xsheet_core::{Animation, Cuts, Error};

/// Runs the rules over a whole utterance: the streaming engine fed every cut, then flushed.
///
/// Words are given to the engine just before the first phone that starts inside them.
pub fn animate(cuts: &Cuts, config: &Config) -> Result<Animation, Error> {
    let mut engine = Engine::new(config.clone())?;
    let mut animation = Animation {
        fps: config.fps,
        duration: cuts.duration(),
        alphabet: cuts.alphabet,
        frames: Vec::with_capacity((cuts.duration() * config.fps) as usize + 1),
        phones: Vec::with_capacity(cuts.phones.len() + 2),
        words: cuts.words.clone(),
        word_records: Vec::with_capacity(cuts.words.len()),
    };
    let mut sink = |event: Event| match event {
        Event::Frame(f) => animation.frames.push(f),
        Event::Phone(p) => animation.phones.push(p),
        Event::Word(w) => animation.word_records.push(w),
    };
    let mut words = cuts.words.iter().peekable();
    for cut in &cuts.phones {
        let mid = 0.5 * (cut.start + cut.end);
        while let Some(w) = words.next_if(|w| w.start <= mid) {
            engine.push_word(w)?;
        }
        engine.push_phone(*cut, &mut sink)?;
    }
    for w in words {
        engine.push_word(w)?;
    }
    engine.finish(&mut sink)?;
    Ok(animation)
}
