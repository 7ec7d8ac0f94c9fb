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

use super::linalg::{cholesky_checked, invert_lower};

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
    diff: Vec<f64>,
    /// x − c_k for one component when the statistics use other centres.
    diff_c: Vec<f64>,
    /// Per-sample log normaliser ln Σ_k π_k N_k, BLOCK.
    pub lnorm: Vec<f64>,
    /// Weighted differences γ (x − c), D × BLOCK.
    wd: Vec<f64>,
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
fn fill_diff(x: &[f64], n: usize, start: usize, len: usize, center: &[f64], diff: &mut [f64]) {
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
    log_sum_exp_block(comps.k(), len, &mut s.lp, &mut s.lnorm);
    if len < BLOCK {
        for c in 0..comps.k() {
            s.lp[c * BLOCK + len..(c + 1) * BLOCK].fill(0.0);
        }
    }
}

/// e^x for x ≤ 0 (−∞ → 0), within 4 ε relative of `f64::exp`. A NaN
/// input gives a meaningless finite value: the only caller overwrites the
/// results of a sample whose maximum is not finite, the one way to get NaN.
///
/// Branch-free so the log-sum-exp loop vectorises (the libm call was a
/// sixth of an EM iteration): x = n ln 2 + r with |r| ≤ ln 2 / 2 (ln 2 split
/// in two parts, Cody–Waite), e^r by its degree-13 Taylor polynomial
/// (truncation error < 2⁻⁵⁶ on that interval), times 2ⁿ built from bits.
/// Below −708 the result is flushed to 0: such a term is below 1e−307 of
/// the largest one and cannot change a sum that contains 1.
#[inline(always)]
fn exp_nonpositive(x: f64) -> f64 {
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // Round to nearest by adding 1.5·2⁵²: `f64::round` and float→int
    // casts are calls or scalar-only on baseline x86-64; this stays in
    // vector registers, and the integer n sits in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let xc = x.max(-708.0);
    let big = xc * std::f64::consts::LOG2_E + SHIFT;
    let n = big - SHIFT;
    let r = (xc - n * LN2_HI) - n * LN2_LO;
    // Horner on 1/k! for k = 13..0.
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let scale = f64::from_bits(
        (big.to_bits()
            .wrapping_sub(SHIFT.to_bits())
            .wrapping_add(1023))
            << 52,
    );
    let y = p * scale;
    if x < -708.0 { 0.0 } else { y }
}

/// Per sample b: lnorm[b] = ln Σ_k exp(lp[k][b]), and lp[k][b] is replaced
/// by the responsibility γ_kb = exp(lp[k][b] − lnorm[b]).
///
/// A sample whose every log-density is −∞ (so far out that all Mahalanobis
/// distances overflowed) gets lnorm = −∞ and uniform responsibilities
/// rather than NaN; callers treat a −∞ log-likelihood as an error or
/// report it as such.
fn log_sum_exp_block(k: usize, len: usize, lp: &mut [f64], lnorm: &mut [f64]) {
    let mx = &mut lnorm[..len];
    mx.copy_from_slice(&lp[..len]);
    for c in 1..k {
        for (m, v) in mx.iter_mut().zip(&lp[c * BLOCK..c * BLOCK + len]) {
            *m = m.max(*v);
        }
    }
    let mut sum = [0.0f64; BLOCK];
    let sum = &mut sum[..len];
    for c in 0..k {
        for ((v, m), s) in lp[c * BLOCK..c * BLOCK + len]
            .iter_mut()
            .zip(mx.iter())
            .zip(sum.iter_mut())
        {
            let e = exp_nonpositive(*v - m);
            *v = e;
            *s += e;
        }
    }
    for (b, (m, s)) in mx.iter_mut().zip(sum.iter()).enumerate() {
        if m.is_finite() {
            let inv = 1.0 / s;
            for c in 0..k {
                lp[c * BLOCK + b] *= inv;
            }
            *m += s.ln();
        } else {
            for c in 0..k {
                lp[c * BLOCK + b] = 1.0 / k as f64;
            }
            *m = f64::NEG_INFINITY;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::exp_nonpositive;

    #[test]
    fn fast_exp_matches_libm() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x = -750.0 * (i as f64 / 200_000.0).powi(3);
            let (a, b) = (exp_nonpositive(x), x.exp());
            if b > 1e-300 {
                worst = worst.max(((a - b) / b).abs());
            } else {
                assert!(a <= 1e-300 || (a - b).abs() <= 4.0 * f64::EPSILON * b);
            }
        }
        assert!(
            worst <= 4.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp_nonpositive(-800.0), 0.0);
    }
}

#[inline]
fn row(v: &[f64], j: usize) -> &[f64; BLOCK] {
    v[j * BLOCK..(j + 1) * BLOCK]
        .try_into()
        .expect("BLOCK-long slice")
}

/// Four dot products of `w` with `r[0..4]` at once: `w` is loaded once
/// per lane group and the 4 × 4 lane accumulators stay in registers.
#[inline]
fn dot4(w: &[f64; BLOCK], r: [&[f64; BLOCK]; 4]) -> [f64; 4] {
    let mut acc = [[0.0f64; 4]; 4];
    for b in (0..BLOCK).step_by(4) {
        for (a, rq) in acc.iter_mut().zip(&r) {
            for t in 0..4 {
                a[t] += w[b + t] * rq[b + t];
            }
        }
    }
    acc.map(|a| (a[0] + a[2]) + (a[1] + a[3]))
}

/// Dot product with eight independent accumulators: a fixed summation
/// order (so results are reproducible) that the compiler can still
/// vectorise, which a plain sequential float sum forbids.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let ca = a.chunks_exact(8);
    let cb = b.chunks_exact(8);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

#[inline]
fn sum(a: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let ca = a.chunks_exact(8);
    let r = ca.remainder();
    for x in ca {
        for i in 0..8 {
            acc[i] += x[i];
        }
    }
    let tail: f64 = r.iter().sum();
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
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
    fn zeros(d: usize, k: usize) -> Self {
        Self {
            nk: vec![0.0; k],
            s1: vec![0.0; k * d],
            s2: vec![0.0; k * d * d],
            loglik: 0.0,
        }
    }

    fn add(&mut self, o: &Stats) {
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
    (0..n.div_ceil(CHUNK))
        .map(|c| (c * CHUNK, ((c + 1) * CHUNK).min(n)))
        .collect()
}

/// One E-step over all of `data` with the statistics of the following
/// M-step accumulated on the fly. `centers = None` centres the statistics
/// on the current means (the differences are then reused from the
/// E-step); `Some` gives other centres (used to redo a pass when the
/// shifted formula would cancel badly).
pub(crate) fn e_step_stats(
    comps: &Comps,
    data: &DMatrix<f64>,
    centers: Option<&[Vec<f64>]>,
) -> Stats {
    let (n, d, k) = (data.nrows(), comps.d, comps.k());
    let x = data.as_slice();
    let parts: Vec<Stats> = chunks(n)
        .into_par_iter()
        .map(|(lo, hi)| {
            let mut st = Stats::zeros(d, k);
            let mut s = Scratch::new(d, k);
            let mut start = lo;
            while start < hi {
                let len = BLOCK.min(hi - start);
                log_prob_block(comps, x, n, start, len, &mut s);
                for v in &s.lnorm[..len] {
                    st.loglik += v;
                }
                for c in 0..k {
                    let diff: &[f64] = match centers {
                        None => &s.diff[c * d * BLOCK..(c + 1) * d * BLOCK],
                        Some(cs) => {
                            fill_diff(x, n, start, len, &cs[c], &mut s.diff_c);
                            &s.diff_c
                        }
                    };
                    let g: &[f64; BLOCK] =
                        s.lp[c * BLOCK..(c + 1) * BLOCK].try_into().expect("block");
                    st.nk[c] += sum(g);
                    for j in 0..d {
                        let dj = &diff[j * BLOCK..(j + 1) * BLOCK];
                        let wj = &mut s.wd[j * BLOCK..(j + 1) * BLOCK];
                        for ((w, gv), dv) in wj.iter_mut().zip(g).zip(dj) {
                            *w = gv * dv;
                        }
                        st.s1[c * d + j] += sum(wj);
                    }
                    let s2 = &mut st.s2[c * d * d..(c + 1) * d * d];
                    for j in 0..d {
                        let wj = row(&s.wd, j);
                        if comps.diag {
                            s2[j * d + j] += dot(wj, row(diff, j));
                            continue;
                        }
                        // Start at the 4-aligned column at or below j: a few
                        // lower-triangle entries are computed for nothing
                        // (m_step reads l ≥ j only) but every product runs
                        // in the 4-wide kernel.
                        let mut l = j - j % 4;
                        while l + 4 <= d {
                            let r = dot4(
                                wj,
                                [
                                    row(diff, l),
                                    row(diff, l + 1),
                                    row(diff, l + 2),
                                    row(diff, l + 3),
                                ],
                            );
                            for (q, v) in r.iter().enumerate() {
                                s2[j * d + l + q] += v;
                            }
                            l += 4;
                        }
                        for l in l.max(j)..d {
                            s2[j * d + l] += dot(wj, row(diff, l));
                        }
                    }
                }
                start += len;
            }
            st
        })
        .collect();
    let mut total = Stats::zeros(d, k);
    for p in &parts {
        total.add(p);
    }
    total
}
