//! The real-time half: the function the audio callback calls, and the queues it feeds.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use cpal::{FromSample, Sample};
use crossbeam_queue::ArrayQueue;

/// One fixed-size chunk of interleaved f32 samples at the device's rate, as the callback filled it.
#[derive(Debug)]
pub struct Block {
    data: Box<[f32]>,
    len: usize,
    index: u64,
    captured_at: Instant,
}

impl Block {
    /// The samples (interleaved; a whole chunk, except perhaps the last one of a file).
    pub fn samples(&self) -> &[f32] {
        &self.data[..self.len]
    }

    /// The chunk's number since the stream started, counting dropped chunks too: a jump means
    /// chunks were dropped (overruns) in between.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// When the callback that completed this chunk ran.
    pub fn captured_at(&self) -> Instant {
        self.captured_at
    }
}

/// Why a capture stopped.
#[derive(Debug)]
pub(crate) enum Failure {
    Device(cpal::Error),
    File(xsheet_core::Error),
}

/// What the callback side and the consumer side share: counters and flags, all atomic.
#[derive(Debug)]
pub(crate) struct Shared {
    pub overruns: AtomicU64,
    pub xruns: AtomicU64,
    pub failed: AtomicBool,
    /// A one-slot lock-free mailbox: the first error is moved in, never formatted on the
    /// audio thread.
    pub failure: ArrayQueue<Failure>,
    pub ended: AtomicBool,
    pub stop: AtomicBool,
}

impl Shared {
    pub fn new() -> Self {
        Shared {
            overruns: AtomicU64::new(0),
            xruns: AtomicU64::new(0),
            failed: AtomicBool::new(false),
            failure: ArrayQueue::new(1),
            ended: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        }
    }

    /// Called from cpal's error callback: an xrun is counted, anything else stops the capture.
    pub fn device_error(&self, e: cpal::Error) {
        match e.kind() {
            cpal::ErrorKind::Xrun => {
                self.xruns.fetch_add(1, Ordering::Relaxed);
            }
            cpal::ErrorKind::RealtimeDenied => {}
            _ => self.fail(Failure::Device(e)),
        }
    }

    pub fn fail(&self, f: Failure) {
        // Only the first error is kept; later ones are dropped.
        let _ = self.failure.push(f);
        self.failed.store(true, Ordering::Release);
    }
}

/// The real-time-safe sink the audio callback feeds.
///
/// [`push`](Self::push) converts the device's samples to f32 and packs them into fixed-size
/// chunks. It never allocates, locks, blocks or prints: the chunk buffers are allocated up front
/// and go round between two lock-free [`ArrayQueue`]s, *free* and *filled*. When the consumer has
/// not given any buffer back (the queue is full), the chunk being captured is dropped and the
/// overrun counter goes up by one.
#[derive(Debug)]
pub struct CaptureSink {
    free: Arc<ArrayQueue<Block>>,
    filled: Arc<ArrayQueue<Block>>,
    shared: Arc<Shared>,
    current: Option<Block>,
    /// Samples taken into the current chunk (also counted while dropping one).
    fill: usize,
    dropping: bool,
    chunk_len: usize,
    next_index: u64,
}

/// The consumer's end of a [`CaptureSink`]: takes filled chunks, gives their buffers back.
#[derive(Debug)]
pub struct SinkReader {
    free: Arc<ArrayQueue<Block>>,
    filled: Arc<ArrayQueue<Block>>,
    shared: Arc<Shared>,
}

impl CaptureSink {
    /// A sink of chunks of `chunk_len` interleaved samples, with `chunks` buffers (the queue's
    /// depth), and its reader. Both must be at least 1.
    pub fn new(chunk_len: usize, chunks: usize) -> (CaptureSink, SinkReader) {
        Self::with_shared(chunk_len, chunks, Arc::new(Shared::new()))
    }

    pub(crate) fn with_shared(
        chunk_len: usize,
        chunks: usize,
        shared: Arc<Shared>,
    ) -> (CaptureSink, SinkReader) {
        let chunk_len = chunk_len.max(1);
        let chunks = chunks.max(1);
        let free = Arc::new(ArrayQueue::new(chunks));
        let filled = Arc::new(ArrayQueue::new(chunks));
        let now = Instant::now();
        for _ in 0..chunks {
            let _ = free.push(Block {
                data: vec![0.0; chunk_len].into_boxed_slice(),
                len: 0,
                index: 0,
                captured_at: now,
            });
        }
        let sink = CaptureSink {
            free: Arc::clone(&free),
            filled: Arc::clone(&filled),
            shared: Arc::clone(&shared),
            current: None,
            fill: 0,
            dropping: false,
            chunk_len,
            next_index: 0,
        };
        (
            sink,
            SinkReader {
                free,
                filled,
                shared,
            },
        )
    }

    /// The chunk length, in interleaved samples.
    pub fn chunk_len(&self) -> usize {
        self.chunk_len
    }

    /// Takes one callback's worth of interleaved samples, delivered at `now`. Real-time safe.
    pub fn push<T>(&mut self, data: &[T], now: Instant)
    where
        T: Sample,
        f32: FromSample<T>,
    {
        let mut rest = data;
        while !rest.is_empty() {
            if self.fill == 0 && self.current.is_none() && !self.dropping {
                match self.free.pop() {
                    Some(b) => self.current = Some(b),
                    None => self.dropping = true,
                }
            }
            let take = (self.chunk_len - self.fill).min(rest.len());
            if let Some(b) = &mut self.current {
                for (d, &s) in b.data[self.fill..self.fill + take]
                    .iter_mut()
                    .zip(&rest[..take])
                {
                    // Clamped, and NaN read as 0: a float device can send anything, and the
                    // resampler's FFT must not see infinities.
                    let x = f32::from_sample_(s);
                    *d = if x.is_nan() { 0.0 } else { x.clamp(-1.0, 1.0) };
                }
            }
            self.fill += take;
            rest = &rest[take..];
            if self.fill == self.chunk_len {
                self.complete(now);
            }
        }
    }

    /// Sends a partly filled chunk on (at the end of a file). Real-time safe.
    pub fn flush(&mut self, now: Instant) {
        if self.fill > 0 {
            self.complete(now);
        }
    }

    fn complete(&mut self, now: Instant) {
        match self.current.take() {
            Some(mut b) => {
                b.len = self.fill;
                b.index = self.next_index;
                b.captured_at = now;
                // There are as many slots as buffers, so this cannot fail; if it did, the chunk
                // is counted as dropped and its buffer kept.
                if let Err(b) = self.filled.push(b) {
                    self.shared.overruns.fetch_add(1, Ordering::Relaxed);
                    self.current = Some(b);
                }
            }
            None => {
                self.shared.overruns.fetch_add(1, Ordering::Relaxed);
            }
        }
        self.dropping = false;
        self.fill = 0;
        self.next_index += 1;
    }

    /// Chunks dropped so far because the queue was full.
    pub fn overruns(&self) -> u64 {
        self.shared.overruns.load(Ordering::Relaxed)
    }
}

impl SinkReader {
    /// The oldest filled chunk, if any.
    pub fn pop(&self) -> Option<Block> {
        self.filled.pop()
    }

    /// Gives a chunk's buffer back to the callback.
    pub fn recycle(&self, block: Block) {
        let _ = self.free.push(block);
    }

    /// Chunks dropped so far because the queue was full.
    pub fn overruns(&self) -> u64 {
        self.shared.overruns.load(Ordering::Relaxed)
    }

    pub(crate) fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }
}
