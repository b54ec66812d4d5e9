//! A counting global allocator, for tests that check a real-time path allocates nothing.
//!
//! A test binary installs it with one line, and counts what a closure allocates on its thread:
//!
//! ```
//! use xsheet_test_support::alloc::{count, Counting};
//!
//! #[global_allocator]
//! static A: Counting = Counting;
//!
//! fn main() {
//!     let (v, n) = count(|| vec![1u8; 100]);
//!     assert_eq!(v.len(), 100);
//!     assert!(n >= 1);
//!     let ((), none) = count(|| ());
//!     assert_eq!(none, 0);
//! }
//! ```
//!
//! Only the thread that calls [`count`] is watched, so other tests running meanwhile do not
//! disturb the figure.

// The one unsafe item of the workspace's tests: a global allocator must be an `unsafe impl`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting the allocations, frees and reallocations made inside
/// [`count`] on the counting thread.
#[derive(Debug, Clone, Copy, Default)]
pub struct Counting;

thread_local! {
    static WATCHING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    if WATCHING.with(Cell::get) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

// SAFETY: every call is passed on unchanged to `System`, which upholds `GlobalAlloc`'s contract;
// the counting itself touches only const-initialised thread-locals of `Cell`s, which never
// allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller upholds `alloc`'s contract (a non-zero-sized layout).
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        // SAFETY: `ptr` came from this allocator, that is from `System`, with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: as for `dealloc`, and the caller upholds `realloc`'s contract on `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Runs `f` and returns what it returned with how many allocations, frees and reallocations it
/// made on this thread (0 unless [`Counting`] is the global allocator).
pub fn count<R>(f: impl FnOnce() -> R) -> (R, u64) {
    ALLOCS.with(|a| a.set(0));
    WATCHING.with(|w| w.set(true));
    let r = f();
    WATCHING.with(|w| w.set(false));
    (r, ALLOCS.with(Cell::get))
}
