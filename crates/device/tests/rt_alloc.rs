//! The callback paths allocate nothing: a counting global allocator
//! (`xsheet_test_support::alloc`) watches `CaptureSink::push` for thousands of blocks,
//! including the queue-full (overrun) case, and the monitor's `PlaybackSink::fill`, including
//! the ring-empty (underrun) case, and `Pusher::push` (samples pushed by the caller, as
//! `xsheet_pipeline::live::Session::push` does), including the queue-full case.

use std::time::Instant;

use std::sync::Arc;
use std::time::Duration;

use crossbeam_queue::ArrayQueue;
use xsheet_device::{Capture, CaptureSink, PlaybackSink, Recv};
use xsheet_test_support::alloc::{count, Counting};

#[global_allocator]
static A: Counting = Counting;

#[test]
fn the_counter_counts() {
    let (v, n) = count(|| vec![1u8; 100]);
    assert_eq!(v.len(), 100);
    assert!(n >= 1);
}

#[test]
fn callback_path_never_allocates_even_when_the_queue_is_full() {
    let channels = 2;
    let chunk_frames = 480;
    let (mut sink, reader) = CaptureSink::new(chunk_frames * channels, 8);
    let i16_block: Vec<i16> = (0..256 * channels)
        .map(|i| ((i * 97) % 65536) as i16)
        .collect();
    let u16_block: Vec<u16> = (0..300 * channels).map(|i| (i * 31) as u16).collect();
    let f32_block: Vec<f32> = (0..333 * channels)
        .map(|i| (i as f32 * 0.01).sin())
        .collect();
    let mut total = 0u64;
    let mut received = 0u64;
    for round in 0..6000usize {
        let now = Instant::now();
        let ((), n) = count(|| match round % 3 {
            0 => sink.push(&i16_block, now),
            1 => sink.push(&u16_block, now),
            _ => sink.push(&f32_block, now),
        });
        total += n;
        // The consumer keeps up for a while, then stalls (the queue fills: overruns), then
        // catches up again.
        if !(2000..3000).contains(&round) {
            while let Some(b) = reader.pop() {
                assert_eq!(b.samples().len(), chunk_frames * channels);
                received += 1;
                reader.recycle(b);
            }
        }
    }
    let ((), n) = count(|| sink.flush(Instant::now()));
    total += n;
    assert_eq!(total, 0, "the callback path allocated {total} times");
    assert!(
        sink.overruns() > 0,
        "the stalled consumer should cause overruns"
    );
    assert!(received > 0);
}

#[test]
fn chunks_hold_the_converted_samples_in_order() {
    let (mut sink, reader) = CaptureSink::new(4, 4);
    let now = Instant::now();
    sink.push(&[i16::MIN, 0, 16384, -16384, 1, 2], now);
    sink.push(&[3i16, 4], now);
    let a = reader.pop().expect("first chunk");
    assert_eq!(a.index(), 0);
    assert_eq!(a.samples(), &[-1.0, 0.0, 0.5, -0.5]);
    let b = reader.pop().expect("second chunk");
    assert_eq!(b.index(), 1);
    assert_eq!(
        b.samples(),
        &[1.0 / 32768.0, 2.0 / 32768.0, 3.0 / 32768.0, 4.0 / 32768.0]
    );
    assert!(reader.pop().is_none());
    // No buffers given back: 4 more chunks fill the queue... after recycling these two, 2 free.
    reader.recycle(a);
    reader.recycle(b);
    for _ in 0..5 {
        sink.push(&[0u16; 4], now);
    }
    assert_eq!(sink.overruns(), 1);
    let indices: Vec<u64> = std::iter::from_fn(|| reader.pop().map(|b| b.index())).collect();
    assert_eq!(indices, vec![2, 3, 4, 5]);
}

#[test]
fn playback_callback_never_allocates_even_when_the_ring_runs_dry() {
    let ring = Arc::new(ArrayQueue::new(4800));
    let (mut sink, shared) = PlaybackSink::new(Arc::clone(&ring), 2);
    PlaybackSink::prime(&shared);
    let mut i16_out = vec![0i16; 2 * 240];
    let mut f32_out = vec![0f32; 2 * 256];
    let mut u8_out = vec![0u8; 2 * 100];
    let mut total = 0u64;
    let mut next = 0u32;
    for round in 0..6000usize {
        // The producer keeps up, then stalls (underruns), then catches up again.
        if !(2000..3000).contains(&round) {
            while ring.len() < 1200 {
                let _ = ring.push((next as f32 * 0.01).sin() * 0.5);
                next += 1;
            }
        }
        let latency = Some(Duration::from_micros(round as u64));
        let ((), n) = count(|| match round % 3 {
            0 => sink.fill(&mut i16_out, latency),
            1 => sink.fill(&mut f32_out, latency),
            _ => sink.fill(&mut u8_out, None),
        });
        total += n;
    }
    assert_eq!(total, 0, "the playback callback allocated {total} times");
}

#[test]
fn playback_writes_mono_to_every_channel_and_skips_what_it_made_up() {
    let ring = Arc::new(ArrayQueue::new(16));
    let (mut sink, shared) = PlaybackSink::new(Arc::clone(&ring), 2);
    for x in [0.5f32, -0.5] {
        ring.push(x).expect("room");
    }
    let mut out = [1.0f32; 6];
    // Not primed yet: silence without an underrun.
    sink.fill(&mut out, None);
    assert_eq!(out, [0.5, 0.5, -0.5, -0.5, 0.0, 0.0]);
    PlaybackSink::prime(&shared);
    sink.fill(&mut out, None);
    assert_eq!(out, [0.0; 6]);
    // 3 frames made up: the next 3 samples to arrive are skipped, so the sound stays on time.
    for x in [0.1f32, 0.2, 0.3, 0.4, 0.25] {
        ring.push(x).expect("room");
    }
    let mut two = [0.0f32; 4];
    sink.fill(&mut two, None);
    assert_eq!(two, [0.4, 0.4, 0.25, 0.25]);
}

#[test]
fn pushing_never_allocates_even_when_the_queue_is_full() {
    // 48 kHz pushed into a queue of 8 chunks of 10 ms; the consumer thread resamples to 16 kHz.
    let (mut input, pusher) = Capture::pushed(48_000, 8).expect("pushed input");
    let block: Vec<f32> = (0..441).map(|i| (i as f32 * 0.02).sin() * 0.5).collect();
    let mut total = 0u64;
    let mut pushed = 0u64;
    for round in 0..3000usize {
        let (r, n) = count(|| pusher.push(&block));
        r.expect("push");
        total += n;
        pushed += block.len() as u64;
        // The consumer keeps up for a while, then the caller of the chunks stalls: the
        // channel and then the queue fill (overruns); then it catches up.
        if !(1000..2000).contains(&round) {
            while let Ok(Recv::Chunk(_)) = input.recv_timeout(Duration::ZERO) {}
        }
    }
    assert_eq!(total, 0, "pushing allocated {total} times");
    assert!(pusher.overruns() > 0, "the stall should cause overruns");
    // A last few blocks at a pace the consumer keeps up with: the chunks lost before them are
    // filled with silence (a run of lost chunks is seen when the next one arrives).
    let mut out = 0u64;
    let mut take = |input: &mut Capture, wait: Duration| loop {
        match input.recv_timeout(wait).expect("no error") {
            Recv::Chunk(c) => out = out.max(c.start_sample + c.samples.len() as u64),
            Recv::Timeout | Recv::Ended => break,
            other => panic!("{other:?}"),
        }
    };
    take(&mut input, Duration::from_millis(200));
    for _ in 0..10 {
        pusher.push(&block).expect("push");
        pushed += block.len() as u64;
        take(&mut input, Duration::from_millis(50));
    }
    pusher.finish();
    // Everything pushed comes out (lost chunks as silence), as 16 kHz, then the end.
    take(&mut input, Duration::from_secs(5));
    assert_eq!(
        input
            .recv_timeout(Duration::from_secs(1))
            .expect("no error"),
        Recv::Ended
    );
    let expected = pushed / 3;
    assert!(out.abs_diff(expected) <= 160, "{out} of {expected} samples");
    assert!(pusher.push(&block).is_err(), "no push after finish");
}
