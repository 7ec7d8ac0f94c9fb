//! Many GMR queries at once, mean and covariance, written straight into the
//! caller's buffers: [`Gmr::predict_batch_into`].
//!
//! The arithmetic is the exact path's ([`Gmr::predict_into`]): every
//! component's input marginal is evaluated about its own mean through its
//! inverse Cholesky factor, its conditional mean as
//! μ̂_k = μ_k^O + A_k (ξ_I − μ_k^I), and the covariance in the centred form
//! Σ̂ = Σ_k h_k (Σ̂_k + d_k d_kᵀ), d_k = μ̂_k − μ̂. Nothing is expanded about a
//! shared centre, so no precision bound is needed; only the order of the
//! operations and the exponential differ, and the results agree with the
//! exact path to about 1e−15 relative (tested to 1e−12).
//!
//! What makes it fast:
//! - the per-component data are laid out once per model ([`BatchLayout`],
//!   built by [`Gmr::new`]), the output dimensions padded to whole vectors;
//! - the log-weights, the exponentials and the means run on blocks of
//!   [`W`] queries, one query per vector lane (structure of arrays), in
//!   plain loops the compiler vectorises, the exponential included
//!   ([`crate::kernel::exp_lanes`]);
//! - with one input and at most [`LANES`] outputs the covariance is
//!   lane-parallel as well, eight queries per vector
//!   (`query_lanes.rs`); otherwise
//! - the covariance runs query by query on whole padded rows, each row
//!   one vector: Σ̂_i· += h_k (Σ̂_k,i· + d_k,i d_k) is two fused
//!   multiply–adds per row and component, and exactly symmetric because
//!   d_k,i d_k,j is;
//! - the bodies are compiled for AVX-512, for AVX2 + FMA and for baseline
//!   x86-64 and chosen at run time (`multiversion`);
//! - nothing is allocated per query: the scratch lives per parallel task
//!   and the means and covariances go straight into the caller's buffers.
//!
//! A query whose log-weights are all −∞ (or NaN: so far from every
//! component that the Mahalanobis distances overflow) is recomputed by the
//! exact path, which either gives its finite answer or the error naming
//! the row. Far queries whose weights merely underflow are no problem:
//! the weights are normalised by the largest log-weight first, as in the
//! exact path, so the nearest component keeps a weight of order 1.

use multiversion::multiversion;
use multiversion::target::match_target;
use nalgebra::DMatrix;
use rayon::prelude::*;

use super::query_lanes::{self, TRI, tri};
use super::{Gmr, weights_underflow};
use crate::error::{GmmError, Result};
use crate::kernel::exact::ranges;
use crate::kernel::exp_lanes::{exp_nonpositive, madd};
use crate::kernel::linalg::invert_lower;

/// Width of a covariance row vector: one AVX-512 register of f64.
pub(super) const LANES: usize = 8;

/// Queries per block of the weights and means: the loops over a block
/// are what the compiler vectorises, and its scratch stays in L1.
const W: usize = 64;

/// One value per query of a block.
type Block = [f64; W];

/// Queries per parallel task: a batch of a thousand still spreads over
/// the threads; fixed, so the result does not depend on their number.
const CHUNK: usize = 4 * W;

/// The per-component data of a [`Gmr`] in the layout the batch kernels
/// read, built once per model.
#[derive(Debug, Clone, Default)]
pub(super) struct BatchLayout {
    pub(super) k: usize,
    pub(super) di: usize,
    pub(super) d_o: usize,
    /// D_O rounded up to a multiple of [`LANES`]; the padding is zero.
    pub(super) p: usize,
    /// ln π_k − ½ D_I ln 2π − ½ ln det Σ_k^I (K).
    pub(super) log_norm: Vec<f64>,
    /// μ_k^I (K × D_I).
    pub(super) mu_in: Vec<f64>,
    /// L_k⁻¹, row-major lower triangular (K × D_I × D_I).
    pub(super) prec: Vec<f64>,
    /// μ_k^O, padded (K × P).
    pub(super) mu_out: Vec<f64>,
    /// Column j of A_k, padded, at (k·D_I + j)·P (K × D_I × P).
    pub(super) reg: Vec<f64>,
    /// Row i of Σ̂_k, padded, at (k·P + i)·P (K × P × P; the padding
    /// rows and columns are zero).
    pub(super) cov: Vec<f64>,
    /// For D_O ≤ [`LANES`] (else empty): μ_k^O, the columns of A_k and
    /// Σ̂_k as whole padded rows, one bounds check per component.
    pub(super) tile_mu: Vec<[f64; LANES]>,
    pub(super) tile_reg: Vec<[f64; LANES]>,
    pub(super) tile_cov: Vec<[[f64; LANES]; LANES]>,
    /// For D_O ≤ [`LANES`]: the upper triangle of Σ̂_k, row-major
    /// ([`query_lanes::tri`]), for the one-input kernel.
    pub(super) tile_tri: Vec<[f64; TRI]>,
}

impl BatchLayout {
    /// From the fields [`Gmr::new`] has filled.
    pub(super) fn new(g: &Gmr) -> Self {
        let (k, di, d_o) = (g.n_components, g.input.len(), g.output.len());
        let p = d_o.div_ceil(LANES) * LANES;
        let mut l = Self {
            k,
            di,
            d_o,
            p,
            log_norm: g.log_norm.clone(),
            mu_in: g.mu_in.clone(),
            prec: Vec::with_capacity(k * di * di),
            mu_out: vec![0.0; k * p],
            reg: vec![0.0; k * di * p],
            cov: vec![0.0; k * p * p],
            tile_mu: Vec::new(),
            tile_reg: Vec::new(),
            tile_cov: Vec::new(),
            tile_tri: Vec::new(),
        };
        for c in 0..k {
            l.prec
                .extend(invert_lower(&g.chol_in[c * di * di..(c + 1) * di * di], di));
            for o in 0..d_o {
                l.mu_out[c * p + o] = g.mu_out[c * d_o + o];
                for j in 0..di {
                    l.reg[(c * di + j) * p + o] = g.regression[(c * d_o + o) * di + j];
                }
                for i in 0..d_o {
                    l.cov[(c * p + i) * p + o] = g.cond_cov[(c * d_o + i) * d_o + o];
                }
            }
        }
        if p == LANES {
            let row = |v: &[f64]| -> [f64; LANES] { v.try_into().expect("LANES-long row") };
            l.tile_mu = l.mu_out.chunks_exact(LANES).map(row).collect();
            l.tile_reg = l.reg.chunks_exact(LANES).map(row).collect();
            l.tile_cov = l
                .cov
                .chunks_exact(LANES * LANES)
                .map(|m| std::array::from_fn(|i| row(&m[i * LANES..(i + 1) * LANES])))
                .collect();
            l.tile_tri = l
                .tile_cov
                .iter()
                .map(|m| {
                    let mut t = [0.0; TRI];
                    for i in 0..LANES {
                        for j in i..LANES {
                            t[tri(i, j)] = m[i][j];
                        }
                    }
                    t
                })
                .collect();
        }
        l
    }
}

impl Gmr {
    /// Predicts every row of `x_in` (N × D_I) into the caller's buffers:
    /// the means into `means` (N × D_O) and, when `covs` is given, the
    /// covariances into it, query r's D_O × D_O matrix (symmetric, so row-
    /// and column-major alike) at `covs[r·D_O²..(r + 1)·D_O²]`.
    ///
    /// The fast batch path: equal to [`Gmr::predict_batch`] to rounding
    /// (tested to 1e−12 relative), many times faster, allocation-free per
    /// query, and independent of the thread count. Errors as
    /// [`Gmr::predict_batch`] (a wrong width, a non-finite value, or a
    /// query so far from every component that all weights underflow, the
    /// error naming its row), and when `means` is not N × D_O or `covs`
    /// does not hold N·D_O² values.
    pub fn predict_batch_into(
        &self,
        x_in: &DMatrix<f64>,
        means: &mut DMatrix<f64>,
        covs: Option<&mut [f64]>,
    ) -> Result<()> {
        self.check_batch(x_in)?;
        let (n, d_o) = (x_in.nrows(), self.output.len());
        if means.shape() != (n, d_o) {
            return Err(GmmError::ShapeMismatch {
                what: "means buffer".into(),
                expected: format!("{n} × {d_o} (one row per query, one column per output)"),
                got: format!("{} × {}", means.nrows(), means.ncols()),
            });
        }
        if let Some(c) = &covs
            && c.len() != n * d_o * d_o
        {
            return Err(GmmError::ShapeMismatch {
                what: "covariance buffer".into(),
                expected: format!("{} values ({n} queries × {d_o} × {d_o})", n * d_o * d_o),
                got: format!("{} values", c.len()),
            });
        }
        if n == 0 {
            return Ok(());
        }
        let x = x_in.as_slice();
        let tasks = ranges(n, CHUNK);
        let per_task = CHUNK * d_o * d_o;
        let mut covs = covs;
        let cov_parts: Vec<Option<&mut [f64]>> = match covs.as_deref_mut() {
            Some(c) => c.chunks_mut(per_task).map(Some).collect(),
            None => tasks.iter().map(|_| None).collect(),
        };
        // Each task writes its rows of every output column in place.
        let out = means.as_mut_slice();
        let mut columns: Vec<_> = out.chunks_mut(n).map(|c| c.chunks_mut(CHUNK)).collect();
        let mean_parts: Vec<Vec<&mut [f64]>> = tasks
            .iter()
            .map(|_| {
                columns
                    .iter_mut()
                    .map(|c| c.next().expect("one chunk of rows per task"))
                    .collect()
            })
            .collect();
        let bad: Vec<Vec<usize>> = tasks
            .par_iter()
            .zip(cov_parts)
            .zip(mean_parts)
            .map(|((&rows, cov), mut m)| {
                let mut bad = Vec::new();
                run_chunk(&self.lanes, x, n, rows, &mut m, cov, &mut bad);
                bad
            })
            .collect();
        // The exact path for the rows the lanes could not weigh: it gives
        // their finite answer or the error, in row order.
        let bad: Vec<usize> = bad.into_iter().flatten().collect();
        if bad.is_empty() {
            return Ok(());
        }
        let di = self.input.len();
        let mut pred = self.new_prediction();
        let mut q = vec![0.0; di];
        for r in bad {
            for (j, v) in q.iter_mut().enumerate() {
                *v = x[j * n + r];
            }
            // The query is checked already, so underflow is the only
            // error left.
            self.predict_into(&q, &mut pred)
                .map_err(|_| weights_underflow(Some(r)))?;
            for o in 0..d_o {
                means[(r, o)] = pred.mean[o];
            }
            if let Some(c) = covs.as_deref_mut() {
                c[r * d_o * d_o..(r + 1) * d_o * d_o].copy_from_slice(pred.cov.as_slice());
            }
        }
        Ok(())
    }

    /// The means alone by the fast batch path, for one input dimension
    /// (see `mean_batch.rs` for more).
    pub(super) fn lane_means(&self, x_in: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let mut means = DMatrix::zeros(x_in.nrows(), self.output.len());
        self.predict_batch_into(x_in, &mut means, None)?;
        Ok(means)
    }
}

/// Rows `lo..hi` of the column-major `x` (`n` rows): the means into `means`
/// (this task's rows of each output column), the covariances into `covs` (this
/// task's part of the caller's slice), and the rows to redo by the exact
/// path into `bad`; on the best body the CPU has.
#[multiversion(targets("x86_64+avx2+fma+avx512f+avx512vl+avx512dq", "x86_64+avx2+fma"))]
fn run_chunk(
    l: &BatchLayout,
    x: &[f64],
    n: usize,
    rows: (usize, usize),
    means: &mut [&mut [f64]],
    covs: Option<&mut [f64]>,
    bad: &mut Vec<usize>,
) {
    match_target! {
        "x86_64+avx2+fma" => by_inputs::<true>(l, x, n, rows, means, covs, bad),
        _ => by_inputs::<false>(l, x, n, rows, means, covs, bad),
    }
}

/// One input dimension (the common case: time) gets its own copy of the
/// body with D_I a constant, so its loops over the input disappear.
#[inline(always)]
fn by_inputs<const F: bool>(
    l: &BatchLayout,
    x: &[f64],
    n: usize,
    rows: (usize, usize),
    means: &mut [&mut [f64]],
    covs: Option<&mut [f64]>,
    bad: &mut Vec<usize>,
) {
    if l.di == 1 && l.p == LANES {
        query_lanes::chunk::<F>(l, x, rows, means, covs, bad);
    } else if l.di == 1 {
        chunk_body::<F, true>(l, x, n, rows, means, covs, bad);
    } else {
        chunk_body::<F, false>(l, x, n, rows, means, covs, bad);
    }
}

/// Per-task scratch: allocated once per chunk of queries, never per query.
struct Scratch {
    /// The block's queries (D_I).
    x: Vec<Block>,
    /// ξ_I − μ_k^I (K × D_I).
    diff: Vec<Block>,
    /// Log-weights, then weights h_k (K).
    h: Vec<Block>,
    /// μ̂ (P; the padding stays zero).
    mean: Vec<Block>,
    /// One query's μ̂ and d_k (P each), and its covariance rows (P × P),
    /// for more than [`LANES`] outputs.
    row_mean: Vec<f64>,
    dev: Vec<f64>,
    c: Vec<f64>,
}

#[inline(always)]
fn lanes_at(v: &[f64], at: usize) -> [f64; LANES] {
    v[at..at + LANES].try_into().expect("LANES-long chunk")
}

/// The kernel for one task; `ONE` fixes D_I = 1. See the module docs.
#[inline(always)]
fn chunk_body<const F: bool, const ONE: bool>(
    l: &BatchLayout,
    x: &[f64],
    n: usize,
    (lo, hi): (usize, usize),
    means: &mut [&mut [f64]],
    mut covs: Option<&mut [f64]>,
    bad: &mut Vec<usize>,
) {
    let (k, d_o, p) = (l.k, l.d_o, l.p);
    let di = if ONE { 1 } else { l.di };
    let mut s = Scratch {
        x: vec![[0.0; W]; di],
        diff: vec![[0.0; W]; k * di],
        h: vec![[0.0; W]; k],
        mean: vec![[0.0; W]; p],
        row_mean: vec![0.0; p],
        dev: vec![0.0; p],
        c: vec![0.0; p * p],
    };
    let mut start = lo;
    while start < hi {
        let len = W.min(hi - start);
        // The padding repeats the block's first query: finite values whose
        // results are dropped.
        for (j, xj) in s.x.iter_mut().enumerate() {
            let col = &x[j * n + start..j * n + start + len];
            xj[..len].copy_from_slice(col);
            xj[len..].fill(col[0]);
        }
        // Log-weights about each component's mean, and their maximum.
        let mut mx = [f64::NEG_INFINITY; W];
        for c in 0..k {
            for j in 0..di {
                let m = l.mu_in[c * di + j];
                let (xj, d) = (&s.x[j], &mut s.diff[c * di + j]);
                for q in 0..W {
                    d[q] = xj[q] - m;
                }
            }
            let mut sq = [0.0; W];
            for r in 0..di {
                let mut z = [0.0; W];
                for j in 0..=r {
                    let (a, d) = (l.prec[(c * di + r) * di + j], &s.diff[c * di + j]);
                    for q in 0..W {
                        z[q] = madd::<F>(a, d[q], z[q]);
                    }
                }
                for q in 0..W {
                    sq[q] = madd::<F>(z[q], z[q], sq[q]);
                }
            }
            let (ln, h) = (l.log_norm[c], &mut s.h[c]);
            for q in 0..W {
                let lp = madd::<F>(-0.5, sq[q], ln);
                h[q] = lp;
                mx[q] = if lp > mx[q] { lp } else { mx[q] };
            }
        }
        // Weights: exp(lp − max) ∈ [0, 1] with the largest 1, so the sum is
        // at least 1. A NaN log-weight or an all −∞ query makes it NaN.
        let mut sum = [0.0; W];
        for h in s.h.iter_mut() {
            for q in 0..W {
                let e = exp_nonpositive::<F>(h[q] - mx[q]);
                h[q] = e;
                sum[q] += e;
            }
        }
        let mut any_bad = false;
        for (q, v) in sum.iter().enumerate().take(len) {
            if !v.is_finite() {
                bad.push(start + q);
                any_bad = true;
            }
        }
        let mut inv = [0.0; W];
        for q in 0..W {
            inv[q] = 1.0 / sum[q];
        }
        for h in s.h.iter_mut() {
            for q in 0..W {
                h[q] *= inv[q];
            }
        }
        // Means, one output at a time across the block, accumulated in
        // place (local block-sized arrays were copied with memset and
        // memcpy calls, a third of the mean-only time).
        let at = start - lo;
        for (o, col) in means.iter_mut().enumerate().take(d_o) {
            let m = &mut s.mean[o];
            m.fill(0.0);
            for c in 0..k {
                let (mu, h) = (l.mu_out[c * p + o], &s.h[c]);
                if ONE {
                    let (a, d) = (l.reg[c * p + o], &s.diff[c]);
                    for q in 0..W {
                        m[q] = madd::<F>(h[q], madd::<F>(a, d[q], mu), m[q]);
                    }
                } else {
                    let mut mk = [mu; W];
                    for j in 0..di {
                        let (a, d) = (l.reg[(c * di + j) * p + o], &s.diff[c * di + j]);
                        for q in 0..W {
                            mk[q] = madd::<F>(a, d[q], mk[q]);
                        }
                    }
                    for q in 0..W {
                        m[q] = madd::<F>(h[q], mk[q], m[q]);
                    }
                }
            }
            col[at..at + len].copy_from_slice(&m[..len]);
        }
        if let Some(out) = covs.as_deref_mut() {
            for q in 0..len {
                if any_bad && bad.contains(&(start + q)) {
                    continue;
                }
                let dst = &mut out[(at + q) * d_o * d_o..(at + q + 1) * d_o * d_o];
                if p == LANES {
                    cov_tile::<F, ONE>(l, &s, q, dst);
                } else {
                    cov_rows::<F, ONE>(l, &mut s, q, dst);
                }
            }
        }
        start += len;
    }
}

/// Half a covariance row.
const HALF: usize = LANES / 2;

/// One query's covariance for D_O ≤ [`LANES`]: the padded LANES × LANES
/// matrix in registers, Σ̂_i· += h_k (Σ̂_k,i· + d_k,i d_k) two fused
/// multiply–adds per row and component. Rows 0..4 are computed whole,
/// rows 4..8 only on columns 4..8 (half vectors): the rest of them is
/// the mirror of rows 0..4, so a quarter of the work is saved. Every
/// entry is symmetric to the bit (d_k,i d_k,j = d_k,j d_k,i and Σ̂_k is
/// exactly symmetric), so the mirror changes nothing.
#[inline(always)]
fn cov_tile<const F: bool, const ONE: bool>(
    l: &BatchLayout,
    s: &Scratch,
    q: usize,
    dst: &mut [f64],
) {
    let (k, d_o) = (l.k, l.d_o);
    let di = if ONE { 1 } else { l.di };
    let mut mean = [0.0; LANES];
    for (o, m) in mean.iter_mut().enumerate() {
        *m = s.mean[o][q];
    }
    let mut top = [[0.0; LANES]; HALF];
    let mut low = [[0.0; HALF]; HALF];
    for c in 0..k {
        let hk = s.h[c][q];
        // d_k = μ_k^O + A_k (ξ − μ_k^I) − μ̂.
        let mut dev = l.tile_mu[c];
        for j in 0..di {
            let (a, dj) = (&l.tile_reg[c * di + j], s.diff[c * di + j][q]);
            for t in 0..LANES {
                dev[t] = madd::<F>(a[t], dj, dev[t]);
            }
        }
        for t in 0..LANES {
            dev[t] -= mean[t];
        }
        let sk = &l.tile_cov[c];
        for (i, row) in top.iter_mut().enumerate() {
            let (dvi, sr) = (dev[i], &sk[i]);
            for t in 0..LANES {
                row[t] = madd::<F>(hk, madd::<F>(dvi, dev[t], sr[t]), row[t]);
            }
        }
        for (i, row) in low.iter_mut().enumerate() {
            let (dvi, sr) = (dev[HALF + i], &sk[HALF + i]);
            for t in 0..HALF {
                row[t] = madd::<F>(hk, madd::<F>(dvi, dev[HALF + t], sr[HALF + t]), row[t]);
            }
        }
    }
    for (i, r) in dst.chunks_exact_mut(d_o).enumerate() {
        if i < HALF {
            r.copy_from_slice(&top[i][..d_o]);
        } else {
            for (j, v) in r.iter_mut().enumerate() {
                *v = if j < HALF {
                    top[j][i]
                } else {
                    low[i - HALF][j - HALF]
                };
            }
        }
    }
}

/// [`cov_tile`] for more than [`LANES`] outputs: the same sums, the rows
/// in the scratch instead of registers.
#[inline(always)]
fn cov_rows<const F: bool, const ONE: bool>(
    l: &BatchLayout,
    s: &mut Scratch,
    q: usize,
    dst: &mut [f64],
) {
    let (k, d_o, p) = (l.k, l.d_o, l.p);
    let di = if ONE { 1 } else { l.di };
    for (rm, m) in s.row_mean.iter_mut().zip(&s.mean) {
        *rm = m[q];
    }
    s.c.fill(0.0);
    for c in 0..k {
        let hk = s.h[c][q];
        for v in (0..p).step_by(LANES) {
            let mut dev = lanes_at(&l.mu_out, c * p + v);
            for j in 0..di {
                let (a, dj) = (
                    lanes_at(&l.reg, (c * di + j) * p + v),
                    s.diff[c * di + j][q],
                );
                for t in 0..LANES {
                    dev[t] = madd::<F>(a[t], dj, dev[t]);
                }
            }
            let m = lanes_at(&s.row_mean, v);
            for t in 0..LANES {
                dev[t] -= m[t];
            }
            s.dev[v..v + LANES].copy_from_slice(&dev);
        }
        for i in 0..d_o {
            let dvi = s.dev[i];
            for v in (0..p).step_by(LANES) {
                let (sk, dv) = (lanes_at(&l.cov, (c * p + i) * p + v), lanes_at(&s.dev, v));
                let mut row = lanes_at(&s.c, i * p + v);
                for t in 0..LANES {
                    row[t] = madd::<F>(hk, madd::<F>(dvi, dv[t], sk[t]), row[t]);
                }
                s.c[i * p + v..i * p + v + LANES].copy_from_slice(&row);
            }
        }
    }
    for (i, r) in dst.chunks_exact_mut(d_o).enumerate() {
        r.copy_from_slice(&s.c[i * p..i * p + d_o]);
    }
}

#[cfg(test)]
mod tests {
    use super::{W, chunk_body};
    use crate::gmr::Gmr;
    use crate::{CovarianceType, GaussianMixture};
    use nalgebra::{DMatrix, DVector};

    fn model(d: usize, k: usize) -> GaussianMixture {
        let weights = DVector::from_fn(k, |c, _| (1 + c % 3) as f64 / 2.0);
        let weights = &weights / weights.sum();
        let means = (0..k)
            .map(|c| DVector::from_fn(d, |i, _| ((c * 7 + i * 3) % 5) as f64 - 2.0))
            .collect();
        let covs = (0..k)
            .map(|c| {
                let a = DMatrix::from_fn(d, d, |i, j| ((i * 5 + j * 3 + c) % 7) as f64 / 7.0 - 0.4);
                let s = &a * a.transpose() + DMatrix::identity(d, d) * 0.2;
                (&s + s.transpose()) * 0.5
            })
            .collect();
        GaussianMixture::from_params(weights, means, covs, CovarianceType::Full).unwrap()
    }

    #[test]
    fn every_body_equals_the_exact_path() {
        // The dispatcher runs one body per CPU; run each directly (the
        // fused ones are slow but exact on a CPU without FMA).
        for (d, input) in [(9, vec![0]), (6, vec![1, 4])] {
            let gmr = Gmr::new(
                &model(d, 10),
                &input,
                &(0..d).filter(|j| !input.contains(j)).collect::<Vec<_>>(),
            )
            .unwrap();
            let (di, d_o, n) = (input.len(), d - input.len(), 3 * W + 5);
            let xs = DMatrix::from_fn(n, di, |r, j| -3.0 + 0.21 * r as f64 + j as f64);
            let (want_m, want_c) = gmr.predict_batch(&xs).unwrap();
            type Body = fn(
                &super::BatchLayout,
                &[f64],
                usize,
                (usize, usize),
                &mut [&mut [f64]],
                Option<&mut [f64]>,
                &mut Vec<usize>,
            );
            // The one-input kernel of `query_lanes.rs`, in the same shape.
            fn lanes<const F: bool>(
                l: &super::BatchLayout,
                x: &[f64],
                _: usize,
                rows: (usize, usize),
                means: &mut [&mut [f64]],
                covs: Option<&mut [f64]>,
                bad: &mut Vec<usize>,
            ) {
                super::query_lanes::chunk::<F>(l, x, rows, means, covs, bad);
            }
            let bodies: [Body; 6] = [
                chunk_body::<false, false>,
                chunk_body::<true, false>,
                chunk_body::<false, true>,
                chunk_body::<true, true>,
                lanes::<false>,
                lanes::<true>,
            ];
            let mut got = vec![None; bodies.len()];
            for (b, body) in bodies.iter().enumerate() {
                if di != 1 && b >= 2 {
                    continue;
                }
                let mut m = vec![f64::NAN; n * d_o];
                let mut c = vec![f64::NAN; n * d_o * d_o];
                let mut bad = Vec::new();
                body(
                    &gmr.lanes,
                    xs.as_slice(),
                    n,
                    (0, n),
                    &mut m.chunks_mut(n).collect::<Vec<_>>(),
                    Some(&mut c),
                    &mut bad,
                );
                assert!(bad.is_empty());
                for r in 0..n {
                    for o in 0..d_o {
                        let (a, w) = (m[o * n + r], want_m[(r, o)]);
                        assert!(
                            (a - w).abs() < 1e-12 * w.abs().max(1.0),
                            "body {b}: {a} vs {w}"
                        );
                    }
                    for (a, w) in c[r * d_o * d_o..(r + 1) * d_o * d_o]
                        .iter()
                        .zip(want_c[r].iter())
                    {
                        assert!(
                            (a - w).abs() < 1e-12 * w.abs().max(1.0),
                            "body {b}: {a} vs {w}"
                        );
                    }
                }
                got[b] = Some((m, c));
            }
            // The lane kernel does the general kernel's arithmetic in
            // another layout: the same bits, fused or not.
            if di == 1 {
                for (general, lanes) in [(2, 4), (3, 5)] {
                    let bits = |v: &Option<(Vec<f64>, Vec<f64>)>| -> Vec<u64> {
                        let (m, c) = v.as_ref().expect("both bodies ran");
                        m.iter().chain(c).map(|x| x.to_bits()).collect()
                    };
                    assert!(
                        bits(&got[general]) == bits(&got[lanes]),
                        "bodies {general} and {lanes} differ"
                    );
                }
            }
        }
    }
}
