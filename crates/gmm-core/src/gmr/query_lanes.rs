//! The batch kernel for one input dimension and at most [`L`] outputs
//! (the common case: outputs regressed on time): eight queries in the
//! eight lanes of one vector, everything else in registers.
//!
//! `batch.rs`'s general kernel weighs blocks of 64 queries across lanes
//! but builds each covariance query by query, broadcasting every d_k,i
//! into a row vector (permutes in its hot loop, perf annotate), 144 ns a
//! query at D_O = 8, K = 10. Here the covariance is lane-parallel too:
//! entry (i, j) of eight queries is one vector, and
//! Σ̂_ij += h_k (Σ̂_k,ij + d_k,i d_k,j) is two fused multiply–adds on it,
//! with Σ̂_k,ij a broadcast constant. Only the upper triangle is summed
//! (36 entries for 8 outputs), the lower one is its mirror, so every
//! covariance is symmetric to the bit. 59 ns a query, 18 ns without the
//! covariances (one thread; the gmm-core README has the measurements).
//!
//! The arithmetic of every query is the general kernel's, operation for
//! operation and in the same order (the log-weight about each
//! component's mean, [`exp_nonpositive`], the normalisation, the mean,
//! the centred covariance), so the results are bit-identical to it and
//! to the mean-only batch (tested); only what shares a vector changed.
//! The accumulators are summed in groups of rows so that each group's
//! accumulators and the d_k,j it reads fit the 32 vector registers of
//! AVX-512 (all 36 and the eight d_k,j would not).

use super::batch::{BatchLayout, LANES};
use crate::kernel::exp_lanes::{exp_nonpositive, madd};

/// Queries per vector, and the largest number of outputs this kernel
/// takes (the outputs padded to it with zeros).
pub(super) const L: usize = LANES;

/// One value per query lane.
type V = [f64; L];

/// Entries of the upper triangle of an L × L matrix.
pub(super) const TRI: usize = L * (L + 1) / 2;

/// Position of entry (i, j), i ≤ j, in the row-major upper triangle.
pub(super) const fn tri(i: usize, j: usize) -> usize {
    // Rows r < i hold L − r entries each: i (2L + 1 − i) / 2 in all.
    i * (2 * L + 1 - i) / 2 + j - i
}

/// The rows of the upper triangle are summed in groups whose
/// accumulators (with the d_k,j they read) fit in the registers: rows 0–1
/// are 15 entries, 2–3 are 11, 4–7 are 10.
const GROUP_MAX: usize = 15;

/// Per-task scratch: the offsets and weights of one block (K each).
pub(super) struct LaneScratch {
    /// ξ − μ_k^I per component.
    d: Vec<V>,
    /// Log-weights, then weights h_k, per component.
    h: Vec<V>,
    /// The block's largest log-weight, once per component.
    rep: Vec<V>,
}

impl LaneScratch {
    pub(super) fn new(k: usize) -> Self {
        Self {
            d: vec![[0.0; L]; k],
            h: vec![[0.0; L]; k],
            rep: vec![[0.0; L]; k],
        }
    }
}

/// One block of up to [`L`] queries `x` (padded to L lanes by the caller
/// with finite values): the means into `mean` (output o in `mean[o]`,
/// lane = query) and, when `cov` is given, the upper triangle of the
/// covariances into it (entry [`tri`]`(i, j)` lane = query). Returns the
/// lanes whose weights are not finite (bit q set for lane q): their
/// results are meaningless and the caller redoes them exactly.
#[inline(always)]
pub(super) fn block<const F: bool>(
    l: &BatchLayout,
    x: &V,
    s: &mut LaneScratch,
    mean: &mut [V; L],
    cov: Option<&mut [V; TRI]>,
) -> u8 {
    let k = l.k;
    let (d, h, rep) = (&mut s.d[..k], &mut s.h[..k], &mut s.rep[..k]);
    // Log-weights about each component's mean, and their maximum. Every
    // lane array is computed in registers and stored whole: stored lane
    // by lane into two scratch vectors the compiler cannot prove
    // disjoint, the stores stayed scalar (measured).
    let mut mx = [f64::NEG_INFINITY; L];
    for c in 0..k {
        let (m, a, ln) = (l.mu_in[c], l.prec[c], l.log_norm[c]);
        let mut dc = [0.0; L];
        let mut lp = [0.0; L];
        for t in 0..L {
            dc[t] = x[t] - m;
            let z = madd::<F>(a, dc[t], 0.0);
            lp[t] = madd::<F>(-0.5, madd::<F>(z, z, 0.0), ln);
            mx[t] = if lp[t] > mx[t] { lp[t] } else { mx[t] };
        }
        d[c] = dc;
        h[c] = lp;
    }
    // Weights exp(lp − max) ∈ [0, 1] with the largest 1, so the sum is at
    // least 1; a NaN log-weight or an all −∞ lane makes it NaN. The
    // exponentials run as one flat loop over all K × L values, the maximum
    // repeated beside them: the compiler vectorises that loop, but left
    // the exponential per component scalar, and subtracted the maximum
    // per component with gathers across components (measured).
    for r in rep.iter_mut() {
        *r = mx;
    }
    for (v, m) in h.as_flattened_mut().iter_mut().zip(rep.as_flattened()) {
        *v = exp_nonpositive::<F>(*v - *m);
    }
    let mut sum = [0.0; L];
    for hc in h.iter() {
        for t in 0..L {
            sum[t] += hc[t];
        }
    }
    let mut bad = 0u8;
    let mut inv = [0.0; L];
    for t in 0..L {
        if !sum[t].is_finite() {
            bad |= 1 << t;
        }
        inv[t] = 1.0 / sum[t];
    }
    *mean = [[0.0; L]; L];
    for c in 0..k {
        let (mu, a, dc) = (&l.tile_mu[c], &l.tile_reg[c], &d[c]);
        let mut hc = h[c];
        for t in 0..L {
            hc[t] *= inv[t];
        }
        h[c] = hc;
        for o in 0..L {
            for t in 0..L {
                mean[o][t] = madd::<F>(hc[t], madd::<F>(a[o], dc[t], mu[o]), mean[o][t]);
            }
        }
    }
    if let Some(cov) = cov {
        rows::<F, 0, 2>(l, d, h, mean, cov);
        rows::<F, 2, 4>(l, d, h, mean, cov);
        rows::<F, 4, L>(l, d, h, mean, cov);
    }
    bad
}

/// Rows `R0..R1` of the upper triangle of the covariances of one block:
/// Σ̂_ij = Σ_k h_k (Σ̂_k,ij + d_k,i d_k,j), d_k = μ_k^O + A_k (ξ − μ_k^I) − μ̂.
/// The bounds are constants so that every accumulator has a fixed place
/// (a register) after unrolling.
#[inline(always)]
fn rows<const F: bool, const R0: usize, const R1: usize>(
    l: &BatchLayout,
    d: &[V],
    h: &[V],
    mean: &[V; L],
    cov: &mut [V; TRI],
) {
    let mut acc = [[0.0; L]; GROUP_MAX];
    for c in 0..l.k {
        let (mu, a, sk, dc, hc) = (&l.tile_mu[c], &l.tile_reg[c], &l.tile_tri[c], &d[c], &h[c]);
        let mut dev = [[0.0; L]; L];
        for o in R0..L {
            for t in 0..L {
                dev[o][t] = madd::<F>(a[o], dc[t], mu[o]) - mean[o][t];
            }
        }
        let mut at = 0;
        for i in R0..R1 {
            for j in i..L {
                let (cij, v) = (sk[tri(i, j)], &mut acc[at]);
                for t in 0..L {
                    v[t] = madd::<F>(hc[t], madd::<F>(dev[i][t], dev[j][t], cij), v[t]);
                }
                at += 1;
            }
        }
    }
    let lo = tri(R0, R0);
    let n = tri(R1 - 1, L - 1) + 1 - lo;
    cov[lo..lo + n].copy_from_slice(&acc[..n]);
}

/// Rows `lo..hi` of the column-major `x` (`n` rows) for [`block`]: the
/// means into `means` (this task's rows of each output column), the covariances
/// into `covs` (this task's part of the caller's slice, row-major D_O × D_O
/// per query), the rows to redo by the exact path into `bad`.
#[inline(always)]
pub(super) fn chunk<const F: bool>(
    l: &BatchLayout,
    x: &[f64],
    (lo, hi): (usize, usize),
    means: &mut [&mut [f64]],
    mut covs: Option<&mut [f64]>,
    bad: &mut Vec<usize>,
) {
    let d_o = l.d_o;
    let mut s = LaneScratch::new(l.k);
    let mut mean = [[0.0; L]; L];
    let mut tri_cov = [[0.0; L]; TRI];
    let mut start = lo;
    while start < hi {
        let len = L.min(hi - start);
        let at = start - lo;
        // A partial block is padded with its first query: finite values
        // whose results are dropped. (Whole blocks are copied as fixed
        // arrays: a copy of `len` values was a library call per output.)
        let xb: V = match x[start..].first_chunk::<L>() {
            Some(full) if len == L => *full,
            _ => {
                let mut xb = [x[start]; L];
                xb[..len].copy_from_slice(&x[start..start + len]);
                xb
            }
        };
        let lanes_bad = block::<F>(
            l,
            &xb,
            &mut s,
            &mut mean,
            covs.is_some().then_some(&mut tri_cov),
        );
        for (col, m) in means.iter_mut().zip(&mean) {
            match col[at..].first_chunk_mut::<L>() {
                Some(dst) if len == L => *dst = *m,
                _ => col[at..at + len].copy_from_slice(&m[..len]),
            }
        }
        if let Some(out) = covs.as_deref_mut() {
            let dst = &mut out[at * d_o * d_o..(at + len) * d_o * d_o];
            if d_o == L {
                for (t, c) in dst.chunks_exact_mut(L * L).enumerate() {
                    store_full(&tri_cov, t, c.try_into().expect("L × L chunk"));
                }
            } else {
                for (t, c) in dst.chunks_exact_mut(d_o * d_o).enumerate() {
                    for i in 0..d_o {
                        for j in 0..d_o {
                            let e = if i <= j { tri(i, j) } else { tri(j, i) };
                            c[i * d_o + j] = tri_cov[e][t];
                        }
                    }
                }
            }
        }
        if lanes_bad != 0 {
            bad.extend(
                (0..len)
                    .filter(|t| lanes_bad & (1 << t) != 0)
                    .map(|t| start + t),
            );
        }
        start += len;
    }
}

/// Lane `t` of the upper triangle `tri_cov` as a full L × L matrix, the
/// lower triangle mirrored (constant indices, so no index arithmetic).
#[inline(always)]
fn store_full(tri_cov: &[V; TRI], t: usize, c: &mut [f64; L * L]) {
    for i in 0..L {
        for j in 0..L {
            let e = if i <= j { tri(i, j) } else { tri(j, i) };
            c[i * L + j] = tri_cov[e][t];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{L, TRI, tri};

    #[test]
    fn the_triangle_index_is_dense_row_major() {
        let mut want = 0;
        for i in 0..L {
            for j in i..L {
                assert_eq!(tri(i, j), want, "({i}, {j})");
                want += 1;
            }
        }
        assert_eq!(want, TRI);
    }
}
