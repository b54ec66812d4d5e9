//! The session's runner thread: it hears the captured chunks, commits the recogniser's phones to
//! the engine, and sends each frame out when the capture clock reaches its deadline.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;
use xsheet_core::{Error, Frame, PhoneCut};
use xsheet_device::{Capture, Chunk, Monitor, Recv};
use xsheet_pocketsphinx::streaming::StreamingSource;
use xsheet_rules::DelayedStream;

use super::clock::CaptureClock;
use super::session::Event;
use super::{LiveFrame, LiveStats, NoticeFn, Provenance};

/// Latencies in 0.1 ms bins up to 10 s: a fixed-size histogram, not a growing list.
pub(super) const HISTOGRAM_BINS: usize = 100_001;

pub(super) struct Params {
    pub(super) fps: f64,
    pub(super) delay: f64,
    /// Stop after this many 16 kHz samples.
    pub(super) limit: Option<u64>,
    pub(super) keep_cuts: bool,
    /// The clock is the audio heard (pushed samples), not the wall clock.
    pub(super) audio_clock: bool,
    /// How late the audio may be before the wall clock sends frames out without it (one
    /// frame), for a device or a paced file.
    pub(super) grace: f64,
}

/// The session thread's state.
pub(super) struct Runner {
    pub(super) input: Capture,
    pub(super) monitor: Option<Monitor>,
    pub(super) recognizer: Box<dyn StreamingSource + Send>,
    pub(super) stream: DelayedStream,
    pub(super) params: Params,
    pub(super) tx: Sender<Event>,
    pub(super) stop: Arc<AtomicBool>,
    pub(super) notice: Option<NoticeFn>,
    pub(super) clock: CaptureClock,
    pub(super) histogram: Vec<u64>,
    pub(super) stats: LiveStats,
    pub(super) heard_end: u64,
    pub(super) last_at: Instant,
    /// The input has ended.
    pub(super) ended: bool,
}

/// At most this many queued chunks (10 ms each) are still heard once a session is stopping.
const MAX_DRAIN_CHUNKS: usize = 6_000;

/// Gives `message` to the session's notice receiver, or to standard error without one.
pub(super) fn tell(notice: &mut Option<NoticeFn>, message: &str) {
    match notice {
        Some(f) => f(message),
        None => eprintln!("xsheet live: {message}"),
    }
}

impl Runner {
    fn say(&mut self, message: &str) {
        tell(&mut self.notice, message);
    }

    /// The capture clock now: the audio heard, held back by the wall clock only when the
    /// audio is late (see the module's **Clock**).
    fn now(&self) -> f64 {
        let heard = self.heard_end as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
        if self.params.audio_clock {
            heard
        } else {
            // The newest audio's time plus how long ago it was captured, less the grace.
            let wall = heard + self.last_at.elapsed().as_secs_f64() - self.params.grace;
            heard.max(wall)
        }
    }

    fn stopping(&self) -> bool {
        self.stop.load(Ordering::Acquire)
    }

    fn emit(&mut self, frames: &[(Frame, Provenance)]) {
        for &(frame, provenance) in frames {
            let t = f64::from(frame.index) / self.params.fps;
            let latency_ms = self
                .clock
                .captured(t)
                .map(|at| at.elapsed().as_secs_f64() * 1000.0);
            if let Some(l) = latency_ms {
                self.histogram[((l * 10.0).round() as usize).min(HISTOGRAM_BINS - 1)] += 1;
            }
            self.stats.frames += 1;
            let sent = self.tx.send(Event::Frame(LiveFrame {
                frame,
                provenance,
                latency_ms,
            }));
            if sent.is_err() {
                // Nobody takes frames any more: the session is being dropped.
                self.stop.store(true, Ordering::Release);
            }
        }
    }

    fn commit(&mut self, committed: &mut Vec<PhoneCut>) -> Result<(), Error> {
        for c in committed.drain(..) {
            if self.params.keep_cuts {
                self.stats.cuts.push(c);
            }
            self.stream.push_phone(c)?;
        }
        Ok(())
    }

    fn hear(
        &mut self,
        chunk: &Chunk,
        committed: &mut Vec<PhoneCut>,
        tentative: &mut Vec<PhoneCut>,
    ) -> Result<(), Error> {
        if let Some(m) = &mut self.monitor {
            m.push(chunk)?;
        }
        let end = chunk.start_sample + chunk.samples.len() as u64;
        self.clock.note(chunk.start_sample, end, chunk.captured_at);
        self.heard_end = end;
        self.last_at = chunk.captured_at;
        committed.clear();
        self.recognizer.feed(&chunk.samples, committed, tentative)?;
        self.commit(committed)?;
        self.stream.set_tentative(tentative);
        Ok(())
    }

    pub(super) fn run(&mut self) -> Result<(), Error> {
        let (mut committed, mut tentative) = (Vec::new(), Vec::new());
        let mut due = Vec::new();
        self.last_at = Instant::now();
        // Once stopping, what is already captured (queued) is still heard, so that no sample a
        // push accepted is lost; capture then stops. The queue is bounded, and so is this.
        let mut drained = 0usize;
        loop {
            let stopping = self.stopping();
            if stopping {
                drained += 1;
                if drained > MAX_DRAIN_CHUNKS {
                    break;
                }
            }
            let wait = if stopping {
                Duration::ZERO
            } else {
                Duration::from_millis(5)
            };
            let mut reached_limit = false;
            match self.input.recv_timeout(wait)? {
                Recv::Chunk(mut chunk) => {
                    if let Some(limit) = self.params.limit {
                        let room = limit.saturating_sub(chunk.start_sample) as usize;
                        if chunk.samples.len() >= room {
                            chunk.samples.truncate(room);
                            reached_limit = true;
                        }
                    }
                    self.hear(&chunk, &mut committed, &mut tentative)?;
                }
                Recv::Timeout if stopping => break,
                Recv::Timeout => {}
                Recv::Ended => break,
                Recv::Lost(why) => {
                    self.say(&format!(
                        "{why}; reconnecting (frames go on from the fallback)"
                    ));
                }
                Recv::Reconnected {
                    gap_samples,
                    attempts,
                } => {
                    let message = format!(
                        "{} is back after {:.2} s ({attempts} attempts); the gap is silence",
                        self.input.info().name,
                        gap_samples as f64 / xsheet_core::audio::SAMPLE_RATE_F64
                    );
                    self.say(&message);
                }
            }
            if let Some(m) = &self.monitor {
                m.check()?;
            }
            let now = self.now();
            due.clear();
            self.stream.emit_due(now, &mut |f, how| due.push((f, how)));
            let heard = self.heard_end as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
            let (fps, delay) = (self.params.fps, self.params.delay);
            self.stats.ahead_of_audio += due
                .iter()
                .filter(|(f, _)| f64::from(f.index) / fps + delay > heard + 1e-9)
                .count() as u64;
            self.emit(&due);
            if reached_limit {
                break;
            }
        }
        // Nothing more is heard: capture stops, and every phone left is committed.
        self.ended = true;
        self.stats.overruns = self.input.overruns();
        self.stats.device_xruns = self.input.device_xruns();
        self.stats.reconnects = self.input.reconnects();
        self.stats.gap_samples = self.input.gap_samples();
        self.input.stop();
        committed.clear();
        self.recognizer.finish(&mut committed)?;
        self.commit(&mut committed)?;
        self.stream.set_tentative(&[]);
        // Frames of the last of the audio still go out at their deadlines; at once when
        // stopping, or when the clock is the pushed audio (it has ended): nothing can change
        // them any more.
        let total = (self.heard_end as f64 / xsheet_core::audio::SAMPLE_RATE_F64 * self.params.fps)
            .round() as u32;
        while self.stream.next_frame() < total {
            let now = if self.stopping() || self.params.audio_clock {
                f64::from(total - 1) / self.params.fps + self.params.delay
            } else {
                // No audio is coming to be late: the wall clock from the last audio, no grace.
                self.heard_end as f64 / xsheet_core::audio::SAMPLE_RATE_F64
                    + self.last_at.elapsed().as_secs_f64()
            };
            due.clear();
            self.stream.emit_due(now, &mut |f, how| {
                if f.index < total {
                    due.push((f, how));
                }
            });
            self.emit(&due);
            if self.stream.next_frame() < total {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        if let Some(mut m) = self.monitor.take() {
            // What is queued is D of audio: let it play out.
            m.drain(Duration::from_secs_f64(self.params.delay + 0.5));
            self.stats.monitor_underruns = m.underruns();
        }
        Ok(())
    }

    pub(super) fn finish_stats(&mut self) {
        self.stats.audio_seconds = self.heard_end as f64 / xsheet_core::audio::SAMPLE_RATE_F64;
        self.stats.late_decisions = self.stream.late_decisions();
        if !self.ended {
            // Ended on an error: the counts so far.
            self.stats.overruns = self.input.overruns();
            self.stats.device_xruns = self.input.device_xruns();
            self.stats.reconnects = self.input.reconnects();
            self.stats.gap_samples = self.input.gap_samples();
        }
        let counted: u64 = self.histogram.iter().sum();
        let quantile = |q: f64| {
            let target = (q * counted as f64).ceil().max(1.0) as u64;
            let mut seen = 0;
            for (bin, n) in self.histogram.iter().enumerate() {
                seen += n;
                if seen >= target {
                    return bin as f64 / 10.0;
                }
            }
            0.0
        };
        self.stats.latency_p50_ms = quantile(0.5);
        self.stats.latency_p95_ms = quantile(0.95);
        self.stats.latency_max_ms = quantile(1.0);
    }
}
