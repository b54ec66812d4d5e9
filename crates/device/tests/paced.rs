//! The paced file source: real-time pace, and the same samples as reading the file directly.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use xsheet_device::{Capture, Chunk, Recv};

fn temp_wav(name: &str, rate: u32, channels: u16, secs: f64) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xsheet-device-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&path, spec).expect("create wav");
    let frames = (secs * f64::from(rate)) as usize;
    for i in 0..frames {
        let t = i as f64 / f64::from(rate);
        for c in 0..channels {
            let x = 0.4 * (2.0 * std::f64::consts::PI * (220.0 + 110.0 * f64::from(c)) * t).sin()
                + 0.1 * (2.0 * std::f64::consts::PI * 1234.5 * t).sin();
            w.write_sample((x * 32767.0) as i16).expect("write");
        }
    }
    w.finalize().expect("finalize");
    path
}

fn collect(input: &mut Capture) -> Vec<Chunk> {
    let mut chunks = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        assert!(Instant::now() < deadline, "the paced source never ended");
        match input
            .recv_timeout(Duration::from_millis(500))
            .expect("no error")
        {
            Recv::Chunk(c) => chunks.push(c),
            Recv::Timeout => {}
            Recv::Ended => return chunks,
            other => panic!("a file cannot be lost: {other:?}"),
        }
    }
}

fn contiguous(chunks: &[Chunk]) -> Vec<f32> {
    let mut out = Vec::new();
    for c in chunks {
        assert_eq!(c.start_sample, out.len() as u64, "chunks are contiguous");
        out.extend_from_slice(&c.samples);
    }
    out
}

#[test]
fn two_seconds_take_two_seconds_and_match_the_file() {
    let path = temp_wav("two.wav", 16_000, 1, 2.0);
    let start = Instant::now();
    let mut input = Capture::from_file_paced(&path).expect("open");
    assert_eq!(input.output_delay_samples(), 160);
    let chunks = collect(&mut input);
    let took = start.elapsed();
    assert!(took >= Duration::from_secs(2), "took {took:?}");
    assert!(took < Duration::from_millis(2200), "took {took:?}");
    assert_eq!(input.overruns(), 0);
    // Chunks arrive as they are captured: the first well before the end.
    let first = chunks.first().expect("chunks").captured_at;
    let last = chunks.last().expect("chunks").captured_at;
    assert!(last - first > Duration::from_millis(1900));
    let got = contiguous(&chunks);
    let want = xsheet_decode::read_all_16k(&path).expect("read").samples;
    assert_eq!(got.len(), want.len());
    assert_eq!(got, want);
}

#[test]
fn resampled_stereo_matches_the_batch_reader() {
    let path = temp_wav("stereo48k.wav", 48_000, 2, 0.5);
    let mut input = Capture::from_file_paced_with(&path, Some(256), 50).expect("open");
    assert_eq!(input.info().chunk_frames, 480);
    // 10 ms chunk + 5 ms filter delay.
    assert_eq!(input.output_delay_samples(), 160 + 80);
    let got = contiguous(&collect(&mut input));
    // The batch reader uses a longer filter; the same 10 ms resampler over the whole file
    // must give the same samples.
    let mut r = xsheet_decode::Resampler16k::with_chunk(48_000, 2, 480).expect("resampler");
    let all: Vec<f32> = hound::WavReader::open(&path)
        .expect("wav")
        .samples::<i16>()
        .map(|s| f32::from(s.expect("sample")) / 32768.0)
        .collect();
    let mut want = Vec::new();
    r.process(&all, &mut want).expect("process");
    r.finish(&mut want).expect("finish");
    assert_eq!(got.len(), want.len());
    let worst = got
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-6, "largest difference {worst}");
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let e = Capture::from_file_paced("/nonexistent/x.wav").expect_err("no file");
    assert!(e.to_string().contains("/nonexistent/x.wav"), "{e}");
}
