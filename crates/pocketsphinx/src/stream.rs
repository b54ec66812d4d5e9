//! Chunked recognition for live audio: PocketSphinx's allphone search fed 10–20 ms chunks,
//! its partial segmentation read after each, and a commit policy deciding when a phone is final.
//! [`StreamingPhones`] is the first [`StreamingSource`].
//!
//! Context-independent allphone is the mode that can stream: a word decoder's partial hypothesis rewrites whole words
//! as the language model changes its mind, and alignment needs the words first. A phone is
//! committed once its end lies [`COMMIT_FRAMES`] behind the newest decoded frame (a first trial
//! found that allphone segments stop changing a median of 89 ms after their end, p90 135 ms);
//! everything after the committed phones is the tentative guess. The utterance restarts at a
//! committed pause once it is longer than [`RESTART_AFTER`] seconds, and at any committed phone
//! boundary once it is longer than [`MAX_UTTERANCE`], so that reading partial results stays cheap
//! and the decoder's per-utterance tables stay bounded (without the cap, speech without a pause
//! the decoder recognises grew them from 13 MB to 60 MB in ten minutes). A restart feeds the new
//! utterance the audio heard since the committed boundary again, so nothing is lost or shifted.

use xsheet_core::{Error, Phone, PhoneCut};
use xsheet_pocketsphinx_sys::{Decoder, Model, FRAME_RATE};

use crate::align::BOUNDARY_SHIFT;
use crate::streaming::StreamingSource;

/// Frames (10 ms) a segment's end must lie behind the newest frame before it is committed.
pub const COMMIT_FRAMES: u32 = 12;

/// The phone language model's weight. Low, because the phone LM mostly makes the newest phones
/// change their minds: on timit-dev at D = 150 ms, weight 2 → 1 → 0.2 → 0.05 took the frames
/// showing the offline picture from 69% to 72%, 78% and 79%, with keyframe accuracy 62.7%, 63.7%,
/// 63.3% and 63.4% (`XSHEET_DEBUG=1 xsheet bench latency`).
pub const LM_WEIGHT: &str = "0.05";

/// An utterance longer than this restarts at its next committed pause (seconds).
pub const RESTART_AFTER: f64 = 8.0;

/// An utterance longer than this restarts at its next committed phone boundary (seconds).
pub const MAX_UTTERANCE: f64 = 15.0;

/// The most audio kept for feeding again after a restart (16 kHz samples, 2 s). Commits lag the
/// newest audio by well under this; if they ever lag more, the restart begins at the newest audio
/// and the gap is counted as the committed phone's.
const REPLAY_CAP: usize = 32_000;

/// Streaming allphone recognition.
pub struct StreamingPhones {
    decoder: Decoder,
    /// 16 kHz samples fed before the current utterance started.
    utt_start: u64,
    /// Samples fed in all.
    fed: u64,
    /// Segments of the current utterance already committed.
    committed_in_utt: usize,
    /// The end of the last committed phone (seconds from the stream's start).
    committed_end: f64,
    buf: Vec<i16>,
    /// The samples fed since `replay_start` (at most [`REPLAY_CAP`]).
    replay: std::collections::VecDeque<i16>,
    /// The sample index of `replay`'s first sample.
    replay_start: u64,
}

impl std::fmt::Debug for StreamingPhones {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamingPhones")
            .field("fed", &self.fed)
            .finish_non_exhaustive()
    }
}

fn phone_of(word: &str) -> Phone {
    if word == "SIL" || word.starts_with('+') || word.starts_with('<') {
        return Phone::Pau;
    }
    Phone::from_arpabet(word).unwrap_or(Phone::Pau)
}

impl StreamingPhones {
    /// A recognizer on the model's phone language model.
    pub fn new(model: &Model) -> Result<StreamingPhones, Error> {
        let hmm = model.hmm.display().to_string();
        let lm = model.phone_lm.display().to_string();
        // Context-independent phones (`-allphone_ci yes`): measured on fixtures/movie.wav, 0.11 s
        // of CPU per audio second, against 1.4 s with triphones, which cannot keep up live.
        let decoder = Decoder::new(&[
            ("-hmm", &hmm),
            ("-allphone", &lm),
            ("-allphone_ci", "yes"),
            ("-remove_silence", "no"),
            ("-beam", "1e-20"),
            ("-pbeam", "1e-20"),
            ("-lw", LM_WEIGHT),
        ])?;
        Ok(StreamingPhones {
            decoder,
            utt_start: 0,
            fed: 0,
            committed_in_utt: 0,
            committed_end: 0.0,
            buf: Vec::with_capacity(1024),
            replay: std::collections::VecDeque::with_capacity(REPLAY_CAP),
            replay_start: 0,
        })
    }

    /// Seconds of audio fed.
    pub fn time(&self) -> f64 {
        self.fed as f64 / xsheet_core::audio::SAMPLE_RATE_F64
    }

    /// Feeds samples in [-1, 1]; appends newly committed phones to `committed` and replaces
    /// `tentative` with the guess after them.
    pub fn feed(
        &mut self,
        samples: &[f32],
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        self.buf.clear();
        self.buf.extend(
            samples
                .iter()
                .map(|&s| (s.clamp(-1.0, 1.0) * 32767.0) as i16),
        );
        self.decoder.process(&self.buf, false)?;
        self.fed += samples.len() as u64;
        self.replay.extend(self.buf.iter().copied());
        self.trim_replay();
        self.collect(false, committed, tentative)
    }

    /// Ends the input: every phone left is committed.
    pub fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        self.decoder.end()?;
        let mut tentative = Vec::new();
        self.collect(true, committed, &mut tentative)?;
        if self.committed_end < self.time() {
            committed.push(PhoneCut::new(Phone::Pau, self.committed_end, self.time()));
            self.committed_end = self.time();
        }
        Ok(())
    }

    fn collect(
        &mut self,
        all: bool,
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        tentative.clear();
        let segs = self.decoder.segments();
        // Fed in chunks, PocketSphinx 0.8 numbers the frames of an utterance on from the last
        // one's (a whole-utterance decode starts at 0): the first segment starts the utterance.
        let frame0 = segs.first().map_or(0, |s| s.start);
        let base = self.utt_start as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
        let now_frame = ((self.fed - self.utt_start) / 160) as u32;
        let now = self.time();
        let mut restart = false;
        for (i, s) in segs.iter().enumerate().skip(self.committed_in_utt) {
            let phone = phone_of(&s.word);
            let s_end = s.end.saturating_sub(frame0);
            let end = (base + (f64::from(s_end) + 1.0) / FRAME_RATE + BOUNDARY_SHIFT).min(now);
            let start = self.committed_end;
            if end <= start {
                continue;
            }
            let is_final = all || s_end + COMMIT_FRAMES <= now_frame;
            let cut = PhoneCut::new(phone, start, end);
            if is_final && tentative.is_empty() {
                committed.push(cut);
                self.committed_end = end;
                self.committed_in_utt = i + 1;
                let long = now - base;
                if (phone == Phone::Pau && long > RESTART_AFTER) || long > MAX_UTTERANCE {
                    restart = true;
                    break;
                }
            } else {
                tentative.push(cut);
            }
        }
        if let Some(last) = tentative.last_mut() {
            last.end = last.end.max(now);
        }
        if restart && !all {
            self.restart(committed, tentative)?;
        }
        Ok(())
    }
}

impl StreamingSource for StreamingPhones {
    fn name(&self) -> &str {
        "pocketsphinx-allphone"
    }

    /// [`COMMIT_FRAMES`], in seconds.
    fn lookahead(&self) -> f64 {
        f64::from(COMMIT_FRAMES) / FRAME_RATE
    }

    fn time(&self) -> f64 {
        StreamingPhones::time(self)
    }

    fn feed(
        &mut self,
        samples: &[f32],
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        StreamingPhones::feed(self, samples, committed, tentative)
    }

    fn finish(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        StreamingPhones::finish(self, committed)
    }
}

impl StreamingPhones {
    /// Drops replay audio from before the committed end (and beyond the cap).
    fn trim_replay(&mut self) {
        let keep_from = ((self.committed_end * xsheet_core::audio::SAMPLE_RATE_F64).round() as u64)
            .max(self.fed.saturating_sub(REPLAY_CAP as u64));
        while self.replay_start < keep_from && self.replay.pop_front().is_some() {
            self.replay_start += 1;
        }
    }

    /// Starts a fresh utterance at the committed end, feeding it the audio heard since.
    fn restart(
        &mut self,
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        self.decoder.end()?;
        self.decoder.start()?;
        self.trim_replay();
        let boundary = (self.committed_end * xsheet_core::audio::SAMPLE_RATE_F64).round() as u64;
        if self.replay_start > boundary {
            // Commits lagged more than the replay holds: the gap goes to the committed phone.
            if let Some(last) = committed.last_mut() {
                last.end = self.replay_start as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
            }
            self.committed_end = self.replay_start as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
        }
        self.utt_start = self.replay_start;
        self.committed_in_utt = 0;
        let (a, b) = self.replay.as_slices();
        self.decoder.process(a, false)?;
        self.decoder.process(b, false)?;
        // Reads the replayed stretch; it is too short to restart again.
        self.collect(false, committed, tentative)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_a_fixture_into_contiguous_phones() {
        let model = match Model::find() {
            Ok(m) => m,
            Err(e) => panic!("PocketSphinx is part of the build: {e}"),
        };
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/movie.wav");
        let audio = xsheet_decode::read_all_16k(&path).expect("wav");
        let mut rec = StreamingPhones::new(&model).expect("recognizer");
        let (mut committed, mut tentative) = (Vec::new(), Vec::new());
        let mut max_lag: f64 = 0.0;
        for chunk in audio.samples.chunks(160) {
            rec.feed(chunk, &mut committed, &mut tentative)
                .expect("feed");
            let done = committed.last().map_or(0.0, |c: &PhoneCut| c.end);
            max_lag = max_lag.max(rec.time() - done);
            // What is committed plus what is guessed covers everything heard.
            if let Some(t) = tentative.last() {
                assert!((t.end - rec.time()).abs() < 1e-9);
            }
        }
        rec.finish(&mut committed).expect("finish");
        for w in committed.windows(2) {
            assert!((w[0].end - w[1].start).abs() < 1e-9, "{w:?}");
        }
        assert!((committed.last().map_or(0.0, |c| c.end) - audio.duration_secs()).abs() < 0.011);
        let speech = committed.iter().filter(|c| c.phone != Phone::Pau).count();
        assert!(speech > 10, "{committed:?}");
        assert!(max_lag < 1.0, "commits lag {max_lag} s");
    }

    #[test]
    fn commits_keep_up_across_restarts() {
        // 40 s of a looped fixture: at least two restarts (at pauses or at MAX_UTTERANCE). Chunked
        // PocketSphinx numbers a new utterance's frames on from the last one's; read as from 0,
        // nothing committed again until the stream had doubled its length.
        let model = match Model::find() {
            Ok(m) => m,
            Err(e) => panic!("PocketSphinx is part of the build: {e}"),
        };
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/movie.wav");
        let audio = xsheet_decode::read_all_16k(&path).expect("wav");
        let mut rec = StreamingPhones::new(&model).expect("recognizer");
        let (mut committed, mut tentative) = (Vec::new(), Vec::new());
        let mut max_lag: f64 = 0.0;
        while rec.time() < 40.0 {
            for chunk in audio.samples.chunks(320) {
                rec.feed(chunk, &mut committed, &mut tentative)
                    .expect("feed");
                let done = committed.last().map_or(0.0, |c: &PhoneCut| c.end);
                if rec.time() > 1.0 {
                    max_lag = max_lag.max(rec.time() - done);
                }
            }
        }
        rec.finish(&mut committed).expect("finish");
        assert!(max_lag < 1.0, "commits lag {max_lag} s");
        for w in committed.windows(2) {
            assert!((w[0].end - w[1].start).abs() < 1e-9, "{w:?}");
        }
        // Every loop of the fixture is heard as speech, the last as well as the first.
        let loop_len = audio.duration_secs();
        let last_loop = (rec.time() / loop_len).floor() - 1.0;
        let speech_in = |k: f64| {
            committed
                .iter()
                .filter(|c| {
                    c.phone != Phone::Pau
                        && c.start >= k * loop_len
                        && c.end <= (k + 1.0) * loop_len
                })
                .count()
        };
        assert!(speech_in(0.0) > 10 && speech_in(last_loop) > 10);
    }
}
