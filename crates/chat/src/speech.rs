//! The speech workers: threads that own the TTS engines and the recogniser, and turn a typed
//! message (text with emotion tags) or a recorded one (WAV, with or without its text) into a
//! wave and its frames. The async server hands them jobs through a bounded queue and never
//! blocks on them.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use xsheet_core::Animation;
use xsheet_pipeline::say::{Said, Say, SayOptions};
use xsheet_pipeline::{EarsOptions, SyncOptions, Syncer};
use xsheet_rules::Config;
use xsheet_tts::{Speech, Timing};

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
    let mut say = Say::new();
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
        if let Err(e) = run(job, &mut say, &mut syncer, &ears) {
            eprintln!("warning: chat: the {engine} engine did not warm up: {e}");
        }
    }
    {
        let (count, signal) = &*warmed;
        *count.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        signal.notify_all();
    }
    while let Ok((job, reply)) = rx.recv() {
        let result = run(job, &mut say, &mut syncer, &ears);
        let _ = reply.send(result);
    }
}

/// A job through the say pipeline ([`xsheet_pipeline::say`]), with the closing tail: typed
/// text through its engine, or a recording timed by the ears.
fn run(
    job: Job,
    say: &mut Say,
    syncer: &mut Option<Syncer>,
    ears: &EarsOptions,
) -> Result<Spoken, String> {
    let options = SayOptions {
        config: job.rules,
        keymap: None,
        tail: true,
    };
    let (said, words) = match job.work {
        Work::Say {
            text,
            engine,
            voice,
        } => {
            let said = say
                .say(&engine, &text, Some(&voice), &options)
                .map_err(|e| e.to_string())?;
            let words = xsheet_cuts::transcript::strip_tags(&text).unwrap_or_default();
            (said, words)
        }
        Work::Voice { wav, transcript } => {
            let audio = xsheet_decode::read_bytes_16k(wav, "the voice message")
                .map_err(|e| e.to_string())?;
            let mut warnings: Vec<String> =
                audio.warnings().iter().map(ToString::to_string).collect();
            let heard = audio.quantized();
            if syncer.is_none() {
                let s = Syncer::new(&SyncOptions {
                    ears: ears.clone(),
                    config: options.config.clone(),
                })
                .map_err(|e| e.to_string())?;
                warnings.extend(s.notices().iter().cloned());
                *syncer = Some(s);
            }
            let Some(s) = syncer.as_mut() else {
                return Err("the recogniser did not load".to_string());
            };
            let synced = s
                .sync_samples(&heard, transcript.as_deref())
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
            // The recording as a speech timed by the ears.
            let speech = Speech {
                samples: xsheet_core::audio::to_i16(&heard),
                rate: xsheet_core::audio::SAMPLE_RATE,
                cuts: synced.cuts,
                timing: Timing::Aligned,
                warnings,
            };
            (
                Said::of(speech, &options).map_err(|e| e.to_string())?,
                words,
            )
        }
    };
    Ok(Spoken {
        duration: said.speech.duration(),
        wav: said.wav,
        animation: said.animation,
        words,
        warnings: said.speech.warnings,
    })
}
