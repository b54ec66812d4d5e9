//! The engine at a fixed delay: frame `n` goes out when the capture clock reaches
//! `n / fps + D`, whatever has been committed by then.
//!
//! Committed cuts go into the one [`Engine`]. At each frame's deadline:
//!
//! - if the engine has decided the frame, it goes out as decided;
//! - if the frame's phone is committed but its rules still wait for lookahead, it goes out as a
//!   copy of the engine flushed as if the utterance ended after the last committed phone (the best
//!   guess; the engine itself goes on undisturbed);
//! - if nothing covers the frame yet, the [`Fallback`] decides: hold the last key shown, or go
//!   toward rest.
//!
//! The delay added is [`DelayedStream::output_delay`], as rubato's `output_delay()` reports its own.

use std::collections::VecDeque;
use std::str::FromStr;

use xsheet_core::{Error, Eyes, Frame, Key, Phone, PhoneCut, WordCut};

use crate::config::Config;
use crate::engine::{Engine, Event};

/// What to show for a frame that no committed cut covers yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fallback {
    /// Hold the key last shown (a still mouth), going to rest after [`HOLD_LIMIT`] seconds.
    #[default]
    Hold,
    /// Blend toward rest at once.
    Rest,
}

impl Fallback {
    /// Every fallback's name ([`Fallback::name`]), as `--fallback` and `fallback=` take them.
    pub const NAMES: &'static [&'static str] = &["hold", "rest"];

    /// Its name: `hold` or `rest`.
    pub fn name(self) -> &'static str {
        match self {
            Fallback::Hold => "hold",
            Fallback::Rest => "rest",
        }
    }
}

impl FromStr for Fallback {
    type Err = Error;

    /// A fallback by its name ([`Fallback::NAMES`]).
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "hold" => Ok(Fallback::Hold),
            "rest" => Ok(Fallback::Rest),
            _ => Err(Error::Config(format!(
                "unknown fallback '{s}' (known: {})",
                Fallback::NAMES.join(", ")
            ))),
        }
    }
}

/// How long [`Fallback::Hold`] holds before going to rest.
pub const HOLD_LIMIT: f64 = 0.25;

/// Where an emitted frame came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Provenance {
    /// Decided by the engine with all the lookahead it needs: the same as offline.
    Final,
    /// From committed cuts, but before their lookahead arrived.
    Provisional,
    /// No cut covered it by its deadline.
    Fallback,
}

impl Provenance {
    /// Its name, as the live JSON lines and Python write it: `final`, `provisional` or
    /// `fallback`.
    pub fn name(self) -> &'static str {
        match self {
            Provenance::Final => "final",
            Provenance::Provisional => "provisional",
            Provenance::Fallback => "fallback",
        }
    }
}

/// The engine behind a fixed delay.
#[derive(Debug, Clone)]
pub struct DelayedStream {
    engine: Engine,
    scratch: Engine,
    decided: VecDeque<Frame>,
    next: u32,
    delay: f64,
    fallback: Fallback,
    last: Option<Frame>,
    uncovered_since: Option<u32>,
    tentative: Vec<PhoneCut>,
    late_decisions: u64,
}

impl DelayedStream {
    /// A stream at delay `delay` seconds.
    pub fn new(config: Config, delay: f64, fallback: Fallback) -> Result<DelayedStream, Error> {
        if !(0.0..=10.0).contains(&delay) {
            return Err(Error::Config(format!(
                "the delay must be between 0 and 10 s, not {delay}"
            )));
        }
        let engine = Engine::new(config)?;
        Ok(DelayedStream {
            scratch: engine.clone(),
            engine,
            decided: VecDeque::with_capacity(64),
            next: 0,
            delay,
            fallback,
            last: None,
            uncovered_since: None,
            tentative: Vec::with_capacity(16),
            late_decisions: 0,
        })
    }

    /// The delay this stream adds, in seconds: frame `n` goes out at `n / fps + delay`.
    pub fn output_delay(&self) -> f64 {
        self.delay
    }

    /// Frames the engine decided only after their deadline had passed (they went out
    /// provisional or as fallback).
    pub fn late_decisions(&self) -> u64 {
        self.late_decisions
    }

    /// The next frame to go out.
    pub fn next_frame(&self) -> u32 {
        self.next
    }

    /// A word, before the phones that fall in it.
    pub fn push_word(&mut self, word: &WordCut) -> Result<(), Error> {
        self.engine.push_word(word)
    }

    /// A committed phone cut.
    pub fn push_phone(&mut self, cut: PhoneCut) -> Result<(), Error> {
        let next = self.next;
        let mut late = 0u64;
        let decided = &mut self.decided;
        self.engine.push_phone(cut, &mut |e| {
            if let Event::Frame(f) = e {
                if f.index >= next {
                    decided.push_back(f);
                } else {
                    late += 1;
                }
            }
        })?;
        self.late_decisions += late;
        Ok(())
    }

    /// The recognizer's current guess after the committed cuts (its partial hypothesis): used
    /// for frames whose deadline comes before their cuts are committed. Replaces the last guess.
    pub fn set_tentative(&mut self, cuts: &[PhoneCut]) {
        self.tentative.clear();
        let from = self.engine.time_pushed();
        self.tentative
            .extend(cuts.iter().filter(|c| c.end > from + 1e-6).copied());
    }

    /// Emits every frame whose deadline has passed when the capture clock reads `now` seconds.
    pub fn emit_due(&mut self, now: f64, out: &mut impl FnMut(Frame, Provenance)) {
        let fps = self.engine.config().fps;
        while f64::from(self.next) / fps + self.delay <= now + 1e-9 {
            let (frame, how) = self.frame(self.next);
            self.last = Some(frame);
            out(frame, how);
            self.next += 1;
        }
    }

    /// Emits everything the committed cuts cover, as final, at the end of the input.
    pub fn finish(&mut self, out: &mut impl FnMut(Frame, Provenance)) -> Result<(), Error> {
        let next = self.next;
        let decided = &mut self.decided;
        self.engine.finish(&mut |e| {
            if let Event::Frame(f) = e {
                if f.index >= next {
                    decided.push_back(f);
                }
            }
        })?;
        while let Some(f) = self.decided.pop_front() {
            if f.index >= self.next {
                self.next = f.index + 1;
                self.last = Some(f);
                out(f, Provenance::Final);
            }
        }
        Ok(())
    }

    fn frame(&mut self, n: u32) -> (Frame, Provenance) {
        while self.decided.front().is_some_and(|f| f.index < n) {
            self.decided.pop_front();
        }
        if let Some(f) = self.decided.front().copied() {
            if f.index == n {
                self.decided.pop_front();
                self.uncovered_since = None;
                return (f, Provenance::Final);
            }
        }
        let fps = self.engine.config().fps;
        let covered = self
            .tentative
            .last()
            .map_or(0.0, |c| c.end)
            .max(self.engine.time_pushed());
        if (f64::from(n) + 0.5) / fps < covered {
            if let Some(f) = self.provisional(n) {
                self.uncovered_since = None;
                return (f, Provenance::Provisional);
            }
        }
        (self.fallback_frame(n, fps), Provenance::Fallback)
    }

    /// Frame `n` from a copy of the engine flushed now.
    fn provisional(&mut self, n: u32) -> Option<Frame> {
        self.scratch.clone_from(&self.engine);
        let mut found = None;
        let mut sink = |e: Event| {
            if let Event::Frame(f) = e {
                if f.index == n {
                    found = Some(f);
                }
            }
        };
        for cut in &self.tentative {
            let mut cut = *cut;
            cut.start = cut.start.max(self.scratch.time_pushed());
            if self.scratch.push_phone(cut, &mut sink).is_err() {
                break;
            }
        }
        let _ = self.scratch.finish(&mut |e| {
            if let Event::Frame(f) = e {
                if f.index == n {
                    found = Some(f);
                }
            }
        });
        found
    }

    fn fallback_frame(&mut self, n: u32, fps: f64) -> Frame {
        let since = *self.uncovered_since.get_or_insert(n);
        let held = f64::from(n - since) / fps;
        let key = match (self.fallback, self.last) {
            (Fallback::Hold, Some(last)) if held < HOLD_LIMIT => last.nearest_key(),
            _ => Key::REST,
        };
        Frame {
            index: n,
            from: key,
            to: key,
            offset: 0,
            phone: Phone::Pau,
            phone_index: self.last.map_or(0, |l| l.phone_index),
            eyes: Eyes::Open,
            emotion: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animate;
    use xsheet_core::Cuts;

    fn cuts() -> Cuts {
        let rows = [
            ("pau", 0.3),
            ("hh", 0.08),
            ("ay", 0.2),
            ("d", 0.1),
            ("pau", 0.4),
            ("m", 0.1),
            ("aa", 0.3),
            ("pau", 0.3),
        ];
        let mut t = 0.0;
        let phones = rows
            .iter()
            .map(|&(p, d)| {
                let c = PhoneCut::new(Phone::from_arpabet(p).unwrap_or(Phone::Pau), t, t + d);
                t += d;
                c
            })
            .collect();
        Cuts {
            phones,
            ..Cuts::default()
        }
    }

    /// Commits each cut `lag` seconds after its end, advances the clock in 10 ms steps.
    fn run(delay: f64, lag: f64) -> Vec<(Frame, Provenance)> {
        let cuts = cuts();
        let mut s = DelayedStream::new(Config::default(), delay, Fallback::Hold).expect("stream");
        let mut out = Vec::new();
        let mut next = 0;
        let end = cuts.duration() + 1.0;
        let mut now = 0.0;
        while now < end {
            while next < cuts.phones.len() && cuts.phones[next].end + lag <= now {
                s.push_phone(cuts.phones[next]).expect("push");
                next += 1;
            }
            // The recognizer's partial hypothesis: what it has heard so far, the last phone cut
            // off at the present.
            let heard: Vec<PhoneCut> = cuts.phones[next..]
                .iter()
                .filter(|c| c.start < now)
                .map(|c| PhoneCut::new(c.phone, c.start, c.end.min(now)))
                .collect();
            s.set_tentative(&heard);
            s.emit_due(now, &mut |f, p| out.push((f, p)));
            now += 0.01;
        }
        s.finish(&mut |f, p| out.push((f, p))).expect("finish");
        out
    }

    #[test]
    fn fallbacks_are_read_by_their_names() {
        for name in Fallback::NAMES {
            let f: Fallback = name.parse().expect("a name");
            assert_eq!(f.name(), *name);
        }
        let e = "Hold"
            .parse::<Fallback>()
            .expect_err("names are lower case");
        assert_eq!(e.to_string(), "unknown fallback 'Hold' (known: hold, rest)");
        assert_eq!(Provenance::Provisional.name(), "provisional");
    }

    #[test]
    fn every_frame_goes_out_once_in_order() {
        for (delay, lag) in [(0.05, 0.1), (0.15, 0.09), (0.3, 0.0)] {
            let out = run(delay, lag);
            for (i, (f, _)) in out.iter().enumerate() {
                assert_eq!(f.index as usize, i, "delay {delay}");
            }
        }
    }

    #[test]
    fn a_long_delay_gives_the_offline_frames() {
        let offline = animate(&cuts(), &Config::default()).expect("batch");
        let out = run(2.0, 0.09);
        assert_eq!(out.len(), offline.frames.len());
        for ((f, how), g) in out.iter().zip(&offline.frames) {
            assert_eq!(f, g);
            assert_eq!(*how, Provenance::Final);
        }
    }

    #[test]
    fn agreement_with_offline_grows_with_the_delay() {
        let offline = animate(&cuts(), &Config::default()).expect("batch");
        let agree = |delay: f64| {
            // A live stream goes on past the utterance; compare the utterance's frames.
            let mut out = run(delay, 0.09);
            assert!(out.len() >= offline.frames.len());
            out.truncate(offline.frames.len());
            let same = out
                .iter()
                .zip(&offline.frames)
                .filter(|((f, _), g)| f == *g)
                .count();
            let guessed = out.iter().filter(|(_, p)| *p != Provenance::Final).count();
            (same as f64 / out.len() as f64, guessed)
        };
        let (short, guessed_short) = agree(0.1);
        let (mid, _) = agree(0.3);
        let (long, guessed_long) = agree(2.0);
        assert!(short <= mid && mid <= long, "{short} {mid} {long}");
        assert!(guessed_short > 0 && guessed_long == 0);
        assert!((long - 1.0).abs() < 1e-9);
        assert!(DelayedStream::new(Config::default(), -1.0, Fallback::Rest).is_err());
    }
}
