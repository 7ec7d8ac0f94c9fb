//! Expectation–maximisation for Gaussian mixtures (METHOD §6).
//!
//! `GmmParams::new(k)…fit(&data)` → [`FittedGmm`]. One iteration is
//! exactly one E-step followed by one M-step, with scikit-learn's
//! semantics: the lower bound of an iteration is the mean log-likelihood
//! computed in its E-step (so of the parameters *before* its M-step), and
//! the fit has converged when that bound changes by less than `tol`. From
//! the same initial parameters, one iteration reproduces
//! `sklearn.mixture.GaussianMixture(max_iter=1, weights_init=…,
//! means_init=…, precisions_init=…)` (see `tests/em_sklearn.rs`).
//!
//! ```
//! use gmm_core::em::{GmmParams, InitMethod};
//! use nalgebra::DMatrix;
//! // Two clusters, around 0 and around 10, with time in column 0.
//! let data = DMatrix::from_fn(200, 2, |i, j| {
//!     if j == 0 { i as f64 } else { 10.0 * (i / 100) as f64 + ((i * 7) % 5) as f64 * 0.1 }
//! });
//! let fit = GmmParams::new(2)
//!     .init(InitMethod::KBins { column: 0 })
//!     .tol(1e-6)
//!     .fit(&data)?;
//! assert!(fit.converged());
//! let model = fit.into_model();
//! assert_eq!(model.predict(&data)?[0], model.predict(&data)?[10]);
//! assert_ne!(model.predict(&data)?[0], model.predict(&data)?[150]);
//! # Ok::<(), gmm_core::GmmError>(())
//! ```
//!
//! Degenerate cases are errors that say what to do, never NaN:
//! a component whose summed responsibility falls below
//! [`MIN_COMPONENT_MASS`] ([`GmmError::EmptyComponent`]), a covariance that
//! is not positive definite to working precision even with `reg_covar`
//! ([`GmmError::NotPositiveDefinite`]), a constant column with
//! `reg_covar = 0`. With `n_init > 1` a restart that fails this way is
//! skipped and counted ([`FittedGmm::failed_restarts`]); the fit fails only
//! when every restart does.

mod fast_exp;
mod init;
pub(crate) mod kernel;
pub(crate) mod lanes;
mod linalg;
pub(crate) mod quadratic;

use nalgebra::{DMatrix, DVector};

use crate::error::{GmmError, Result};
use crate::model::{CovarianceType, GaussianMixture};
use kernel::{Comps, e_step_stats};

/// Below this summed responsibility (in samples) a component is treated
/// as having lost all its mass: its mean and covariance would be
/// determined by rounding noise.
pub const MIN_COMPONENT_MASS: f64 = 1e-10;

/// When the M-step's shifted formula Σ = S/n_k − δδᵀ would lose more
/// than about four digits (δ_j² above this multiple of Σ_jj), the
/// statistics are recomputed centred on the new means.
const CANCELLATION_RATIO: f64 = 1e4;

/// How EM starts.
#[derive(Debug, Clone, PartialEq)]
pub enum InitMethod {
    /// k-means++ seeding (from the seed) refined by Lloyd's k-means; the
    /// components start from the clusters' weights, means and covariances
    /// (like scikit-learn's default `init_params="kmeans"`).
    KMeansPlusPlus,
    /// K equal-width bins of one column (e.g. time): the usual start for
    /// time-indexed demonstrations. Every bin must hold a sample.
    KBins {
        /// The column that is cut into bins.
        column: usize,
    },
    /// Random responsibilities, uniform and normalised per sample
    /// (scikit-learn's `init_params="random"`).
    Random,
    /// Start from these parameters (covariances, not precisions).
    Given {
        /// Mixing weights (length K, summing to 1).
        weights: DVector<f64>,
        /// K means of length D.
        means: Vec<DVector<f64>>,
        /// K covariances D×D (diagonal when fitting a diagonal model).
        covariances: Vec<DMatrix<f64>>,
    },
}

/// Parameters of an EM fit: a consuming builder, checked in [`GmmParams::fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct GmmParams {
    n_components: usize,
    covariance_type: CovarianceType,
    tol: f64,
    reg_covar: f64,
    max_iter: usize,
    n_init: usize,
    init: InitMethod,
    seed: u64,
}

impl GmmParams {
    /// `k` components; defaults as scikit-learn: full covariances,
    /// `tol = 1e-3`, `reg_covar = 1e-6`, `max_iter = 100`, `n_init = 1`,
    /// k-means++ init, seed 0.
    pub fn new(k: usize) -> Self {
        Self {
            n_components: k,
            covariance_type: CovarianceType::Full,
            tol: 1e-3,
            reg_covar: 1e-6,
            max_iter: 100,
            n_init: 1,
            init: InitMethod::KMeansPlusPlus,
            seed: 0,
        }
    }
    /// Full or diagonal covariances.
    pub fn covariance_type(mut self, t: CovarianceType) -> Self {
        self.covariance_type = t;
        self
    }
    /// Stop when the mean log-likelihood changes by less than this (≥ 0).
    pub fn tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self
    }
    /// Added to every covariance diagonal in the M-step (≥ 0).
    pub fn reg_covar(mut self, r: f64) -> Self {
        self.reg_covar = r;
        self
    }
    /// Maximum number of iterations (≥ 1).
    pub fn max_iter(mut self, m: usize) -> Self {
        self.max_iter = m;
        self
    }
    /// Number of restarts; the one with the best lower bound is kept (≥ 1).
    pub fn n_init(mut self, n: usize) -> Self {
        self.n_init = n;
        self
    }
    /// Initialisation method.
    pub fn init(mut self, init: InitMethod) -> Self {
        self.init = init;
        self
    }
    /// Seed of every random choice (same seed → bit-identical model).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// The number of components K.
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// Same parameters with another number of components.
    pub fn with_n_components(mut self, k: usize) -> Self {
        self.n_components = k;
        self
    }
    /// The seed.
    pub fn get_seed(&self) -> u64 {
        self.seed
    }
    /// The initialisation method.
    pub fn get_init(&self) -> &InitMethod {
        &self.init
    }

    fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(GmmError::InvalidParameter { name, reason });
        if self.n_components == 0 {
            return bad("n_components", "must be at least 1".into());
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return bad("tol", format!("is {}; must be finite and ≥ 0", self.tol));
        }
        if !(self.reg_covar.is_finite() && self.reg_covar >= 0.0) {
            return bad(
                "reg_covar",
                format!("is {}; must be finite and ≥ 0 (e.g. 1e-6)", self.reg_covar),
            );
        }
        if self.max_iter == 0 {
            return bad("max_iter", "must be at least 1".into());
        }
        if self.n_init == 0 {
            return bad("n_init", "must be at least 1".into());
        }
        Ok(())
    }

    /// Fits the mixture to `data` (one sample per row) by EM.
    ///
    /// Errors: bad parameters, empty or non-finite data (naming row and
    /// column), fewer rows than components, a `Given` init of the wrong
    /// shape, and the degenerate cases of the module docs.
    pub fn fit(&self, data: &DMatrix<f64>) -> Result<FittedGmm> {
        self.validate()?;
        check_data(data, None)?;
        let (n, d, k) = (data.nrows(), data.ncols(), self.n_components);
        if n < k {
            return Err(GmmError::TooFewSamples {
                n_samples: n,
                n_components: k,
            });
        }
        let floor = noise_floor(data);
        let basis = quadratic::Basis::new(data);
        let constant = (0..d).find(|&j| {
            let c = data.column(j);
            c.iter().all(|v| *v == c[0])
        });
        if self.reg_covar == 0.0
            && let Some(j) = constant
        {
            return Err(GmmError::InvalidParameter {
                name: "reg_covar",
                reason: format!(
                    "is 0 but column {j} of the data is constant, so every covariance would be singular: set reg_covar > 0 (e.g. 1e-6) or drop the column"
                ),
            });
        }
        let mut best: Option<FittedGmm> = None;
        let mut first_err = None;
        let mut failed = 0;
        for r in 0..self.n_init {
            match self.run_once(data, r, &floor, &basis) {
                Ok(f) => {
                    if best.as_ref().is_none_or(|b| f.lower_bound > b.lower_bound) {
                        best = Some(f);
                    }
                }
                Err(e) => {
                    failed += 1;
                    first_err.get_or_insert(e);
                }
            }
        }
        match best {
            Some(mut b) => {
                b.failed_restarts = failed;
                Ok(b)
            }
            None => Err(first_err.expect("n_init ≥ 1 so some restart ran")),
        }
    }

    fn initial_params(&self, data: &DMatrix<f64>, restart: usize) -> Result<Params> {
        let (d, k) = (data.ncols(), self.n_components);
        let diag = self.covariance_type == CovarianceType::Diag;
        let mut rng = init::restart_rng(self.seed, restart);
        Ok(match &self.init {
            InitMethod::KMeansPlusPlus => {
                let labels = init::kmeans_labels(data, k, &mut rng);
                init::params_from_resp(data, &init::one_hot(&labels, k), self.reg_covar, diag)
            }
            InitMethod::KBins { column } => {
                let labels = init::kbins_labels(data, k, *column)?;
                init::params_from_resp(data, &init::one_hot(&labels, k), self.reg_covar, diag)
            }
            InitMethod::Random => {
                let resp = init::random_resp(data.nrows(), k, &mut rng);
                init::params_from_resp(data, &resp, self.reg_covar, diag)
            }
            InitMethod::Given {
                weights,
                means,
                covariances,
            } => {
                if weights.len() != k {
                    return Err(GmmError::ShapeMismatch {
                        what: "init weights".into(),
                        expected: format!("{k} values (n_components)"),
                        got: format!("{} values", weights.len()),
                    });
                }
                if let Some((c, m)) = means.iter().enumerate().find(|(_, m)| m.len() != d) {
                    return Err(GmmError::ShapeMismatch {
                        what: format!("init mean of component {c}"),
                        expected: format!("{d} values (data columns)"),
                        got: format!("{} values", m.len()),
                    });
                }
                let g = GaussianMixture::from_params(
                    weights.clone(),
                    means.clone(),
                    covariances.clone(),
                    self.covariance_type,
                )?;
                Params::from_model(&g)
            }
        })
    }

    fn run_once(
        &self,
        data: &DMatrix<f64>,
        restart: usize,
        floor: &[f64],
        basis: &quadratic::Basis,
    ) -> Result<FittedGmm> {
        let n = data.nrows();
        let d = data.ncols();
        let diag = self.covariance_type == CovarianceType::Diag;
        let mut params = self.initial_params(data, restart)?;
        let mut comps = params.comps(d, diag, floor, " at initialisation")?;
        let mut trace = Vec::new();
        let mut prev = f64::NEG_INFINITY;
        let mut converged = false;
        for it in 1..=self.max_iter {
            // The shared-feature pass when it is as precise as needed,
            // else the exact per-component one (statistics about the
            // current means).
            let (stats, centers) = match quadratic::QuadForm::new(&comps, basis) {
                Some(q) => (
                    quadratic::e_step_stats(&q, comps.k(), data),
                    q.centers(comps.k()),
                ),
                None => (
                    e_step_stats(&comps, data, None),
                    comps.comps.iter().map(|c| c.mean.clone()).collect(),
                ),
            };
            let ll = stats.loglik / n as f64;
            if !ll.is_finite() {
                return Err(GmmError::Numerical {
                    reason: format!(
                        "the log-likelihood is {ll} in EM iteration {it}: some samples are too far from every component for f64; rescale the data"
                    ),
                });
            }
            trace.push(ll);
            let (mut next, redo) = m_step(&stats, &centers, d, self.reg_covar, diag, it)?;
            if redo {
                let stats2 = e_step_stats(&comps, data, Some(&next.means));
                next = m_step(&stats2, &next.means.clone(), d, self.reg_covar, diag, it)?.0;
            }
            params = next;
            comps = params.comps(d, diag, floor, &format!(" after EM iteration {it}"))?;
            let change = ll - prev;
            prev = ll;
            if change.abs() < self.tol {
                converged = true;
                break;
            }
        }
        let model = params.into_model(d, self.covariance_type)?;
        Ok(FittedGmm {
            model,
            converged,
            n_iter: trace.len(),
            lower_bound: *trace.last().expect("max_iter ≥ 1"),
            trace,
            failed_restarts: 0,
        })
    }
}

/// Per-column variance floor: (64 ε)² (mean² + variance) of the column,
/// the size of the rounding noise in a variance computed from it.
fn noise_floor(data: &DMatrix<f64>) -> Vec<f64> {
    let n = data.nrows();
    data.as_slice()
        .chunks_exact(n)
        .map(|col| {
            let m = lanes::sum(col) / n as f64;
            let v = lanes::squared_deviation_sum(col, m) / n as f64;
            (64.0 * f64::EPSILON).powi(2) * (m * m + v)
        })
        .collect()
}

/// Checks that `data` has rows, the expected width (when given) and only
/// finite values; the error names the first bad row and column.
pub(crate) fn check_data(data: &DMatrix<f64>, width: Option<usize>) -> Result<()> {
    if let Some(w) = width {
        if data.ncols() != w {
            return Err(GmmError::ShapeMismatch {
                what: "data columns (n_features)".into(),
                expected: format!("{w} columns, as the model"),
                got: format!("{} columns", data.ncols()),
            });
        }
    } else if data.ncols() == 0 {
        return Err(GmmError::InvalidParameter {
            name: "data",
            reason: "has no columns; give at least one feature".into(),
        });
    }
    if data.nrows() == 0 {
        return Err(GmmError::InvalidParameter {
            name: "data",
            reason: "has no rows; give at least one sample".into(),
        });
    }
    // Fast check first (a branch-free fold per chunk vectorises); the
    // slow scan below only runs to name the first bad value.
    if data
        .as_slice()
        .chunks(4096)
        .all(|c| c.iter().fold(true, |ok, v| ok & v.is_finite()))
    {
        return Ok(());
    }
    for i in 0..data.nrows() {
        for j in 0..data.ncols() {
            let value = data[(i, j)];
            if !value.is_finite() {
                return Err(GmmError::NonFinite {
                    row: i,
                    col: j,
                    value,
                });
            }
        }
    }
    unreachable!("a non-finite value was found above")
}

/// Parameters during EM: weights, means, row-major covariances.
#[derive(Debug, Clone)]
pub(crate) struct Params {
    pub weights: Vec<f64>,
    pub means: Vec<Vec<f64>>,
    pub covs: Vec<Vec<f64>>,
}

impl Params {
    fn from_model(g: &GaussianMixture) -> Self {
        Self {
            weights: g.weights().iter().copied().collect(),
            means: g
                .means()
                .iter()
                .map(|m| m.iter().copied().collect())
                .collect(),
            covs: g
                .covariances()
                .iter()
                .map(|s| s.transpose().iter().copied().collect())
                .collect(),
        }
    }

    fn comps(&self, d: usize, diag: bool, floor: &[f64], context: &str) -> Result<Comps> {
        Comps::from_covariances(&self.weights, &self.means, &self.covs, d, diag, floor).map_err(
            |kernel::CompError::NotPd(component)| GmmError::NotPositiveDefinite {
                component,
                context: context.to_string(),
            },
        )
    }

    fn into_model(self, d: usize, ct: CovarianceType) -> Result<GaussianMixture> {
        GaussianMixture::from_params(
            DVector::from_vec(self.weights),
            self.means.into_iter().map(DVector::from_vec).collect(),
            self.covs
                .into_iter()
                .map(|c| DMatrix::from_row_slice(d, d, &c))
                .collect(),
            ct,
        )
    }
}

/// The M-step from the E-step's statistics about `centers`. Returns the
/// new parameters and whether the shifted covariance formula cancelled
/// too much (then the caller recomputes the statistics about the new means).
pub(crate) fn m_step(
    st: &kernel::Stats,
    centers: &[Vec<f64>],
    d: usize,
    reg: f64,
    diag: bool,
    iteration: usize,
) -> Result<(Params, bool)> {
    let k = centers.len();
    let mut redo = false;
    let mut weights = Vec::with_capacity(k);
    let mut means = Vec::with_capacity(k);
    let mut covs = Vec::with_capacity(k);
    for (c, center) in centers.iter().enumerate() {
        let raw = st.nk[c];
        if raw.is_nan() || raw < MIN_COMPONENT_MASS {
            return Err(GmmError::EmptyComponent {
                component: c,
                iteration,
                mass: raw,
            });
        }
        // As scikit-learn: 10ε keeps the division finite; it changes
        // nothing above MIN_COMPONENT_MASS beyond the last bits.
        let nk = raw + 10.0 * f64::EPSILON;
        // μ = Σγx / n_k with n_k = raw + 10ε exactly as scikit-learn,
        // written about the centre c: μ − c = (s1 − c·10ε) / n_k.
        let s1 = &st.s1[c * d..(c + 1) * d];
        let mean: Vec<f64> = (0..d).map(|j| (center[j] * raw + s1[j]) / nk).collect();
        let delta: Vec<f64> = (0..d).map(|j| mean[j] - center[j]).collect();
        let s2 = &st.s2[c * d * d..(c + 1) * d * d];
        let mut cov = vec![0.0; d * d];
        for j in 0..d {
            for l in j..d {
                if diag && l != j {
                    continue;
                }
                // Σγ(x−μ)(x−μ)ᵀ = S − δ s1ᵀ − s1 δᵀ + raw δδᵀ (δ = μ − c).
                let v = (s2[j * d + l] - delta[j] * s1[l] - s1[j] * delta[l]
                    + raw * delta[j] * delta[l])
                    / nk;
                cov[j * d + l] = v;
                cov[l * d + j] = v;
            }
            if cov[j * d + j].is_nan() || delta[j] * delta[j] > CANCELLATION_RATIO * cov[j * d + j]
            {
                redo = true;
            }
            cov[j * d + j] += reg;
        }
        weights.push(nk);
        means.push(mean);
        covs.push(cov);
    }
    let total: f64 = weights.iter().sum();
    for w in &mut weights {
        *w /= total;
    }
    Ok((
        Params {
            weights,
            means,
            covs,
        },
        redo,
    ))
}

/// The result of [`GmmParams::fit`]: the model and how EM went.
#[derive(Debug, Clone)]
pub struct FittedGmm {
    model: GaussianMixture,
    converged: bool,
    n_iter: usize,
    trace: Vec<f64>,
    lower_bound: f64,
    failed_restarts: usize,
}

impl FittedGmm {
    /// The fitted mixture.
    pub fn model(&self) -> &GaussianMixture {
        &self.model
    }
    /// The fitted mixture, by value.
    pub fn into_model(self) -> GaussianMixture {
        self.model
    }
    /// Whether the lower bound changed by less than `tol` before `max_iter`.
    pub fn converged(&self) -> bool {
        self.converged
    }
    /// Iterations (E-step + M-step) run by the kept restart.
    pub fn n_iter(&self) -> usize {
        self.n_iter
    }
    /// Mean log-likelihood of each iteration's E-step, in order (the kept
    /// restart's).
    pub fn log_likelihood_trace(&self) -> &[f64] {
        &self.trace
    }
    /// The last entry of the trace: the mean log-likelihood of the
    /// parameters before the final M-step (scikit-learn's `lower_bound_`).
    pub fn lower_bound(&self) -> f64 {
        self.lower_bound
    }
    /// Restarts (of `n_init`) that failed with a degenerate-case error and
    /// were skipped.
    pub fn failed_restarts(&self) -> usize {
        self.failed_restarts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One EM step against the textbook two-pass M-step computed from the
    /// initial model's responsibilities, including a start so far off that
    /// the shifted one-pass formula would cancel (δ² ≈ 1e6 Σ) and the
    /// statistics are recomputed about the new means.
    #[test]
    fn one_step_equals_two_pass_m_step_even_after_cancellation() {
        let n = 500;
        let data = DMatrix::from_fn(n, 2, |i, j| {
            let t = i as f64 / n as f64;
            if j == 0 {
                (17.0 * t).sin()
            } else {
                (5.0 * t).cos() + 0.3 * t
            }
        });
        for (far, diag) in [(1e3, false), (1e3, true), (0.5, false)] {
            let init = GaussianMixture::from_params(
                DVector::from_vec(vec![0.4, 0.6]),
                vec![
                    DVector::from_vec(vec![far, -far]),
                    DVector::from_vec(vec![0.2, 0.1]),
                ],
                vec![
                    DMatrix::from_diagonal_element(2, 2, 1e6),
                    DMatrix::identity(2, 2),
                ],
                if diag {
                    CovarianceType::Diag
                } else {
                    CovarianceType::Full
                },
            )
            .unwrap();
            let resp = init.predict_proba(&data).unwrap();
            let want = init::params_from_resp(&data, &resp, 1e-6, diag);
            let got = GmmParams::new(2)
                .covariance_type(init.covariance_type())
                .max_iter(1)
                .init(InitMethod::Given {
                    weights: init.weights().clone(),
                    means: init.means().to_vec(),
                    covariances: init.covariances().to_vec(),
                })
                .fit(&data)
                .unwrap()
                .into_model();
            let gp = Params::from_model(&got);
            for c in 0..2 {
                assert!((gp.weights[c] - want.weights[c]).abs() < 1e-13);
                for j in 0..2 {
                    assert!(
                        (gp.means[c][j] - want.means[c][j]).abs() < 1e-12,
                        "far {far}: mean"
                    );
                }
                for (a, b) in gp.covs[c].iter().zip(&want.covs[c]) {
                    assert!(
                        (a - b).abs() < 1e-12 * b.abs().max(1e-3),
                        "far {far}: {a} vs {b}"
                    );
                }
            }
        }
    }
}
