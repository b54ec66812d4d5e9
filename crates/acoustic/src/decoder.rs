//! The phone decoder: a phone loop HMM run by a fixed-lag Viterbi search.
//!
//! Each phone is a left-to-right chain of [`DecoderConfig::min_frames`] states, the last with a
//! self-loop, so a phone lasts at least that many frames; from the last state of any phone the
//! search may enter the first state of any other, paying [`DecoderConfig::switch_penalty`].
//! A state's score per frame is the network's log posterior of its phone times
//! [`DecoderConfig::scale`]. After frame `t`, the best path's state at `t - lag` is traced back
//! and committed: frame `t - lag`'s phone is final. The best path's phones after it are the
//! tentative guess. Nothing is allocated after [`Decoder::new`].

use xsheet_core::Phone;

use crate::error::Error;

/// The decoder's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecoderConfig {
    /// Frames (10 ms) between a frame's posterior and the commitment of its phone.
    pub lag: usize,
    /// The fewest frames a phone lasts (states per phone).
    pub min_frames: usize,
    /// Log-probability paid to go from one phone to another.
    pub switch_penalty: f32,
    /// The weight of the network's log posteriors.
    pub scale: f32,
}

impl Default for DecoderConfig {
    fn default() -> Self {
        DecoderConfig {
            lag: DEFAULT_LAG,
            min_frames: DEFAULT_MIN_FRAMES,
            switch_penalty: DEFAULT_SWITCH_PENALTY,
            scale: 1.0,
        }
    }
}

/// The default lag, frames.
pub const DEFAULT_LAG: usize = 6;
/// The default shortest phone, frames.
pub const DEFAULT_MIN_FRAMES: usize = 3;
/// The default switch penalty (natural log). Chosen on the fixtures (4 eSpeak clips with exact
/// timings, `examples/tune.rs`, the first trained GRU and TDNN): lag 6, min 3, penalty 4, scale 1
/// gave the best keyframe accuracy for both (87.2% and 86.6%, against 85.5% and 84.9% at
/// penalty 2 and 83.8% and 84.4% for the frames' argmax).
pub const DEFAULT_SWITCH_PENALTY: f32 = 4.0;

/// The most states the decoder handles (backpointers are `u16`).
const MAX_STATES: usize = u16::MAX as usize;

/// A fixed-lag Viterbi phone-loop decoder over the network's classes.
#[derive(Debug, Clone)]
pub struct Decoder {
    config: DecoderConfig,
    classes: Vec<Phone>,
    score: Vec<f32>,
    next: Vec<f32>,
    logp: Vec<f32>,
    /// Backpointers of the last `lag` frames, `[lag][states]`, frame `f` at row `f % lag`.
    back: Vec<u16>,
    /// The best path's states over the frames not yet committed (scratch).
    path: Vec<u16>,
    /// The phones of the frames not committed yet, on the best path (oldest first).
    tail: Vec<Phone>,
    frames: u64,
    committed: u64,
}

impl Decoder {
    /// A decoder over `classes` (the network's outputs, in order).
    pub fn new(classes: &[Phone], config: DecoderConfig) -> Result<Decoder, Error> {
        if config.min_frames == 0 || config.min_frames > 20 {
            return Err(Error::Config(format!(
                "acoustic decoder: a shortest phone of {} frames (give 1 to 20)",
                config.min_frames
            )));
        }
        if config.lag > 100 {
            return Err(Error::Config(format!(
                "acoustic decoder: a lag of {} frames (give 0 to 100)",
                config.lag
            )));
        }
        if !(config.switch_penalty.is_finite() && config.scale.is_finite() && config.scale > 0.0) {
            return Err(Error::Config(format!(
                "acoustic decoder: switch penalty {} and scale {} (finite, scale above 0)",
                config.switch_penalty, config.scale
            )));
        }
        let states = classes.len() * config.min_frames;
        if classes.is_empty() || states > MAX_STATES {
            return Err(Error::Config(format!(
                "acoustic decoder: {} classes × {} frames is not a decodable size",
                classes.len(),
                config.min_frames
            )));
        }
        Ok(Decoder {
            config,
            classes: classes.to_vec(),
            score: vec![f32::NEG_INFINITY; states],
            next: vec![f32::NEG_INFINITY; states],
            logp: vec![0.0; classes.len()],
            back: vec![0; states * config.lag],
            path: vec![0; config.lag + 1],
            tail: Vec::with_capacity(config.lag + 1),
            frames: 0,
            committed: 0,
        })
    }

    /// Its settings.
    pub fn config(&self) -> DecoderConfig {
        self.config
    }

    /// Back to the start of a stream.
    pub fn reset(&mut self) {
        self.score.fill(f32::NEG_INFINITY);
        self.tail.clear();
        self.frames = 0;
        self.committed = 0;
    }

    /// Frames decoded.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames committed: frames `0..committed()` are final.
    pub fn committed(&self) -> u64 {
        self.committed
    }

    /// The best path's phones for the frames after the committed ones, oldest first.
    pub fn tail(&self) -> &[Phone] {
        &self.tail
    }

    /// One frame's logits in; `commit` is called with each frame (index, phone) that becomes
    /// final.
    pub fn push(&mut self, logits: &[f32], mut commit: impl FnMut(u64, Phone)) {
        let m = self.config.min_frames;
        let n = self.classes.len();
        // Log-softmax, scaled.
        let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let sum: f32 = logits.iter().map(|&x| (x - max).exp()).sum();
        let lse = max + sum.ln();
        for (l, &x) in self.logp.iter_mut().zip(logits) {
            *l = (x - lse) * self.config.scale;
        }
        let row = if self.config.lag > 0 {
            (self.frames % self.config.lag as u64) as usize * n * m
        } else {
            0
        };
        if self.frames == 0 {
            for c in 0..n {
                self.next[c * m] = self.logp[c];
                for k in 1..m {
                    self.next[c * m + k] = f32::NEG_INFINITY;
                }
            }
        } else {
            // The best and second-best phone ends, to enter each phone from the best other.
            let (mut b1, mut b1v, mut b2, mut b2v) =
                (0usize, f32::NEG_INFINITY, 0usize, f32::NEG_INFINITY);
            for c in 0..n {
                let v = self.score[c * m + m - 1];
                if v > b1v {
                    (b2, b2v) = (b1, b1v);
                    (b1, b1v) = (c, v);
                } else if v > b2v {
                    (b2, b2v) = (c, v);
                }
            }
            for c in 0..n {
                let (src, v) = if b1 == c { (b2, b2v) } else { (b1, b1v) };
                let lp = self.logp[c];
                let base = c * m;
                let put = |k: usize, v: f32, from: usize, next: &mut [f32], back: &mut [u16]| {
                    next[base + k] = v + lp;
                    if !back.is_empty() {
                        back[row + base + k] = from as u16;
                    }
                };
                let enter = (v - self.config.switch_penalty, src * m + m - 1);
                if m == 1 {
                    let stay = (self.score[base], base);
                    let (v, from) = if stay.0 >= enter.0 { stay } else { enter };
                    put(0, v, from, &mut self.next, &mut self.back);
                } else {
                    put(0, enter.0, enter.1, &mut self.next, &mut self.back);
                    for k in 1..m - 1 {
                        put(
                            k,
                            self.score[base + k - 1],
                            base + k - 1,
                            &mut self.next,
                            &mut self.back,
                        );
                    }
                    let (adv, stay) = (self.score[base + m - 2], self.score[base + m - 1]);
                    if stay >= adv {
                        put(m - 1, stay, base + m - 1, &mut self.next, &mut self.back);
                    } else {
                        put(m - 1, adv, base + m - 2, &mut self.next, &mut self.back);
                    }
                }
            }
        }
        // Keep the scores near 0.
        let top = self.next.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        if top.is_finite() {
            self.next.iter_mut().for_each(|v| *v -= top);
        }
        std::mem::swap(&mut self.score, &mut self.next);
        self.frames += 1;
        self.trace(false, &mut commit);
    }

    /// The input has ended: every frame left is committed on the best path.
    pub fn finish(&mut self, mut commit: impl FnMut(u64, Phone)) {
        self.trace(true, &mut commit);
    }

    /// Traces the best path back over the uncommitted frames, commits what the lag (or the
    /// end) makes final, and keeps the rest as the tail.
    fn trace(&mut self, all: bool, commit: &mut impl FnMut(u64, Phone)) {
        let m = self.config.min_frames;
        let states = self.classes.len() * m;
        let open = (self.frames - self.committed) as usize;
        if open == 0 {
            self.tail.clear();
            return;
        }
        let mut s = self
            .score
            .iter()
            .enumerate()
            .fold((0usize, f32::NEG_INFINITY), |b, (i, &v)| {
                if v > b.1 {
                    (i, v)
                } else {
                    b
                }
            })
            .0;
        // path[i] = the state at frame committed + i.
        self.path[open - 1] = s as u16;
        for i in (1..open).rev() {
            let frame = self.committed + i as u64;
            let row = (frame % self.config.lag as u64) as usize * states;
            s = usize::from(self.back[row + s]);
            self.path[i - 1] = s as u16;
        }
        let keep = if all { 0 } else { self.config.lag.min(open) };
        let done = open - keep;
        for i in 0..done {
            commit(
                self.committed + i as u64,
                self.classes[usize::from(self.path[i]) / m],
            );
        }
        self.committed += done as u64;
        self.tail.clear();
        for i in done..open {
            self.tail.push(self.classes[usize::from(self.path[i]) / m]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn logits(n: usize, best: usize) -> Vec<f32> {
        (0..n).map(|i| if i == best { 5.0 } else { 0.0 }).collect()
    }

    fn run(classes: &[Phone], config: DecoderConfig, frames: &[usize]) -> Vec<Phone> {
        let mut d = Decoder::new(classes, config).expect("decoder");
        let mut out = Vec::new();
        for (t, &f) in frames.iter().enumerate() {
            d.push(&logits(classes.len(), f), |i, p| {
                assert_eq!(i as usize, out.len());
                out.push(p)
            });
            // Committed frames trail the newest by the lag; the tail is the rest.
            assert_eq!(d.committed() + d.tail().len() as u64, t as u64 + 1);
            assert!(d.tail().len() <= config.lag);
        }
        d.finish(|i, p| {
            assert_eq!(i as usize, out.len());
            out.push(p)
        });
        out
    }

    #[test]
    fn a_blip_shorter_than_the_shortest_phone_is_smoothed_away() {
        let classes = [Phone::Pau, Phone::M, Phone::Aa];
        let config = DecoderConfig {
            lag: 4,
            min_frames: 3,
            switch_penalty: 1.0,
            scale: 1.0,
        };
        // pau ×5, one frame of m, pau ×4, aa ×6.
        let frames = [0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2, 2, 2, 2, 2, 2];
        let out = run(&classes, config, &frames);
        let mut want = vec![Phone::Pau; 10];
        want.extend([Phone::Aa; 6]);
        assert_eq!(out, want);
        // Three frames of m make a phone.
        let frames = [0, 0, 0, 1, 1, 1, 0, 0, 0];
        let out = run(&classes, config, &frames);
        assert_eq!(&out[3..6], &[Phone::M; 3]);
    }

    #[test]
    fn zero_lag_commits_every_frame_at_once() {
        let classes = [Phone::Pau, Phone::M];
        let config = DecoderConfig {
            lag: 0,
            min_frames: 1,
            switch_penalty: 0.0,
            scale: 1.0,
        };
        let out = run(&classes, config, &[0, 1, 0, 1]);
        assert_eq!(out, vec![Phone::Pau, Phone::M, Phone::Pau, Phone::M]);
    }

    #[test]
    fn bad_settings_are_refused() {
        let c = [Phone::Pau];
        for config in [
            DecoderConfig {
                min_frames: 0,
                ..DecoderConfig::default()
            },
            DecoderConfig {
                scale: 0.0,
                ..DecoderConfig::default()
            },
            DecoderConfig {
                switch_penalty: f32::NAN,
                ..DecoderConfig::default()
            },
        ] {
            assert!(Decoder::new(&c, config).is_err(), "{config:?}");
        }
        assert!(Decoder::new(&[], DecoderConfig::default()).is_err());
    }
}
