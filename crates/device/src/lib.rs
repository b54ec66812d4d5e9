//! Live capture for xsheet: a microphone through [cpal], or a WAV file played at real-time pace,
//! as 16 kHz mono chunks with capture timestamps.
//!
//! ```text
//! device / paced file ──callback──▶ CaptureSink ──ArrayQueue──▶ consumer thread ──channel──▶ Capture::recv_timeout
//!   (real-time thread)   (f32, fixed chunks,       (lock-free,     (Resampler16k,            (Chunk)
//!                         no alloc, no locks)       bounded)         gap = silence)
//! ```
//!
//! **Real-time safety.** The audio callback only calls [`CaptureSink::push`]: it converts the
//! device's samples to f32 into chunk buffers allocated up front, which go round between two
//! lock-free `crossbeam_queue::ArrayQueue`s (free and filled). No allocation, no lock, no
//! blocking, no printing. When no free buffer is left (the consumer is behind and the queue is
//! full) the chunk is dropped and counted ([`Capture::overruns`]); the consumer replaces it by
//! silence so timestamps stay on the device clock. Device errors are moved into a one-slot
//! lock-free mailbox and a flag; the consumer turns them into an [`Error`] from
//! [`Capture::recv_timeout`], and the capture stops.
//!
//! **Delay.** [`Capture::output_delay`] is what the capture path adds, in 16 kHz samples:
//! one capture chunk (the resampler's input chunk, about 10 ms) plus the resampler's filter
//! delay (rubato's `output_delay()`). At 16 kHz it is 160 samples (10 ms), at 48 kHz
//! 160 + 80 = 240 (15 ms). The consumer polls the queue every millisecond, on top.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cpal::traits::{DeviceTrait, StreamTrait};
use crossbeam_channel::{Receiver, RecvTimeoutError};
use xsheet_core::{Error, Result};
use xsheet_decode::{Resampler16k, MAX_RATE, MIN_RATE, SAMPLE_RATE};

mod consumer;
mod devices;
mod file;
mod monitor;
mod play;
mod push;
mod sink;

pub use cpal::SampleFormat;
pub(crate) use devices::{
    cpal_error, device_message, device_name, find_device, stream_config, Direction, Wanted,
};
pub use devices::{list_devices, ConfigRange, DeviceInfo};
pub use monitor::{Monitor, MonitorConfig, OutputInfo, PlaybackShared, PlaybackSink};
pub use play::{play, Played};
pub use push::Pusher;
pub use sink::{Block, CaptureSink, SinkReader};

use consumer::Msg;
use sink::Shared;

/// Chunks the consumer may hold for the caller before it stops taking from the queue.
const CHANNEL_DEPTH: usize = 64;

/// A run of 16 kHz mono samples from a live input.
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk {
    /// The samples, in [-1, 1].
    pub samples: Vec<f32>,
    /// The index, at 16 kHz since the stream started, of `samples[0]` (compensated for the
    /// resampler's delay: sample `k` is the sound at `k / 16000` s of the stream).
    pub start_sample: u64,
    /// When the device delivered the block that completed this chunk.
    pub captured_at: Instant,
}

/// What [`Capture::recv_timeout`] got.
#[derive(Debug, Clone, PartialEq)]
pub enum Recv {
    /// A chunk.
    Chunk(Chunk),
    /// Nothing within the timeout.
    Timeout,
    /// The input has ended (a file played to its end, or the input was stopped).
    Ended,
    /// The device failed and [`CaptureConfig::reconnect`] is set: it is being reopened (by name,
    /// with backoff). The message names the device and the error.
    Lost(String),
    /// The device is back. The next chunk is the silence that fills the gap, so that the
    /// stream's timeline continues on the wall clock; its length is set by the new stream's first
    /// chunk, and `gap_samples` is the estimate at reopening.
    Reconnected {
        /// The gap, in 16 kHz samples.
        gap_samples: u64,
        /// Attempts it took.
        attempts: u32,
    },
}

/// How to reopen a device that failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reconnect {
    /// The wait before the first attempt; it doubles after each failed one.
    pub first_wait: Duration,
    /// The longest wait between attempts.
    pub max_wait: Duration,
    /// Give up (with the error) after this long without a device; `None`: never.
    pub give_up_after: Option<Duration>,
}

impl Default for Reconnect {
    fn default() -> Self {
        Reconnect {
            first_wait: Duration::from_millis(100),
            max_wait: Duration::from_secs(2),
            give_up_after: None,
        }
    }
}

/// Where a device input stands after a failure.
#[derive(Debug)]
struct Outage {
    /// Why it failed.
    error: String,
    /// The end of the audio delivered before (16 kHz samples, on the caller's timeline) and when
    /// it was captured.
    end: u64,
    end_at: Instant,
    since: Instant,
    next_try: Instant,
    wait: Duration,
    attempts: u32,
}

/// How to open a live device. `None` fields take the device's default.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureConfig {
    /// The device: its ALSA PCM name (as `xsheet devices` lists it, e.g. `hw:CARD=0,DEV=0`) or
    /// its description; `None` for the default input.
    pub device: Option<String>,
    /// The sample rate to ask for.
    pub sample_rate: Option<u32>,
    /// The channel count to ask for.
    pub channels: Option<u16>,
    /// The sample format to ask for.
    pub sample_format: Option<SampleFormat>,
    /// How many chunks (about 10 ms each) the queue between the callback and the consumer holds.
    pub queue_chunks: usize,
    /// The device period to ask for, in frames (cpal's `BufferSize::Fixed`); `None`: the
    /// device's default.
    pub buffer_frames: Option<u32>,
    /// Reopen the device when it fails, instead of ending with the error.
    pub reconnect: Option<Reconnect>,
}

impl Default for CaptureConfig {
    fn default() -> Self {
        CaptureConfig {
            device: None,
            sample_rate: None,
            channels: None,
            sample_format: None,
            queue_chunks: 50,
            buffer_frames: None,
            reconnect: None,
        }
    }
}

/// What a live input is reading.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CaptureInfo {
    /// The device's name, or the file's path.
    pub name: String,
    /// The device rate.
    pub rate: u32,
    /// Interleaved channels.
    pub channels: u16,
    /// The device's sample format (`i16`, `f32`...).
    pub format: String,
    /// Frames per capture chunk.
    pub chunk_frames: usize,
}

/// The capture chunk for `rate` Hz (about 10 ms, the resampler's input chunk) and its resampler.
fn plan(rate: u32, channels: u16) -> Result<(usize, Resampler16k)> {
    if !(MIN_RATE..=MAX_RATE).contains(&rate) {
        return Err(Error::Config(format!(
            "audio input at {rate} Hz: xsheet takes {MIN_RATE} to {MAX_RATE} Hz"
        )));
    }
    let ten_ms = (rate as usize).div_ceil(100);
    let r = Resampler16k::with_chunk(rate, usize::from(channels), ten_ms)?;
    let chunk_frames = if r.is_passthrough() {
        ten_ms
    } else {
        r.chunk_in()
    };
    Ok((chunk_frames, r))
}

/// A live 16 kHz mono input: a device or a paced file.
pub struct Capture {
    rx: Receiver<Msg>,
    shared: Arc<Shared>,
    stream: Option<cpal::Stream>,
    threads: Vec<JoinHandle<()>>,
    info: CaptureInfo,
    delay: usize,
    ended: bool,
    /// How a device was opened (to reopen it); `None` for a file.
    config: Option<CaptureConfig>,
    outage: Option<Outage>,
    /// Added to the start of every chunk of the current device stream (the gaps so far).
    offset: u64,
    /// A chunk held back while the gap's silence goes out first.
    held: Option<Chunk>,
    /// Whether the current stream has delivered its first chunk since a reconnect.
    resync: bool,
    /// The end and capture time of the latest chunk given out.
    last_end: u64,
    last_at: Option<Instant>,
    reconnects: u64,
    gap_samples: u64,
    /// Overruns and xruns of device streams closed since.
    past_overruns: u64,
    past_xruns: u64,
}

impl std::fmt::Debug for Capture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Capture")
            .field("info", &self.info)
            .field("output_delay", &self.delay)
            .field("overruns", &self.overruns())
            .finish()
    }
}

impl Capture {
    /// Opens an input device by name (see [`CaptureConfig::device`]), or the default one, at its
    /// default configuration.
    pub fn open(device: Option<&str>) -> Result<Capture> {
        Self::open_with(&CaptureConfig {
            device: device.map(str::to_owned),
            ..CaptureConfig::default()
        })
    }

    /// Opens an input device as `config` says.
    pub fn open_with(config: &CaptureConfig) -> Result<Capture> {
        let mut input = Self::open_device(config)?;
        input.config = Some(config.clone());
        Ok(input)
    }

    fn open_device(config: &CaptureConfig) -> Result<Capture> {
        let host = cpal::default_host();
        let device = find_device(&host, Direction::Input, config.device.as_deref())?;
        let name = device_name(&device);
        let (stream_config, format) = stream_config(
            device.default_input_config(),
            Wanted {
                sample_rate: config.sample_rate,
                channels: config.channels,
                sample_format: config.sample_format,
                buffer_frames: config.buffer_frames,
            },
            || format!("audio device '{name}': no default input configuration"),
        )?;
        let rate = stream_config.sample_rate;
        let channels = stream_config.channels;
        let (chunk_frames, resampler) = plan(rate, channels)?;
        let shared = Arc::new(Shared::new());
        let (sink, reader) = CaptureSink::with_shared(
            chunk_frames * usize::from(channels),
            config.queue_chunks,
            Arc::clone(&shared),
        );
        let stream = build_stream(&device, &stream_config, format, sink, &shared)
            .map_err(|e| cpal_error(&format!("opening audio device '{name}'"), e))?;
        let info = CaptureInfo {
            name: name.clone(),
            rate,
            channels,
            format: format.to_string(),
            chunk_frames,
        };
        let mut input = Self::start(reader, resampler, info, shared)?;
        stream
            .play()
            .map_err(|e| cpal_error(&format!("starting audio device '{name}'"), e))?;
        input.stream = Some(stream);
        Ok(input)
    }

    /// Plays a WAV file at real-time pace through the same callback a device uses, in blocks
    /// of 10 ms.
    pub fn from_file_paced(path: impl AsRef<Path>) -> Result<Capture> {
        Self::from_file_paced_with(path, None, 50)
    }

    /// [`from_file_paced`](Self::from_file_paced) with blocks of `block_frames` (default 10 ms)
    /// and a queue of `queue_chunks`.
    pub fn from_file_paced_with(
        path: impl AsRef<Path>,
        block_frames: Option<usize>,
        queue_chunks: usize,
    ) -> Result<Capture> {
        let path = path.as_ref();
        let f = file::open(path)?;
        let (chunk_frames, resampler) = plan(f.rate, f.channels)?;
        let shared = Arc::new(Shared::new());
        let (sink, reader) = CaptureSink::with_shared(
            chunk_frames * usize::from(f.channels),
            queue_chunks,
            Arc::clone(&shared),
        );
        let info = CaptureInfo {
            name: path.display().to_string(),
            rate: f.rate,
            channels: f.channels,
            format: f.format.clone(),
            chunk_frames,
        };
        let block = block_frames.unwrap_or((f.rate as usize).div_ceil(100));
        let mut input = Self::start(reader, resampler, info, Arc::clone(&shared))?;
        let feeder = std::thread::Builder::new()
            .name("xsheet-paced-file".into())
            .spawn(move || file::play(f, sink, block, shared))
            .map_err(|e| Error::Io {
                at: xsheet_core::Location::default(),
                source: e,
            })?;
        input.threads.push(feeder);
        Ok(input)
    }

    /// An input fed by the caller: mono samples at `rate` Hz go in through the returned
    /// [`Pusher`] (real-time safe, like a device callback), and come out of this input as
    /// 16 kHz chunks, resampled by the consumer thread. The queue holds `queue_chunks` chunks of
    /// about 10 ms; [`Pusher::finish`] ends the input.
    pub fn pushed(rate: u32, queue_chunks: usize) -> Result<(Capture, Pusher)> {
        let (chunk_frames, resampler) = plan(rate, 1)?;
        let shared = Arc::new(Shared::new());
        let (sink, reader) =
            CaptureSink::with_shared(chunk_frames, queue_chunks, Arc::clone(&shared));
        let info = CaptureInfo {
            name: "pushed samples".into(),
            rate,
            channels: 1,
            format: "f32".into(),
            chunk_frames,
        };
        let input = Self::start(reader, resampler, info, Arc::clone(&shared))?;
        Ok((input, Pusher::new(sink, shared, rate)))
    }

    fn start(
        reader: SinkReader,
        resampler: Resampler16k,
        info: CaptureInfo,
        shared: Arc<Shared>,
    ) -> Result<Capture> {
        let delay = resampler.output_delay_samples()
            + resampler.output_len(info.chunk_frames as u64) as usize;
        let (tx, rx) = crossbeam_channel::bounded(CHANNEL_DEPTH);
        let consumer = std::thread::Builder::new()
            .name("xsheet-device-consumer".into())
            .spawn({
                let name = info.name.clone();
                move || consumer::run(reader, resampler, tx, name)
            })
            .map_err(|e| Error::Io {
                at: xsheet_core::Location::default(),
                source: e,
            })?;
        Ok(Capture {
            rx,
            shared,
            stream: None,
            threads: vec![consumer],
            info,
            delay,
            ended: false,
            config: None,
            outage: None,
            offset: 0,
            held: None,
            resync: false,
            last_end: 0,
            last_at: None,
            reconnects: 0,
            gap_samples: 0,
            past_overruns: 0,
            past_xruns: 0,
        })
    }

    /// The next chunk, waiting at most `timeout`. A device or file error comes back once as
    /// `Err` (the capture has stopped); after that, and after the end, [`Recv::Ended`]. With
    /// [`CaptureConfig::reconnect`], a device error comes back as [`Recv::Lost`] instead, then
    /// [`Recv::Reconnected`] once the device is reopened.
    pub fn recv_timeout(&mut self, timeout: Duration) -> Result<Recv> {
        if let Some(c) = self.held.take() {
            return Ok(Recv::Chunk(self.deliver(c)));
        }
        if self.outage.is_some() {
            return self.try_reconnect(timeout);
        }
        if self.ended {
            return Ok(Recv::Ended);
        }
        match self.rx.recv_timeout(timeout) {
            Ok(Msg::Chunk(mut c)) => {
                c.start_sample += self.offset;
                if self.resync {
                    self.resync = false;
                    // The new stream's first sample was captured about when this chunk began.
                    let began = c
                        .captured_at
                        .checked_sub(Duration::from_secs_f64(
                            c.samples.len() as f64 / f64::from(SAMPLE_RATE),
                        ))
                        .unwrap_or(c.captured_at);
                    let gap = match self.last_at {
                        Some(at) => (began.saturating_duration_since(at).as_secs_f64()
                            * f64::from(SAMPLE_RATE))
                        .round() as u64,
                        None => 0,
                    };
                    self.offset += gap;
                    c.start_sample += gap;
                    self.gap_samples += gap;
                    if gap > 0 {
                        let silence = Chunk {
                            samples: vec![0.0; gap as usize],
                            start_sample: self.last_end,
                            captured_at: began,
                        };
                        self.held = Some(c);
                        return Ok(Recv::Chunk(self.deliver(silence)));
                    }
                }
                Ok(Recv::Chunk(self.deliver(c)))
            }
            Ok(Msg::Ended) | Err(RecvTimeoutError::Disconnected) => {
                self.ended = true;
                Ok(Recv::Ended)
            }
            Ok(Msg::Failed(e)) => match (&self.config, self.stream.is_some()) {
                (Some(config), true) if config.reconnect.is_some() => {
                    let wait = config.reconnect.map_or(Duration::ZERO, |r| r.first_wait);
                    self.close_stream();
                    let now = Instant::now();
                    let message = e.to_string();
                    self.outage = Some(Outage {
                        error: message.clone(),
                        end: self.last_end,
                        end_at: self.last_at.unwrap_or(now),
                        since: now,
                        next_try: now + wait,
                        wait,
                        attempts: 0,
                    });
                    Ok(Recv::Lost(message))
                }
                _ => {
                    self.ended = true;
                    self.stop();
                    Err(e)
                }
            },
            Err(RecvTimeoutError::Timeout) => Ok(Recv::Timeout),
        }
    }

    fn deliver(&mut self, c: Chunk) -> Chunk {
        self.last_end = c.start_sample + c.samples.len() as u64;
        self.last_at = Some(c.captured_at);
        c
    }

    /// Stops the current device stream and its consumer, keeping their counts.
    fn close_stream(&mut self) {
        self.past_overruns += self.shared.overruns.load(Ordering::Relaxed);
        self.past_xruns += self.shared.xruns.load(Ordering::Relaxed);
        self.shared.stop.store(true, Ordering::Release);
        if let Some(stream) = self.stream.take() {
            let _ = stream.pause();
            drop(stream);
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }

    fn try_reconnect(&mut self, timeout: Duration) -> Result<Recv> {
        let (Some(config), Some(outage)) = (self.config.clone(), self.outage.as_mut()) else {
            return Ok(Recv::Ended);
        };
        let policy = config.reconnect.unwrap_or_default();
        let now = Instant::now();
        if now < outage.next_try {
            std::thread::sleep((outage.next_try - now).min(timeout));
            return Ok(Recv::Timeout);
        }
        outage.attempts += 1;
        match Self::open_device(&config) {
            Ok(mut fresh) => {
                std::mem::swap(&mut self.rx, &mut fresh.rx);
                std::mem::swap(&mut self.shared, &mut fresh.shared);
                self.stream = fresh.stream.take();
                self.threads = std::mem::take(&mut fresh.threads);
                self.delay = fresh.delay;
                self.info = fresh.info.clone();
                drop(fresh);
                let attempts = outage.attempts;
                let gap =
                    (outage.end_at.elapsed().as_secs_f64() * f64::from(SAMPLE_RATE)).round() as u64;
                self.last_end = outage.end;
                self.last_at = Some(outage.end_at);
                self.offset = outage.end;
                self.outage = None;
                self.resync = true;
                self.reconnects += 1;
                Ok(Recv::Reconnected {
                    gap_samples: gap,
                    attempts,
                })
            }
            Err(e) => {
                if policy
                    .give_up_after
                    .is_some_and(|limit| outage.since.elapsed() >= limit)
                {
                    let message = format!(
                        "{}; reopening it failed for {:.1} s ({} attempts), the last time: {e}",
                        outage.error,
                        outage.since.elapsed().as_secs_f64(),
                        outage.attempts
                    );
                    self.outage = None;
                    self.ended = true;
                    return Err(device_message(message));
                }
                outage.wait = (outage.wait * 2)
                    .min(policy.max_wait)
                    .max(Duration::from_millis(1));
                outage.next_try = Instant::now() + outage.wait;
                Ok(Recv::Timeout)
            }
        }
    }

    /// Times the device was reopened after failing.
    pub fn reconnects(&self) -> u64 {
        self.reconnects
    }

    /// 16 kHz samples of silence put in for the time the device was gone.
    pub fn gap_samples(&self) -> u64 {
        self.gap_samples
    }

    /// Chunks dropped because the queue was full (the consumer fell behind). Each is replaced
    /// by silence in the output.
    pub fn overruns(&self) -> u64 {
        self.past_overruns + self.shared.overruns.load(Ordering::Relaxed)
    }

    /// Overruns the device itself reported (ALSA xruns).
    pub fn device_xruns(&self) -> u64 {
        self.past_xruns + self.shared.xruns.load(Ordering::Relaxed)
    }

    /// The delay the capture path adds, in seconds: one capture chunk plus the resampler's
    /// filter delay.
    pub fn output_delay(&self) -> f64 {
        xsheet_core::audio::seconds(self.delay as u64)
    }

    /// [`output_delay`](Self::output_delay) in 16 kHz samples.
    pub fn output_delay_samples(&self) -> usize {
        self.delay
    }

    /// What is being read.
    pub fn info(&self) -> &CaptureInfo {
        &self.info
    }

    /// Stops the device (or file) and the consumer thread. Idempotent; also done on drop.
    pub fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(stream) = self.stream.take() {
            let _ = stream.pause();
            drop(stream);
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        self.ended = true;
        self.outage = None;
        self.held = None;
    }
}

impl Drop for Capture {
    fn drop(&mut self) {
        self.stop();
    }
}

fn build_stream(
    device: &cpal::Device,
    config: &cpal::StreamConfig,
    format: SampleFormat,
    mut sink: CaptureSink,
    shared: &Arc<Shared>,
) -> std::result::Result<cpal::Stream, String> {
    macro_rules! build {
        ($t:ty) => {{
            let errors = Arc::clone(shared);
            device
                .build_input_stream::<$t, _, _>(
                    config.clone(),
                    move |data: &[$t], _: &cpal::InputCallbackInfo| sink.push(data, Instant::now()),
                    move |e| errors.device_error(e),
                    None,
                )
                .map_err(|e| e.to_string())
        }};
    }
    match format {
        SampleFormat::I8 => build!(i8),
        SampleFormat::I16 => build!(i16),
        SampleFormat::I32 => build!(i32),
        SampleFormat::I64 => build!(i64),
        SampleFormat::U8 => build!(u8),
        SampleFormat::U16 => build!(u16),
        SampleFormat::U32 => build!(u32),
        SampleFormat::U64 => build!(u64),
        SampleFormat::F32 => build!(f32),
        SampleFormat::F64 => build!(f64),
        other => Err(format!("sample format {other} is not supported by xsheet")),
    }
}
