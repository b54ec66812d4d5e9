//! The callback path allocates nothing: a counting global allocator watches
//! `CaptureSink::push` for thousands of blocks, including the queue-full (overrun) case.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Instant;

use xsheet_live::CaptureSink;

struct Counting;

thread_local! {
    static WATCHING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    if WATCHING.with(Cell::get) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

// The one unsafe item in this crate: a global allocator must be an `unsafe impl`.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns how many allocations, frees and reallocations it made on this thread.
fn count<R>(f: impl FnOnce() -> R) -> (R, u64) {
    ALLOCS.with(|a| a.set(0));
    WATCHING.with(|w| w.set(true));
    let r = f();
    WATCHING.with(|w| w.set(false));
    (r, ALLOCS.with(Cell::get))
}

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
