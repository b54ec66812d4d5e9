//! Decode + resample speed, in multiples of real time: `cargo bench -p xsheet-decode`.
//!
//! Writes a minute of 44.1 kHz stereo 16-bit WAV (the common case) to a temporary file, then
//! streams it through `WavSource::read_chunk` to 16 kHz mono, best of three runs. Also times the
//! resampler stage alone on the same audio, and 48 kHz and 16 kHz (pass-through) files.

use std::path::Path;
use std::time::Instant;

use xsheet_decode::{Resampler16k, WavSource};

const SECONDS: u32 = 60;

fn write_wav(path: &Path, rate: u32, channels: u16) {
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).expect("create");
    let frames = rate * SECONDS;
    let mut block = Vec::with_capacity(4096);
    let mut n = 0u32;
    while n < frames {
        block.clear();
        let end = (n + 4096).min(frames);
        for k in n..end {
            let t = f64::from(k) / f64::from(rate);
            let x = 0.3 * (std::f64::consts::TAU * 440.0 * t).sin()
                + 0.2 * (std::f64::consts::TAU * 2500.0 * t).sin();
            block.push((x * 32767.0) as i16);
        }
        let mut sw = w.get_i16_writer(block.len() as u32 * u32::from(channels));
        for &s in &block {
            for _ in 0..channels {
                sw.write_sample(s);
            }
        }
        sw.flush().expect("flush");
        n = end;
    }
    w.finalize().expect("finalize");
}

fn best_of_3(mut f: impl FnMut() -> usize) -> (f64, usize) {
    let mut best = f64::INFINITY;
    let mut n = 0;
    for _ in 0..3 {
        let t = Instant::now();
        n = f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, n)
}

fn stream(path: &Path) -> usize {
    let mut source = WavSource::open(path).expect("open");
    let mut chunk = Vec::with_capacity(16384);
    let mut total = 0;
    loop {
        chunk.clear();
        let n = source.read_chunk(&mut chunk).expect("read");
        if n == 0 {
            return total;
        }
        total += n;
    }
}

fn main() {
    let dir = std::env::temp_dir().join(format!("xsheet-decode-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let audio = f64::from(SECONDS);
    for (rate, channels) in [(44100u32, 2u16), (48000, 2), (16000, 1)] {
        let path = dir.join(format!("{rate}-{channels}.wav"));
        write_wav(&path, rate, channels);
        let (secs, n) = best_of_3(|| stream(&path));
        assert_eq!(n, 16000 * SECONDS as usize);
        println!(
            "decode+resample {rate} Hz {channels}-ch 16-bit -> 16 kHz mono: {:7.1} ms for {SECONDS} s, {:6.0}x real time",
            secs * 1e3,
            audio / secs
        );
    }
    // The resampler alone, on interleaved stereo f32 at 44.1 kHz, in 1024-frame pieces.
    let input: Vec<f32> = (0..44100 * SECONDS as usize * 2)
        .map(|i| (0.3 * ((i / 2) as f64 * 0.0627).sin()) as f32)
        .collect();
    let (secs, n) = best_of_3(|| {
        let mut r = Resampler16k::with_chunk(44100, 2, 4096).expect("resampler");
        let mut out = Vec::with_capacity(16000 * SECONDS as usize + r.max_finish_len());
        for piece in input.chunks(2048) {
            r.process(piece, &mut out).expect("process");
        }
        r.finish(&mut out).expect("finish");
        out.len()
    });
    assert_eq!(n, 16000 * SECONDS as usize);
    println!(
        "resampler alone 44100 Hz stereo f32 -> 16 kHz mono:        {:7.1} ms for {SECONDS} s, {:6.0}x real time",
        secs * 1e3,
        audio / secs
    );
    let _ = std::fs::remove_dir_all(&dir);
}
