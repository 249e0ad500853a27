//! A global allocator that counts the allocations of one thread, for the
//! tests that prove a code path never touches the heap.
//!
//! Per thread, not per process: the test harness allocates on its own
//! threads whenever it likes (its "has been running for over 60 seconds"
//! notice on a slow machine, for one), and those are not the code under test.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts, then hands every request to the system allocator.
pub struct Counting;

thread_local! {
    // Const-initialised and without a destructor: reading them from inside
    // the allocator allocates nothing.
    static WATCHED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if WATCHED.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Runs `f` on this thread; the allocations it made, and its result.
pub fn allocations_during<R>(f: impl FnOnce() -> R) -> (usize, R) {
    COUNT.with(|c| c.set(0));
    WATCHED.with(|w| w.set(true));
    let r = f();
    WATCHED.with(|w| w.set(false));
    (COUNT.with(Cell::get), r)
}
