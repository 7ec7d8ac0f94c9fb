//! The AVX-512 body of the exact EM pass ([`super::exact`]): the same
//! chunk pass on tiles of eight samples, one 512-bit register of f64,
//! giving the two-lane body's bits.
//!
//! # Why the bits are the same
//! Every step either works lane by lane or reduces in a fixed order that
//! eight lanes can reproduce:
//! - the differences, the Mahalanobis distances, the maximum, the
//!   exponentials ([`super::exp_x8::exp_nonpositive_x8`] is the two-lane
//!   exp operation for operation) and the responsibilities are per sample,
//!   with the same operations in the same order (separate multiplies and
//!   adds, never a fused one);
//! - the per-sample `ln` and the block's log-likelihood stay scalar, in
//!   sample order;
//! - a block sum ([`super::lanes::sum`], [`super::lanes::dot`]) has eight
//!   partial sums, the one of lane t over the samples b ≡ t (mod 8), added
//!   pairwise at the end: lane t of one 512-bit accumulator over the
//!   block's eight tiles is the same sum, and [`reduce`] adds the lanes in
//!   the same pairs;
//! - the 2 × 4 and 1 × 4 tiles of the full scatter for D ≥ 4 sum two lanes
//!   over 32 pairs of samples, an order eight lanes cannot reproduce: they
//!   run the two-lane kernels as they are (the rest of the pass around
//!   them is still in 512-bit lanes).
//!
//! For D ≤ 3 (a K sweep's [t, v] data) the differences and the statistics
//! stay in registers ([`log_densities_small`], [`stats_small`]): D known at
//! compile time, one pass over a block's tiles each, the same operations
//! in the same order as the general loops.
//!
//! A test (`exact_pass_is_bit_identical_on_every_body`) checks the
//! statistics bit for bit against the two-lane body.

#![allow(unsafe_code)]
// Tiles are indexed by compile-time bounds.
#![allow(clippy::needless_range_loop)]

use std::arch::x86_64::*;

use super::exact::{BLOCK, BlockKernels, Comps, Scratch, Stats, add_block_stats, chunk_stats};
use super::zmm::{L, TILES, centred, exp_rows, lanes, load, prefetch_next, store, tile_max};

/// One chunk `lo..hi` of the exact pass on AVX-512 (the contract of the
/// two-lane chunk in [`super::exact::e_step_stats_on`]). Panics when the
/// CPU lacks AVX-512F (check `quadratic::Body::available` first).
pub(crate) fn e_step_chunk(
    comps: &Comps,
    x: &[f64],
    n: usize,
    centers: Option<&[Vec<f64>]>,
    range: (usize, usize),
) -> Stats {
    assert!(
        super::quadratic::simd::has_avx512(),
        "the AVX-512 body needs a CPU with AVX-512F"
    );
    chunk_stats(comps, range, |start, len, s, st| {
        // SAFETY: the CPU has AVX-512F (checked above).
        unsafe { block(comps, x, n, centers, (start, len), s, st) }
    })
}

/// One block: the E-step into `s`, then its statistics into `st`.
#[target_feature(enable = "avx512f")]
fn block(
    comps: &Comps,
    x: &[f64],
    n: usize,
    centers: Option<&[Vec<f64>]>,
    (start, len): (usize, usize),
    s: &mut Scratch,
    st: &mut Stats,
) {
    prefetch_next(x, n, comps.d, start);
    log_densities(comps, x, n, start, len, s);
    st.loglik = normalise(comps.k(), len, &mut s.lp, &mut s.lnorm, st.loglik);
    let at = (x, n, start, len);
    match comps.d {
        1 => return stats_small::<1>(comps, at, centers, s, st),
        2 => return stats_small::<2>(comps, at, centers, s, st),
        3 => return stats_small::<3>(comps, at, centers, s, st),
        _ => {}
    }
    add_block_stats(
        comps,
        (x, n, start, len),
        centers,
        s,
        st,
        BlockKernels {
            fill: |x: &[f64], n, start, len, c: &[f64], diff: &mut [f64]| {
                fill_diff(x, n, start, len, c, diff)
            },
            sum: |g: &[f64; BLOCK]| sum(g),
            weigh: |g: &[f64; BLOCK], dj: &[f64; BLOCK], wj: &mut [f64]| {
                let mut acc = _mm512_setzero_pd();
                for t in 0..TILES {
                    let w = _mm512_mul_pd(load(g, L * t), load(dj, L * t));
                    store(wj, L * t, w);
                    acc = _mm512_add_pd(acc, w);
                }
                reduce(acc)
            },
            dot: |a: &[f64; BLOCK], b: &[f64; BLOCK]| dot(a, b),
        },
    );
}

/// [`add_block_stats`] for D ≤ 3 in one pass over the block's tiles: the
/// responsibility, the weighted differences and every product stay in
/// registers (1 + D + D(D+1)/2 accumulators), where the general loop makes
/// a pass and a store per statistic. Each accumulator adds the same
/// products in the same tile order, and [`reduce`] ends it the same way,
/// so the statistics are the same bits. (For D ≥ 4 the full scatter's
/// two-lane tiles fix another order: the general loop runs.)
#[target_feature(enable = "avx512f")]
#[inline]
fn stats_small<const D: usize>(
    comps: &Comps,
    (x, n, start, len): (&[f64], usize, usize, usize),
    centers: Option<&[Vec<f64>]>,
    s: &mut Scratch,
    st: &mut Stats,
) {
    let zero = _mm512_setzero_pd();
    for c in 0..comps.k() {
        if let Some(cs) = centers {
            fill_diff(x, n, start, len, &cs[c], &mut s.diff_c);
        }
        let diff: &[f64] = match centers {
            None => &s.diff[c * D * BLOCK..(c + 1) * D * BLOCK],
            Some(_) => &s.diff_c,
        };
        let g = &s.lp[c * BLOCK..(c + 1) * BLOCK];
        let mut acc_n = zero;
        let mut acc_1 = [zero; D];
        let mut acc_2 = [[zero; D]; D];
        for t in 0..TILES {
            let o = L * t;
            let gv = load(g, o);
            acc_n = _mm512_add_pd(acc_n, gv);
            let dv: [__m512d; D] = std::array::from_fn(|j| load(diff, j * BLOCK + o));
            for j in 0..D {
                let w = _mm512_mul_pd(gv, dv[j]);
                acc_1[j] = _mm512_add_pd(acc_1[j], w);
                // The upper triangle's row j; only its diagonal when diagonal.
                let last = if comps.diag { j + 1 } else { D };
                for l in j..last {
                    acc_2[j][l] = _mm512_add_pd(acc_2[j][l], _mm512_mul_pd(w, dv[l]));
                }
            }
        }
        st.nk[c] += reduce(acc_n);
        let s2 = &mut st.s2[c * D * D..(c + 1) * D * D];
        for j in 0..D {
            st.s1[c * D + j] += reduce(acc_1[j]);
            let last = if comps.diag { j + 1 } else { D };
            for l in j..last {
                s2[j * D + l] += reduce(acc_2[j][l]);
            }
        }
    }
}

/// `diff[j*BLOCK + b] = x[start+b, j] − center[j]`, zero in the padding
/// (`exact::fill_diff`'s values).
#[target_feature(enable = "avx512f")]
#[inline]
fn fill_diff(x: &[f64], n: usize, start: usize, len: usize, center: &[f64], diff: &mut [f64]) {
    let full = len / L;
    for (j, &c) in center.iter().enumerate() {
        // One bounds check per column; the full tiles load plainly, the
        // last (partial or empty) ones through the mask.
        let col = &x[j * n + start..j * n + start + len];
        let cv = _mm512_set1_pd(c);
        for t in 0..full {
            store(diff, j * BLOCK + L * t, _mm512_sub_pd(load(col, L * t), cv));
        }
        for t in full..TILES {
            let valid = len.saturating_sub(L * t).min(L);
            store(
                diff,
                j * BLOCK + L * t,
                centred(x, n, start, L * t, valid, c, j),
            );
        }
    }
}

/// `lp[k*BLOCK + b] = ln π_k N(x_b; μ_k, Σ_k)` for every sample of the
/// block, the differences kept in `s.diff` (`exact::log_prob_block`'s
/// first half; the padding lanes get finite values the caller discards).
#[target_feature(enable = "avx512f")]
#[inline(never)]
fn log_densities(comps: &Comps, x: &[f64], n: usize, start: usize, len: usize, s: &mut Scratch) {
    match comps.d {
        1 => return log_densities_small::<1>(comps, x, n, start, len, s),
        2 => return log_densities_small::<2>(comps, x, n, start, len, s),
        3 => return log_densities_small::<3>(comps, x, n, start, len, s),
        _ => {}
    }
    let d = comps.d;
    for (k, comp) in comps.comps.iter().enumerate() {
        let diff = &mut s.diff[k * d * BLOCK..(k + 1) * d * BLOCK];
        fill_diff(x, n, start, len, &comp.mean, diff);
        let diff = &*diff;
        let half = _mm512_set1_pd(0.5);
        let log_const = _mm512_set1_pd(comp.log_const);
        for t in 0..TILES {
            let o = L * t;
            let maha = mahalanobis(
                d,
                comps.diag,
                |i| _mm512_set1_pd(comp.prec[i]),
                |l| load(diff, l * BLOCK + o),
            );
            store(
                &mut s.lp,
                k * BLOCK + o,
                _mm512_sub_pd(log_const, _mm512_mul_pd(half, maha)),
            );
        }
    }
}

/// One tile's squared Mahalanobis distances |L⁻¹ (x − μ)|² in `d`
/// dimensions from the inverse factor's entries `prec(i)` (row-major
/// lower triangle; the inverse standard deviations when `diag`) and the
/// differences `diff(l)`: each row of L⁻¹ times the tile, squared and
/// added, in the order both log-density loops use.
#[target_feature(enable = "avx512f")]
#[inline]
fn mahalanobis(
    d: usize,
    diag: bool,
    prec: impl Fn(usize) -> __m512d,
    diff: impl Fn(usize) -> __m512d,
) -> __m512d {
    let mut maha = _mm512_setzero_pd();
    for j in 0..d {
        let y = if diag {
            _mm512_mul_pd(diff(j), prec(j))
        } else {
            let mut y = _mm512_setzero_pd();
            for l in 0..=j {
                y = _mm512_add_pd(y, _mm512_mul_pd(prec(j * d + l), diff(l)));
            }
            y
        };
        maha = _mm512_add_pd(maha, _mm512_mul_pd(y, y));
    }
    maha
}

/// [`log_densities`] for D ≤ 3: each tile's differences are formed in
/// registers, stored once (the statistics read them) and used from the
/// registers, where the general loop fills them in a pass of its own and
/// loads them back. The same operations on the same values: the same bits.
#[target_feature(enable = "avx512f")]
#[inline(never)]
fn log_densities_small<const D: usize>(
    comps: &Comps,
    x: &[f64],
    n: usize,
    start: usize,
    len: usize,
    s: &mut Scratch,
) {
    let half = _mm512_set1_pd(0.5);
    let full = len / L;
    // One bounds check per column: the full tiles load plainly.
    let cols: [&[f64]; D] = std::array::from_fn(|j| &x[j * n + start..j * n + start + len]);
    for (k, comp) in comps.comps.iter().enumerate() {
        let mean: [__m512d; D] = std::array::from_fn(|j| _mm512_set1_pd(comp.mean[j]));
        let prec: [__m512d; 9] =
            std::array::from_fn(|i| _mm512_set1_pd(comp.prec.get(i).copied().unwrap_or(0.0)));
        let diff = &mut s.diff[k * D * BLOCK..(k + 1) * D * BLOCK];
        let log_const = _mm512_set1_pd(comp.log_const);
        for t in 0..TILES {
            let o = L * t;
            let dv: [__m512d; D] = std::array::from_fn(|j| {
                let v = if t < full {
                    _mm512_sub_pd(load(cols[j], o), mean[j])
                } else {
                    let valid = len.saturating_sub(o).min(L);
                    centred(x, n, start, o, valid, comp.mean[j], j)
                };
                store(diff, j * BLOCK + o, v);
                v
            });
            let maha = mahalanobis(D, comps.diag, |i| prec[i], |l| dv[l]);
            store(
                &mut s.lp,
                k * BLOCK + o,
                _mm512_sub_pd(log_const, _mm512_mul_pd(half, maha)),
            );
        }
    }
}

/// `exact::normalise_block` on eight lanes: log-densities → responsibilities
/// (zero in the padding), each sample's log-likelihood into `lnorm`;
/// returns `loglik` plus the block's log-likelihoods added in sample order
/// (in the loop of the logarithms, whose latency hides the additions').
#[target_feature(enable = "avx512f")]
#[inline(never)]
fn normalise(k: usize, len: usize, lp: &mut [f64], lnorm: &mut [f64], mut loglik: f64) -> f64 {
    let mut mx = [0.0; BLOCK];
    let mut total = [0.0; BLOCK];
    for t in 0..TILES {
        let o = L * t;
        let m = tile_max(lp, k, o);
        let sum = exp_rows(lp, k, o, m);
        let inv = _mm512_div_pd(_mm512_set1_pd(1.0), sum);
        let valid = lanes(len.saturating_sub(o).min(L));
        for c in 0..k {
            let g = _mm512_maskz_mul_pd(valid, load(lp, c * BLOCK + o), inv);
            store(lp, c * BLOCK + o, g);
        }
        store(&mut mx, o, m);
        store(&mut total, o, sum);
    }
    for b in 0..len {
        if mx[b].is_finite() {
            lnorm[b] = mx[b] + total[b].ln();
        } else {
            for c in 0..k {
                lp[c * BLOCK + b] = 1.0 / k as f64;
            }
            lnorm[b] = f64::NEG_INFINITY;
        }
        loglik += lnorm[b];
    }
    loglik
}

/// The lanes of a block accumulator added in the pairs of
/// [`super::lanes::sum`]'s final step: the upper half onto the lower one
/// (a_t + a_{t+4}), then the upper quarter onto the lower one, then the
/// two lanes left.
#[target_feature(enable = "avx512f")]
#[inline]
fn reduce(acc: __m512d) -> f64 {
    let h = _mm256_add_pd(
        _mm512_castpd512_pd256(acc),
        _mm512_extractf64x4_pd::<1>(acc),
    );
    let q = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h));
    _mm_cvtsd_f64(q) + _mm_cvtsd_f64(_mm_unpackhi_pd(q, q))
}

/// [`super::lanes::sum`] of a block row, bit for bit.
#[target_feature(enable = "avx512f")]
#[inline]
fn sum(a: &[f64; BLOCK]) -> f64 {
    let mut acc = _mm512_setzero_pd();
    for t in 0..TILES {
        acc = _mm512_add_pd(acc, load(a, L * t));
    }
    reduce(acc)
}

/// [`super::lanes::dot`] of two block rows, bit for bit.
#[target_feature(enable = "avx512f")]
#[inline]
fn dot(a: &[f64; BLOCK], b: &[f64; BLOCK]) -> f64 {
    let mut acc = _mm512_setzero_pd();
    for t in 0..TILES {
        acc = _mm512_add_pd(acc, _mm512_mul_pd(load(a, L * t), load(b, L * t)));
    }
    reduce(acc)
}
