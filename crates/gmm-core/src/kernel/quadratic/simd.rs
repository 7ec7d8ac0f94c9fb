//! The explicitly vectorised bodies of the fast EM pass: the AVX2 + FMA
//! product (a target-feature wrapper around the portable fused body, so a
//! test can force it) and the whole AVX-512 chunk pass.
//!
//! # The AVX-512 pass
//! One chunk of samples, [`BLOCK`] at a time, each block in four steps on
//! tiles of eight samples (one 512-bit register of f64, samples in lanes):
//!
//! 1. features z (F × BLOCK) — the same values as `fill_features`;
//! 2. lp = A·z, a register-blocked product: up to 6 components × 4 tiles
//!    = 24 accumulators, each feature row loaded once per group of
//!    components and each coefficient broadcast into the FMA;
//! 3. the log-sum-exp per tile in lanes (`zmm::exp_rows`: `exp_x8`, the
//!    two-lane exp's bits), the responsibilities, and the block's
//!    log-likelihood as Σ max + Σ_lanes ln Π_tiles (total): one `ln` per
//!    lane and block instead of one per sample (each total is in [1, K],
//!    so a product of eight cannot overflow);
//! 4. the statistics acc += Γ·zᵀ as 4 components × 5 features = 20
//!    accumulators over the block's eight tiles, added into per-lane
//!    accumulators that are summed across lanes once per chunk, in a fixed
//!    order.
//!
//! Everything is in a fixed order within a chunk, so the result does not
//! depend on the thread count (the chunks are reduced in index order by
//! the caller).

#![allow(unsafe_code)]
// Register tiles are indexed by compile-time bounds (components × tiles,
// components × features): index loops state the tile's shape, and the
// compiler unrolls them into registers either way.
#![allow(clippy::needless_range_loop)]

use std::arch::x86_64::*;

use super::{QuadForm, log_densities_fused};
use crate::kernel::exact::BLOCK;

use crate::kernel::zmm::{
    L, TILES, centred, exp_rows, lanes, ld, load, prefetch_next, st, store, tile_max,
};

/// Whether this CPU runs the AVX2 + FMA body.
pub(crate) fn has_avx2_fma() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

/// Whether this CPU runs the AVX-512 body.
pub(crate) fn has_avx512() -> bool {
    is_x86_feature_detected!("avx512f")
}

/// [`super::log_densities`]' fused body compiled for AVX2 + FMA, callable
/// directly. Panics when the CPU lacks them (a caller bug: check
/// [`has_avx2_fma`] first).
pub(crate) fn log_densities_avx2_fma(coef: &[f64], f: usize, k: usize, z: &[f64], lp: &mut [f64]) {
    assert!(
        has_avx2_fma(),
        "the AVX2 + FMA body needs a CPU with AVX2 and FMA"
    );
    // SAFETY: the CPU has AVX2 and FMA (checked above).
    unsafe { fused_avx2(coef, f, k, z, lp) }
}

#[target_feature(enable = "avx2,fma")]
fn fused_avx2(coef: &[f64], f: usize, k: usize, z: &[f64], lp: &mut [f64]) {
    log_densities_fused(coef, f, k, z, lp);
}

/// The per-chunk state of the AVX-512 pass (allocated once per chunk).
pub(crate) struct Chunk {
    /// Features, F × BLOCK.
    pub z: Vec<f64>,
    /// Log-densities, then responsibilities, K × BLOCK.
    pub lp: Vec<f64>,
    /// Per-lane statistics, K × F × [`L`].
    pub acc: Vec<f64>,
}

impl Chunk {
    pub(crate) fn new(f: usize, k: usize) -> Self {
        Self {
            z: vec![0.0; f * BLOCK],
            lp: vec![0.0; k * BLOCK],
            acc: vec![0.0; k * f * L],
        }
    }

    /// The statistics summed across lanes (a fixed pairwise order), K × F.
    pub(crate) fn reduced(&self) -> Vec<f64> {
        self.acc
            .chunks_exact(L)
            .map(|a| ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7])))
            .collect()
    }
}

/// One chunk `lo..hi` of the fast pass on AVX-512: returns the K × F
/// statistics (n_k, Σγx', Σγx'x'ᵀ on the pairs of `q`) and the summed
/// log-likelihood. Panics when the CPU lacks AVX-512F (check
/// [`has_avx512`] first).
pub(crate) fn e_step_chunk(
    q: &QuadForm,
    k: usize,
    x: &[f64],
    n: usize,
    (lo, hi): (usize, usize),
) -> (Vec<f64>, f64) {
    assert!(has_avx512(), "the AVX-512 body needs a CPU with AVX-512F");
    let mut c = Chunk::new(q.f, k);
    let mut loglik = 0.0;
    let mut start = lo;
    while start < hi {
        let len = BLOCK.min(hi - start);
        // SAFETY: the CPU has AVX-512F (checked above).
        loglik += unsafe { block(q, k, x, n, (start, len), &mut c) };
        start += len;
    }
    (c.reduced(), loglik)
}

/// All four steps for one block; returns its log-likelihood. (The steps
/// are kept out of line: four calls per block cost nothing measurable and
/// keep each step visible to a profiler.)
///
/// # Safety
/// The CPU must have AVX-512F.
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn block(
    q: &QuadForm,
    k: usize,
    x: &[f64],
    n: usize,
    (start, len): (usize, usize),
    c: &mut Chunk,
) -> f64 {
    features(q, x, n, start, len, &mut c.z);
    products(&q.coef, q.f, k, &c.z, &mut c.lp);
    let ll = normalise(k, len, &mut c.lp);
    accumulate(q.f, k, &c.lp, &c.z, &mut c.acc);
    ll
}

/// Step 1: the F × BLOCK features of samples `start..start + len`, zero
/// in the padding lanes; bit-identical to `fill_features`.
#[target_feature(enable = "avx512f")]
#[inline(never)]
pub(crate) fn features(q: &QuadForm, x: &[f64], n: usize, start: usize, len: usize, z: &mut [f64]) {
    let full = q.pairs.len() == q.d * (q.d + 1) / 2 && q.d > 1;
    match q.d {
        2 if full => features_full::<2>(q, x, n, start, len, z),
        3 if full => features_full::<3>(q, x, n, start, len, z),
        4 if full => features_full::<4>(q, x, n, start, len, z),
        5 if full => features_full::<5>(q, x, n, start, len, z),
        6 if full => features_full::<6>(q, x, n, start, len, z),
        7 if full => features_full::<7>(q, x, n, start, len, z),
        8 if full => features_full::<8>(q, x, n, start, len, z),
        9 if full => features_full::<9>(q, x, n, start, len, z),
        10 if full => features_full::<10>(q, x, n, start, len, z),
        _ => features_any(q, x, n, start, len, z),
    }
}

/// [`features`] for full covariances in D dimensions known at compile
/// time: x − c stays in D registers and the D(D+1)/2 products are formed
/// from them in the order of `q.pairs` (row by row of the upper triangle).
#[target_feature(enable = "avx512f")]
#[inline]
fn features_full<const D: usize>(
    q: &QuadForm,
    x: &[f64],
    n: usize,
    start: usize,
    len: usize,
    z: &mut [f64],
) {
    prefetch_next(x, n, D, start);
    assert!(z.len() >= (1 + D + D * (D + 1) / 2) * BLOCK && q.center.len() == D);
    let zp = z.as_mut_ptr();
    for t in 0..TILES {
        let o = L * t;
        let valid = len.saturating_sub(o).min(L);
        let v: [__m512d; D] =
            std::array::from_fn(|j| centred(x, n, start, o, valid, q.center[j], j));
        // SAFETY: every row index is below 1 + D + D(D+1)/2 and o + 8 ≤
        // BLOCK: inside z (asserted above).
        unsafe {
            st(
                zp,
                o,
                _mm512_maskz_mov_pd(lanes(valid), _mm512_set1_pd(1.0)),
            );
            for j in 0..D {
                st(zp, (1 + j) * BLOCK + o, v[j]);
            }
            let mut i = 1 + D;
            for a in 0..D {
                for b in a..D {
                    st(zp, i * BLOCK + o, _mm512_mul_pd(v[a], v[b]));
                    i += 1;
                }
            }
        }
    }
}

/// [`features`] for any D and for diagonal models.
#[target_feature(enable = "avx512f")]
#[inline]
fn features_any(q: &QuadForm, x: &[f64], n: usize, start: usize, len: usize, z: &mut [f64]) {
    let d = q.d;
    prefetch_next(x, n, d, start);
    for t in 0..TILES {
        let o = L * t;
        let valid = len.saturating_sub(o).min(L);
        let m = lanes(valid);
        store(z, o, _mm512_maskz_mov_pd(m, _mm512_set1_pd(1.0)));
        for j in 0..d {
            let v = if valid == 0 {
                _mm512_setzero_pd()
            } else {
                let src = &x[j * n + start + o..];
                // SAFETY: lane l is read only when l < valid, and
                // start + o + valid ≤ n, so inside column j.
                unsafe { _mm512_maskz_loadu_pd(m, src.as_ptr()) }
            };
            let v = _mm512_maskz_sub_pd(m, v, _mm512_set1_pd(q.center[j]));
            store(z, (1 + j) * BLOCK + o, v);
        }
        for (i, &(a, b)) in q.pairs.iter().enumerate() {
            let v = _mm512_mul_pd(load(z, (1 + a) * BLOCK + o), load(z, (1 + b) * BLOCK + o));
            store(z, (1 + d + i) * BLOCK + o, v);
        }
    }
}

/// Step 2: lp[k][b] = a_k · z_b, components in groups of up to six of
/// near-equal size (K = 10: 5 + 5), so no group is left with too few
/// accumulators to hide the FMA latency behind the loads.
#[target_feature(enable = "avx512f")]
#[inline(never)]
pub(crate) fn products(coef: &[f64], f: usize, k: usize, z: &[f64], lp: &mut [f64]) {
    let groups = k.div_ceil(6);
    let mut c0 = 0;
    for gi in 0..groups {
        // The first k mod groups groups take one component more.
        let g = k / groups + usize::from(gi < k % groups);
        match g {
            1 => product_group::<1>(coef, f, c0, z, lp),
            2 => product_group::<2>(coef, f, c0, z, lp),
            3 => product_group::<3>(coef, f, c0, z, lp),
            4 => product_group::<4>(coef, f, c0, z, lp),
            5 => product_group::<5>(coef, f, c0, z, lp),
            _ => product_group::<6>(coef, f, c0, z, lp),
        }
        c0 += g;
    }
}

/// G components × 4 tiles of accumulators (at most 24 of the 32
/// registers), over every feature.
#[target_feature(enable = "avx512f")]
#[inline]
fn product_group<const G: usize>(coef: &[f64], f: usize, c0: usize, z: &[f64], lp: &mut [f64]) {
    assert!(coef.len() >= (c0 + G) * f && z.len() >= f * BLOCK && lp.len() >= (c0 + G) * BLOCK);
    let (cp, zp, lpp) = (coef.as_ptr(), z.as_ptr(), lp.as_mut_ptr());
    for t0 in (0..TILES).step_by(4) {
        let mut s = [[_mm512_setzero_pd(); 4]; G];
        for fi in 0..f {
            let zb = fi * BLOCK + L * t0;
            // SAFETY: fi < f and t0 + 3 < TILES, so every read is inside
            // z (asserted above), and (c0 + g) * f + fi inside coef.
            unsafe {
                let zv = [
                    ld(zp, zb),
                    ld(zp, zb + L),
                    ld(zp, zb + 2 * L),
                    ld(zp, zb + 3 * L),
                ];
                for g in 0..G {
                    let a = _mm512_set1_pd(*cp.add((c0 + g) * f + fi));
                    for t in 0..4 {
                        s[g][t] = _mm512_fmadd_pd(a, zv[t], s[g][t]);
                    }
                }
            }
        }
        for g in 0..G {
            for t in 0..4 {
                // SAFETY: inside lp (asserted above).
                unsafe { st(lpp, (c0 + g) * BLOCK + L * (t0 + t), s[g][t]) };
            }
        }
    }
}

/// Step 3: log-densities → responsibilities in `lp`, returning the
/// block's log-likelihood Σ_{b < len} ln Σ_k exp(lp[k][b]).
///
/// A sample whose every log-density is −∞ gets uniform responsibilities
/// and makes the result −∞, as in `normalise_block`. Padding lanes (b ≥
/// len, features zero) have finite log-densities and are left out of the
/// sum; their responsibilities multiply zero features.
#[target_feature(enable = "avx512f")]
#[inline(never)]
pub(crate) fn normalise(k: usize, len: usize, lp: &mut [f64]) -> f64 {
    let mut max_sum = _mm512_setzero_pd();
    let mut prod = _mm512_set1_pd(1.0);
    let mut any_lost = false;
    let uniform = _mm512_set1_pd(1.0 / k as f64);
    for t in 0..TILES {
        let o = L * t;
        let valid = lanes(len.saturating_sub(o).min(L));
        let mx = tile_max(lp, k, o);
        let finite = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(mx, _mm512_set1_pd(f64::NEG_INFINITY));
        let shift = _mm512_maskz_mov_pd(finite, mx);
        let total = exp_rows(lp, k, o, shift);
        let inv = _mm512_div_pd(_mm512_set1_pd(1.0), total);
        for c in 0..k {
            let g = _mm512_mul_pd(load(lp, c * BLOCK + o), inv);
            store(lp, c * BLOCK + o, _mm512_mask_mov_pd(uniform, finite, g));
        }
        max_sum = _mm512_mask_add_pd(max_sum, valid, max_sum, mx);
        prod = _mm512_mask_mul_pd(prod, valid, prod, total);
        any_lost |= (valid & !finite) != 0;
    }
    if any_lost {
        return f64::NEG_INFINITY;
    }
    let mut m = [0.0; L];
    let mut p = [0.0; L];
    store(&mut m, 0, max_sum);
    store(&mut p, 0, prod);
    let logs: f64 = p.iter().map(|v| v.ln()).sum();
    m.iter().sum::<f64>() + logs
}

/// Step 4: acc[k][f] (per lane) += Σ_tiles γ_k z_f over the block.
#[target_feature(enable = "avx512f")]
#[inline(never)]
pub(crate) fn accumulate(f: usize, k: usize, gamma: &[f64], z: &[f64], acc: &mut [f64]) {
    let mut c0 = 0;
    while c0 < k {
        match k - c0 {
            1 => accumulate_group::<1>(f, c0, gamma, z, acc),
            2 => accumulate_group::<2>(f, c0, gamma, z, acc),
            3 => accumulate_group::<3>(f, c0, gamma, z, acc),
            _ => accumulate_group::<4>(f, c0, gamma, z, acc),
        }
        c0 += 4;
    }
}

#[target_feature(enable = "avx512f")]
#[inline]
fn accumulate_group<const G: usize>(
    f: usize,
    c0: usize,
    gamma: &[f64],
    z: &[f64],
    acc: &mut [f64],
) {
    let mut f0 = 0;
    while f0 + 5 <= f {
        accumulate_tile::<G, 5>(f, c0, f0, gamma, z, acc);
        f0 += 5;
    }
    while f0 < f {
        accumulate_tile::<G, 1>(f, c0, f0, gamma, z, acc);
        f0 += 1;
    }
}

/// G components × E features of accumulators over the block's tiles.
#[target_feature(enable = "avx512f")]
#[inline]
fn accumulate_tile<const G: usize, const E: usize>(
    f: usize,
    c0: usize,
    f0: usize,
    gamma: &[f64],
    z: &[f64],
    acc: &mut [f64],
) {
    assert!(
        gamma.len() >= (c0 + G) * BLOCK
            && z.len() >= (f0 + E) * BLOCK
            && acc.len() >= ((c0 + G - 1) * f + f0 + E) * L
    );
    let (gp, zp, ap) = (gamma.as_ptr(), z.as_ptr(), acc.as_mut_ptr());
    let mut a = [[_mm512_setzero_pd(); E]; G];
    for t in 0..TILES {
        let o = L * t;
        // SAFETY: every offset is inside the slices (asserted above).
        unsafe {
            let g: [__m512d; G] = std::array::from_fn(|i| ld(gp, (c0 + i) * BLOCK + o));
            for e in 0..E {
                let zv = ld(zp, (f0 + e) * BLOCK + o);
                for i in 0..G {
                    a[i][e] = _mm512_fmadd_pd(g[i], zv, a[i][e]);
                }
            }
        }
    }
    for i in 0..G {
        for e in 0..E {
            let at = ((c0 + i) * f + f0 + e) * L;
            // SAFETY: inside acc (asserted above).
            unsafe { st(ap, at, _mm512_add_pd(ld(ap, at), a[i][e])) };
        }
    }
}

/// `iters` rounds of 16 independent chains of 512-bit FMAs: the FMA
/// peak of one core (each chain's latency is hidden by the others).
/// Panics without AVX-512F.
pub(crate) fn fma_chains(iters: u64) -> f64 {
    assert!(has_avx512(), "the FMA peak needs a CPU with AVX-512F");
    // SAFETY: the CPU has AVX-512F (checked above).
    unsafe { fma_chains_512(iters) }
}

#[target_feature(enable = "avx512f")]
fn fma_chains_512(iters: u64) -> f64 {
    // Opaque inputs: nothing can be computed at compile time, and FMA
    // chains cannot be reassociated, so every FMA is executed.
    let (a, b) = std::hint::black_box((_mm512_set1_pd(1.0 - 1e-9), _mm512_set1_pd(1e-9)));
    let mut s: [__m512d; 16] = std::array::from_fn(|i| _mm512_set1_pd(i as f64));
    for _ in 0..iters {
        for v in &mut s {
            *v = _mm512_fmadd_pd(*v, a, b);
        }
    }
    s.iter().map(|v| _mm512_reduce_add_pd(*v)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_lost_by_every_component_gives_minus_infinity_and_uniform_weights() {
        if !has_avx512() {
            eprintln!("no AVX-512 on this CPU: nothing to check");
            return;
        }
        let k = 3;
        let mut lp = vec![-1.0; k * BLOCK];
        for c in 0..k {
            lp[c * BLOCK + 5] = f64::NEG_INFINITY;
        }
        // SAFETY: AVX-512F was detected above.
        let ll = unsafe { normalise(k, 40, &mut lp) };
        assert_eq!(ll, f64::NEG_INFINITY);
        for c in 0..k {
            assert_eq!(lp[c * BLOCK + 5], 1.0 / 3.0);
            assert!((lp[c * BLOCK + 4] - 1.0 / 3.0).abs() < 1e-15);
        }
        // The same block with that sample in the padding is finite:
        // 5 samples of ln(3 e⁻¹) each.
        let mut lp = vec![-1.0; k * BLOCK];
        for c in 0..k {
            lp[c * BLOCK + 5] = f64::NEG_INFINITY;
        }
        // SAFETY: as above.
        let ll = unsafe { normalise(k, 5, &mut lp) };
        assert!((ll - 5.0 * (3.0f64.ln() - 1.0)).abs() < 1e-13, "{ll}");
    }
}
