//! A counting global allocator: forwards to the system allocator and counts
//! every allocation, per thread and in total, so a process can report how
//! many allocations its frame loop made after warm-up and a test can prove
//! that a step allocates nothing.
//!
//! A binary (or a test binary) installs it with
//! `#[global_allocator] static A: CountingAlloc = CountingAlloc;`; without
//! that, the counters stay at zero. The counters are plain relaxed atomics
//! and a thread-local cell: no lock, no allocation of their own.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The counting allocator.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAlloc;

static TOTAL: AtomicU64 = AtomicU64::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static THREAD: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds the
// `GlobalAlloc` contract; the counting touches only atomics and a
// const-initialised thread-local (no allocation, no re-entry).
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[inline]
fn count() {
    INSTALLED.store(true, Ordering::Relaxed);
    TOTAL.fetch_add(1, Ordering::Relaxed);
    // During thread teardown the cell may be gone: then only the total counts.
    let _ = THREAD.try_with(|c| c.set(c.get() + 1));
}

/// Allocations (including reallocations) made by the calling thread so far.
pub fn thread_allocations() -> u64 {
    THREAD.try_with(Cell::get).unwrap_or(0)
}

/// Allocations made by every thread of the process so far.
pub fn total_allocations() -> u64 {
    TOTAL.load(Ordering::Relaxed)
}

/// True once the counting allocator has served an allocation, i.e. it is the
/// process's global allocator (the counts mean something).
pub fn installed() -> bool {
    INSTALLED.load(Ordering::Relaxed)
}

/// Allocations the calling thread makes while running `f`, and its result.
pub fn count_allocations<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = thread_allocations();
    let r = f();
    (thread_allocations() - before, r)
}
