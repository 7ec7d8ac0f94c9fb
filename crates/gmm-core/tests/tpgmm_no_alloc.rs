//! `TpGmm::predict_into` allocates nothing: a counting global allocator
//! sees zero allocations on the test's thread across many queries (per
//! thread, as `gmr_no_alloc.rs`: the harness's main thread may allocate
//! meanwhile).

// Implementing `GlobalAlloc` requires `unsafe impl`; it only forwards to the
// system allocator and counts.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use gmm_core::tpgmm::{Frame, TpGmmParams};
use nalgebra::{DMatrix, DVector};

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

#[test]
fn tp_gmr_queries_do_not_allocate() {
    // Five demonstrations [t, x, y] between varied starts and goals, seen
    // from a start pose, a goal and a translation-only frame.
    let (mut demos, mut frames) = (Vec::new(), Vec::new());
    for m in 0..5 {
        let f = m as f64;
        let (s, g) = ([0.1 * f, 0.3 - 0.05 * f], [3.0 + 0.2 * f, 2.0 - 0.15 * f]);
        demos.push(DMatrix::from_fn(60, 3, |i, j| {
            let t = i as f64 / 59.0;
            let sg = t * t * (3.0 - 2.0 * t);
            let bulge = (0.2 - 0.1 * f) * (std::f64::consts::PI * sg).sin();
            [
                t,
                s[0] + sg * (g[0] - s[0]),
                s[1] + sg * (g[1] - s[1]) + bulge,
            ][j]
        }));
        frames.push(vec![
            Frame::pose(1, s, 0.5 + 0.1 * f).unwrap(),
            Frame::goal(1, s, g).unwrap(),
            Frame::translation(1, &[1.5 + 0.05 * f, 1.0]).unwrap(),
        ]);
    }
    let model = TpGmmParams::new(4, 1)
        .fit(&demos, &frames)
        .unwrap()
        .into_model();
    let new = [
        Frame::pose(1, [0.4, -0.2], 0.7).unwrap(),
        Frame::goal(1, [0.4, -0.2], [3.5, 1.2]).unwrap(),
        Frame::new(
            1,
            DMatrix::identity(2, 2),
            DVector::from_vec(vec![1.7, 0.8]),
        )
        .unwrap(),
    ];
    let mut out = model.new_prediction();
    let want = model.predict(&[0.5], &new).unwrap();

    let before = allocations();
    let mut checksum = 0.0;
    for q in 0..1000 {
        let t = q as f64 / 999.0;
        model.predict_into(&[t], &new, &mut out).unwrap();
        checksum += out.mean[0] + out.cov[(1, 1)] + out.frame_covs[2][(0, 1)];
    }
    let after = allocations();
    assert!(checksum.is_finite());
    assert_eq!(
        after - before,
        0,
        "queries allocated {} times",
        after - before
    );
    // The reused buffer gives what a fresh prediction gives.
    model.predict_into(&[0.5], &new, &mut out).unwrap();
    assert_eq!(out, want);
}
