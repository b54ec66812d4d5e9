//! A WAV file played at real-time pace through the same callback as a device.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use cpal::{FromSample, Sample};
use xsheet_core::{Error, Result};

use crate::sink::{CaptureSink, Failure, Shared};

/// A WAV file opened for paced playback.
pub(crate) struct PacedFile {
    pub reader: hound::WavReader<std::io::BufReader<std::fs::File>>,
    pub rate: u32,
    pub channels: u16,
    pub format: String,
}

pub(crate) fn open(path: &Path) -> Result<PacedFile> {
    let reader = hound::WavReader::open(path).map_err(|e| match e {
        hound::Error::IoError(source) => Error::Io {
            at: xsheet_core::Location::default().in_file(path),
            source,
        },
        e => Error::Parse {
            at: xsheet_core::Location::default().in_file(path),
            message: format!("not a WAV file xsheet can read: {e}"),
        },
    })?;
    let spec = reader.spec();
    let format = match (spec.sample_format, spec.bits_per_sample) {
        (hound::SampleFormat::Float, 32) => "f32",
        (hound::SampleFormat::Int, 8) => "i8",
        (hound::SampleFormat::Int, 16) => "i16",
        (hound::SampleFormat::Int, 24) => "i24",
        (hound::SampleFormat::Int, 32) => "i32",
        (f, b) => {
            return Err(Error::Parse {
                at: xsheet_core::Location::default().in_file(path),
                message: format!("{b}-bit {f:?} samples are not supported"),
            })
        }
    };
    Ok(PacedFile {
        rate: spec.sample_rate,
        channels: spec.channels,
        format: format.into(),
        reader,
    })
}

/// Plays `file` into `sink` in blocks of `block_frames`, each delivered when its last frame is
/// due (absolute deadlines from the start, so no drift), then marks the stream ended.
pub(crate) fn play(
    file: PacedFile,
    mut sink: CaptureSink,
    block_frames: usize,
    shared: Arc<Shared>,
) {
    let PacedFile {
        mut reader,
        rate,
        channels,
        format,
    } = file;
    let block = block_frames.max(1) * usize::from(channels.max(1));
    let pace = Pace {
        start: Instant::now(),
        rate,
        channels,
        block,
    };
    let result = match format.as_str() {
        "f32" => pace.run(reader.samples::<f32>(), |x| x, &mut sink, &shared),
        "i8" => pace.run(reader.samples::<i8>(), |x| x, &mut sink, &shared),
        "i16" => pace.run(reader.samples::<i16>(), |x| x, &mut sink, &shared),
        "i24" => pace.run(
            reader.samples::<i32>(),
            |x: i32| x.wrapping_shl(8),
            &mut sink,
            &shared,
        ),
        _ => pace.run(reader.samples::<i32>(), |x| x, &mut sink, &shared),
    };
    match result {
        Ok(()) => {
            sink.flush(Instant::now());
            shared.ended.store(true, Ordering::Release);
        }
        Err(e) => shared.fail(Failure::File(e)),
    }
}

struct Pace {
    start: Instant,
    rate: u32,
    channels: u16,
    block: usize,
}

impl Pace {
    fn run<T, I>(
        &self,
        mut samples: I,
        map: impl Fn(T) -> T,
        sink: &mut CaptureSink,
        shared: &Shared,
    ) -> Result<()>
    where
        T: Sample,
        f32: FromSample<T>,
        I: Iterator<Item = hound::Result<T>>,
    {
        let mut buf: Vec<T> = Vec::with_capacity(self.block);
        let mut frames = 0u64;
        let ch = usize::from(self.channels.max(1));
        loop {
            buf.clear();
            for s in samples.by_ref().take(self.block) {
                let s = s.map_err(|e| Error::Parse {
                    at: xsheet_core::Location::default(),
                    message: format!("reading the WAV file: {e}"),
                })?;
                buf.push(map(s));
            }
            if buf.is_empty() {
                return Ok(());
            }
            frames += (buf.len() / ch) as u64;
            let due = self.start
                + Duration::from_nanos(
                    u64::try_from(
                        u128::from(frames) * 1_000_000_000 / u128::from(self.rate.max(1)),
                    )
                    .unwrap_or(u64::MAX),
                );
            loop {
                let now = Instant::now();
                if now >= due {
                    break;
                }
                std::thread::sleep(due - now);
            }
            if shared.stop.load(Ordering::Acquire) {
                return Ok(());
            }
            sink.push(&buf, Instant::now());
        }
    }
}
