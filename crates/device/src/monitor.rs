//! The monitor: the input played back through an output device, delayed by the same D as the
//! frames, so that voice and mouth stay in sync.
//!
//! ```text
//! Chunk ──Monitor::push──▶ Upsampler (16 kHz → device rate) ──ArrayQueue<f32>──▶ PlaybackSink::fill (callback)
//!   (pipeline thread: may allocate)                               (lock-free ring)   (real-time: no alloc, no lock)
//! ```
//!
//! **Timing.** The output stream runs from [`Monitor::open`], writing silence. The first
//! [`Monitor::push`] pre-fills the ring with silence so that the sound captured at `t` comes out
//! of the device at `t + D`: the pre-fill is D minus the age of the first sample (how long ago it
//! was captured), minus the device's own latency (cpal's `playback - callback` of the latest
//! callback), minus the resampler's filter delay ([`Monitor::output_delay`]). After that the ring
//! plays contiguously. A callback that finds the ring empty writes silence, counts an underrun and
//! owes the frames it made up: as soon as the ring has data again that many frames are skipped,
//! so the sound stays at `t + D` instead of slipping later with every underrun.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use audioadapter_buffers::direct::InterleavedSlice;
use cpal::traits::{DeviceTrait, StreamTrait};
use cpal::{FromSample, Sample, SampleFormat};
use crossbeam_queue::ArrayQueue;
use rubato::{Fft, FixedSync, Resampler};
use xsheet_core::{Error, Result};
use xsheet_decode::{MAX_RATE, MIN_RATE, SAMPLE_RATE};

use crate::sink::{Failure, Shared};
use crate::{
    cpal_error, device_message, device_name, find_device, stream_config, Chunk, Direction, Wanted,
};

/// How to open the monitor's output device. `None` fields take the device's default.
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorConfig {
    /// The output device: its ALSA PCM name or its description; `None` for the default output.
    pub device: Option<String>,
    /// The sample rate to ask for.
    pub sample_rate: Option<u32>,
    /// The channel count to ask for (the mono input goes to every channel).
    pub channels: Option<u16>,
    /// The sample format to ask for.
    pub sample_format: Option<SampleFormat>,
    /// The device period to ask for, in frames (cpal's `BufferSize::Fixed`).
    pub buffer_frames: Option<u32>,
    /// The delay D, in seconds: the sound captured at `t` comes out at `t + D`.
    pub delay: f64,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        MonitorConfig {
            device: None,
            sample_rate: None,
            channels: None,
            sample_format: None,
            buffer_frames: None,
            delay: 0.15,
        }
    }
}

/// What the monitor plays to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputInfo {
    /// The device's name.
    pub name: String,
    /// The device rate.
    pub rate: u32,
    /// Interleaved channels.
    pub channels: u16,
    /// The sample format.
    pub format: String,
}

/// Counters and flags the output callback shares with the pipeline thread, all atomic.
#[derive(Debug)]
pub struct PlaybackShared {
    /// Set once the ring has been pre-filled: from then on an empty ring is an underrun.
    primed: AtomicBool,
    /// Callbacks that found the ring empty (after priming).
    underruns: AtomicU64,
    /// Frames of silence written for want of data.
    underrun_frames: AtomicU64,
    /// The device latency (cpal's playback − callback) at the latest callback, in ns + 1
    /// (0: no callback yet).
    latency_ns: AtomicU64,
    /// Callbacks run.
    callbacks: AtomicU64,
    errors: Shared,
}

impl PlaybackShared {
    fn new() -> Self {
        PlaybackShared {
            primed: AtomicBool::new(false),
            underruns: AtomicU64::new(0),
            underrun_frames: AtomicU64::new(0),
            latency_ns: AtomicU64::new(0),
            callbacks: AtomicU64::new(0),
            errors: Shared::new(),
        }
    }
}

/// The real-time half of the monitor: what the output callback calls.
///
/// [`fill`](Self::fill) pops mono samples from a lock-free ring and writes each to every channel
/// of the device's frames, converted to its sample format. It never allocates, locks, blocks or
/// prints. When the ring is empty it writes silence, counts an underrun and skips as many frames
/// later (see the module docs).
#[derive(Debug)]
pub struct PlaybackSink {
    ring: Arc<ArrayQueue<f32>>,
    shared: Arc<PlaybackShared>,
    channels: usize,
    /// Frames of silence made up and not yet skipped.
    debt: u64,
}

impl PlaybackSink {
    /// A sink over `ring`, for `channels` interleaved channels, and the shared counters.
    pub fn new(ring: Arc<ArrayQueue<f32>>, channels: u16) -> (PlaybackSink, Arc<PlaybackShared>) {
        let shared = Arc::new(PlaybackShared::new());
        (
            PlaybackSink {
                ring,
                shared: Arc::clone(&shared),
                channels: usize::from(channels.max(1)),
                debt: 0,
            },
            shared,
        )
    }

    /// Marks the ring as pre-filled: from now on an empty ring is an underrun. (The monitor does
    /// this itself; for tests.)
    pub fn prime(shared: &PlaybackShared) {
        shared.primed.store(true, Ordering::Release);
    }

    /// Fills one callback's buffer of interleaved frames. `latency` is the device's latency at
    /// this callback (playback − callback), if known. Real-time safe.
    pub fn fill<T>(&mut self, data: &mut [T], latency: Option<Duration>)
    where
        T: Sample + FromSample<f32>,
    {
        self.shared.callbacks.fetch_add(1, Ordering::Relaxed);
        if let Some(l) = latency {
            let ns = u64::try_from(l.as_nanos()).unwrap_or(u64::MAX - 1);
            self.shared.latency_ns.store(ns + 1, Ordering::Relaxed);
        }
        let primed = self.shared.primed.load(Ordering::Acquire);
        // Pay back frames made up earlier, from what has arrived since.
        while self.debt > 0 && self.ring.pop().is_some() {
            self.debt -= 1;
        }
        let mut short = 0u64;
        for frame in data.chunks_mut(self.channels) {
            let x = match self.ring.pop() {
                Some(x) => x,
                None => {
                    if primed {
                        short += 1;
                    }
                    0.0
                }
            };
            let s = T::from_sample_(x);
            for d in frame {
                *d = s;
            }
        }
        if short > 0 {
            self.debt += short;
            self.shared.underruns.fetch_add(1, Ordering::Relaxed);
            self.shared
                .underrun_frames
                .fetch_add(short, Ordering::Relaxed);
        }
    }
}

/// 16 kHz mono to the device rate: rubato's synchronous FFT resampler in chunks of about 10 ms.
/// Its output lags its input by [`delay`](Upsampler::delay) output samples; the monitor counts
/// that as part of D rather than trimming it.
struct Upsampler {
    fft: Fft<f32>,
    pending: Vec<f32>,
    fill: usize,
    out: Vec<f32>,
    delay: usize,
}

fn rubato_error(e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::engine("monitor resampler", e)
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Upsampler {
    /// `None` when the device runs at 16 kHz.
    fn new(rate: u32) -> Result<Option<Upsampler>> {
        if rate == SAMPLE_RATE {
            return Ok(None);
        }
        let g = gcd(u64::from(rate), u64::from(SAMPLE_RATE)).max(1);
        let in_min = (u64::from(SAMPLE_RATE) / g) as usize;
        let out_min = (u64::from(rate) / g) as usize;
        // At least 10 ms in, an even number of whole-ratio blocks.
        let mut k = 160usize.div_ceil(in_min).max(2);
        if k % 2 == 1 {
            k += 1;
        }
        let (chunk_in, chunk_out) = (k * in_min, k * out_min);
        let fft = Fft::<f32>::new(
            SAMPLE_RATE as usize,
            rate as usize,
            chunk_in,
            1,
            1,
            FixedSync::Both,
        )
        .map_err(rubato_error)?;
        if fft.input_frames_next() != chunk_in || fft.output_frames_next() != chunk_out {
            return Err(Error::engine_message(format!(
                "monitor resampler: rubato chose chunks of {} in, {} out for {rate} Hz \
                 (expected {chunk_in}, {chunk_out})",
                fft.input_frames_next(),
                fft.output_frames_next()
            )));
        }
        let delay = fft.output_delay();
        Ok(Some(Upsampler {
            fft,
            pending: vec![0.0; chunk_in],
            fill: 0,
            out: vec![0.0; chunk_out],
            delay,
        }))
    }

    /// Feeds `input`; `emit` gets every output sample ready.
    fn process(&mut self, mut input: &[f32], emit: &mut impl FnMut(f32)) -> Result<()> {
        while !input.is_empty() {
            let take = (self.pending.len() - self.fill).min(input.len());
            self.pending[self.fill..self.fill + take].copy_from_slice(&input[..take]);
            self.fill += take;
            input = &input[take..];
            if self.fill == self.pending.len() {
                let n_in = self.pending.len();
                let n_out = self.out.len();
                let i = InterleavedSlice::new(&self.pending[..], 1, n_in).map_err(rubato_error)?;
                let mut o =
                    InterleavedSlice::new_mut(&mut self.out[..], 1, n_out).map_err(rubato_error)?;
                let (_, produced) = self
                    .fft
                    .process_into_buffer(&i, &mut o, None)
                    .map_err(rubato_error)?;
                self.fill = 0;
                for &x in &self.out[..produced.min(n_out)] {
                    emit(if x.is_finite() {
                        x.clamp(-1.0, 1.0)
                    } else {
                        0.0
                    });
                }
            }
        }
        Ok(())
    }
}

/// Plays live 16 kHz audio through an output device at a fixed delay D behind its capture.
pub struct Monitor {
    ring: Arc<ArrayQueue<f32>>,
    shared: Arc<PlaybackShared>,
    stream: Option<cpal::Stream>,
    upsampler: Option<Upsampler>,
    info: OutputInfo,
    delay: f64,
    /// The next 16 kHz sample expected (`None` before the first push).
    next: Option<u64>,
    prefill: Option<Duration>,
    late: Option<Duration>,
    dropped: u64,
    gap_samples: u64,
    zeros: Vec<f32>,
}

impl std::fmt::Debug for Monitor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Monitor")
            .field("info", &self.info)
            .field("delay", &self.delay)
            .field("prefill", &self.prefill)
            .field("underruns", &self.underruns())
            .finish_non_exhaustive()
    }
}

impl Monitor {
    /// Opens the output device and starts it (playing silence until the first
    /// [`push`](Self::push)).
    pub fn open(config: &MonitorConfig) -> Result<Monitor> {
        if !(config.delay.is_finite() && (0.0..=10.0).contains(&config.delay)) {
            return Err(Error::Config(format!(
                "monitor: a delay of {} s (0 to 10 s)",
                config.delay
            )));
        }
        let host = cpal::default_host();
        let device = find_device(&host, Direction::Output, config.device.as_deref())?;
        let name = device_name(&device);
        let (sc, format) = stream_config(
            device.default_output_config(),
            Wanted {
                sample_rate: config.sample_rate,
                channels: config.channels,
                sample_format: config.sample_format,
                buffer_frames: config.buffer_frames,
            },
            || format!("audio output '{name}': no default output configuration"),
        )?;
        let rate = sc.sample_rate;
        if !(MIN_RATE..=MAX_RATE).contains(&rate) {
            return Err(Error::Config(format!(
                "audio output at {rate} Hz: xsheet plays {MIN_RATE} to {MAX_RATE} Hz"
            )));
        }
        let upsampler = Upsampler::new(rate)?;
        // D plus a second of room, at the device rate.
        let capacity = ((config.delay + 1.0) * f64::from(rate)) as usize;
        let ring = Arc::new(ArrayQueue::new(capacity.max(1)));
        let (sink, shared) = PlaybackSink::new(Arc::clone(&ring), sc.channels);
        let stream = build_output(&device, &sc, format, sink, &shared)
            .map_err(|e| cpal_error(&format!("opening audio output '{name}'"), e))?;
        stream
            .play()
            .map_err(|e| cpal_error(&format!("starting audio output '{name}'"), e))?;
        Ok(Monitor {
            ring,
            shared,
            stream: Some(stream),
            upsampler,
            info: OutputInfo {
                name,
                rate,
                channels: sc.channels,
                format: format.to_string(),
            },
            delay: config.delay,
            next: None,
            prefill: None,
            late: None,
            dropped: 0,
            gap_samples: 0,
            zeros: vec![0.0; 160],
        })
    }

    /// Queues one chunk for playback. The first chunk sets the pre-fill (see the module docs);
    /// a chunk that starts after the one expected is preceded by silence for the gap. Returns an
    /// error naming the device if it has failed.
    pub fn push(&mut self, chunk: &Chunk) -> Result<()> {
        self.check()?;
        let rate = f64::from(self.info.rate);
        if self.next.is_none() {
            let age = chunk.captured_at.elapsed().as_secs_f64()
                + chunk.samples.len() as f64 / f64::from(SAMPLE_RATE);
            let frames = (self.delay - age - self.device_latency().as_secs_f64()) * rate
                - self.output_delay_frames() as f64;
            let frames = if frames < 0.0 {
                self.late = Some(Duration::from_secs_f64(-frames / rate));
                0
            } else {
                frames.round() as usize
            };
            self.prefill = Some(Duration::from_secs_f64(frames as f64 / rate));
            for _ in 0..frames {
                if self.ring.push(0.0).is_err() {
                    self.dropped += 1;
                }
            }
            self.next = Some(chunk.start_sample);
        }
        let next = self.next.unwrap_or(chunk.start_sample);
        if chunk.start_sample > next {
            let mut gap = chunk.start_sample - next;
            self.gap_samples += gap;
            while gap > 0 {
                let n = gap.min(self.zeros.len() as u64) as usize;
                let zeros = std::mem::take(&mut self.zeros);
                let r = self.feed(&zeros[..n]);
                self.zeros = zeros;
                r?;
                gap -= n as u64;
            }
        }
        // A chunk that overlaps what was played already is played from where it was left.
        let skip = next.saturating_sub(chunk.start_sample) as usize;
        if skip < chunk.samples.len() {
            self.feed(&chunk.samples[skip..])?;
        }
        self.next = Some(next.max(chunk.start_sample + chunk.samples.len() as u64));
        PlaybackSink::prime(&self.shared);
        Ok(())
    }

    fn feed(&mut self, samples: &[f32]) -> Result<()> {
        let ring = &self.ring;
        let dropped = &mut self.dropped;
        let mut emit = |x: f32| {
            if ring.push(x).is_err() {
                *dropped += 1;
            }
        };
        match &mut self.upsampler {
            Some(u) => u.process(samples, &mut emit),
            None => {
                for &x in samples {
                    emit(x.clamp(-1.0, 1.0));
                }
                Ok(())
            }
        }
    }

    /// An error naming the device if it has failed (its stream has stopped).
    pub fn check(&self) -> Result<()> {
        if self.shared.errors.failed.load(Ordering::Acquire) {
            let why = match self.shared.errors.failure.pop() {
                Some(Failure::Device(e)) => e.to_string(),
                Some(Failure::File(e)) => e.to_string(),
                None => "stopped".into(),
            };
            // Keep it failed for later calls.
            return Err(device_message(format!(
                "audio output '{}' failed: {why}; monitor stopped",
                self.info.name
            )));
        }
        Ok(())
    }

    /// The delay the monitor's resampler adds, in seconds (rubato's `output_delay()`; 0 at
    /// 16 kHz). It is taken out of the pre-fill, so it is part of D, not on top of it.
    pub fn output_delay(&self) -> f64 {
        self.output_delay_frames() as f64 / f64::from(self.info.rate)
    }

    /// [`output_delay`](Self::output_delay) in output frames (at the device's rate).
    pub fn output_delay_frames(&self) -> usize {
        self.upsampler.as_ref().map_or(0, |u| u.delay)
    }

    /// The device's own latency as cpal reported it at the latest callback (0 before any).
    pub fn device_latency(&self) -> Duration {
        match self.shared.latency_ns.load(Ordering::Relaxed) {
            0 => Duration::ZERO,
            n => Duration::from_nanos(n - 1),
        }
    }

    /// The silence put ahead of the first sample (`None` before the first push).
    pub fn prefill(&self) -> Option<Duration> {
        self.prefill
    }

    /// How much later than D the first sample will come out, when it arrived too late to make
    /// D (D is shorter than the capture, device and resampler delays together).
    pub fn late_by(&self) -> Option<Duration> {
        self.late
    }

    /// Callbacks that found the ring empty after it was primed.
    pub fn underruns(&self) -> u64 {
        self.shared.underruns.load(Ordering::Relaxed)
    }

    /// Frames of silence written for want of data (and skipped later to stay at D).
    pub fn underrun_frames(&self) -> u64 {
        self.shared.underrun_frames.load(Ordering::Relaxed)
    }

    /// Samples that found the ring full and were dropped.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// 16 kHz samples of silence played for gaps in the input.
    pub fn gap_samples(&self) -> u64 {
        self.gap_samples
    }

    /// Output callbacks run so far.
    pub fn callbacks(&self) -> u64 {
        self.shared.callbacks.load(Ordering::Relaxed)
    }

    /// Frames queued and not yet played.
    pub fn queued(&self) -> usize {
        self.ring.len()
    }

    /// What is being played to.
    pub fn info(&self) -> &OutputInfo {
        &self.info
    }

    /// The input has ended: lets what is queued play out (at most `max`), then stops the
    /// device. The ring running dry now is the end, not an underrun.
    pub fn drain(&mut self, max: Duration) {
        self.shared.primed.store(false, Ordering::Release);
        let deadline = Instant::now() + max;
        while !self.ring.is_empty() && Instant::now() < deadline && self.check().is_ok() {
            std::thread::sleep(Duration::from_millis(5));
        }
        self.stop();
    }

    /// Stops the device. Idempotent; also done on drop.
    pub fn stop(&mut self) {
        if let Some(s) = self.stream.take() {
            let _ = s.pause();
            drop(s);
        }
    }
}

impl Drop for Monitor {
    fn drop(&mut self) {
        self.stop();
    }
}

fn build_output(
    device: &cpal::Device,
    config: &cpal::StreamConfig,
    format: SampleFormat,
    mut sink: PlaybackSink,
    shared: &Arc<PlaybackShared>,
) -> std::result::Result<cpal::Stream, String> {
    macro_rules! build {
        ($t:ty) => {{
            let errors = Arc::clone(shared);
            device
                .build_output_stream::<$t, _, _>(
                    config.clone(),
                    move |data: &mut [$t], info: &cpal::OutputCallbackInfo| {
                        let ts = info.timestamp();
                        sink.fill(data, Some(ts.playback.duration_since(ts.callback)))
                    },
                    move |e| errors.errors.device_error(e),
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
