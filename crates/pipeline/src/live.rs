//! The live pipeline as a library: capture → streaming recognition → the engine at a fixed
//! delay D → frames out, on a thread of its own.
//!
//! ```text
//! source ──16 kHz chunks──▶ StreamingSource ──committed/tentative──▶ DelayedStream ──frames──▶ next_frame / Iterator / run
//! (device, paced file,         (allphone, replay, ...)                (frame n out at        (LiveFrame: frame, provenance,
//!  pushed samples)                                                     n / fps + D)            capture-to-emit latency)
//! ```
//!
//! A [`Session`] is started from [`LiveOptions`]: the source ([`LiveSource`]: an input device
//! through cpal, a WAV played at real-time pace through the same capture path, or samples
//! pushed by the caller), the streaming recogniser ([`LiveRecognizer`]: by name or any
//! [`StreamingSource`]), the delay D, the [`Fallback`], and an optional monitor that plays the
//! input back at D. Frames come out of [`Session::next_frame`], the session as an iterator, or
//! the callback of [`run`]; [`Session::stop`] ends it cleanly and returns the [`LiveStats`]
//! (latency p50/p95/max, overruns, the committed phones if asked for).
//!
//! **Delay.** Frame `n` goes out when the capture clock reaches `n / fps + D`
//! ([`Session::output_delay`] is D). On top of D come the capture path's own delay
//! ([`Session::capture_delay`]: one chunk plus the resampler's) and the recogniser's lookahead
//! ([`Session::lookahead`]), which decide how much of what goes out at D is final.
//!
//! **Clock.** The capture clock is the audio heard so far: frame `n` goes out as soon as the
//! recogniser has heard the audio up to `n / fps + D`, so what a frame shows depends on the
//! audio only, never on scheduling, and a paced file gives the same frames in every run (and
//! in `xsheet live`). For a device or a paced file the wall clock is the backstop: when the
//! audio is late (a stalled device, a recogniser behind) by more than one frame, the frame
//! goes out on the newest audio's time plus the wall time since it was captured, less that
//! frame of grace, so no frame leaves later than `D` plus one frame plus one capture chunk.
//! For pushed samples there is no backstop: a caller pushing in real time gets real-time
//! frames, one pushing a file at once gets the frames as fast as the recogniser goes, the
//! same every time; once the input is finished the last frames (the last D of audio) go out
//! at once.
//!
//! **Real time.** A device callback (and [`Session::push`]) only fills preallocated chunks
//! (`xsheet_device::CaptureSink`): no allocation, no lock, no waiting. Everything else runs on
//! the session's threads.
//!
//! ```
//! use xsheet_pipeline::live::{LiveOptions, LiveSource, Session};
//!
//! let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
//! let audio = xsheet_decode::read_all_16k(fixtures.join("love.wav"))?;
//! // Samples pushed by the caller, here a whole file at once (the queue holds 30 s by default).
//! let mut session = Session::start(LiveOptions {
//!     source: LiveSource::Pushed,
//!     delay: 0.15,
//!     ..LiveOptions::default()
//! })?;
//! assert_eq!(session.output_delay(), 0.15);
//! session.push(&audio.samples, 16_000)?;
//! session.finish_input();
//! let mut frames = Vec::new();
//! for frame in &mut session {
//!     frames.push(frame?);
//! }
//! let stats = session.stop()?;
//! // love.wav is 0.975 s: round(0.975 × 30) frames, numbered in order.
//! assert_eq!(frames.len(), 29);
//! assert!(frames.iter().enumerate().all(|(i, f)| f.frame.index as usize == i));
//! assert_eq!(stats.frames, 29);
//! assert_eq!(stats.overruns, 0);
//! # Ok::<(), xsheet_core::Error>(())
//! ```

pub mod bench;

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};
use xsheet_core::{Error, Frame, PhoneCut};
use xsheet_device::{
    Chunk16k, InputInfo, LiveConfig, LiveInput, Monitor, MonitorConfig, OutputInfo, Pusher, Recv,
};
use xsheet_pocketsphinx::streaming::StreamingSource;
use xsheet_rules::DelayedStream;

use crate::registry::RecognizerName;
pub use xsheet_rules::{Config, Fallback, Provenance};

/// Where the live audio comes from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum LiveSource {
    /// An input device by name (as `xsheet devices` lists it), or the default input. Its
    /// settings are [`LiveOptions::capture`].
    Device(Option<String>),
    /// A WAV file played at real-time pace through the same capture path as a device.
    File(PathBuf),
    /// Samples given with [`Session::push`] (at [`LiveOptions::push_rate`]).
    #[default]
    Pushed,
}

/// The streaming recogniser of a session.
pub enum LiveRecognizer {
    /// By name: [`AUTO`] (the default), the recogniser right most often at the session's delay
    /// ([`xsheet_acoustic::model_for_delay`]: PocketSphinx's allphone below 80 ms,
    /// `whisper-probe-h40` from 80 to 140 ms, `whisper-probe` from 140 ms), and allphone, said
    /// in a notice, where the acoustic model cannot be loaded (the Whisper model not installed);
    /// `allphone` (or `pocketsphinx-allphone`), PocketSphinx's allphone search; `acoustic` or
    /// `acoustic:NAME` (with decoder settings, `acoustic:NAME,lag=6`), the acoustic model of
    /// `models/acoustic/` ([`xsheet_acoustic::Spec`]): the registry's names ([`RecognizerName`]).
    Named(String),
    /// Any streaming source (a [`Replay`](xsheet_pocketsphinx::streaming::Replay) of known cuts,
    /// say).
    Source(Box<dyn StreamingSource + Send>),
}

impl Default for LiveRecognizer {
    fn default() -> Self {
        LiveRecognizer::Named(AUTO.into())
    }
}

impl std::fmt::Debug for LiveRecognizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LiveRecognizer::Named(n) => f.debug_tuple("Named").field(n).finish(),
            LiveRecognizer::Source(s) => f.debug_tuple("Source").field(&s.name()).finish(),
        }
    }
}

pub use crate::registry::ALLPHONE;

/// The name of the default streaming recogniser (see [`RecognizerName::Auto`]).
pub const AUTO: &str = "auto";

impl LiveRecognizer {
    /// The recogniser itself (a named one is loaded now, by the registry:
    /// [`RecognizerName::streaming`]), for a session at delay `delay` (seconds); a fallback (only
    /// `auto` falls back) is told to `notice`.
    pub fn into_source(
        self,
        delay: f64,
        notice: &mut dyn FnMut(&str),
    ) -> Result<Box<dyn StreamingSource + Send>, Error> {
        match self {
            LiveRecognizer::Source(s) => Ok(s),
            LiveRecognizer::Named(name) => name.parse::<RecognizerName>()?.streaming(delay, notice),
        }
    }
}

/// A receiver of a session's notices ([`LiveOptions::on_notice`]).
pub type NoticeFn = Box<dyn FnMut(&str) + Send>;

/// How a session runs.
pub struct LiveOptions {
    /// Where the audio comes from.
    pub source: LiveSource,
    /// The engine's settings (fps, rules).
    pub config: Config,
    /// The fixed delay D, in seconds: frame `n` goes out when its audio is D old.
    pub delay: f64,
    /// What to show where nothing is known yet.
    pub fallback: Fallback,
    /// The streaming recogniser.
    pub recognizer: LiveRecognizer,
    /// The device settings for [`LiveSource::Device`] (rate, channels, format, period,
    /// reconnection); its `device` field is replaced by the source's name.
    pub capture: LiveConfig,
    /// Play the input back through an output device at the delay (its `delay` is set to D).
    pub monitor: Option<MonitorConfig>,
    /// Stop after this many seconds of audio.
    pub limit_seconds: Option<f64>,
    /// Keep the committed phones for [`LiveStats::cuts`] (they grow with the session; a live
    /// session keeps nothing otherwise, so its memory stays flat).
    pub keep_cuts: bool,
    /// The rate of pushed samples ([`LiveSource::Pushed`]).
    pub push_rate: u32,
    /// The capture queue, in seconds of audio (`None`: 0.5 s for a device or a file, 30 s for
    /// pushed samples, so that a file can be pushed at once). What does not fit is dropped and
    /// counted in [`LiveStats::overruns`].
    pub queue_seconds: Option<f64>,
    /// A stop flag: setting it ends the session as [`Session::stop`] does (for [`run`], from
    /// another thread or a signal handler). `None`: the session makes its own.
    pub stop: Option<Arc<AtomicBool>>,
    /// Where the session's notices go (a device lost and reopened, the default recogniser's
    /// fallback); `None`: standard error, as `xsheet live: <notice>`. Called on the session's
    /// thread, or, for the recogniser's fallback, in [`Session::start`].
    pub on_notice: Option<NoticeFn>,
}

impl Default for LiveOptions {
    fn default() -> Self {
        LiveOptions {
            source: LiveSource::default(),
            config: Config::default(),
            delay: 0.15,
            fallback: Fallback::Hold,
            recognizer: LiveRecognizer::default(),
            capture: LiveConfig::default(),
            monitor: None,
            limit_seconds: None,
            keep_cuts: false,
            push_rate: xsheet_core::audio::SAMPLE_RATE,
            queue_seconds: None,
            stop: None,
            on_notice: None,
        }
    }
}

impl std::fmt::Debug for LiveOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveOptions")
            .field("source", &self.source)
            .field("delay", &self.delay)
            .field("fallback", &self.fallback)
            .field("recognizer", &self.recognizer)
            .finish_non_exhaustive()
    }
}

/// One frame as it went out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveFrame {
    /// The frame.
    pub frame: Frame,
    /// How it was made: final (as offline), provisional, or fallback.
    pub provenance: Provenance,
    /// Capture-to-emit latency, in ms: from when the sound at the frame's start was captured
    /// (for pushed samples: pushed) to when the frame went out. `None` when that sound is no
    /// longer known (it fell out of the clock's window, or was never heard).
    pub latency_ms: Option<f64>,
}

impl LiveFrame {
    /// The frame's start, in seconds, at `fps`.
    pub fn time(&self, fps: f64) -> f64 {
        f64::from(self.frame.index) / fps
    }
}

/// What a session did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiveStats {
    /// The streaming recogniser that ran ([`Session::recognizer`]): with [`AUTO`], the model
    /// chosen for the delay, or allphone where it fell back.
    pub recognizer: String,
    /// Frames emitted.
    pub frames: u64,
    /// Seconds of audio heard.
    pub audio_seconds: f64,
    /// Capture chunks lost (the consumer fell behind, or pushed samples found the queue full);
    /// each was replaced by silence.
    pub overruns: u64,
    /// Overruns the device itself reported (ALSA xruns).
    pub device_xruns: u64,
    /// Times the input device was reopened.
    pub reconnects: u64,
    /// 16 kHz samples of silence that filled the gaps while the device was gone.
    pub gap_samples: u64,
    /// Monitor underruns (callbacks that found nothing to play).
    pub monitor_underruns: u64,
    /// Capture-to-emit latency over the frames that have one, in ms (0.1 ms bins): the median.
    pub latency_p50_ms: f64,
    /// The 95th percentile.
    pub latency_p95_ms: f64,
    /// The largest.
    pub latency_max_ms: f64,
    /// Frames the engine decided only after their deadline (they went out provisional or as
    /// fallback).
    pub late_decisions: u64,
    /// Frames the wall clock sent out before the audio up to their deadline had been heard
    /// (it was more than one frame late: a stalled device, a recogniser behind). Every other
    /// frame depends on the audio only, so two runs on the same paced file can differ in
    /// these frames alone.
    pub ahead_of_audio: u64,
    /// The committed phones, if [`LiveOptions::keep_cuts`].
    pub cuts: Vec<PhoneCut>,
    /// Frames that went out before [`Session::stop`] and were not taken with
    /// [`Session::next_frame`]: none is lost.
    pub unread: Vec<LiveFrame>,
}

/// The monitor a session plays to.
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorReport {
    /// The output device.
    pub info: OutputInfo,
    /// The delay its resampler adds, in seconds (inside D).
    pub output_delay: f64,
    /// The device's own latency as cpal reported it when the session started.
    pub device_latency: Duration,
}

/// What the session thread sends.
enum Event {
    Frame(LiveFrame),
    Done(Box<(LiveStats, Option<Error>)>),
}

/// What the session thread reports once its input is open.
struct Ready {
    info: InputInfo,
    capture_delay: f64,
    monitor: Option<MonitorReport>,
    pusher: Option<Pusher>,
}

/// A live session, running on its own thread. See the [module docs](self).
pub struct Session {
    rx: Receiver<Event>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    pusher: Option<Pusher>,
    delay: f64,
    fps: f64,
    info: InputInfo,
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
                return Err(Error::Config(
                    "the live session's thread ended before its input opened".into(),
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
    pub fn input_info(&self) -> &InputInfo {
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
            return Err(Error::Config(format!(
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
                    Some(Error::Config("the live session's thread stopped".into())),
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
                        Some(Error::Config("the live session's thread stopped".into())),
                    ))
                }
            }
        }
        if let Some(t) = self.thread.take() {
            if t.join().is_err() {
                return Err(Error::Config("the live session's thread panicked".into()));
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
    mut on_frame: impl FnMut(&LiveFrame) -> Result<(), Error>,
) -> Result<LiveStats, Error> {
    let mut session = Session::start(options)?;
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

fn open_input(
    source: &LiveSource,
    capture: LiveConfig,
    push_rate: u32,
    queue_seconds: Option<f64>,
) -> Result<(LiveInput, Option<Pusher>), Error> {
    // Capture chunks are about 10 ms.
    let chunks = |default: f64| (queue_seconds.unwrap_or(default) * 100.0).ceil().max(1.0) as usize;
    match source {
        LiveSource::File(path) => Ok((
            LiveInput::from_file_paced_with(path, None, chunks(0.5))?,
            None,
        )),
        LiveSource::Device(name) => {
            let mut config = LiveConfig {
                device: name.clone(),
                ..capture
            };
            if queue_seconds.is_some() {
                config.queue_chunks = chunks(0.5);
            }
            Ok((LiveInput::open_with(&config)?, None))
        }
        LiveSource::Pushed => {
            let (input, pusher) = LiveInput::pushed(push_rate, chunks(30.0))?;
            Ok((input, Some(pusher)))
        }
    }
}

/// Capture chunks the clock remembers (about 4 s of 10 ms chunks).
const CLOCK_CHUNKS: usize = 400;

/// Latencies in 0.1 ms bins up to 10 s: a fixed-size histogram, not a growing list.
const HISTOGRAM_BINS: usize = 100_001;

/// When each stretch of 16 kHz audio was captured.
struct CaptureClock {
    chunks: VecDeque<(u64, u64, Instant)>,
}

impl CaptureClock {
    fn note(&mut self, start: u64, end: u64, at: Instant) {
        self.chunks.push_back((start, end, at));
        if self.chunks.len() > CLOCK_CHUNKS {
            self.chunks.pop_front();
        }
    }

    /// The instant the sound at `time` seconds was captured.
    fn captured(&self, time: f64) -> Option<Instant> {
        let s = (time * xsheet_core::audio::SAMPLE_RATE_F64) as u64;
        let &(_, end, at) = self.chunks.iter().find(|(a, b, _)| *a <= s && s < *b)?;
        at.checked_sub(Duration::from_secs_f64(
            (end - s) as f64 / xsheet_core::audio::SAMPLE_RATE_F64,
        ))
    }
}

struct Params {
    fps: f64,
    delay: f64,
    /// Stop after this many 16 kHz samples.
    limit: Option<u64>,
    keep_cuts: bool,
    /// The clock is the audio heard (pushed samples), not the wall clock.
    audio_clock: bool,
    /// How late the audio may be before the wall clock sends frames out without it (one
    /// frame), for a device or a paced file.
    grace: f64,
}

/// The session thread's state.
struct Runner {
    input: LiveInput,
    monitor: Option<Monitor>,
    recognizer: Box<dyn StreamingSource + Send>,
    stream: DelayedStream,
    params: Params,
    tx: Sender<Event>,
    stop: Arc<AtomicBool>,
    notice: Option<NoticeFn>,
    clock: CaptureClock,
    histogram: Vec<u64>,
    stats: LiveStats,
    heard_end: u64,
    last_at: Instant,
    /// The input has ended.
    ended: bool,
}

/// At most this many queued chunks (10 ms each) are still heard once a session is stopping.
const MAX_DRAIN_CHUNKS: usize = 6_000;

/// Gives `message` to the session's notice receiver, or to standard error without one.
fn tell(notice: &mut Option<NoticeFn>, message: &str) {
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
        chunk: &Chunk16k,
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

    fn run(&mut self) -> Result<(), Error> {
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
                self.now()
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

    fn finish_stats(&mut self) {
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
