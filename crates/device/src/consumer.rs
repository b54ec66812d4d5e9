//! The consumer thread: chunks from the callback, resampled to 16 kHz mono, sent on a channel.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crossbeam_channel::{SendTimeoutError, Sender};
use xsheet_core::{Error, Result};
use xsheet_decode::Resampler16k;

use crate::sink::{Failure, SinkReader};
use crate::Chunk;

/// How long the consumer sleeps when the queue is empty.
const POLL: Duration = Duration::from_millis(1);

pub(crate) enum Msg {
    Chunk(Chunk),
    Ended,
    Failed(Error),
}

pub(crate) fn run(reader: SinkReader, mut resampler: Resampler16k, tx: Sender<Msg>, name: String) {
    let shared = std::sync::Arc::clone(reader.shared());
    let mut expected = 0u64;
    let mut zeros: Vec<f32> = Vec::new();
    let send = |msg: Msg| -> bool {
        let mut msg = msg;
        loop {
            match tx.send_timeout(msg, Duration::from_millis(50)) {
                Ok(()) => return true,
                Err(SendTimeoutError::Disconnected(_)) => return false,
                Err(SendTimeoutError::Timeout(m)) => {
                    if shared.stop.load(Ordering::Acquire) {
                        return false;
                    }
                    msg = m;
                }
            }
        }
    };
    loop {
        if shared.stop.load(Ordering::Acquire) {
            return;
        }
        let ended = shared.ended.load(Ordering::Acquire);
        if let Some(block) = reader.pop() {
            let result = process(&mut resampler, &block, &mut expected, &mut zeros);
            let captured_at = block.captured_at();
            reader.recycle(block);
            match result {
                Ok(Some((start_sample, samples))) => {
                    if !send(Msg::Chunk(Chunk {
                        samples,
                        start_sample,
                        captured_at,
                    })) {
                        return;
                    }
                }
                Ok(None) => {}
                Err(e) => {
                    send(Msg::Failed(e));
                    return;
                }
            }
            continue;
        }
        if shared.failed.load(Ordering::Acquire) {
            let e = match shared.failure.pop() {
                Some(Failure::Device(e)) => {
                    Error::device(format!("audio input '{name}' failed (capture stopped)"), e)
                }
                Some(Failure::File(e)) => e,
                None => Error::Device {
                    message: "audio capture stopped on an unknown error".into(),
                    source: None,
                },
            };
            send(Msg::Failed(e));
            return;
        }
        if ended {
            let start_sample = resampler.samples_out();
            let mut out = Vec::with_capacity(resampler.max_finish_len());
            match resampler.finish(&mut out) {
                Ok(_) if !out.is_empty() => {
                    if !send(Msg::Chunk(Chunk {
                        samples: out,
                        start_sample,
                        captured_at: Instant::now(),
                    })) {
                        return;
                    }
                }
                Ok(_) => {}
                Err(e) => {
                    send(Msg::Failed(e));
                    return;
                }
            }
            send(Msg::Ended);
            return;
        }
        std::thread::sleep(POLL);
    }
}

/// Resamples one block; chunks dropped before it are replaced by silence so that the 16 kHz
/// timeline stays on the device's clock.
fn process(
    resampler: &mut Resampler16k,
    block: &crate::sink::Block,
    expected: &mut u64,
    zeros: &mut Vec<f32>,
) -> Result<Option<(u64, Vec<f32>)>> {
    let start_sample = resampler.samples_out();
    let input = block.samples();
    let mut out = Vec::new();
    if block.index() > *expected {
        let len = input.len();
        if zeros.len() < len {
            zeros.resize(len, 0.0);
        }
        for _ in *expected..block.index() {
            out.reserve(resampler.max_output_len(len));
            resampler.process(&zeros[..len], &mut out)?;
        }
    }
    *expected = block.index() + 1;
    out.reserve(resampler.max_output_len(input.len()));
    resampler.process(input, &mut out)?;
    Ok((!out.is_empty()).then_some((start_sample, out)))
}
