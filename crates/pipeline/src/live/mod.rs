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
//! Once a file has ended no audio can be late: the frames of its last D go out on the wall
//! clock from its last audio, with no grace.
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

mod clock;
mod input;
mod runner;
mod session;

pub use session::{run, Session};

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use xsheet_core::{Error, Frame, PhoneCut};
use xsheet_device::{CaptureConfig, MonitorConfig, OutputInfo};
use xsheet_pocketsphinx::streaming::StreamingSource;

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
    pub capture: CaptureConfig,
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
            capture: CaptureConfig::default(),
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
