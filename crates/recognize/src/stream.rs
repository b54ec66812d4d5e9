//! Chunked recognition for live audio: PocketSphinx's allphone search fed 10–20 ms chunks,
//! its partial segmentation read after each, and a commit policy deciding when a phone is final.
//!
//! Context-independent allphone is the mode that can stream: a word decoder's partial hypothesis rewrites whole words
//! as the language model changes its mind, and alignment needs the words first. A phone is
//! committed once its end lies [`COMMIT_FRAMES`] behind the newest decoded frame (a first trial
//! found that allphone segments stop changing a median of 89 ms after their end, p90 135 ms);
//! everything after the committed phones is the tentative guess. The utterance restarts at a
//! committed pause once it is longer than [`RESTART_AFTER`] seconds, so that reading partial
//! results stays cheap.

use xsheet_core::{Error, Phone, PhoneCut};
use xsheet_sphinx::{Decoder, Model, FRAME_RATE};

use crate::align::BOUNDARY_SHIFT;

/// Frames (10 ms) a segment's end must lie behind the newest frame before it is committed.
pub const COMMIT_FRAMES: u32 = 12;

/// An utterance longer than this restarts at its next committed pause (seconds).
pub const RESTART_AFTER: f64 = 8.0;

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
            ("-lw", "2.0"),
        ])?;
        Ok(StreamingPhones {
            decoder,
            utt_start: 0,
            fed: 0,
            committed_in_utt: 0,
            committed_end: 0.0,
            buf: Vec::with_capacity(1024),
        })
    }

    /// Seconds of audio fed.
    pub fn time(&self) -> f64 {
        self.fed as f64 / 16_000.0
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
        let base = self.utt_start as f64 / 16_000.0;
        let now_frame = ((self.fed - self.utt_start) / 160) as u32;
        let now = self.time();
        let mut restart = false;
        for (i, s) in segs.iter().enumerate().skip(self.committed_in_utt) {
            let phone = phone_of(&s.word);
            let end = (base + (f64::from(s.end) + 1.0) / FRAME_RATE + BOUNDARY_SHIFT).min(now);
            let start = self.committed_end;
            if end <= start {
                continue;
            }
            let is_final = all || s.end + COMMIT_FRAMES <= now_frame;
            let cut = PhoneCut::new(phone, start, end);
            if is_final && tentative.is_empty() {
                committed.push(cut);
                self.committed_end = end;
                self.committed_in_utt = i + 1;
                if phone == Phone::Pau && now - base > RESTART_AFTER {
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
            // A fresh utterance from here: the partial results stay short.
            self.decoder.end()?;
            self.decoder.start()?;
            self.utt_start = self.fed;
            self.committed_in_utt = 0;
            // Audio after the committed pause and before the restart is counted as that pause.
            if let Some(last) = committed.last_mut() {
                last.end = now;
            }
            self.committed_end = now;
            tentative.clear();
        }
        Ok(())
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
        let audio = xsheet_capture::read_all_16k(&path).expect("wav");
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
}
