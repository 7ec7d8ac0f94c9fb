//! The fast EM pass for well-conditioned mixtures.
//!
//! About one centre c (the data mean), every component's log-density is a
//! linear function of the same quadratic features of a sample,
//!
//! ```text
//! z(x) = [1, x'_1 … x'_D, x'_p x'_q for the stored pairs p ≤ q],  x' = x − c,
//! ln π_k N(x; μ_k, Σ_k) = a_k · z(x),
//! ```
//!
//! with a_k from the precision P_k = Σ_k⁻¹ (see [`QuadForm::new`]). So the
//! E-step for all K components is one small matrix product A·Z and the
//! M-step statistics (n_k, Σγx', Σγx'x'ᵀ) are another, Γ·Zᵀ. The features
//! are built once per sample instead of once per sample *and component*,
//! and both products are register-tiled dot products over contiguous rows.
//! This is the kernel of the EM benchmark; [`super::exact`] keeps the
//! exact per-component pass for everything else.
//!
//! Precision: expanding (x − μ)ᵀP(x − μ) about c instead of μ costs a
//! rounding error of about ε·tr(P)(|x − c| + |μ − c|)² in a log-density,
//! and the M-step's shifted covariance formula loses digits in proportion
//! to (μ_j − c_j)²/Σ_jj. [`QuadForm::new`] bounds both for every component
//! and declines (returns `None`, so the caller uses the exact pass) when
//! either bound is exceeded: the fast pass is never less accurate than
//! about 1e−10 absolute in a log-density, and the M-step's own
//! cancellation check still applies after it.
//!
//! Determinism is as in [`super::exact`]: fixed chunks reduced in order.

use nalgebra::DMatrix;
use rayon::prelude::*;

#[cfg(target_arch = "x86_64")]
pub(crate) mod simd;

use super::exact::{BLOCK, Comps, Stats, chunks, fill_diff, normalise_block};
use super::lanes::{dot, dot2x4, dot4, pair, row, sum};
use multiversion::multiversion;
use multiversion::target::match_target;
use wide::f64x2;

/// Largest accepted ε-free error bound tr(P)(R + |μ − c|)² of the
/// expanded quadratic form: times ε ≈ 2.2e−16 and a few for the sum, an
/// absolute error below about 1e−9 in a log-density in the worst case
/// and far below it typically.
const MAX_EXPANSION: f64 = 1e6;

/// Largest accepted (μ_j − c_j)² P_jj: the M-step's covariance about c then
/// loses at most about three digits to cancellation.
const MAX_SHIFT: f64 = 1e3;

/// The centre of the features and the radius of the data about it,
/// computed once per fit (the data do not change between iterations).
#[derive(Debug, Clone)]
pub(crate) struct Basis {
    /// c: the column means.
    pub center: Vec<f64>,
    /// R = max_i |x_i − c|.
    radius: f64,
}

impl Basis {
    pub(crate) fn new(data: &DMatrix<f64>) -> Self {
        let n = data.nrows();
        let columns: Vec<&[f64]> = data.as_slice().chunks_exact(n).collect();
        let center: Vec<f64> = columns.iter().map(|c| sum(c) / n as f64).collect();
        // |x_i − c|² for a block of rows at a time, column by column, so
        // every pass is over contiguous memory.
        let mut radius2 = 0.0f64;
        let mut sq = [0.0f64; BLOCK];
        for lo in (0..n).step_by(BLOCK) {
            let len = BLOCK.min(n - lo);
            sq[..len].fill(0.0);
            for (col, c) in columns.iter().zip(&center) {
                for (s, x) in sq.iter_mut().zip(&col[lo..lo + len]) {
                    *s += (x - c) * (x - c);
                }
            }
            radius2 = sq[..len].iter().fold(radius2, |m, &v| m.max(v));
        }
        Self {
            center,
            radius: radius2.sqrt(),
        }
    }
}

/// The coefficients a_k of every component on the shared features.
#[derive(Debug, Clone)]
pub(crate) struct QuadForm {
    d: usize,
    /// Number of features F = 1 + D + pairs.
    f: usize,
    center: Vec<f64>,
    /// Feature 1 + D + i is x'_p x'_q for `pairs[i] = (p, q)`: the upper
    /// triangle for full covariances, only the diagonal for diagonal ones.
    pairs: Vec<(usize, usize)>,
    /// a_k, K × F row-major.
    coef: Vec<f64>,
}

impl QuadForm {
    /// The coefficients for `comps` about `basis.center`, or `None` when
    /// the expansion would cost precision (see the module docs).
    ///
    /// With y = x' − μ' (μ' = μ − c),
    /// −½ yᵀPy = −½ x'ᵀPx' + (Pμ')ᵀx' − ½ μ'ᵀPμ', so a_k holds
    /// ln const_k − ½ μ'ᵀPμ', then Pμ', then −½P_pp and −P_pq (p < q).
    pub(crate) fn new(comps: &Comps, basis: &Basis) -> Option<Self> {
        let d = comps.d;
        let pairs: Vec<(usize, usize)> = if comps.diag {
            (0..d).map(|j| (j, j)).collect()
        } else {
            (0..d).flat_map(|p| (p..d).map(move |q| (p, q))).collect()
        };
        let f = 1 + d + pairs.len();
        let mut coef = Vec::with_capacity(comps.k() * f);
        for comp in &comps.comps {
            let p = precision(&comp.prec, d, comps.diag);
            let mu: Vec<f64> = comp
                .mean
                .iter()
                .zip(&basis.center)
                .map(|(m, c)| m - c)
                .collect();
            let trace: f64 = (0..d).map(|j| p[j * d + j]).sum();
            let mu_norm = mu.iter().map(|v| v * v).sum::<f64>().sqrt();
            let expansion = trace * (basis.radius + mu_norm).powi(2);
            let shift = (0..d)
                .map(|j| mu[j] * mu[j] * p[j * d + j])
                .fold(0.0f64, f64::max);
            // A zero-weight component (ln π = −∞, possible in GMR) would
            // put −∞ · 0 = NaN in the padding: leave it to the exact pass.
            if !(expansion <= MAX_EXPANSION && shift <= MAX_SHIFT && comp.log_const.is_finite()) {
                return None;
            }
            let p_mu: Vec<f64> = (0..d)
                .map(|j| (0..d).map(|l| p[j * d + l] * mu[l]).sum())
                .collect();
            let mu_p_mu: f64 = mu.iter().zip(&p_mu).map(|(a, b)| a * b).sum();
            coef.push(comp.log_const - 0.5 * mu_p_mu);
            coef.extend_from_slice(&p_mu);
            coef.extend(pairs.iter().map(|&(a, b)| {
                if a == b {
                    -0.5 * p[a * d + a]
                } else {
                    -p[a * d + b]
                }
            }));
        }
        Some(Self {
            d,
            f,
            center: basis.center.clone(),
            pairs,
            coef,
        })
    }

    /// ln π_k N(x_b; μ_k, Σ_k) into `lp` (K × BLOCK) for the samples
    /// `start..start + len` of the column-major `x` with `n` rows, the
    /// features of the block left in `z` (F × BLOCK, see [`Self::n_features`]):
    /// rows 1..=D hold x − c.
    pub(crate) fn block_log_densities(
        &self,
        x: &[f64],
        n: usize,
        (start, len): (usize, usize),
        z: &mut [f64],
        lp: &mut [f64],
    ) {
        fill_features(self, x, n, start, len, z);
        log_densities(&self.coef, self.f, self.coef.len() / self.f, z, lp);
    }

    /// a_k for every component, K × F row-major.
    pub(crate) fn coef(&self) -> &[f64] {
        &self.coef
    }

    /// Number of features F per sample.
    pub(crate) fn n_features(&self) -> usize {
        self.f
    }

    /// The centre c of the features.
    pub(crate) fn center(&self) -> &[f64] {
        &self.center
    }

    /// The centre every statistic is taken about (one per component, for
    /// the M-step).
    pub(crate) fn centers(&self, k: usize) -> Vec<Vec<f64>> {
        vec![self.center.clone(); k]
    }
}

/// P = L⁻ᵀL⁻¹ (row-major D × D) from the row-major lower L⁻¹, or from the
/// per-column 1/σ of a diagonal model.
fn precision(prec: &[f64], d: usize, diag: bool) -> Vec<f64> {
    let mut p = vec![0.0; d * d];
    if diag {
        for j in 0..d {
            p[j * d + j] = prec[j] * prec[j];
        }
        return p;
    }
    for a in 0..d {
        for b in a..d {
            let v: f64 = (b..d).map(|m| prec[m * d + a] * prec[m * d + b]).sum();
            p[a * d + b] = v;
            p[b * d + a] = v;
        }
    }
    p
}

/// Fills the F × BLOCK features of samples `start..start + len` (zero for
/// the padding columns, so they add nothing to any statistic).
fn fill_features(q: &QuadForm, x: &[f64], n: usize, start: usize, len: usize, z: &mut [f64]) {
    let (lin, quad) = z.split_at_mut((1 + q.d) * BLOCK);
    lin[..len].fill(1.0);
    lin[len..BLOCK].fill(0.0);
    fill_diff(x, n, start, len, &q.center, &mut lin[BLOCK..]);
    for (i, &(a, b)) in q.pairs.iter().enumerate() {
        let (ra, rb) = (row(lin, 1 + a), row(lin, 1 + b));
        for ((o, u), v) in quad[i * BLOCK..(i + 1) * BLOCK].iter_mut().zip(ra).zip(rb) {
            *o = u * v;
        }
    }
}

/// Samples per register tile of the E-step product (four vectors).
const TILE: usize = 8;

/// lp[k][b] = a_k · z_b for the whole block, on the best kernel the CPU
/// has (see [`log_densities_fused`]): the K × F row-major `coef` times the
/// F × BLOCK `z`. (GMR's mean-only batch uses it for other products of
/// that shape.)
#[multiversion(targets("x86_64+avx2+fma"))]
pub(crate) fn log_densities(coef: &[f64], f: usize, k: usize, z: &[f64], lp: &mut [f64]) {
    match_target! {
        "x86_64+avx2+fma" => log_densities_fused(coef, f, k, z, lp),
        _ => log_densities_sse2(coef, f, k, z, lp),
    }
}

/// The tiling both bodies share: components in pairs, [`TILE`] samples at
/// a time; `tile(a0, a1, o)` returns the two partial-sum rows for
/// coefficient rows `a0`, `a1` and samples `o..o + TILE`. With an odd K
/// the last pair repeats its component and drops the copy.
#[inline(always)]
fn for_each_tile(
    coef: &[f64],
    f: usize,
    k: usize,
    lp: &mut [f64],
    mut tile: impl FnMut(&[f64], &[f64], usize) -> [[f64; TILE]; 2],
) {
    for c in (0..k).step_by(2) {
        let two = c + 1 < k;
        let a0 = &coef[c * f..(c + 1) * f];
        let a1 = if two {
            &coef[(c + 1) * f..(c + 2) * f]
        } else {
            a0
        };
        for o in (0..BLOCK).step_by(TILE) {
            let [s0, s1] = tile(a0, a1, o);
            lp[c * BLOCK + o..c * BLOCK + o + TILE].copy_from_slice(&s0);
            if two {
                lp[(c + 1) * BLOCK + o..(c + 1) * BLOCK + o + TILE].copy_from_slice(&s1);
            }
        }
    }
}

/// [`log_densities`] with fused multiply–adds: the compiler turns these
/// plain TILE-long arrays into 256-bit FMAs once FMA and AVX2 are enabled,
/// and the fused form halves the instructions, which is what bounds this
/// loop (on Zen 1 the FMA and the mul + add peaks are equal).
#[inline(always)]
fn log_densities_fused(coef: &[f64], f: usize, k: usize, z: &[f64], lp: &mut [f64]) {
    for_each_tile(coef, f, k, lp, |a0, a1, o| {
        let mut s = [[0.0f64; TILE]; 2];
        for ((zr, &p0), &p1) in z.chunks_exact(BLOCK).zip(a0).zip(a1) {
            let zt: &[f64; TILE] = zr[o..o + TILE].try_into().expect("TILE-long slice");
            for t in 0..TILE {
                s[0][t] = p0.mul_add(zt[t], s[0][t]);
                s[1][t] = p1.mul_add(zt[t], s[1][t]);
            }
        }
        s
    });
}

/// [`log_densities`] on baseline x86-64 (SSE2): each feature row is loaded
/// once per pair of components and the 2 × TILE partial sums stay in
/// registers as two-lane vectors.
#[inline(always)]
fn log_densities_sse2(coef: &[f64], f: usize, k: usize, z: &[f64], lp: &mut [f64]) {
    for_each_tile(coef, f, k, lp, |a0, a1, o| {
        let mut s0 = [f64x2::ZERO; TILE / 2];
        let mut s1 = [f64x2::ZERO; TILE / 2];
        for ((zr, &p0), &p1) in z.chunks_exact(BLOCK).zip(a0).zip(a1) {
            let (p0, p1) = (f64x2::splat(p0), f64x2::splat(p1));
            for t in 0..TILE / 2 {
                let zt = pair(zr, o + 2 * t);
                s0[t] += p0 * zt;
                s1[t] += p1 * zt;
            }
        }
        let mut s = [[0.0f64; TILE]; 2];
        for t in 0..TILE / 2 {
            s[0][2 * t..2 * t + 2].copy_from_slice(&s0[t].to_array());
            s[1][2 * t..2 * t + 2].copy_from_slice(&s1[t].to_array());
        }
        s
    });
}

/// acc[k][f] += Σ_b γ_kb z_fb: 2 components × 4 features per register
/// tile. One version only: FMA builds of this loop (128- and 256-bit)
/// are no faster, unlike the E-step product's.
fn accumulate(f: usize, k: usize, gamma: &[f64], z: &[f64], acc: &mut [f64]) {
    let mut c = 0;
    while c < k {
        let g0 = row(gamma, c);
        let two = c + 1 < k;
        let mut fi = 0;
        while fi + 4 <= f {
            let r = [row(z, fi), row(z, fi + 1), row(z, fi + 2), row(z, fi + 3)];
            if two {
                let t = dot2x4(g0, row(gamma, c + 1), r);
                for e in 0..4 {
                    acc[c * f + fi + e] += t[0][e];
                    acc[(c + 1) * f + fi + e] += t[1][e];
                }
            } else {
                let t = dot4(g0, r);
                for e in 0..4 {
                    acc[c * f + fi + e] += t[e];
                }
            }
            fi += 4;
        }
        for fr in fi..f {
            acc[c * f + fr] += dot(g0, row(z, fr));
            if two {
                acc[(c + 1) * f + fr] += dot(row(gamma, c + 1), row(z, fr));
            }
        }
        c += 2;
    }
}

/// The bodies of the fast pass. Each computes the same statistics; the
/// roundings differ between bodies (fused or separate multiply–adds, the
/// order of the lane sums), never between runs or thread counts of one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Body {
    /// Two-lane vectors: SSE2 on x86-64, whatever `wide` maps them to
    /// elsewhere. Runs everywhere.
    Sse2,
    /// The E-step product with 256-bit FMAs, the rest as [`Body::Sse2`].
    Avx2Fma,
    /// The whole chunk pass on 512-bit registers (`simd`'s module docs).
    Avx512,
}

impl Body {
    /// Every body, slowest first.
    pub(crate) const ALL: [Body; 3] = [Body::Sse2, Body::Avx2Fma, Body::Avx512];

    /// Whether this CPU can run the body (checked at run time).
    pub(crate) fn available(self) -> bool {
        match self {
            Body::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Body::Avx2Fma => simd::has_avx2_fma(),
            #[cfg(target_arch = "x86_64")]
            Body::Avx512 => simd::has_avx512(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest body this CPU runs: what [`e_step_stats`] uses.
    pub(crate) fn best() -> Body {
        *Self::ALL
            .iter()
            .rev()
            .find(|b| b.available())
            .expect("the SSE2 body runs everywhere")
    }
}

/// One E-step over `data` with the M-step statistics about the centre of
/// `q`, through the shared features (same contract as
/// [`super::exact::e_step_stats`] with every centre equal to c), on the
/// fastest body this CPU runs.
pub(crate) fn e_step_stats(q: &QuadForm, k: usize, data: &DMatrix<f64>) -> Stats {
    e_step_stats_on(Body::best(), q, k, data)
}

/// One chunk `lo..hi` of the fast pass on a two-lane body: the K × F
/// statistics and the summed log-likelihood.
fn chunk_two_lane(
    body: Body,
    q: &QuadForm,
    k: usize,
    x: &[f64],
    n: usize,
    (lo, hi): (usize, usize),
) -> (Vec<f64>, f64) {
    let f = q.f;
    let mut acc = vec![0.0; k * f];
    let mut loglik = 0.0;
    let mut z = vec![0.0; f * BLOCK];
    let mut lp = vec![0.0; k * BLOCK];
    let mut lnorm = vec![0.0; BLOCK];
    let mut start = lo;
    while start < hi {
        let len = BLOCK.min(hi - start);
        fill_features(q, x, n, start, len, &mut z);
        match body {
            #[cfg(target_arch = "x86_64")]
            Body::Avx2Fma => simd::log_densities_avx2_fma(&q.coef, f, k, &z, &mut lp),
            _ => log_densities_sse2(&q.coef, f, k, &z, &mut lp),
        }
        normalise_block(k, len, &mut lp, &mut lnorm);
        for v in &lnorm[..len] {
            loglik += v;
        }
        accumulate(f, k, &lp, &z, &mut acc);
        start += len;
    }
    (acc, loglik)
}

/// [`e_step_stats`] on a given body. Panics when the CPU cannot run it
/// (a caller bug: check [`Body::available`]).
pub(crate) fn e_step_stats_on(body: Body, q: &QuadForm, k: usize, data: &DMatrix<f64>) -> Stats {
    assert!(
        body.available(),
        "the {body:?} body does not run on this CPU"
    );
    let (n, d, f) = (data.nrows(), q.d, q.f);
    let x = data.as_slice();
    let parts: Vec<(Vec<f64>, f64)> = chunks(n)
        .into_par_iter()
        .map(|range| match body {
            #[cfg(target_arch = "x86_64")]
            Body::Avx512 => simd::e_step_chunk(q, k, x, n, range),
            _ => chunk_two_lane(body, q, k, x, n, range),
        })
        .collect();
    let mut acc = vec![0.0; k * f];
    let mut loglik = 0.0;
    for (a, l) in &parts {
        for (t, v) in acc.iter_mut().zip(a) {
            *t += v;
        }
        loglik += l;
    }
    let mut st = Stats::zeros(d, k);
    st.loglik = loglik;
    for c in 0..k {
        let a = &acc[c * f..(c + 1) * f];
        st.nk[c] = a[0];
        st.s1[c * d..(c + 1) * d].copy_from_slice(&a[1..1 + d]);
        for (i, &(p, r)) in q.pairs.iter().enumerate() {
            st.s2[c * d * d + p * d + r] = a[1 + d + i];
        }
    }
    st
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{
        Basis, Body, QuadForm, e_step_stats, e_step_stats_on, log_densities_fused,
        log_densities_sse2,
    };
    use crate::em::fit::m_step;
    use crate::kernel::exact::{self, BLOCK, Comps};
    use nalgebra::DMatrix;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// n samples around k centres spread `spread` apart, with random
    /// full covariances, and the mixture they were drawn from (also the
    /// exact pass's test problem).
    pub(crate) fn problem(
        n: usize,
        d: usize,
        k: usize,
        spread: f64,
        scale: f64,
        diag: bool,
    ) -> (DMatrix<f64>, Comps) {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let means: Vec<Vec<f64>> = (0..k)
            .map(|_| {
                (0..d)
                    .map(|_| spread * (rng.random::<f64>() - 0.5))
                    .collect()
            })
            .collect();
        let data = DMatrix::from_fn(n, d, |i, j| {
            means[i % k][j] + scale * (rng.random::<f64>() - 0.5) * (1.0 + j as f64)
        });
        let covs: Vec<Vec<f64>> = (0..k)
            .map(|_| {
                let a: Vec<f64> = (0..d * d).map(|_| rng.random::<f64>() - 0.5).collect();
                let mut s = vec![0.0; d * d];
                for p in 0..d {
                    for q in 0..d {
                        let v: f64 = (0..d).map(|m| a[p * d + m] * a[q * d + m]).sum();
                        s[p * d + q] = scale * scale * (v + if p == q { 0.5 } else { 0.0 });
                        if diag && p != q {
                            s[p * d + q] = 0.0;
                        }
                    }
                }
                s
            })
            .collect();
        let weights: Vec<f64> = (0..k)
            .map(|c| (1.0 + c as f64) / (k * (k + 1) / 2) as f64)
            .collect();
        let comps = Comps::from_covariances(&weights, &means, &covs, d, diag, &vec![0.0; d])
            .unwrap_or_else(|_| panic!("test covariances are positive definite"));
        (data, comps)
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1.0)
    }

    /// The bodies this CPU runs, each forced explicitly by the tests.
    pub(crate) fn bodies() -> Vec<Body> {
        let b: Vec<Body> = Body::ALL.into_iter().filter(|b| b.available()).collect();
        eprintln!("bodies exercised on this CPU: {b:?}");
        b
    }

    #[test]
    fn fast_pass_gives_the_exact_pass_m_step_on_every_body() {
        // 9 000 rows: two full chunks, a partial chunk and a partial
        // block; K = 10 and D = 8 is the benchmark's shape (F = 45, K not a
        // multiple of the AVX-512 component groups), D = 1 the smallest.
        for body in bodies() {
            for diag in [false, true] {
                for (d, k) in [(5, 1), (5, 4), (5, 5), (8, 10), (1, 3)] {
                    let (data, comps) = problem(9_000, d, k, 6.0, 1.0, diag);
                    let q = QuadForm::new(&comps, &Basis::new(&data)).expect("well conditioned");
                    let fast = e_step_stats_on(body, &q, k, &data);
                    let slow = exact::e_step_stats(&comps, &data, None);
                    assert!(
                        rel(fast.loglik, slow.loglik) < 1e-12,
                        "{body:?}: log-likelihood"
                    );
                    let centers: Vec<Vec<f64>> =
                        comps.comps.iter().map(|c| c.mean.clone()).collect();
                    let (a, redo_a) = m_step(&fast, &q.centers(k), d, 0.0, diag, 1).unwrap();
                    let (b, redo_b) = m_step(&slow, &centers, d, 0.0, diag, 1).unwrap();
                    assert!(!redo_a && !redo_b);
                    for c in 0..k {
                        assert!(rel(a.weights[c], b.weights[c]) < 1e-12, "{body:?}: weight");
                        for (x, y) in a.means[c].iter().zip(&b.means[c]) {
                            assert!(rel(*x, *y) < 1e-12, "{body:?}: mean {x} vs {y}");
                        }
                        for (x, y) in a.covs[c].iter().zip(&b.covs[c]) {
                            assert!(
                                (x - y).abs() < 1e-12 * b.covs[c][0].abs(),
                                "{body:?}: cov {x} vs {y}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_default_is_the_fastest_body_the_cpu_runs() {
        let best = Body::best();
        assert!(best.available());
        assert_eq!(Some(&best), bodies().last());
        let (data, comps) = problem(3_000, 3, 2, 6.0, 1.0, false);
        let q = QuadForm::new(&comps, &Basis::new(&data)).expect("well conditioned");
        let (a, b) = (
            e_step_stats(&q, 2, &data),
            e_step_stats_on(best, &q, 2, &data),
        );
        assert_eq!(a.loglik.to_bits(), b.loglik.to_bits());
    }

    /// A log-density product body: (coef, F, K, z, lp).
    type Product = fn(&[f64], usize, usize, &[f64], &mut [f64]);

    #[test]
    fn both_log_density_kernels_compute_the_products() {
        // The dispatcher picks one body per CPU; check both directly
        // against a plain sum (the fused one is slow but exact without FMA).
        let (k, f) = (5, 11);
        let coef: Vec<f64> = (0..k * f)
            .map(|i| ((i * 37) % 23) as f64 * 0.1 - 1.0)
            .collect();
        let z: Vec<f64> = (0..f * BLOCK)
            .map(|i| ((i * 13) % 17) as f64 * 0.25 - 2.0)
            .collect();
        let mut want = vec![0.0; k * BLOCK];
        for c in 0..k {
            for b in 0..BLOCK {
                want[c * BLOCK + b] = (0..f).map(|i| coef[c * f + i] * z[i * BLOCK + b]).sum();
            }
        }
        #[cfg(target_arch = "x86_64")]
        let avx2 = Body::Avx2Fma
            .available()
            .then_some(super::simd::log_densities_avx2_fma as Product);
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = None;
        let plain: [Product; 2] = [log_densities_sse2, log_densities_fused];
        for kernel in plain.into_iter().chain(avx2) {
            let mut lp = vec![f64::NAN; k * BLOCK];
            kernel(&coef, f, k, &z, &mut lp);
            for (a, b) in lp.iter().zip(&want) {
                assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn fast_pass_is_bit_identical_for_any_thread_count_on_every_body() {
        let (data, comps) = problem(9_000, 4, 3, 6.0, 1.0, false);
        let q = QuadForm::new(&comps, &Basis::new(&data)).expect("well conditioned");
        for body in bodies() {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| e_step_stats_on(body, &q, 3, &data))
            };
            let (one, two, three) = (run(1), run(2), run(3));
            for other in [&two, &three] {
                assert_eq!(one.loglik.to_bits(), other.loglik.to_bits(), "{body:?}");
                for (a, b) in [
                    (&one.nk, &other.nk),
                    (&one.s1, &other.s1),
                    (&one.s2, &other.s2),
                ] {
                    for (x, y) in a.iter().zip(b) {
                        assert_eq!(x.to_bits(), y.to_bits(), "{body:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn declines_when_the_expansion_would_cost_precision() {
        // Tight clusters far from the data mean: the expanded quadratic
        // form would lose digits, so the exact pass must be used.
        let (data, comps) = problem(2_000, 3, 3, 1e4, 1e-3, false);
        assert!(QuadForm::new(&comps, &Basis::new(&data)).is_none());
        let (data, comps) = problem(2_000, 3, 3, 1e4, 1e-3, true);
        assert!(QuadForm::new(&comps, &Basis::new(&data)).is_none());
    }
}
