//! The per-sample work of EM and of the model queries: component
//! log-densities in blocks of samples, log-sum-exp, and the sufficient
//! statistics of the M-step, fused in one pass over the data.
//!
//! Layout: nalgebra stores an (N × D) matrix column-major, so feature j of
//! consecutive samples is contiguous — exactly the "transposed, D × N"
//! layout the inner loops want. A block of [`BLOCK`] samples is processed
//! component by component with the sample index innermost, so every inner
//! loop is a contiguous, vectorisable axpy or a dot product.
//!
//! Determinism: the samples are cut into fixed chunks of [`CHUNK`] rows,
//! each chunk is reduced sequentially into its own statistics, and the
//! chunks are summed in index order afterwards. The result is therefore
//! bit-identical whatever the number of rayon threads.

use nalgebra::DMatrix;
use rayon::prelude::*;

use wide::f64x2;

use super::fast_exp::exp_nonpositive_x2;
use super::lanes::{dot, dot2x4, dot4, pair, row, sum};
use super::linalg::{cholesky_checked, invert_lower};
use super::quadratic::Body;

/// Samples per inner block: the per-block scratch (K × BLOCK log-densities,
/// D × BLOCK differences) stays in L1/L2.
pub(crate) const BLOCK: usize = 64;
/// Samples per parallel task. A multiple of [`BLOCK`]; fixed, so the
/// reduction order never depends on the thread count.
pub(crate) const CHUNK: usize = 64 * BLOCK;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// One component in the form the E-step uses.
#[derive(Debug, Clone)]
pub(crate) struct Comp {
    /// Mean μ_k (length D).
    pub mean: Vec<f64>,
    /// Full: L_k⁻¹ row-major D×D lower triangular (Σ_k = L_k L_kᵀ), so the
    /// Mahalanobis distance is |L_k⁻¹ (x − μ_k)|². Diag: 1/σ_kj (length D).
    pub prec: Vec<f64>,
    /// ln π_k − ½ D ln 2π − ½ ln det Σ_k.
    pub log_const: f64,
}

/// All components, ready for [`log_prob_block`].
#[derive(Debug, Clone)]
pub(crate) struct Comps {
    pub d: usize,
    pub diag: bool,
    pub comps: Vec<Comp>,
}

/// Why a component could not be prepared.
pub(crate) enum CompError {
    NotPd(usize),
}

impl Comps {
    /// From weights, means and row-major covariances; each covariance is
    /// factorised with [`cholesky_checked`] against the per-column floors.
    pub(crate) fn from_covariances(
        weights: &[f64],
        means: &[Vec<f64>],
        covs: &[Vec<f64>],
        d: usize,
        diag: bool,
        floor: &[f64],
    ) -> Result<Self, CompError> {
        let mut comps = Vec::with_capacity(weights.len());
        for (c, ((w, m), s)) in weights.iter().zip(means).zip(covs).enumerate() {
            let (prec, log_det) = if diag {
                let mut prec = Vec::with_capacity(d);
                let mut log_det = 0.0;
                for j in 0..d {
                    let v = s[j * d + j];
                    if !(v.is_finite() && v > floor[j]) {
                        return Err(CompError::NotPd(c));
                    }
                    prec.push(1.0 / v.sqrt());
                    log_det += v.ln();
                }
                (prec, log_det)
            } else {
                let l = cholesky_checked(s, d, floor).ok_or(CompError::NotPd(c))?;
                let log_det = 2.0 * (0..d).map(|j| l[j * d + j].ln()).sum::<f64>();
                (invert_lower(&l, d), log_det)
            };
            if !log_det.is_finite() {
                return Err(CompError::NotPd(c));
            }
            comps.push(Comp {
                mean: m.clone(),
                prec,
                log_const: w.ln() - 0.5 * (d as f64 * LN_2PI + log_det),
            });
        }
        Ok(Self { d, diag, comps })
    }

    /// From a validated model (its Cholesky factors are trusted).
    pub(crate) fn from_model(model: &crate::GaussianMixture) -> Self {
        let d = model.n_features();
        let diag = model.covariance_type() == crate::CovarianceType::Diag;
        let comps = (0..model.n_components())
            .map(|c| {
                let l = &model.cholesky_lower()[c];
                let prec = if diag {
                    (0..d).map(|j| 1.0 / l[(j, j)]).collect()
                } else {
                    let lr: Vec<f64> = (0..d * d).map(|i| l[(i / d, i % d)]).collect();
                    invert_lower(&lr, d)
                };
                Comp {
                    mean: model.means()[c].iter().copied().collect(),
                    prec,
                    log_const: model.weights()[c].ln()
                        - 0.5 * (d as f64 * LN_2PI + model.log_determinants()[c]),
                }
            })
            .collect();
        Self { d, diag, comps }
    }

    /// Full components from their log constants, means and row-major
    /// lower Cholesky factors (trusted: already checked by the caller).
    pub(crate) fn from_cholesky(
        log_consts: &[f64],
        means: &[f64],
        chols: &[f64],
        d: usize,
    ) -> Self {
        let comps = log_consts
            .iter()
            .enumerate()
            .map(|(c, &log_const)| Comp {
                mean: means[c * d..(c + 1) * d].to_vec(),
                prec: invert_lower(&chols[c * d * d..(c + 1) * d * d], d),
                log_const,
            })
            .collect();
        Self {
            d,
            diag: false,
            comps,
        }
    }

    pub(crate) fn k(&self) -> usize {
        self.comps.len()
    }
}

/// Per-block scratch, allocated once per chunk (never per sample).
pub(crate) struct Scratch {
    /// ln π_k N(x_b; μ_k, Σ_k), K × BLOCK.
    pub lp: Vec<f64>,
    /// x − μ_k for every component, K × D × BLOCK (kept from the E-step
    /// for the M-step statistics).
    pub(crate) diff: Vec<f64>,
    /// x − c_k for one component when the statistics use other centres.
    pub(crate) diff_c: Vec<f64>,
    /// Per-sample log normaliser ln Σ_k π_k N_k, BLOCK.
    pub lnorm: Vec<f64>,
    /// Weighted differences γ (x − c), D × BLOCK.
    pub(crate) wd: Vec<f64>,
}

impl Scratch {
    pub(crate) fn new(d: usize, k: usize) -> Self {
        Self {
            lp: vec![0.0; k * BLOCK],
            diff: vec![0.0; k * d * BLOCK],
            diff_c: vec![0.0; d * BLOCK],
            lnorm: vec![0.0; BLOCK],
            wd: vec![0.0; d * BLOCK],
        }
    }
}

/// Samples per register tile of the E-step: the tile's partial products
/// stay in registers while a row of L⁻¹ is applied.
const TILE: usize = 8;

/// Fills `diff[j*BLOCK + b] = x[start+b, j] − center[j]` for b < len and
/// zero for len ≤ b < BLOCK, so full-block loops add nothing for padding.
#[inline]
pub(crate) fn fill_diff(
    x: &[f64],
    n: usize,
    start: usize,
    len: usize,
    center: &[f64],
    diff: &mut [f64],
) {
    for (j, c) in center.iter().enumerate() {
        let src = &x[j * n + start..j * n + start + len];
        let dst = &mut diff[j * BLOCK..(j + 1) * BLOCK];
        for (o, v) in dst.iter_mut().zip(src) {
            *o = v - c;
        }
        dst[len..].fill(0.0);
    }
}

#[inline]
fn tile(v: &[f64], at: usize) -> &[f64; TILE] {
    v[at..at + TILE].try_into().expect("TILE-long slice")
}

/// Computes `lp[k*BLOCK + b] = ln π_k N(x_{start+b}; μ_k, Σ_k)` for a block
/// of `len ≤ BLOCK` samples, then the per-sample log-sum-exp into
/// `lnorm[b]` and the responsibilities into `lp` (zero for b ≥ len).
/// `x` is the column-major data with `n` rows.
pub(crate) fn log_prob_block(
    comps: &Comps,
    x: &[f64],
    n: usize,
    start: usize,
    len: usize,
    s: &mut Scratch,
) {
    let d = comps.d;
    for (k, comp) in comps.comps.iter().enumerate() {
        let diff = &mut s.diff[k * d * BLOCK..(k + 1) * d * BLOCK];
        fill_diff(x, n, start, len, &comp.mean, diff);
        let diff = &*diff;
        let out = &mut s.lp[k * BLOCK..(k + 1) * BLOCK];
        for o in (0..len.div_ceil(TILE) * TILE).step_by(TILE) {
            let mut maha = [0.0f64; TILE];
            if comps.diag {
                for j in 0..d {
                    let (p, dj) = (comp.prec[j], tile(diff, j * BLOCK + o));
                    for q in 0..TILE {
                        let y = dj[q] * p;
                        maha[q] += y * y;
                    }
                }
            } else {
                for j in 0..d {
                    // Row j of L⁻¹ (lower triangular: columns 0..=j) times
                    // the tile's differences, accumulated in registers.
                    let mut y = [0.0f64; TILE];
                    for (l, p) in comp.prec[j * d..j * d + j + 1].iter().enumerate() {
                        let dl = tile(diff, l * BLOCK + o);
                        for q in 0..TILE {
                            y[q] += p * dl[q];
                        }
                    }
                    for q in 0..TILE {
                        maha[q] += y[q] * y[q];
                    }
                }
            }
            for q in 0..TILE {
                out[o + q] = comp.log_const - 0.5 * maha[q];
            }
        }
    }
    normalise_block(comps.k(), len, &mut s.lp, &mut s.lnorm);
}

/// Turns the K × BLOCK log-densities `lp` of a block of `len` samples into
/// responsibilities (zero for the padding b ≥ len) and fills `lnorm[b]`
/// with each sample's log-likelihood.
pub(crate) fn normalise_block(k: usize, len: usize, lp: &mut [f64], lnorm: &mut [f64]) {
    log_sum_exp_block(k, len, lp, lnorm);
    if len < BLOCK {
        for c in 0..k {
            lp[c * BLOCK + len..(c + 1) * BLOCK].fill(0.0);
        }
    }
}

/// Vectors per row of a block.
const HALF: usize = BLOCK / 2;

/// Per sample b: lnorm[b] = ln Σ_k exp(lp[k][b]), and lp[k][b] is replaced
/// by the responsibility γ_kb = exp(lp[k][b] − lnorm[b]).
///
/// The whole block is processed in vectors, padding included (its values
/// are finite or give lanes the caller discards). Four vectors of
/// exponentials are in flight at a time: each is a long dependent chain,
/// and interleaving them is what keeps the floating-point units busy.
///
/// A sample whose every log-density is −∞ (so far out that all Mahalanobis
/// distances overflowed) gets lnorm = −∞ and uniform responsibilities
/// rather than NaN; callers treat a −∞ log-likelihood as an error or
/// report it as such.
fn log_sum_exp_block(k: usize, len: usize, lp: &mut [f64], lnorm: &mut [f64]) {
    let mut mx = [f64x2::ZERO; HALF];
    for (i, m) in mx.iter_mut().enumerate() {
        *m = pair(lp, 2 * i);
    }
    for c in 1..k {
        let r = row(lp, c);
        for (i, m) in mx.iter_mut().enumerate() {
            *m = m.max(pair(r, 2 * i));
        }
    }
    let mut total = [f64x2::ZERO; HALF];
    for c in 0..k {
        let r = &mut lp[c * BLOCK..(c + 1) * BLOCK];
        for i in (0..HALF).step_by(4) {
            // Written out: `array::map` with this closure was not inlined.
            let e = [
                exp_nonpositive_x2(pair(r, 2 * i) - mx[i]),
                exp_nonpositive_x2(pair(r, 2 * i + 2) - mx[i + 1]),
                exp_nonpositive_x2(pair(r, 2 * i + 4) - mx[i + 2]),
                exp_nonpositive_x2(pair(r, 2 * i + 6) - mx[i + 3]),
            ];
            for q in 0..4 {
                r[2 * (i + q)..2 * (i + q) + 2].copy_from_slice(&e[q].to_array());
                total[i + q] += e[q];
            }
        }
    }
    let inv = total.map(|s| f64x2::ONE / s);
    for c in 0..k {
        let r = &mut lp[c * BLOCK..(c + 1) * BLOCK];
        for (i, v) in inv.iter().enumerate() {
            let g = pair(r, 2 * i) * *v;
            r[2 * i..2 * i + 2].copy_from_slice(&g.to_array());
        }
    }
    for b in 0..len {
        let (m, s) = (mx[b / 2].to_array()[b % 2], total[b / 2].to_array()[b % 2]);
        if m.is_finite() {
            lnorm[b] = m + s.ln();
        } else {
            for c in 0..k {
                lp[c * BLOCK + b] = 1.0 / k as f64;
            }
            lnorm[b] = f64::NEG_INFINITY;
        }
    }
}

/// Sufficient statistics of one E-step, about per-component centers c_k:
/// n_k = Σ γ, s1_k = Σ γ (x − c_k), s2_k = Σ γ (x − c_k)(x − c_k)ᵀ (upper
/// triangle, row-major; only the diagonal for diagonal models), and the
/// total log-likelihood Σ_i ln p(x_i).
#[derive(Debug, Clone)]
pub(crate) struct Stats {
    pub nk: Vec<f64>,
    pub s1: Vec<f64>,
    pub s2: Vec<f64>,
    pub loglik: f64,
}

impl Stats {
    pub(crate) fn zeros(d: usize, k: usize) -> Self {
        Self {
            nk: vec![0.0; k],
            s1: vec![0.0; k * d],
            s2: vec![0.0; k * d * d],
            loglik: 0.0,
        }
    }

    pub(crate) fn add(&mut self, o: &Stats) {
        for (a, b) in self.nk.iter_mut().zip(&o.nk) {
            *a += b;
        }
        for (a, b) in self.s1.iter_mut().zip(&o.s1) {
            *a += b;
        }
        for (a, b) in self.s2.iter_mut().zip(&o.s2) {
            *a += b;
        }
        self.loglik += o.loglik;
    }
}

/// Ranges of the fixed parallel chunks over `n` samples.
pub(crate) fn chunks(n: usize) -> Vec<(usize, usize)> {
    ranges(n, CHUNK)
}

/// `0..n` cut into consecutive `(lo, hi)` ranges of `size` (the last one
/// shorter): fixed parallel tasks whose reduction order never depends on
/// the thread count.
pub(crate) fn ranges(n: usize, size: usize) -> Vec<(usize, usize)> {
    (0..n.div_ceil(size))
        .map(|c| (c * size, ((c + 1) * size).min(n)))
        .collect()
}

/// One E-step over all of `data` with the statistics of the following
/// M-step accumulated on the fly. `centers = None` centres the statistics
/// on the current means (the differences are then reused from the
/// E-step); `Some` gives other centres (used to redo a pass when the
/// shifted formula would cancel badly). Runs on the fastest body this CPU
/// has; every body gives the same bits ([`crate::kernel::exact_simd`]).
pub(crate) fn e_step_stats(
    comps: &Comps,
    data: &DMatrix<f64>,
    centers: Option<&[Vec<f64>]>,
) -> Stats {
    e_step_stats_on(Body::best(), comps, data, centers)
}

/// [`e_step_stats`] on a given body ([`Body::Avx2Fma`] runs the two-lane
/// pass: the exact pass has no product for FMA to fuse without changing
/// its bits). Panics when the CPU cannot run it (a caller bug: check
/// [`Body::available`]).
pub(crate) fn e_step_stats_on(
    body: Body,
    comps: &Comps,
    data: &DMatrix<f64>,
    centers: Option<&[Vec<f64>]>,
) -> Stats {
    assert!(
        body.available(),
        "the {body:?} body does not run on this CPU"
    );
    let (n, d, k) = (data.nrows(), comps.d, comps.k());
    let x = data.as_slice();
    let parts: Vec<Stats> = chunks(n)
        .into_par_iter()
        .map(|range| match body {
            #[cfg(target_arch = "x86_64")]
            Body::Avx512 => super::exact_simd::e_step_chunk(comps, x, n, centers, range),
            _ => chunk_two_lane(comps, x, n, centers, range),
        })
        .collect();
    let mut total = Stats::zeros(d, k);
    for p in &parts {
        total.add(p);
    }
    total
}

/// A chunk `lo..hi` of the exact pass, block by block: `block(start, len,
/// scratch, stats)` adds each block of `len ≤ BLOCK` samples from `start`
/// into the chunk's statistics (every body's chunk loop).
pub(crate) fn chunk_stats(
    comps: &Comps,
    (lo, hi): (usize, usize),
    mut block: impl FnMut(usize, usize, &mut Scratch, &mut Stats),
) -> Stats {
    let (d, k) = (comps.d, comps.k());
    let mut st = Stats::zeros(d, k);
    let mut s = Scratch::new(d, k);
    let mut start = lo;
    while start < hi {
        let len = BLOCK.min(hi - start);
        block(start, len, &mut s, &mut st);
        start += len;
    }
    st
}

/// One chunk `lo..hi` of the exact pass on two-lane vectors.
fn chunk_two_lane(
    comps: &Comps,
    x: &[f64],
    n: usize,
    centers: Option<&[Vec<f64>]>,
    range: (usize, usize),
) -> Stats {
    chunk_stats(comps, range, |start, len, s, st| {
        log_prob_block(comps, x, n, start, len, s);
        for v in &s.lnorm[..len] {
            st.loglik += v;
        }
        add_block_stats(
            comps,
            (x, n, start, len),
            centers,
            s,
            st,
            BlockKernels {
                fill: fill_diff,
                sum: |g: &[f64; BLOCK]| sum(g),
                weigh: |g: &[f64; BLOCK], dj: &[f64; BLOCK], wj: &mut [f64]| {
                    for ((w, gv), dv) in wj.iter_mut().zip(g).zip(dj) {
                        *w = gv * dv;
                    }
                    sum(wj)
                },
                dot: |a: &[f64; BLOCK], b: &[f64; BLOCK]| dot(a, b),
            },
        );
    })
}

/// A body's kernels over block rows, for [`add_block_stats`]: `fill` is
/// [`fill_diff`]'s contract, `sum` and `dot` sum in [`super::lanes::sum`]'s
/// order, `weigh(g, d, w)` writes w = g·d and returns its sum.
pub(crate) struct BlockKernels<F, S, W, D> {
    pub fill: F,
    pub sum: S,
    pub weigh: W,
    pub dot: D,
}

/// The block's M-step statistics into `st` (its log-likelihood is the
/// caller's: Σ lnorm in sample order), from the
/// responsibilities and differences the E-step left in `s` (the
/// differences about other centres when `centers` is given), through a
/// body's kernels: the one loop every body runs, so that they add the same
/// terms in the same order.
#[inline(always)]
pub(crate) fn add_block_stats<F, S, W, D>(
    comps: &Comps,
    (x, n, start, len): (&[f64], usize, usize, usize),
    centers: Option<&[Vec<f64>]>,
    s: &mut Scratch,
    st: &mut Stats,
    kern: BlockKernels<F, S, W, D>,
) where
    F: Fn(&[f64], usize, usize, usize, &[f64], &mut [f64]),
    S: Fn(&[f64; BLOCK]) -> f64,
    W: Fn(&[f64; BLOCK], &[f64; BLOCK], &mut [f64]) -> f64,
    D: Fn(&[f64; BLOCK], &[f64; BLOCK]) -> f64,
{
    let (d, k) = (comps.d, comps.k());
    for c in 0..k {
        let diff: &[f64] = match centers {
            None => &s.diff[c * d * BLOCK..(c + 1) * d * BLOCK],
            Some(cs) => {
                (kern.fill)(x, n, start, len, &cs[c], &mut s.diff_c);
                &s.diff_c
            }
        };
        let g = row(&s.lp, c);
        st.nk[c] += (kern.sum)(g);
        for j in 0..d {
            st.s1[c * d + j] +=
                (kern.weigh)(g, row(diff, j), &mut s.wd[j * BLOCK..(j + 1) * BLOCK]);
        }
        let s2 = &mut st.s2[c * d * d..(c + 1) * d * d];
        if comps.diag {
            for j in 0..d {
                s2[j * d + j] += (kern.dot)(row(&s.wd, j), row(diff, j));
            }
            continue;
        }
        scatter_full(d, &s.wd, diff, s2, &kern.dot);
    }
}

/// s2 += the upper triangle of wd · diffᵀ for a full model, where `dot`
/// is the plain dot product of two block rows (the body's own; every body
/// sums in the order of [`super::lanes::dot`]).
///
/// Rows in pairs, columns in fours from the 4-aligned column at or below
/// the pair: a 2 × 4 tile of S keeps its accumulators in registers and
/// loads each weighted row once per four columns. A few lower-triangle
/// entries are computed for nothing (m_step reads l ≥ j only).
#[inline(always)]
pub(crate) fn scatter_full(
    d: usize,
    wd: &[f64],
    diff: &[f64],
    s2: &mut [f64],
    dot: impl Fn(&[f64; BLOCK], &[f64; BLOCK]) -> f64,
) {
    let mut j = 0;
    while j < d {
        let pair = j + 1 < d;
        let mut l = j - j % 4;
        while l + 4 <= d {
            let r = [
                row(diff, l),
                row(diff, l + 1),
                row(diff, l + 2),
                row(diff, l + 3),
            ];
            if pair {
                let t = dot2x4(row(wd, j), row(wd, j + 1), r);
                for q in 0..4 {
                    s2[j * d + l + q] += t[0][q];
                    s2[(j + 1) * d + l + q] += t[1][q];
                }
            } else {
                let t = dot4(row(wd, j), r);
                for q in 0..4 {
                    s2[j * d + l + q] += t[q];
                }
            }
            l += 4;
        }
        for jj in j..(j + 2).min(d) {
            for l in l.max(jj)..d {
                s2[jj * d + l] += dot(row(wd, jj), row(diff, l));
            }
        }
        j += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::{Body, Stats, e_step_stats_on};
    use crate::kernel::quadratic::tests::{bodies, problem};

    fn bits(s: &Stats) -> Vec<u64> {
        s.nk.iter()
            .chain(&s.s1)
            .chain(&s.s2)
            .chain([&s.loglik])
            .map(|v| v.to_bits())
            .collect()
    }

    /// Every body gives the two-lane body's statistics bit for bit: every
    /// D from 1 to 6 (the 2 × 4 scatter tiles start at 4), diagonal and
    /// full, with the statistics about the means and about other centres,
    /// on sizes that end inside a tile, inside a block and across chunks.
    #[test]
    fn exact_pass_is_bit_identical_on_every_body() {
        for n in [5, 61, 1000, 9001] {
            for d in 1..=6 {
                for k in [1, 3, 7] {
                    for diag in [false, true] {
                        let (data, comps) = problem(n, d, k, 6.0, 1.0, diag);
                        let others: Vec<Vec<f64>> = comps
                            .comps
                            .iter()
                            .map(|c| c.mean.iter().map(|m| m + 0.25).collect())
                            .collect();
                        for centers in [None, Some(&others[..])] {
                            let want = bits(&e_step_stats_on(Body::Sse2, &comps, &data, centers));
                            for body in bodies() {
                                let got = e_step_stats_on(body, &comps, &data, centers);
                                assert_eq!(
                                    bits(&got),
                                    want,
                                    "{body:?}, n {n}, d {d}, k {k}, diag {diag}, centres {}",
                                    centers.is_some()
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// A sample lost by every component: −∞ and uniform weights on every
    /// body, as on the two-lane one.
    #[test]
    fn a_lost_sample_is_minus_infinity_on_every_body() {
        let (mut data, comps) = problem(70, 2, 3, 1.0, 0.01, false);
        data[(65, 0)] = 1e200;
        for body in bodies() {
            let st = e_step_stats_on(body, &comps, &data, None);
            assert_eq!(st.loglik, f64::NEG_INFINITY, "{body:?}");
            assert!(st.nk.iter().all(|v| v.is_finite()), "{body:?}");
        }
    }
}
