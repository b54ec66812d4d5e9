//! The speech workers: threads that own the TTS engines and the recogniser, and turn a typed
//! message (text with emotion tags) or a recorded one (WAV, with or without its text) into a
//! wave and its frames. The async server hands them jobs through a bounded queue and never
//! blocks on them.

use std::collections::HashMap;
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use xsheet_core::{Animation, Cuts, Phone, PhoneCut};
use xsheet_pipeline::{EarsOptions, SyncOptions, Syncer};
use xsheet_rules::engine::EMOTION_TAIL;
use xsheet_rules::Config;
use xsheet_tts::Engine;

/// What to say.
#[derive(Debug)]
pub(crate) enum Work {
    /// Typed text, spoken by `engine` with `voice`.
    Say {
        text: String,
        engine: String,
        voice: String,
    },
    /// A recording (a WAV file's bytes), aligned with its text or recognised without.
    Voice {
        wav: Vec<u8>,
        transcript: Option<String>,
    },
}

/// A job: the work and the rules' settings of the speaker's avatar (its keymap).
#[derive(Debug)]
pub(crate) struct Job {
    pub work: Work,
    pub rules: Config,
}

/// What a job gave.
#[derive(Debug)]
pub(crate) struct Spoken {
    /// The wave, 16-bit mono, as a WAV file.
    pub wav: Vec<u8>,
    /// Its length in seconds.
    pub duration: f64,
    /// The frames.
    pub animation: Animation,
    /// The words heard (a voice message without text) or given.
    pub words: String,
    /// What was not quite right.
    pub warnings: Vec<String>,
}

type Reply = tokio::sync::oneshot::Sender<Result<Spoken, String>>;

/// The workers and their queue.
#[derive(Debug)]
pub(crate) struct Speakers {
    tx: Option<crossbeam_channel::Sender<(Job, Reply)>>,
    threads: Vec<JoinHandle<()>>,
    /// How many workers have warmed up, and a signal each time one has.
    warmed: Arc<(Mutex<usize>, Condvar)>,
}

/// The queue is full.
#[derive(Debug)]
pub(crate) struct Busy;

impl Speakers {
    /// `workers` threads (at least one) behind a queue of `queue` jobs.
    pub fn start(
        workers: usize,
        queue: usize,
        ears: EarsOptions,
        warm: Vec<(String, String)>,
    ) -> Speakers {
        let (tx, rx) = crossbeam_channel::bounded::<(Job, Reply)>(queue.max(1));
        let warmed = Arc::new((Mutex::new(0usize), Condvar::new()));
        let threads = (0..workers.max(1))
            .filter_map(|i| {
                let rx = rx.clone();
                let ears = ears.clone();
                let warm = warm.clone();
                let warmed = warmed.clone();
                std::thread::Builder::new()
                    .name(format!("xsheet-chat-speech-{i}"))
                    .spawn(move || worker(rx, ears, warm, warmed))
                    .ok()
            })
            .collect();
        Speakers {
            tx: Some(tx),
            threads,
            warmed,
        }
    }

    /// Waits until every worker has warmed up, or `timeout` has passed; returns whether they
    /// all have.
    pub fn wait_warm(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let (count, signal) = &*self.warmed;
        let mut n = count.lock().unwrap_or_else(|e| e.into_inner());
        while *n < self.threads.len() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return false;
            }
            n = signal
                .wait_timeout(n, left)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        true
    }

    /// Queues a job; its result comes on the receiver. Refused when the queue is full.
    pub fn submit(
        &self,
        job: Job,
    ) -> Result<tokio::sync::oneshot::Receiver<Result<Spoken, String>>, Busy> {
        let (reply, rx) = tokio::sync::oneshot::channel();
        match &self.tx {
            Some(tx) => tx.try_send((job, reply)).map_err(|_| Busy)?,
            None => return Err(Busy),
        }
        Ok(rx)
    }
}

impl Drop for Speakers {
    fn drop(&mut self) {
        self.tx = None;
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// A worker: first it loads each engine and its aligner by saying a word with one of its voices
/// (`warm`: engine and voice), so that the first message is not slower than the rest; then it
/// takes jobs until the queue closes.
fn worker(
    rx: crossbeam_channel::Receiver<(Job, Reply)>,
    ears: EarsOptions,
    warm: Vec<(String, String)>,
    warmed: Arc<(Mutex<usize>, Condvar)>,
) {
    let mut engines: HashMap<String, Box<dyn Engine>> = HashMap::new();
    let mut syncer: Option<Syncer> = None;
    for (engine, voice) in warm {
        let job = Job {
            work: Work::Say {
                text: "Hello.".to_string(),
                engine: engine.clone(),
                voice,
            },
            rules: Config::default(),
        };
        if let Err(e) = run(job, &mut engines, &mut syncer, &ears) {
            eprintln!("warning: chat: the {engine} engine did not warm up: {e}");
        }
    }
    {
        let (count, signal) = &*warmed;
        *count.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        signal.notify_all();
    }
    while let Ok((job, reply)) = rx.recv() {
        let result = run(job, &mut engines, &mut syncer, &ears);
        let _ = reply.send(result);
    }
}

fn run(
    job: Job,
    engines: &mut HashMap<String, Box<dyn Engine>>,
    syncer: &mut Option<Syncer>,
    ears: &EarsOptions,
) -> Result<Spoken, String> {
    let (samples, cuts, words, warnings) = match job.work {
        Work::Say {
            text,
            engine,
            voice,
        } => {
            if !engines.contains_key(&engine) {
                let e = xsheet_tts::engine(&engine).map_err(|e| e.to_string())?;
                engines.insert(engine.clone(), e);
            }
            let Some(e) = engines.get_mut(&engine) else {
                return Err(format!("the engine {engine} did not load"));
            };
            let speech = e.speak(&text, Some(&voice)).map_err(|e| e.to_string())?;
            let words = xsheet_cuts::transcript::strip_tags(&text).unwrap_or_default();
            (speech.samples, speech.cuts, words, speech.warnings)
        }
        Work::Voice { wav, transcript } => {
            let audio = xsheet_capture::read_bytes_16k(wav, "the voice message")
                .map_err(|e| e.to_string())?;
            let mut warnings: Vec<String> =
                audio.warnings().iter().map(ToString::to_string).collect();
            let samples = audio.to_i16();
            if syncer.is_none() {
                let s = Syncer::new(&SyncOptions {
                    ears: ears.clone(),
                    config: job.rules.clone(),
                })
                .map_err(|e| e.to_string())?;
                warnings.extend(s.notices().iter().cloned());
                *syncer = Some(s);
            }
            let Some(s) = syncer.as_mut() else {
                return Err("the recogniser did not load".to_string());
            };
            let synced = s
                .sync_samples(&samples, transcript.as_deref())
                .map_err(|e| e.to_string())?;
            let words = match &transcript {
                Some(t) => xsheet_cuts::transcript::strip_tags(t).unwrap_or_default(),
                None => synced
                    .cuts
                    .words
                    .iter()
                    .map(|w| w.word.as_str())
                    .collect::<Vec<_>>()
                    .join(" "),
            };
            warnings.extend(synced.warnings);
            (samples, synced.cuts, words, warnings)
        }
    };
    let cuts = with_tail(cuts);
    let animation = xsheet_rules::animate(&cuts, &job.rules).map_err(|e| e.to_string())?;
    let wav = wav_bytes(&samples)?;
    Ok(Spoken {
        wav,
        duration: samples.len() as f64 / 16_000.0,
        animation,
        words,
        warnings,
    })
}

/// The cuts with a closing pause that lasts [`EMOTION_TAIL`] past the last word, so an emotion
/// at the sentence's end shows after the speech, as the rules play it.
fn with_tail(mut cuts: Cuts) -> Cuts {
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

/// 16 kHz 16-bit mono samples as a WAV file.
fn wav_bytes(samples: &[i16]) -> Result<Vec<u8>, String> {
    xsheet_capture::encode_wav_16bit(samples, 16_000)
        .map_err(|e| format!("cannot write the speech as WAV: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use xsheet_core::WordCut;

    #[test]
    fn the_tail_outlasts_the_last_word() {
        let p = |s, e| PhoneCut::new(Phone::from_arpabet("aa").expect("aa"), s, e);
        let cuts = Cuts {
            phones: vec![p(0.0, 0.5)],
            words: vec![WordCut::new("ah", 0.0, 0.5)],
            alphabet: Default::default(),
        };
        let t = with_tail(cuts);
        assert_eq!(t.phones.len(), 2);
        assert!((t.duration() - (0.5 + EMOTION_TAIL)).abs() < 1e-9);
        let again = with_tail(t.clone());
        assert_eq!(
            again.phones.len(),
            2,
            "a closing pause is lengthened, not added"
        );
    }
}
