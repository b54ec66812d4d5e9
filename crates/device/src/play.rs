//! Playing a whole recording on an output device (`xsheet say --play`), through the monitor's
//! real-time-safe path: 10 ms chunks queued at the pace the device plays them.

use std::time::{Duration, Instant};

use xsheet_core::Result;

use crate::monitor::{Monitor, MonitorConfig};
use crate::Chunk;

/// What playing did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Played {
    /// Device callbacks that found nothing to play.
    pub underruns: u64,
}

/// Plays 16 kHz samples (in [-1, 1]) on the output `device` (`None`: the default), returning
/// when they have been played.
pub fn play(samples: &[f32], device: Option<&str>) -> Result<Played> {
    // A little queued ahead, so that the device never waits on this thread.
    let ahead = 0.1;
    let mut monitor = Monitor::open(&MonitorConfig {
        device: device.map(str::to_string),
        delay: ahead,
        ..MonitorConfig::default()
    })?;
    let started = Instant::now();
    for (k, piece) in samples.chunks(160).enumerate() {
        let at = k as f64 * 0.01;
        // Keep at most `ahead` queued: wait until the clock is within it of this chunk.
        let due = Duration::from_secs_f64((at - ahead).max(0.0));
        if let Some(wait) = due.checked_sub(started.elapsed()) {
            std::thread::sleep(wait);
        }
        monitor.push(&Chunk {
            samples: piece.to_vec(),
            start_sample: (k * 160) as u64,
            captured_at: Instant::now(),
        })?;
    }
    monitor.drain(Duration::from_secs_f64(ahead + 1.0));
    Ok(Played {
        underruns: monitor.underruns(),
    })
}
