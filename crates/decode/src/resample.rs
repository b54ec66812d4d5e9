//! The resampler stage: any rate, any channel count, in chunks of any size, to 16 kHz mono.

use audioadapter_buffers::direct::InterleavedSlice;
use rubato::{Fft, FixedSync, Resampler};
use xsheet_core::{Error, Result};

use crate::{MAX_RATE, MIN_RATE, SAMPLE_RATE};

/// The input chunk (in frames) that [`Resampler16k::new`] aims for: about 21 ms at 48 kHz.
pub const DEFAULT_CHUNK: usize = 1024;

/// A streaming band-limited resampler from any rate in [`MIN_RATE`]..=[`MAX_RATE`] and any
/// number of interleaved channels to 16 kHz mono.
///
/// Channels are averaged to mono, then resampled by rubato's synchronous FFT resampler
/// ([`rubato::Fft`], a windowed-sinc anti-aliasing filter as long as one chunk, applied by
/// overlap-add in the frequency domain). At 16 kHz in, samples pass through untouched.
///
/// **Time alignment.** The FFT resampler delays its output by [`output_delay`] samples (half an
/// output chunk). `Resampler16k` drops that many samples from the start of its output, so output
/// sample `k` is the signal at time `k / 16000` s of the input, and [`finish`] pads the end with
/// silence so that the whole output is exactly `round(frames_in × 16000 / rate)` samples. The
/// delay is still *latency*: a sample that went in comes out `output_delay()` samples (plus up to
/// one chunk of buffering) later.
///
/// **No allocation.** All buffers are allocated by the constructor; [`process`] and [`finish`]
/// only push into the caller's `Vec`, which does not allocate while it has the capacity that
/// [`max_output_len`] and [`max_finish_len`] give.
///
/// Samples out are clamped to [-1, 1] (the filter can ring a little past full scale); non-finite
/// samples in are read as 0.
///
/// ```
/// use xsheet_decode::Resampler16k;
/// let mut r = Resampler16k::new(48_000, 2)?;
/// let stereo = vec![0.25_f32; 2 * 4800]; // 0.1 s of interleaved stereo
/// let mut out = Vec::with_capacity(r.max_output_len(stereo.len()) + r.max_finish_len());
/// r.process(&stereo, &mut out)?;
/// r.finish(&mut out)?;
/// assert_eq!(out.len(), 1600);
/// assert!((out[800] - 0.25).abs() < 1e-3);
/// # Ok::<(), xsheet_core::Error>(())
/// ```
///
/// [`output_delay`]: Resampler16k::output_delay
/// [`finish`]: Resampler16k::finish
/// [`process`]: Resampler16k::process
/// [`max_output_len`]: Resampler16k::max_output_len
/// [`max_finish_len`]: Resampler16k::max_finish_len
pub struct Resampler16k {
    rate: u32,
    channels: usize,
    /// `None` when the input is already at 16 kHz.
    engine: Option<Engine>,
    /// The start of an interleaved frame whose other channels have not arrived yet.
    carry: Vec<f32>,
    frames_in: u64,
    emitted: u64,
    finished: bool,
}

struct Engine {
    fft: Fft<f32>,
    /// One input chunk of mono samples, filled up to `fill`.
    pending: Vec<f32>,
    fill: usize,
    /// One output chunk.
    out: Vec<f32>,
    /// Output samples still to drop to compensate the delay.
    skip: usize,
    delay: usize,
}

impl std::fmt::Debug for Resampler16k {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Resampler16k")
            .field("rate", &self.rate)
            .field("channels", &self.channels)
            .field("chunk_in", &self.chunk_in())
            .field("chunk_out", &self.chunk_out())
            .field("output_delay_samples", &self.output_delay_samples())
            .field("frames_in", &self.frames_in)
            .field("emitted", &self.emitted)
            .finish()
    }
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// The input and output chunk sizes for `rate` Hz and a wanted input chunk of `chunk` frames:
/// an even number of the smallest whole-ratio blocks (a 7-smooth number of them), so that the filter's centre, half a chunk
/// in, falls on a whole output sample and the delay is exactly `chunk_out / 2`.
pub(crate) fn plan(rate: u32, chunk: usize) -> (usize, usize) {
    let g = gcd(u64::from(rate), u64::from(SAMPLE_RATE)).max(1);
    let in_min = (u64::from(rate) / g).max(1) as usize;
    let out_min = (u64::from(SAMPLE_RATE) / g) as usize;
    let mut k = chunk.div_ceil(in_min).max(2);
    // Even, and with no prime factor above 7, so that the FFT sizes (2 × chunk) stay fast.
    while k % 2 == 1 || !is_7_smooth(k) {
        k += 1;
    }
    (k * in_min, k * out_min)
}

fn is_7_smooth(mut n: usize) -> bool {
    for p in [2, 3, 5, 7] {
        while n % p == 0 {
            n /= p;
        }
    }
    n == 1
}

/// `round(frames × 16000 / rate)`, halves rounded up.
pub(crate) fn output_len_for(frames: u64, rate: u32) -> u64 {
    let rate = u128::from(rate.max(1));
    ((u128::from(frames) * u128::from(SAMPLE_RATE) + rate / 2) / rate) as u64
}

fn clamp_unit(x: f32) -> f32 {
    if x.is_finite() {
        x.clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

impl Resampler16k {
    /// A resampler from `rate` Hz and `channels` interleaved channels, with input chunks of
    /// about [`DEFAULT_CHUNK`] frames.
    pub fn new(rate: u32, channels: usize) -> Result<Self> {
        Self::with_chunk(rate, channels, DEFAULT_CHUNK)
    }

    /// A resampler whose input chunk is about `chunk` frames (at least `chunk`, rounded up to what
    /// the ratio allows). A longer chunk means a longer, sharper anti-aliasing filter and a longer
    /// delay (half an output chunk); a shorter one the opposite.
    pub fn with_chunk(rate: u32, channels: usize, chunk: usize) -> Result<Self> {
        if !(MIN_RATE..=MAX_RATE).contains(&rate) {
            return Err(Error::Config(format!(
                "resampler: unsupported input rate {rate} Hz (xsheet resamples {MIN_RATE} to {MAX_RATE} Hz)"
            )));
        }
        if channels == 0 || channels > usize::from(u16::MAX) {
            return Err(Error::Config(format!(
                "resampler: {channels} channels (1 to 65535 can be mixed down)"
            )));
        }
        if chunk == 0 {
            return Err(Error::Config("resampler: a chunk of 0 frames".into()));
        }
        let engine = if rate == SAMPLE_RATE {
            None
        } else {
            Some(Engine::new(rate, chunk)?)
        };
        Ok(Resampler16k {
            rate,
            channels,
            engine,
            carry: Vec::with_capacity(channels),
            frames_in: 0,
            emitted: 0,
            finished: false,
        })
    }

    /// The input rate.
    pub fn input_rate(&self) -> u32 {
        self.rate
    }

    /// The number of interleaved input channels.
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Whether samples pass through unresampled (the input is already 16 kHz).
    pub fn is_passthrough(&self) -> bool {
        self.engine.is_none()
    }

    /// The input frames the FFT resampler takes at a time (1 when passing through).
    pub fn chunk_in(&self) -> usize {
        self.engine.as_ref().map_or(1, |e| e.pending.len())
    }

    /// The 16 kHz samples each input chunk gives (1 when passing through).
    pub fn chunk_out(&self) -> usize {
        self.engine.as_ref().map_or(1, |e| e.out.len())
    }

    /// The delay the FFT resampler adds, in seconds (rubato's `output_delay()`; 0 when passing
    /// through). The output is already compensated for it (see the type's docs): this is the
    /// latency it costs.
    pub fn output_delay(&self) -> f64 {
        xsheet_core::audio::seconds(self.output_delay_samples() as u64)
    }

    /// [`output_delay`](Self::output_delay) in 16 kHz output samples.
    pub fn output_delay_samples(&self) -> usize {
        self.engine.as_ref().map_or(0, |e| e.delay)
    }

    /// Frames taken in so far.
    pub fn frames_in(&self) -> u64 {
        self.frames_in
    }

    /// Samples given out so far.
    pub fn samples_out(&self) -> u64 {
        self.emitted
    }

    /// The output length that `frames` input frames make: `round(frames × 16000 / rate)`.
    pub fn output_len(&self, frames: u64) -> u64 {
        output_len_for(frames, self.rate)
    }

    /// The most samples one [`process`](Self::process) call with `input_len` interleaved samples
    /// can push.
    pub fn max_output_len(&self, input_len: usize) -> usize {
        let frames = (self.carry.len() + input_len) / self.channels;
        match &self.engine {
            None => frames,
            Some(e) => (e.fill + frames) / e.pending.len() * e.out.len(),
        }
    }

    /// The most samples [`finish`](Self::finish) can push.
    pub fn max_finish_len(&self) -> usize {
        self.engine.as_ref().map_or(0, |e| 2 * e.out.len())
    }

    /// The samples the internal buffers hold room for (fixed at construction).
    pub fn buffer_capacity(&self) -> usize {
        self.carry.capacity()
            + self
                .engine
                .as_ref()
                .map_or(0, |e| e.pending.capacity() + e.out.capacity())
    }

    /// Takes `input` (interleaved frames of [`channels`](Self::channels) samples; a frame may be
    /// split across calls) and pushes the 16 kHz mono samples that are ready onto `out`. Returns
    /// how many were pushed.
    pub fn process(&mut self, input: &[f32], out: &mut Vec<f32>) -> Result<usize> {
        if self.finished {
            return Err(Error::State(
                "resampler: process called after finish (call reset first)".into(),
            ));
        }
        let before = out.len();
        let ch = self.channels;
        let mut rest = input;
        if !self.carry.is_empty() {
            let need = ch - self.carry.len();
            let take = need.min(rest.len());
            self.carry.extend_from_slice(&rest[..take]);
            rest = &rest[take..];
            if self.carry.len() == ch {
                let m = mix(&self.carry);
                self.carry.clear();
                self.push_mono(m, out)?;
            }
        }
        let whole = rest.len() / ch * ch;
        if ch == 1 {
            self.push_block(&rest[..whole], out)?;
        } else {
            for frame in rest[..whole].chunks_exact(ch) {
                let m = mix(frame);
                self.push_mono(m, out)?;
            }
        }
        self.carry.extend_from_slice(&rest[whole..]);
        Ok(out.len() - before)
    }

    /// Ends the stream: pushes what is left, padded with silence, so that the whole output is
    /// exactly [`output_len`](Self::output_len)`(frames_in)` samples. A partial frame left over
    /// from [`process`](Self::process) is dropped. Returns how many samples were pushed.
    pub fn finish(&mut self, out: &mut Vec<f32>) -> Result<usize> {
        if self.finished {
            return Ok(0);
        }
        self.finished = true;
        self.carry.clear();
        let target = output_len_for(self.frames_in, self.rate);
        let before = out.len();
        if let Some(e) = &mut self.engine {
            // Bounded: each round gives a chunk_out of samples, and at most delay + one chunk
            // are missing.
            let mut rounds = 0;
            while self.emitted < target && rounds < 4 {
                e.pending[e.fill..].fill(0.0);
                e.fill = e.pending.len();
                let left = target - self.emitted;
                self.emitted += e.run(out, left)?;
                rounds += 1;
            }
        }
        Ok(out.len() - before)
    }

    /// Makes the resampler ready for a new stream at the same rate and channel count.
    pub fn reset(&mut self) {
        if let Some(e) = &mut self.engine {
            e.fft.reset();
            e.fill = 0;
            e.skip = e.delay;
        }
        self.carry.clear();
        self.frames_in = 0;
        self.emitted = 0;
        self.finished = false;
    }

    fn push_mono(&mut self, x: f32, out: &mut Vec<f32>) -> Result<()> {
        self.frames_in += 1;
        match &mut self.engine {
            None => {
                out.push(clamp_unit(x));
                self.emitted += 1;
            }
            Some(e) => {
                e.pending[e.fill] = if x.is_finite() { x } else { 0.0 };
                e.fill += 1;
                if e.fill == e.pending.len() {
                    self.emitted += e.run(out, u64::MAX)?;
                }
            }
        }
        Ok(())
    }

    fn push_block(&mut self, mut xs: &[f32], out: &mut Vec<f32>) -> Result<()> {
        self.frames_in += xs.len() as u64;
        match &mut self.engine {
            None => {
                out.extend(xs.iter().map(|&x| clamp_unit(x)));
                self.emitted += xs.len() as u64;
            }
            Some(e) => {
                while !xs.is_empty() {
                    let room = e.pending.len() - e.fill;
                    let take = room.min(xs.len());
                    for (d, &s) in e.pending[e.fill..e.fill + take].iter_mut().zip(xs) {
                        *d = if s.is_finite() { s } else { 0.0 };
                    }
                    e.fill += take;
                    xs = &xs[take..];
                    if e.fill == e.pending.len() {
                        self.emitted += e.run(out, u64::MAX)?;
                    }
                }
            }
        }
        Ok(())
    }
}

fn mix(frame: &[f32]) -> f32 {
    let sum: f32 = frame
        .iter()
        .map(|&s| if s.is_finite() { s } else { 0.0 })
        .sum();
    sum / frame.len() as f32
}

fn rubato_error(e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::engine("resampler", e)
}

impl Engine {
    fn new(rate: u32, chunk: usize) -> Result<Self> {
        let (chunk_in, chunk_out) = plan(rate, chunk);
        let fft = Fft::<f32>::new(
            rate as usize,
            SAMPLE_RATE as usize,
            chunk_in,
            1,
            1,
            FixedSync::Both,
        )
        .map_err(rubato_error)?;
        let delay = fft.output_delay();
        if fft.input_frames_next() != chunk_in
            || fft.output_frames_next() != chunk_out
            || delay * 2 != chunk_out
        {
            return Err(Error::engine_message(format!(
                "resampler: rubato chose chunks of {} in, {} out, delay {} for {rate} Hz (expected \
                 {chunk_in}, {chunk_out}, {})",
                fft.input_frames_next(),
                fft.output_frames_next(),
                delay,
                chunk_out / 2
            )));
        }
        Ok(Engine {
            fft,
            pending: vec![0.0; chunk_in],
            fill: 0,
            out: vec![0.0; chunk_out],
            skip: delay,
            delay,
        })
    }

    /// Resamples the full pending chunk and pushes at most `limit` of its samples, after the ones
    /// still to skip. Returns how many were pushed.
    fn run(&mut self, out: &mut Vec<f32>, limit: u64) -> Result<u64> {
        let chunk_in = self.pending.len();
        let chunk_out = self.out.len();
        let input = InterleavedSlice::new(&self.pending[..], 1, chunk_in).map_err(rubato_error)?;
        let mut output =
            InterleavedSlice::new_mut(&mut self.out[..], 1, chunk_out).map_err(rubato_error)?;
        let (_, produced) = self
            .fft
            .process_into_buffer(&input, &mut output, None)
            .map_err(rubato_error)?;
        self.fill = 0;
        let produced = produced.min(chunk_out);
        let start = self.skip.min(produced);
        self.skip -= start;
        let avail = (produced - start) as u64;
        let n = avail.min(limit) as usize;
        out.extend(self.out[start..start + n].iter().map(|&x| clamp_unit(x)));
        Ok(n as u64)
    }
}
