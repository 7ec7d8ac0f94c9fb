//! A counting global allocator for the no-allocation tests: it forwards
//! to the system allocator and counts allocations per thread. Include it
//! with `#[path = "support/counting_alloc.rs"] mod counting_alloc;` in a
//! test file of its own, since it installs the `#[global_allocator]`.

// Implementing `GlobalAlloc` requires `unsafe impl`; it only forwards to the
// system allocator and counts.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // `const` and without a destructor: reading it never allocates.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Counts one allocation on the calling thread (nothing during thread
/// teardown, when the slot may be gone).
fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// Allocations counted so far on the calling thread.
fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs the queries `f` and asserts that they made no allocation on the
/// calling thread.
pub fn assert_no_allocations_in(f: impl FnOnce()) {
    let before = allocations();
    f();
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "queries allocated {} times",
        after - before
    );
}
