//! The AVX-512 building blocks shared by the two explicitly vectorised
//! E-step bodies (`quadratic::simd`, `exact_simd`): a tile is eight
//! consecutive samples of one feature column, one 512-bit register of f64.

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use super::exact::BLOCK;
use super::exp_x8::exp_nonpositive_x8;

/// Lanes per register.
pub(crate) const L: usize = 8;
/// Tiles of [`L`] samples per block.
pub(crate) const TILES: usize = BLOCK / L;

/// Eight f64 from `v[at..at + 8]`, unaligned (bounds-checked).
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn load(v: &[f64], at: usize) -> __m512d {
    let s = &v[at..at + L];
    // SAFETY: `s` holds eight f64 (bounds-checked above); unaligned load.
    unsafe { _mm512_loadu_pd(s.as_ptr()) }
}

/// Eight f64 to `v[at..at + 8]`, unaligned (bounds-checked).
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn store(v: &mut [f64], at: usize, x: __m512d) {
    let s = &mut v[at..at + L];
    // SAFETY: `s` holds eight f64 (bounds-checked above); unaligned store.
    unsafe { _mm512_storeu_pd(s.as_mut_ptr(), x) }
}

/// Eight f64 from `p + at`, unaligned.
///
/// # Safety
/// `p + at .. p + at + 8` must be inside one allocation the caller reads:
/// every caller asserts the lengths of its slices once, up front, for all
/// the offsets it uses (the bounds checks of `load` per access were a
/// third of the statistics step's instructions).
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) unsafe fn ld(p: *const f64, at: usize) -> __m512d {
    // SAFETY: as the function's contract.
    unsafe { _mm512_loadu_pd(p.add(at)) }
}

/// Eight f64 to `p + at`, unaligned.
///
/// # Safety
/// As [`ld`], for a slice the caller writes.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) unsafe fn st(p: *mut f64, at: usize, x: __m512d) {
    // SAFETY: as the function's contract.
    unsafe { _mm512_storeu_pd(p.add(at), x) }
}

/// Lanes `0..valid` set.
#[inline(always)]
pub(crate) fn lanes(valid: usize) -> __mmask8 {
    if valid >= L {
        0xff
    } else {
        ((1u16 << valid) - 1) as u8
    }
}

/// Prefetches the next block's samples, one cache line (eight f64) at a
/// time: the hardware prefetcher left the features waiting on the D
/// column streams (the load of x was most of their time in a profile).
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn prefetch_next(x: &[f64], n: usize, d: usize, start: usize) {
    for j in 0..d {
        for line in (0..BLOCK).step_by(L) {
            let p = x.as_ptr().wrapping_add(j * n + start + BLOCK + line);
            // A prefetch is a hint: it never faults, even past the end
            // of `x` (hence `wrapping_add`).
            _mm_prefetch::<_MM_HINT_T0>(p.cast());
        }
    }
}

/// Tile `o` of x − c for D columns, zero in the padding lanes.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn centred(
    x: &[f64],
    n: usize,
    start: usize,
    o: usize,
    valid: usize,
    c: f64,
    j: usize,
) -> __m512d {
    let m = lanes(valid);
    let v = if valid == 0 {
        _mm512_setzero_pd()
    } else {
        let src = &x[j * n + start + o..];
        // SAFETY: lane l is read only when l < valid, and
        // start + o + valid ≤ n, so inside column j.
        unsafe { _mm512_maskz_loadu_pd(m, src.as_ptr()) }
    };
    _mm512_maskz_sub_pd(m, v, _mm512_set1_pd(c))
}

/// The maximum over the `k` rows (each [`BLOCK`] long) of `lp` at tile `o`:
/// the log-sum-exp's shift.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn tile_max(lp: &[f64], k: usize, o: usize) -> __m512d {
    let mut m = load(lp, o);
    for c in 1..k {
        m = _mm512_max_pd(m, load(lp, c * BLOCK + o));
    }
    m
}

/// Replaces tile `o` of each of the `k` rows of `lp` by `exp(lp − shift)`
/// and returns their sum, added in row order.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn exp_rows(lp: &mut [f64], k: usize, o: usize, shift: __m512d) -> __m512d {
    let mut sum = _mm512_setzero_pd();
    for c in 0..k {
        let e = exp_nonpositive_x8(_mm512_sub_pd(load(lp, c * BLOCK + o), shift));
        store(lp, c * BLOCK + o, e);
        sum = _mm512_add_pd(sum, e);
    }
    sum
}
