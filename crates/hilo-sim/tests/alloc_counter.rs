//! A global allocator that counts allocations while armed: per thread (for single-threaded hot
//! paths) and process-wide (for the rayon batch step, whose work runs on pool threads).
#![allow(unsafe_code, reason = "a counting GlobalAlloc wrapper needs unsafe; it only forwards to System")]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}
static GLOBAL_ARMED: AtomicBool = AtomicBool::new(false);
static GLOBAL_COUNT: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        if GLOBAL_ARMED.load(Ordering::Relaxed) {
            GLOBAL_COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Number of allocations `f` makes on this thread.
pub fn allocations<F: FnOnce()>(f: F) -> usize {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    COUNT.with(|c| c.get())
}

/// Number of allocations anywhere in the process while `f` runs (other tests running in
/// parallel threads may add to it; callers take the minimum of a few tries).
pub fn allocations_global<F: FnOnce()>(f: F) -> usize {
    GLOBAL_COUNT.store(0, Ordering::SeqCst);
    GLOBAL_ARMED.store(true, Ordering::SeqCst);
    f();
    GLOBAL_ARMED.store(false, Ordering::SeqCst);
    GLOBAL_COUNT.load(Ordering::SeqCst)
}
