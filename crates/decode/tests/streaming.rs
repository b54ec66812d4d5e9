//! Streaming: chunked reads give the same samples as one read, memory stays bounded on a long
//! file, and the resampler stage works on input cut into pieces of any size.

mod common;

use std::io::Cursor;

use common::*;
use proptest::prelude::*;
use xsheet_decode::{read_all_16k, Resampler16k, WavSource, READ_FRAMES};

/// A long file streams in bounded memory: every chunk is small, the internal buffers never grow
/// after the first chunk, and the total length is exact. One minute of 48 kHz stereo 16-bit
/// (11.5 MB), so that the debug-build test takes a couple of seconds.
#[test]
fn a_long_file_streams_in_bounded_memory() {
    stream_long(1);
}

/// The same for ten minutes (110 MB of WAV, about 20 s in a debug build, hence ignored; run it
/// with `cargo test -p xsheet-decode --test streaming -- --ignored`).
#[test]
#[ignore = "slow in debug builds: 110 MB of WAV"]
fn a_ten_minute_file_streams_in_bounded_memory() {
    stream_long(10);
}

fn stream_long(minutes: u64) {
    let rate = 48_000u32;
    let frames = minutes * 60 * u64::from(rate);
    let dir = TempDir::new("long");
    let path = dir.path().join("long.wav");
    {
        // Written in blocks straight to disk, never whole in memory.
        let spec = hound::WavSpec {
            channels: 2,
            sample_rate: rate,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(&path, spec).expect("create");
        // A 1 kHz tone: one period is 48 samples, repeated.
        let period: Vec<i16> = (0..48)
            .map(|n| (10000.0 * (std::f64::consts::TAU * f64::from(n) / 48.0).sin()) as i16)
            .collect();
        for _ in 0..frames / 4800 {
            let mut block = w.get_i16_writer(2 * 4800);
            for n in 0..4800 {
                block.write_sample(period[n % 48]);
                block.write_sample(period[n % 48]);
            }
            block.flush().expect("flush");
        }
        w.finalize().expect("finalize");
    }
    let mut source = WavSource::open(&path).expect("open");
    assert_eq!(source.info().frames, frames);
    let want = source.info().output_len();
    let mut chunk = Vec::new();
    let mut total = 0u64;
    let mut cap_after_first = None;
    let mut biggest = 0;
    let mut peak = 0.0f32;
    loop {
        chunk.clear();
        let n = source.read_chunk(&mut chunk).expect("read");
        if n == 0 {
            break;
        }
        total += n as u64;
        biggest = biggest.max(n);
        peak = peak.max(xsheet_decode::peak(&chunk));
        let cap = source.buffer_capacity();
        match cap_after_first {
            None => cap_after_first = Some(cap),
            Some(c) => assert_eq!(cap, c, "internal buffers grew"),
        }
    }
    assert_eq!(total, want);
    assert_eq!(total, frames / 3);
    // One read decodes READ_FRAMES frames; at 48 kHz that is at most one resampler chunk out
    // (4116 frames in → 1372 out), or two when a read straddles two chunks.
    assert!(biggest <= 2 * 1372, "a chunk of {biggest} samples");
    let cap = cap_after_first.expect("some chunks");
    assert!(cap < 4 * READ_FRAMES, "buffers of {cap} samples");
    assert!(chunk.capacity() < 4 * READ_FRAMES);
    assert!((peak - 10000.0 / 32768.0).abs() < 0.01, "peak {peak}");
}

/// Reading chunk by chunk gives what reading the file whole gives, and `position` counts.
#[test]
fn chunks_add_up_to_the_whole() {
    let dir = TempDir::new("chunks");
    for (rate, channels) in [(44100u32, 2u16), (8000, 1), (16000, 6)] {
        let signal = test_signal(rate, usize::from(channels));
        let path = dir.write(
            "c.wav",
            &wav_bytes(rate, channels, Enc::I16, Form::Plain, &signal),
        );
        let whole = read_all_16k(&path).expect("whole");
        let mut source = WavSource::open(&path).expect("open");
        let mut joined = Vec::new();
        let mut chunk = Vec::new();
        loop {
            chunk.clear();
            if source.read_chunk(&mut chunk).expect("read") == 0 {
                break;
            }
            joined.extend_from_slice(&chunk);
            assert_eq!(source.position(), joined.len() as u64);
        }
        assert_eq!(joined, whole.samples, "{rate} Hz");
    }
}

/// The delay each common rate's resampler adds (and the reader removes), in 16 kHz samples.
#[test]
fn resampler_delays_are_half_an_output_chunk() {
    for (rate, delay) in [
        (8000u32, 4096usize),
        (11025, 3200),
        (16000, 0),
        (22050, 1600),
        (44100, 800),
        (48000, 686),
        (96000, 343),
        (192000, 175),
    ] {
        let r = Resampler16k::with_chunk(rate, 1, 4096).expect("resampler");
        assert_eq!(r.output_delay_samples(), delay, "{rate} Hz");
        assert_eq!(
            r.output_delay_samples() * 2,
            r.chunk_out() * usize::from(rate != 16000)
        );
        let src = WavSource::from_reader(
            Cursor::new(wav_bytes(rate, 1, Enc::I16, Form::Plain, &[0.0; 10])),
            "mem.wav",
        )
        .expect("open");
        assert_eq!(src.resampler_delay_samples(), delay, "{rate} Hz");
    }
    let live = Resampler16k::new(48000, 2).expect("resampler");
    assert_eq!(live.chunk_in(), 1050);
    assert_eq!(live.output_delay_samples(), 175); // 10.9 ms
}

fn run_resampler(rate: u32, channels: usize, input: &[f32], cuts: &[usize]) -> Vec<f32> {
    let mut r = Resampler16k::new(rate, channels).expect("resampler");
    let mut out = Vec::new();
    let mut rest = input;
    for &c in cuts {
        let c = c.min(rest.len());
        r.process(&rest[..c], &mut out).expect("process");
        rest = &rest[c..];
    }
    r.process(rest, &mut out).expect("process");
    r.finish(&mut out).expect("finish");
    out
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 24,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Cutting the interleaved input anywhere (even inside a frame) changes nothing.
    #[test]
    fn any_chunking_gives_the_same_output(
        rate in prop::sample::select(vec![8000u32, 16000, 22050, 44100, 48000]),
        channels in 1usize..=3,
        cuts in prop::collection::vec(0usize..3000, 0..12),
    ) {
        let frames = 5000;
        let input: Vec<f32> = (0..frames * channels)
            .map(|i| (0.3 * ((i / channels) as f64 * 0.05 + (i % channels) as f64).sin()) as f32)
            .collect();
        let whole = run_resampler(rate, channels, &input, &[]);
        let pieces = run_resampler(rate, channels, &input, &cuts);
        prop_assert_eq!(whole.len(), expected_len(frames, rate));
        prop_assert_eq!(whole, pieces);
    }
}

/// `process` pushes no more than `max_output_len` says, so a `Vec` reserved for that never
/// reallocates; the internal buffers stay as built; `reset` starts a stream over.
#[test]
fn the_live_stage_does_not_grow() {
    let rate = 44100;
    let mut r = Resampler16k::new(rate, 2).expect("resampler");
    let cap = r.buffer_capacity();
    let input: Vec<f32> = (0..2 * 44100)
        .map(|i| {
            (0.5 * ((i / 2) as f64 * 2.0 * std::f64::consts::PI * 440.0 / 44100.0).sin()) as f32
        })
        .collect();
    let mut out: Vec<f32> = Vec::with_capacity(16000 + r.max_finish_len());
    let mut first = Vec::new();
    for piece in input.chunks(441 * 2 + 1) {
        let room = r.max_output_len(piece.len());
        let before = (out.len(), out.as_ptr());
        let n = r.process(piece, &mut out).expect("process");
        assert!(n <= room, "{n} > {room}");
        assert_eq!(out.len(), before.0 + n);
        assert_eq!(out.as_ptr(), before.1, "the output Vec reallocated");
        assert_eq!(r.buffer_capacity(), cap);
    }
    let room = r.max_finish_len();
    let n = r.finish(&mut out).expect("finish");
    assert!(n <= room);
    assert_eq!(out.len(), 16000);
    assert_eq!(r.buffer_capacity(), cap);
    assert!(
        r.process(&input[..2], &mut first).is_err(),
        "process after finish"
    );
    r.reset();
    let again = run_resampler(rate, 2, &input, &[]);
    r.process(&input, &mut first).expect("process");
    r.finish(&mut first).expect("finish");
    assert_eq!(first, again);
    assert_eq!(first, out);
}

/// Both can be moved to a capture or decoding thread.
#[test]
fn sources_and_resamplers_are_send() {
    fn send<T: Send>() {}
    send::<WavSource>();
    send::<Resampler16k>();
}

#[test]
fn the_live_stage_rejects_what_it_cannot_do() {
    for (rate, ch) in [(0u32, 1usize), (7999, 1), (192_001, 1), (16000, 0)] {
        let e = Resampler16k::new(rate, ch).expect_err("bad setting");
        assert!(e.to_string().starts_with("resampler: "), "{e}");
    }
}
