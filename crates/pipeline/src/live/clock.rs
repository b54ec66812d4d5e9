//! The capture clock: when each stretch of audio was captured, for the frames' latencies.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Capture chunks the clock remembers (about 4 s of 10 ms chunks).
pub(super) const CLOCK_CHUNKS: usize = 400;

/// When each stretch of 16 kHz audio was captured.
pub(super) struct CaptureClock {
    pub(super) chunks: VecDeque<(u64, u64, Instant)>,
}

impl CaptureClock {
    pub(super) fn note(&mut self, start: u64, end: u64, at: Instant) {
        self.chunks.push_back((start, end, at));
        if self.chunks.len() > CLOCK_CHUNKS {
            self.chunks.pop_front();
        }
    }

    /// The instant the sound at `time` seconds was captured.
    pub(super) fn captured(&self, time: f64) -> Option<Instant> {
        let s = (time * xsheet_core::audio::SAMPLE_RATE_F64) as u64;
        let &(_, end, at) = self.chunks.iter().find(|(a, b, _)| *a <= s && s < *b)?;
        at.checked_sub(Duration::from_secs_f64(
            (end - s) as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use xsheet_core::audio::SAMPLE_RATE_F64;

    /// 250 samples (1/64 s) a chunk: every chunk edge is a time a float holds exactly.
    const CHUNK: u64 = 250;

    /// A clock that has noted `n` chunks from sample 0, chunk `k` arriving `k` chunks after
    /// `base`.
    fn noted(n: u64, base: Instant) -> CaptureClock {
        let mut clock = CaptureClock {
            chunks: VecDeque::with_capacity(CLOCK_CHUNKS + 1),
        };
        for k in 0..n {
            clock.note(k * CHUNK, (k + 1) * CHUNK, base + samples(k * CHUNK));
        }
        clock
    }

    fn samples(n: u64) -> Duration {
        Duration::from_secs_f64(n as f64 / SAMPLE_RATE_F64)
    }

    fn seconds(sample: u64) -> f64 {
        sample as f64 / SAMPLE_RATE_F64
    }

    #[test]
    fn the_sound_at_a_chunks_edges_was_captured_before_the_chunk_arrived() {
        let base = Instant::now();
        let clock = noted(2, base);
        // A chunk's first sample: a whole chunk before the chunk arrived.
        assert_eq!(clock.captured(0.0), Some(base - samples(CHUNK)));
        // Its last sample (any time inside it): one sample before.
        let last = seconds(CHUNK) - 1e-9;
        assert_eq!(clock.captured(last), Some(base - samples(1)));
        // A chunk's end is the next chunk's first sample.
        let second = base + samples(CHUNK);
        assert_eq!(
            clock.captured(seconds(CHUNK)),
            Some(second - samples(CHUNK))
        );
        assert_eq!(
            clock.captured(seconds(2 * CHUNK) - 1e-9),
            Some(second - samples(1))
        );
    }

    #[test]
    fn sound_not_heard_yet_has_no_capture_time() {
        let base = Instant::now();
        assert_eq!(noted(0, base).captured(0.0), None);
        let clock = noted(2, base);
        assert_eq!(clock.captured(seconds(2 * CHUNK)), None);
        assert_eq!(clock.captured(60.0), None);
    }

    #[test]
    fn the_clock_remembers_its_last_chunks_only() {
        let base = Instant::now();
        let n = CLOCK_CHUNKS as u64;
        // A full window: the first chunk is still known.
        let clock = noted(n, base);
        assert_eq!(clock.chunks.len(), CLOCK_CHUNKS);
        assert_eq!(clock.captured(0.0), Some(base - samples(CHUNK)));
        // One chunk more: the first falls out of the window, the second is the oldest known.
        let clock = noted(n + 1, base);
        assert_eq!(clock.chunks.len(), CLOCK_CHUNKS);
        assert_eq!(clock.captured(0.0), None);
        assert_eq!(clock.captured(seconds(CHUNK) - 1e-9), None);
        assert_eq!(clock.captured(seconds(CHUNK)), Some(base));
        let newest = base + samples(n * CHUNK);
        assert_eq!(
            clock.captured(seconds((n + 1) * CHUNK) - 1e-9),
            Some(newest - samples(1))
        );
        assert_eq!(clock.captured(seconds((n + 1) * CHUNK)), None);
    }
}
