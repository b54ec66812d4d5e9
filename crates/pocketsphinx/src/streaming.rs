//! The adapter trait for streaming phoneme sources: chunks of 16 kHz audio in, committed and
//! tentative phones out, the source's own lookahead reported.
//!
//! A live pipeline feeds a [`StreamingSource`] whatever the capture delivers (10–20 ms chunks)
//! and hands what it commits to the delayed engine; what it only guesses so far (the tentative
//! phones) serves the frames whose deadline comes first. Two implementations:
//!
//! - [`StreamingPhones`](crate::stream::StreamingPhones): PocketSphinx's allphone search
//!   (`pocketsphinx-allphone`), the recogniser `xsheet live` falls back to where its acoustic
//!   model cannot be loaded;
//! - [`Replay`]: known cuts (hand labels, or cuts found offline) replayed against the audio
//!   clock, each committed a fixed lag after its end: a perfect recogniser, to measure what the
//!   delay costs the engine alone, and to test a live pipeline against known truth.

pub use xsheet_core::streaming::StreamingSource;
use xsheet_core::{Error, Phone, PhoneCut};

/// Known cuts replayed as a streaming source: a cut is committed once the audio fed reaches
/// its end plus the lag; what has been heard of the cuts after the committed ones (those that
/// started, the last cut off at the present) is the tentative guess. The samples' values are
/// not looked at, only how many there are: the audio is the clock.
#[derive(Debug, Clone)]
pub struct Replay {
    cuts: Vec<PhoneCut>,
    lag: f64,
    fed: u64,
    next: usize,
    committed_end: f64,
}

impl Replay {
    /// Replays `cuts` (sorted, not overlapping), each committed `lag` seconds after its end.
    pub fn new(cuts: Vec<PhoneCut>, lag: f64) -> Result<Replay, Error> {
        if !(lag.is_finite() && lag >= 0.0) {
            return Err(Error::Config(format!(
                "replay: the commit lag must be 0 s or more, not {lag}"
            )));
        }
        for (i, w) in cuts.windows(2).enumerate() {
            if w[1].start + 1e-9 < w[0].end {
                return Err(Error::Config(format!(
                    "replay: cut {} ({} at {:.3}-{:.3} s) starts before cut {} ends ({:.3} s); \
                     the cuts must be sorted and not overlap",
                    i + 2,
                    w[1].phone.name(),
                    w[1].start,
                    w[1].end,
                    i + 1,
                    w[0].end
                )));
            }
        }
        Ok(Replay {
            cuts,
            lag,
            fed: 0,
            next: 0,
            committed_end: 0.0,
        })
    }

    /// The cuts being replayed.
    pub fn cuts(&self) -> &[PhoneCut] {
        &self.cuts
    }

    fn commit(&mut self, cut: PhoneCut, committed: &mut Vec<PhoneCut>) {
        self.committed_end = cut.end;
        committed.push(cut);
    }
}

impl StreamingSource for Replay {
    fn name(&self) -> &str {
        "replay"
    }

    fn lookahead(&self) -> f64 {
        self.lag
    }

    fn time(&self) -> f64 {
        self.fed as f64 / xsheet_core::audio::SAMPLE_RATE_F64
    }

    fn feed(
        &mut self,
        samples: &[f32],
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        self.fed += samples.len() as u64;
        let t = self.time();
        while let Some(&c) = self.cuts.get(self.next) {
            if c.end > t - self.lag {
                break;
            }
            self.next += 1;
            self.commit(c, committed);
        }
        tentative.clear();
        tentative.extend(
            self.cuts[self.next..]
                .iter()
                .take_while(|c| c.start < t)
                .map(|c| PhoneCut::new(c.phone, c.start, c.end.min(t))),
        );
        Ok(())
    }

    fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        let t = self.time();
        while let Some(&c) = self.cuts.get(self.next) {
            self.next += 1;
            if c.start >= t {
                break;
            }
            self.commit(PhoneCut::new(c.phone, c.start, c.end.min(t)), committed);
        }
        self.next = self.cuts.len();
        // Audio after the last cut is heard as a pause, as a recogniser would commit it.
        if self.committed_end < t {
            let start = self.committed_end;
            self.commit(PhoneCut::new(Phone::Pau, start, t), committed);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cut(p: &str, a: f64, b: f64) -> PhoneCut {
        PhoneCut::new(Phone::from_arpabet(p).unwrap_or(Phone::Pau), a, b)
    }

    #[test]
    fn replay_commits_a_lag_after_each_end_and_guesses_the_rest() {
        let cuts = vec![
            cut("pau", 0.0, 0.1),
            cut("m", 0.1, 0.2),
            cut("aa", 0.2, 0.5),
        ];
        let mut r = Replay::new(cuts.clone(), 0.05).expect("replay");
        let (mut committed, mut tentative) = (Vec::new(), Vec::new());
        // 0.12 s: nothing is 50 ms past its end yet; pau and the start of m are heard.
        r.feed(&[0.0; 1920], &mut committed, &mut tentative)
            .expect("feed");
        assert!(committed.is_empty());
        assert_eq!(tentative, vec![cut("pau", 0.0, 0.1), cut("m", 0.1, 0.12)]);
        // 0.26 s: m ended 60 ms ago.
        r.feed(&[0.0; 2240], &mut committed, &mut tentative)
            .expect("feed");
        assert_eq!(committed, cuts[..2].to_vec());
        assert_eq!(tentative, vec![cut("aa", 0.2, 0.26)]);
        // The input ends at 0.3 s: aa is committed as far as it was heard.
        r.feed(&[0.0; 640], &mut committed, &mut tentative)
            .expect("feed");
        r.finish(&mut committed).expect("finish");
        assert_eq!(committed.last(), Some(&cut("aa", 0.2, 0.3)));
        assert_eq!(r.lookahead(), 0.05);
        assert_eq!(r.name(), "replay");
    }

    #[test]
    fn replay_covers_audio_after_the_cuts_with_a_pause() {
        let mut r = Replay::new(vec![cut("m", 0.0, 0.1)], 0.0).expect("replay");
        let (mut committed, mut tentative) = (Vec::new(), Vec::new());
        r.feed(&[0.0; 3200], &mut committed, &mut tentative)
            .expect("feed");
        r.finish(&mut committed).expect("finish");
        assert_eq!(committed, vec![cut("m", 0.0, 0.1), cut("pau", 0.1, 0.2)]);
    }

    #[test]
    fn replay_refuses_overlapping_cuts_and_a_negative_lag() {
        let overlapping = vec![cut("m", 0.0, 0.2), cut("aa", 0.1, 0.3)];
        let e = Replay::new(overlapping, 0.0).expect_err("overlap");
        assert!(e.to_string().contains("cut 2"), "{e}");
        assert!(Replay::new(Vec::new(), -0.1).is_err());
    }
}
