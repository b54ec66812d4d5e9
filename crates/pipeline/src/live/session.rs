//! The [`Session`]: started from [`LiveOptions`], its runner thread spawned, its frames taken
//! one by one, as an iterator or by [`run`], and stopped cleanly.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError};
use xsheet_core::Error;
use xsheet_device::{CaptureInfo, Monitor, MonitorConfig, Pusher};
use xsheet_rules::DelayedStream;

use super::clock::{CaptureClock, CLOCK_CHUNKS};
use super::input::open_input;
use super::runner::{tell, Params, Runner, HISTOGRAM_BINS};
use super::{LiveFrame, LiveOptions, LiveSource, LiveStats, MonitorReport};

/// What the session thread sends.
pub(super) enum Event {
    Frame(LiveFrame),
    Done(Box<(LiveStats, Option<Error>)>),
}

/// What the session thread reports once its input is open.
struct Ready {
    info: CaptureInfo,
    capture_delay: f64,
    monitor: Option<MonitorReport>,
    pusher: Option<Pusher>,
}

/// A live session, running on its own thread. See the [module docs](super).
pub struct Session {
    rx: Receiver<Event>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    pusher: Option<Pusher>,
    delay: f64,
    fps: f64,
    info: CaptureInfo,
    capture_delay: f64,
    monitor: Option<MonitorReport>,
    recognizer: String,
    lookahead: f64,
    done: Option<(LiveStats, Option<Error>)>,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("input", &self.info.name)
            .field("delay", &self.delay)
            .field("recognizer", &self.recognizer)
            .finish_non_exhaustive()
    }
}

fn spawn_error(e: std::io::Error) -> Error {
    Error::Io {
        at: xsheet_core::Location::default(),
        source: e,
    }
}

impl Session {
    /// Opens the source (and the monitor), loads the recogniser and starts the session's
    /// thread. Errors (no such device, not a WAV file, a bad delay) come back from here.
    pub fn start(options: LiveOptions) -> Result<Session, Error> {
        let LiveOptions {
            source,
            config,
            delay,
            fallback,
            recognizer,
            capture,
            monitor,
            limit_seconds,
            keep_cuts,
            push_rate,
            queue_seconds,
            stop,
            on_notice,
        } = options;
        config.validate()?;
        if let Some(s) = limit_seconds {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::Config(format!(
                    "a limit of {s} s: give a positive number of seconds"
                )));
            }
        }
        if let Some(q) = queue_seconds {
            if !(q.is_finite() && q > 0.0 && q <= 3600.0) {
                return Err(Error::Config(format!(
                    "a capture queue of {q} s: give 0 to 3600 seconds"
                )));
            }
        }
        let fps = config.fps;
        let stream = DelayedStream::new(config, delay, fallback)?;
        let mut on_notice = on_notice;
        let recognizer = recognizer.into_source(delay, &mut |m: &str| tell(&mut on_notice, m))?;
        let recognizer_name = recognizer.name().to_owned();
        let lookahead = recognizer.lookahead();
        let stop = stop.unwrap_or_default();
        let (tx, rx) = crossbeam_channel::unbounded();
        let (ready_tx, ready_rx) = crossbeam_channel::bounded::<Result<Ready, Error>>(1);
        let audio_clock = source == LiveSource::Pushed;
        let params = Params {
            fps,
            delay,
            limit: limit_seconds.map(|s| (s * xsheet_core::audio::SAMPLE_RATE_F64).round() as u64),
            keep_cuts,
            audio_clock,
            grace: 1.0 / fps,
        };
        let thread_stop = Arc::clone(&stop);
        let thread_recognizer_name = recognizer_name.clone();
        let thread = std::thread::Builder::new()
            .name("xsheet-device-session".into())
            .spawn(move || {
                // The input and the monitor hold cpal streams: they are opened, used and
                // dropped on this thread.
                let opened = open_input(&source, capture, push_rate, queue_seconds).and_then(
                    |(input, pusher)| {
                        let monitor = match monitor {
                            Some(m) => Some(Monitor::open(&MonitorConfig { delay, ..m })?),
                            None => None,
                        };
                        Ok((input, pusher, monitor))
                    },
                );
                let (input, monitor) = match opened {
                    Ok((input, pusher, monitor)) => {
                        let ready = Ready {
                            info: input.info().clone(),
                            capture_delay: input.output_delay(),
                            monitor: monitor.as_ref().map(|m| MonitorReport {
                                info: m.info().clone(),
                                output_delay: m.output_delay(),
                                device_latency: m.device_latency(),
                            }),
                            pusher,
                        };
                        if ready_tx.send(Ok(ready)).is_err() {
                            return;
                        }
                        (input, monitor)
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let mut runner = Runner {
                    input,
                    monitor,
                    recognizer,
                    stream,
                    params,
                    tx,
                    stop: thread_stop,
                    notice: on_notice,
                    clock: CaptureClock {
                        chunks: VecDeque::with_capacity(CLOCK_CHUNKS + 1),
                    },
                    histogram: vec![0u64; HISTOGRAM_BINS],
                    stats: LiveStats {
                        recognizer: thread_recognizer_name,
                        ..LiveStats::default()
                    },
                    heard_end: 0,
                    last_at: Instant::now(),
                    ended: false,
                };
                let error = runner.run().err();
                runner.finish_stats();
                let Runner { stats, tx, .. } = runner;
                let _ = tx.send(Event::Done(Box::new((stats, error))));
            })
            .map_err(spawn_error)?;
        let ready = match ready_rx.recv() {
            Ok(Ok(r)) => r,
            Ok(Err(e)) => {
                let _ = thread.join();
                return Err(e);
            }
            Err(_) => {
                let _ = thread.join();
                return Err(Error::engine_message(
                    "the live session's thread ended before its input opened",
                ));
            }
        };
        Ok(Session {
            rx,
            stop,
            thread: Some(thread),
            pusher: ready.pusher,
            delay,
            fps,
            info: ready.info,
            capture_delay: ready.capture_delay,
            monitor: ready.monitor,
            recognizer: recognizer_name,
            lookahead,
            done: None,
        })
    }

    /// The delay D the session adds, in seconds: frame `n` goes out when the capture clock
    /// reaches `n / fps + D` (as rubato's `output_delay()` reports its own).
    pub fn output_delay(&self) -> f64 {
        self.delay
    }

    /// What the capture path adds before audio reaches the recogniser, in seconds (one capture
    /// chunk plus the resampler's delay).
    pub fn capture_delay(&self) -> f64 {
        self.capture_delay
    }

    /// How long after a phone's end the recogniser commits it, in seconds.
    pub fn lookahead(&self) -> f64 {
        self.lookahead
    }

    /// The recogniser's name.
    pub fn recognizer(&self) -> &str {
        &self.recognizer
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// What is being captured (the device and its rate, or the file).
    pub fn input_info(&self) -> &CaptureInfo {
        &self.info
    }

    /// The monitor, if one plays.
    pub fn monitor(&self) -> Option<&MonitorReport> {
        self.monitor.as_ref()
    }

    /// Gives mono samples in [-1, 1] at `rate` Hz to a [`LiveSource::Pushed`] session; they
    /// count as captured now. Real-time safe: it never allocates, locks (it only tries) or
    /// waits, so it may be called from an audio callback. What finds the capture queue full is
    /// dropped and counted as overruns ([`LiveOptions::queue_seconds`]).
    pub fn push(&self, samples: &[f32], rate: u32) -> Result<(), Error> {
        let Some(p) = &self.pusher else {
            return Err(Error::State(format!(
                "samples pushed to a session reading {}: only a LiveSource::Pushed session takes them",
                self.info.name
            )));
        };
        if rate != p.rate() {
            return Err(Error::Config(format!(
                "samples pushed at {rate} Hz to a session started for {} Hz (LiveOptions::push_rate)",
                p.rate()
            )));
        }
        p.push(samples)
    }

    /// No more samples ([`LiveSource::Pushed`]): the session hears what was pushed, sends the
    /// last frames, and ends. Does nothing for other sources.
    pub fn finish_input(&self) {
        if let Some(p) = &self.pusher {
            p.finish();
        }
    }

    /// Asks the session to stop without waiting: capture stops, the audio already captured (the
    /// queue) is heard, the phones heard are committed, and the frames for the audio heard go out
    /// at once; the iterator then ends.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::Release);
    }

    /// Whether the session has ended and every frame has been taken.
    pub fn ended(&self) -> bool {
        self.done.is_some()
    }

    /// The next frame, waiting at most `timeout`. `Ok(None)` when none came in time, or when
    /// the session has ended ([`ended`](Self::ended) tells which). An error that ended the
    /// session (the device failed) comes back once, after the frames before it.
    pub fn next_frame(&mut self, timeout: Duration) -> Result<Option<LiveFrame>, Error> {
        if let Some((_, error)) = &mut self.done {
            return match error.take() {
                Some(e) => Err(e),
                None => Ok(None),
            };
        }
        let event = match self.rx.recv_timeout(timeout) {
            Ok(e) => e,
            Err(RecvTimeoutError::Timeout) => return Ok(None),
            Err(RecvTimeoutError::Disconnected) => {
                self.done = Some((
                    LiveStats::default(),
                    Some(Error::engine_message("the live session's thread stopped")),
                ));
                return self.next_frame(timeout);
            }
        };
        match event {
            Event::Frame(f) => Ok(Some(f)),
            Event::Done(done) => {
                self.done = Some(*done);
                self.next_frame(timeout)
            }
        }
    }

    /// Stops the session cleanly: capture stops, the phones heard so far are committed and
    /// their frames go out, the thread is joined. Frames not taken yet are in
    /// [`LiveStats::unread`]. Returns the session's error if it ended on one that
    /// [`next_frame`](Self::next_frame) has not returned.
    pub fn stop(mut self) -> Result<LiveStats, Error> {
        self.request_stop();
        if let Some(p) = &self.pusher {
            p.finish();
        }
        let mut unread = Vec::new();
        while self.done.is_none() {
            match self.rx.recv() {
                Ok(Event::Frame(f)) => unread.push(f),
                Ok(Event::Done(done)) => self.done = Some(*done),
                Err(_) => {
                    self.done = Some((
                        LiveStats::default(),
                        Some(Error::engine_message("the live session's thread stopped")),
                    ))
                }
            }
        }
        if let Some(t) = self.thread.take() {
            if t.join().is_err() {
                return Err(Error::engine_message("the live session's thread panicked"));
            }
        }
        let (mut stats, error) = self.done.take().unwrap_or_default();
        if let Some(e) = error {
            return Err(e);
        }
        stats.unread = unread;
        Ok(stats)
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(p) = &self.pusher {
            p.finish();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Iterator for Session {
    type Item = Result<LiveFrame, Error>;

    /// The next frame, waiting for it; `None` once the session has ended.
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            match self.next_frame(Duration::from_secs(3600)) {
                Ok(Some(f)) => return Some(Ok(f)),
                Ok(None) if self.ended() => return None,
                Ok(None) => {}
                Err(e) => return Some(Err(e)),
            }
        }
    }
}

/// Runs a session to its end (a file played out, pushed samples finished, the stop flag set,
/// or the limit reached), handing each frame to `on_frame` as it goes out. An error from
/// `on_frame` stops the session and comes back.
pub fn run(
    options: LiveOptions,
    on_frame: impl FnMut(&LiveFrame) -> Result<(), Error>,
) -> Result<LiveStats, Error> {
    play_out(Session::start(options)?, on_frame)
}

/// [`run`]'s loop, on a session already started.
pub(super) fn play_out(
    mut session: Session,
    mut on_frame: impl FnMut(&LiveFrame) -> Result<(), Error>,
) -> Result<LiveStats, Error> {
    loop {
        match session.next_frame(Duration::from_secs(3600)) {
            Ok(Some(f)) => {
                if let Err(e) = on_frame(&f) {
                    let _ = session.stop();
                    return Err(e);
                }
            }
            Ok(None) if session.ended() => break,
            Ok(None) => {}
            Err(e) => return Err(e),
        }
    }
    session.stop()
}
