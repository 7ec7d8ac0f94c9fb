//! The EM loop: [`GmmParams::fit`] runs `n_init` restarts, each
//! alternating one E-step (through the fast or the exact pass of
//! [`crate::kernel`]) with one M-step, and keeps the best.

use nalgebra::{DMatrix, DVector};

use super::init;
use super::params::{GmmParams, InitMethod};
use super::result::FittedGmm;
use crate::checks;
use crate::error::{GmmError, Result};
use crate::kernel::exact::{self, Comps, e_step_stats};
use crate::kernel::{lanes, quadratic};
use crate::model::{CovarianceType, GaussianMixture};

/// Below this summed responsibility (in samples) a component is treated
/// as having lost all its mass: its mean and covariance would be
/// determined by rounding noise.
pub const MIN_COMPONENT_MASS: f64 = 1e-10;

/// When the M-step's shifted formula Σ = S/n_k − δδᵀ would lose more
/// than about four digits (δ_j² above this multiple of Σ_jj), the
/// statistics are recomputed centred on the new means.
const CANCELLATION_RATIO: f64 = 1e4;

impl GmmParams {
    /// Fits the mixture to `data` (one sample per row) by EM.
    ///
    /// Errors: bad parameters, empty or non-finite data (naming row and
    /// column), fewer rows than components, a `Given` init of the wrong
    /// shape, and the degenerate cases of the module docs.
    pub fn fit(&self, data: &DMatrix<f64>) -> Result<FittedGmm> {
        self.validate()?;
        checks::data(data, None)?;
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
                checks::len("init weights (one per component)", weights.len(), k)?;
                if let Some((c, m)) = means.iter().enumerate().find(|(_, m)| m.len() != d) {
                    let what = format!("init mean of component {c} (one value per data column)");
                    checks::len(&what, m.len(), d)?;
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

/// Parameters during EM: weights, means, row-major covariances.
#[derive(Debug, Clone)]
pub(crate) struct Params {
    pub weights: Vec<f64>,
    pub means: Vec<Vec<f64>>,
    pub covs: Vec<Vec<f64>>,
}

impl Params {
    /// From each component's mass n_k (the weights before they are
    /// normalised to sum to 1), mean and covariance.
    pub(crate) fn from_masses(
        mut masses: Vec<f64>,
        means: Vec<Vec<f64>>,
        covs: Vec<Vec<f64>>,
    ) -> Self {
        let total: f64 = masses.iter().sum();
        for w in &mut masses {
            *w /= total;
        }
        Self {
            weights: masses,
            means,
            covs,
        }
    }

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
            |exact::CompError::NotPd(component)| GmmError::NotPositiveDefinite {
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
    st: &exact::Stats,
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
    Ok((Params::from_masses(weights, means, covs), redo))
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
