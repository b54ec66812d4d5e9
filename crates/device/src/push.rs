//! Samples pushed by the caller, through the same real-time-safe sink a device callback feeds.

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex, TryLockError};
use std::time::Instant;

use xsheet_core::{Error, Result};

use crate::sink::{CaptureSink, Shared};

/// The caller's end of a pushed input ([`Capture::pushed`](crate::Capture::pushed)).
///
/// [`push`](Self::push) may be called from an audio callback: it only takes the sink with a
/// `try_lock` (never waiting) and calls [`CaptureSink::push`], which never allocates, locks or
/// blocks. Samples that find the queue full are dropped and counted as overruns, as a device's
/// are; the consumer puts silence in their place, so times stay right. To push faster than real
/// time (a whole file at once), give the queue room for what is pushed ahead.
#[derive(Debug)]
pub struct Pusher {
    sink: Mutex<CaptureSink>,
    shared: Arc<Shared>,
    rate: u32,
}

impl Pusher {
    pub(crate) fn new(sink: CaptureSink, shared: Arc<Shared>, rate: u32) -> Pusher {
        Pusher {
            sink: Mutex::new(sink),
            shared,
            rate,
        }
    }

    /// The rate the samples are pushed at.
    pub fn rate(&self) -> u32 {
        self.rate
    }

    /// Takes mono samples in [-1, 1] (NaN reads as 0, the rest is clamped), captured now.
    /// Real-time safe. Fails (without waiting) when another thread is pushing at the same
    /// moment, and after [`finish`](Self::finish) or a stop.
    pub fn push(&self, samples: &[f32]) -> Result<()> {
        let mut sink = match self.sink.try_lock() {
            Ok(s) => s,
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => {
                return Err(Error::State(
                    "two threads pushed samples at once: push from one thread at a time".into(),
                ))
            }
        };
        if self.shared.ended.load(Ordering::Acquire) || self.shared.stop.load(Ordering::Acquire) {
            return Err(Error::State(
                "samples pushed after the input was finished or stopped".into(),
            ));
        }
        sink.push(samples, Instant::now());
        Ok(())
    }

    /// No more samples: what is in the sink goes on, and the input ends once it is through.
    pub fn finish(&self) {
        let mut sink = match self.sink.lock() {
            Ok(s) => s,
            Err(p) => p.into_inner(),
        };
        if !self.shared.ended.load(Ordering::Acquire) {
            sink.flush(Instant::now());
            self.shared.ended.store(true, Ordering::Release);
        }
    }

    /// Chunks dropped because the queue was full.
    pub fn overruns(&self) -> u64 {
        self.shared.overruns.load(Ordering::Relaxed)
    }
}
