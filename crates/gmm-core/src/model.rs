//! The fitted Gaussian mixture: weights, means and covariances, validated
//! once at construction so every query can trust them.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};
use serde::{Deserialize, Serialize};

use crate::checks;
use crate::error::{GmmError, Result};

/// Shape of the component covariances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CovarianceType {
    /// Full D×D covariance per component.
    #[default]
    Full,
    /// Diagonal covariance per component (stored as a full matrix with zero
    /// off-diagonal entries).
    Diag,
}

impl CovarianceType {
    /// Free parameters of one component's covariance in `d` dimensions.
    pub fn n_covariance_parameters(self, d: usize) -> usize {
        match self {
            CovarianceType::Full => d * (d + 1) / 2,
            CovarianceType::Diag => d,
        }
    }
}

/// A Gaussian mixture p(ξ) = Σ_k π_k N(ξ; μ_k, Σ_k) with validated
/// parameters and the Cholesky factors of its covariances.
///
/// Build one with [`GaussianMixture::from_params`] or by fitting with EM.
#[derive(Debug, Clone)]
pub struct GaussianMixture {
    weights: DVector<f64>,
    means: Vec<DVector<f64>>,
    covariances: Vec<DMatrix<f64>>,
    covariance_type: CovarianceType,
    /// Lower Cholesky factor L_k of each Σ_k (Σ_k = L_k L_kᵀ).
    chol_lower: Vec<DMatrix<f64>>,
    /// log det Σ_k for each component.
    log_det: Vec<f64>,
}

/// Relative tolerance on Σ π_k = 1.
const WEIGHT_SUM_TOL: f64 = 1e-8;

impl GaussianMixture {
    /// Builds a mixture from its parameters, checking that:
    /// there is at least one component; all means have the same dimension
    /// D ≥ 1; each covariance is D×D, symmetric and positive definite (and
    /// diagonal when `covariance_type` is `Diag`); the weights are finite,
    /// non-negative and sum to 1 (within 1e-8); every value is finite.
    pub fn from_params(
        weights: DVector<f64>,
        means: Vec<DVector<f64>>,
        covariances: Vec<DMatrix<f64>>,
        covariance_type: CovarianceType,
    ) -> Result<Self> {
        let k = weights.len();
        if k == 0 {
            return Err(GmmError::InvalidParameter {
                name: "weights",
                reason: "a mixture needs at least one component".into(),
            });
        }
        if means.len() != k || covariances.len() != k {
            return Err(GmmError::ShapeMismatch {
                what: "number of components (weights, means, covariances)".into(),
                expected: format!("{k} means and {k} covariances"),
                got: format!(
                    "{} means and {} covariances",
                    means.len(),
                    covariances.len()
                ),
            });
        }
        let d = means[0].len();
        if d == 0 {
            return Err(GmmError::InvalidParameter {
                name: "means",
                reason: "means must have at least one dimension".into(),
            });
        }
        for (i, w) in weights.iter().enumerate() {
            if !w.is_finite() || *w < 0.0 {
                return Err(GmmError::InvalidParameter {
                    name: "weights",
                    reason: format!("weight {i} is {w}; weights must be finite and non-negative"),
                });
            }
        }
        let sum: f64 = weights.sum();
        if (sum - 1.0).abs() > WEIGHT_SUM_TOL {
            return Err(GmmError::InvalidParameter {
                name: "weights",
                reason: format!("weights sum to {sum}, not 1; normalise them"),
            });
        }
        let mut chol_lower = Vec::with_capacity(k);
        let mut log_det = Vec::with_capacity(k);
        for c in 0..k {
            let (m, s) = (&means[c], &covariances[c]);
            if m.len() != d {
                return Err(GmmError::ShapeMismatch {
                    what: format!("mean of component {c}"),
                    expected: format!("{d} values"),
                    got: format!("{} values", m.len()),
                });
            }
            if let Some((_, v)) = checks::first_non_finite(m.as_slice()) {
                return Err(GmmError::InvalidParameter {
                    name: "means",
                    reason: format!("mean of component {c} contains {v}"),
                });
            }
            if s.nrows() != d || s.ncols() != d {
                return Err(GmmError::ShapeMismatch {
                    what: format!("covariance of component {c}"),
                    expected: format!("{d}x{d}"),
                    got: format!("{}x{}", s.nrows(), s.ncols()),
                });
            }
            if let Some((_, v)) = checks::first_non_finite(s.as_slice()) {
                return Err(GmmError::InvalidParameter {
                    name: "covariances",
                    reason: format!("covariance of component {c} contains {v}"),
                });
            }
            let scale = s.amax().max(f64::MIN_POSITIVE);
            for i in 0..d {
                for j in 0..i {
                    if (s[(i, j)] - s[(j, i)]).abs() > 1e-9 * scale {
                        return Err(GmmError::InvalidParameter {
                            name: "covariances",
                            reason: format!(
                                "covariance of component {c} is not symmetric at ({i}, {j})"
                            ),
                        });
                    }
                    if covariance_type == CovarianceType::Diag && s[(i, j)] != 0.0 {
                        return Err(GmmError::InvalidParameter {
                            name: "covariances",
                            reason: format!(
                                "covariance of component {c} has an off-diagonal entry at ({i}, {j}) but covariance_type is diag"
                            ),
                        });
                    }
                }
            }
            let chol = Cholesky::<f64, Dyn>::new(s.clone()).ok_or_else(|| {
                GmmError::NotPositiveDefinite {
                    component: c,
                    context: String::new(),
                }
            })?;
            let l = chol.l();
            let ld = 2.0 * l.diagonal().iter().map(|x| x.ln()).sum::<f64>();
            if !ld.is_finite() {
                return Err(GmmError::NotPositiveDefinite {
                    component: c,
                    context: " (its determinant under- or overflows)".into(),
                });
            }
            chol_lower.push(l);
            log_det.push(ld);
        }
        Ok(Self {
            weights,
            means,
            covariances,
            covariance_type,
            chol_lower,
            log_det,
        })
    }

    /// Number of components K.
    pub fn n_components(&self) -> usize {
        self.weights.len()
    }

    /// Dimension D of the data space.
    pub fn n_features(&self) -> usize {
        self.means[0].len()
    }

    /// Mixing weights π (length K, summing to 1).
    pub fn weights(&self) -> &DVector<f64> {
        &self.weights
    }

    /// Component means μ_k (K vectors of length D).
    pub fn means(&self) -> &[DVector<f64>] {
        &self.means
    }

    /// Component covariances Σ_k (K matrices D×D).
    pub fn covariances(&self) -> &[DMatrix<f64>] {
        &self.covariances
    }

    /// Covariance shape the model was built with.
    pub fn covariance_type(&self) -> CovarianceType {
        self.covariance_type
    }

    /// Lower Cholesky factors L_k with Σ_k = L_k L_kᵀ.
    pub fn cholesky_lower(&self) -> &[DMatrix<f64>] {
        &self.chol_lower
    }

    /// log det Σ_k per component.
    pub fn log_determinants(&self) -> &[f64] {
        &self.log_det
    }

    /// Number of free parameters p = (K−1) + K·D + K·(covariance parameters),
    /// as used by BIC and AIC.
    pub fn n_parameters(&self) -> usize {
        let (k, d) = (self.n_components(), self.n_features());
        (k - 1) + k * d + k * self.covariance_type.n_covariance_parameters(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_component(d: usize, ct: CovarianceType) -> GaussianMixture {
        GaussianMixture::from_params(
            DVector::from_vec(vec![0.5, 0.5]),
            vec![DVector::zeros(d), DVector::from_element(d, 1.0)],
            vec![DMatrix::identity(d, d), DMatrix::identity(d, d)],
            ct,
        )
        .unwrap()
    }

    #[test]
    fn bic_parameter_counts_match_hand_values() {
        assert_eq!(two_component(5, CovarianceType::Full).n_parameters(), 41);
        assert_eq!(two_component(5, CovarianceType::Diag).n_parameters(), 21);
    }

    #[test]
    fn rejects_weights_not_summing_to_one() {
        let err = GaussianMixture::from_params(
            DVector::from_vec(vec![0.5, 0.6]),
            vec![DVector::zeros(1), DVector::zeros(1)],
            vec![DMatrix::identity(1, 1), DMatrix::identity(1, 1)],
            CovarianceType::Full,
        )
        .unwrap_err();
        assert!(err.to_string().contains("sum to"), "{err}");
    }

    #[test]
    fn rejects_indefinite_covariance() {
        let err = GaussianMixture::from_params(
            DVector::from_vec(vec![1.0]),
            vec![DVector::zeros(2)],
            vec![DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0])],
            CovarianceType::Full,
        )
        .unwrap_err();
        assert!(matches!(
            err,
            GmmError::NotPositiveDefinite { component: 0, .. }
        ));
    }
}
