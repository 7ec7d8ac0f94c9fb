//! Dot-product micro-kernels over blocks of [`BLOCK`] samples, written on
//! explicit two-lane vectors (`wide::f64x2`, one SSE2 register).
//!
//! Left to itself the compiler vectorised the 2 × 4 tile across its four
//! outputs instead of along the samples and spent most of its time
//! shuffling; spelling the lanes out keeps every accumulator in a register
//! and every load contiguous. Lane t of an accumulator sums the samples
//! b ≡ t (mod 2), and the lanes are added last: a fixed order, so results
//! are reproducible.

use wide::f64x2;

use super::exact::BLOCK;

/// Row `j` of a row-major matrix with [`BLOCK`] columns.
#[inline]
pub(crate) fn row(v: &[f64], j: usize) -> &[f64; BLOCK] {
    v[j * BLOCK..(j + 1) * BLOCK]
        .try_into()
        .expect("BLOCK-long slice")
}

/// Elements `b` and `b + 1` of `v` as one vector.
#[inline(always)]
pub(crate) fn pair(v: &[f64], b: usize) -> f64x2 {
    f64x2::new([v[b], v[b + 1]])
}

/// The 2 × 4 dot products of `w0`, `w1` with `r[0..4]`: eight vector
/// accumulators, each operand loaded once per step.
#[inline(always)]
pub(crate) fn dot2x4(w0: &[f64; BLOCK], w1: &[f64; BLOCK], r: [&[f64; BLOCK]; 4]) -> [[f64; 4]; 2] {
    let mut a0 = [f64x2::ZERO; 4];
    let mut a1 = [f64x2::ZERO; 4];
    for b in (0..BLOCK).step_by(2) {
        let (x0, x1) = (pair(w0, b), pair(w1, b));
        for q in 0..4 {
            let y = pair(r[q], b);
            a0[q] += x0 * y;
            a1[q] += x1 * y;
        }
    }
    [a0.map(f64x2::reduce_add), a1.map(f64x2::reduce_add)]
}

/// Four dot products of `w` with `r[0..4]`.
#[inline]
pub(crate) fn dot4(w: &[f64; BLOCK], r: [&[f64; BLOCK]; 4]) -> [f64; 4] {
    let mut acc = [f64x2::ZERO; 4];
    for b in (0..BLOCK).step_by(2) {
        let x = pair(w, b);
        for q in 0..4 {
            acc[q] += x * pair(r[q], b);
        }
    }
    acc.map(f64x2::reduce_add)
}

/// Σ over i < n of a term given in pairs (`pair_term(i)` covers i and
/// i + 1) with four vector accumulators, the last n mod 8 terms by
/// `term(i)`: a fixed summation order that still vectorises, which a plain
/// sequential float sum forbids.
#[inline(always)]
fn sum_terms(n: usize, pair_term: impl Fn(usize) -> f64x2, term: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [f64x2::ZERO; 4];
    let mut i = 0;
    while i + 8 <= n {
        for (q, v) in acc.iter_mut().enumerate() {
            *v += pair_term(i + 2 * q);
        }
        i += 8;
    }
    let tail: f64 = (i..n).map(term).sum();
    ((acc[0] + acc[2]) + (acc[1] + acc[3])).reduce_add() + tail
}

/// Dot product of two slices (over the shorter length).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    sum_terms(n, |i| pair(a, i) * pair(b, i), |i| a[i] * b[i])
}

/// Sum of a slice.
#[inline]
pub(crate) fn sum(a: &[f64]) -> f64 {
    sum_terms(a.len(), |i| pair(a, i), |i| a[i])
}

/// Σ (a_i − m)².
#[inline]
pub(crate) fn squared_deviation_sum(a: &[f64], m: f64) -> f64 {
    let mv = f64x2::splat(m);
    sum_terms(
        a.len(),
        |i| {
            let d = pair(a, i) - mv;
            d * d
        },
        |i| (a[i] - m) * (a[i] - m),
    )
}
