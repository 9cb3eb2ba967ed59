//! Test helpers shared by hilo's test binaries.
//!
//! Linking this crate installs a counting global allocator, so a test can assert that a hot
//! path (sim step, controller step, policy inference) does not allocate:
//! [`allocations`] counts on the calling thread, [`allocations_global`] anywhere in the
//! process (for work that runs on rayon pool threads).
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

#[inline]
fn count() {
    // `try_with`: thread-locals may already be gone while a thread shuts down
    if ARMED.try_with(|a| a.get()).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
    if GLOBAL_ARMED.load(Ordering::Relaxed) {
        GLOBAL_COUNT.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Number of allocations (including reallocations) `f` makes on the calling thread.
pub fn allocations<F: FnOnce()>(f: F) -> usize {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    COUNT.with(|c| c.get())
}

/// Number of allocations anywhere in the process while `f` runs (tests running in parallel
/// threads of the same process may add to it; callers take the minimum of a few tries).
pub fn allocations_global<F: FnOnce()>(f: F) -> usize {
    GLOBAL_COUNT.store(0, Ordering::SeqCst);
    GLOBAL_ARMED.store(true, Ordering::SeqCst);
    f();
    GLOBAL_ARMED.store(false, Ordering::SeqCst);
    GLOBAL_COUNT.load(Ordering::SeqCst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_allocations_and_nothing_else() {
        assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);
        let mut v: Vec<u8> = Vec::with_capacity(4);
        assert_eq!(allocations(|| v.push(1)), 0);
        assert!(allocations_global(|| drop(std::hint::black_box(Box::new(3u64)))) >= 1);
    }
}
