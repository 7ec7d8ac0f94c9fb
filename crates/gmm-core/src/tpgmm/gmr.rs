//! TP-GMR: retrieval in a new situation, and the product of Gaussians
//! that fuses the frames.
//!
//! # Choices
//! - Each frame's GMR is [`crate::gmr::Gmr`] on that frame's mixture
//!   (outputs: every column after the inputs), so it inherits the exact
//!   law of total covariance and its checks on the query.
//! - Precisions come from Cholesky factors, never from a general inverse;
//!   a Gaussian that is not positive definite is an error naming the frame.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::{Frame, TpGmm};
use crate::error::{GmmError, Result};

/// The result of [`TpGmm::predict`]: the fused Gaussian and each frame's
/// Gaussian in the world, over the spatial columns (length m = D − n_in).
#[derive(Debug, Clone, PartialEq)]
pub struct TpPrediction {
    /// Product mean μ = Σ Σ_j Σ̃_j⁻¹ μ̃_j.
    pub mean: DVector<f64>,
    /// Product covariance Σ = (Σ_j Σ̃_j⁻¹)⁻¹.
    pub cov: DMatrix<f64>,
    /// μ̃_j = A_j μ̂⁽ʲ⁾ + b_j, frame j's GMR mean in the world.
    pub frame_means: Vec<DVector<f64>>,
    /// Σ̃_j = A_j Σ̂⁽ʲ⁾ A_jᵀ, frame j's GMR covariance in the world.
    pub frame_covs: Vec<DMatrix<f64>>,
}

impl TpGmm {
    /// Retrieval at the inputs `x_in` (length n_in, e.g. `[t]`) in the
    /// situation given by `frames` (one per model frame, in the training
    /// order): GMR in each frame, each result mapped to the world, and
    /// their product.
    ///
    /// Errors when the number or size of the frames differs from the
    /// model's, on a query of the wrong width or not finite, when every
    /// GMR weight of a frame underflows (a query far outside the
    /// demonstrated inputs), or when the product is singular.
    pub fn predict(&self, x_in: &[f64], frames: &[Frame]) -> Result<TpPrediction> {
        if frames.len() != self.n_frames() {
            return Err(GmmError::ShapeMismatch {
                what: "frames of the query situation".into(),
                expected: format!("{} frames, in the order of training", self.n_frames()),
                got: format!("{} frames", frames.len()),
            });
        }
        let d = self.n_features();
        for (j, f) in frames.iter().enumerate() {
            if f.n_in() != self.n_in || f.n_features() != d {
                return Err(GmmError::ShapeMismatch {
                    what: format!("frame {j} of the query situation"),
                    expected: format!("{} inputs and {} spatial columns", self.n_in, d - self.n_in),
                    got: format!(
                        "{} inputs and {} spatial columns",
                        f.n_in(),
                        f.n_features() - f.n_in()
                    ),
                });
            }
        }
        let mut frame_means = Vec::with_capacity(frames.len());
        let mut frame_covs = Vec::with_capacity(frames.len());
        for (g, f) in self.gmr.iter().zip(frames) {
            let local = g.predict(x_in)?;
            let (m, s) = f.gaussian_to_world(&local.mean, &local.cov)?;
            frame_means.push(m);
            frame_covs.push(s);
        }
        let (mean, cov) = product_of_gaussians(&frame_means, &frame_covs)?;
        Ok(TpPrediction {
            mean,
            cov,
            frame_means,
            frame_covs,
        })
    }
}

/// The normalised product of Gaussians N(μ_j, Σ_j), j = 1..P:
/// Σ = (Σ_j Σ_j⁻¹)⁻¹ and μ = Σ Σ_j Σ_j⁻¹ μ_j. Returns (μ, Σ).
///
/// Errors when there is no Gaussian, the sizes differ, a value is not
/// finite, or a covariance or the summed precision is not positive
/// definite.
pub fn product_of_gaussians(
    means: &[DVector<f64>],
    covs: &[DMatrix<f64>],
) -> Result<(DVector<f64>, DMatrix<f64>)> {
    if means.is_empty() {
        return Err(GmmError::InvalidParameter {
            name: "means",
            reason: "the product needs at least one Gaussian".into(),
        });
    }
    if covs.len() != means.len() {
        return Err(GmmError::ShapeMismatch {
            what: "number of Gaussians (means, covariances)".into(),
            expected: format!("{} covariances, as means", means.len()),
            got: format!("{}", covs.len()),
        });
    }
    let m = means[0].len();
    let mut precision = DMatrix::<f64>::zeros(m, m);
    let mut info = DVector::<f64>::zeros(m);
    for (j, (mu, s)) in means.iter().zip(covs).enumerate() {
        if mu.len() != m || s.nrows() != m || s.ncols() != m {
            return Err(GmmError::ShapeMismatch {
                what: format!("Gaussian {j} of the product"),
                expected: format!("a mean of {m} and a {m}x{m} covariance, as Gaussian 0"),
                got: format!("{} and {}x{}", mu.len(), s.nrows(), s.ncols()),
            });
        }
        if let Some(v) = mu.iter().chain(s.iter()).find(|v| !v.is_finite()) {
            return Err(GmmError::InvalidParameter {
                name: "means",
                reason: format!("Gaussian {j} of the product contains {v}; give finite values"),
            });
        }
        let chol = Cholesky::<f64, Dyn>::new(s.clone()).ok_or_else(|| GmmError::Singular {
            what: format!("covariance {j} of the product (frame {j})"),
            hint: "it is not positive definite; fit with a larger reg_covar".into(),
        })?;
        let p = chol.inverse();
        info += &p * mu;
        precision += p;
    }
    // Summed precisions are symmetric in exact arithmetic; keep them so.
    let precision = (&precision + precision.transpose()) * 0.5;
    let chol = Cholesky::<f64, Dyn>::new(precision).ok_or_else(|| GmmError::Singular {
        what: "the summed precision of the product".into(),
        hint: "no Gaussian constrains some direction; fit with a larger reg_covar".into(),
    })?;
    let mean = chol.solve(&info);
    let cov = chol.inverse();
    let cov = (&cov + cov.transpose()) * 0.5;
    if let Some(v) = mean.iter().chain(cov.iter()).find(|v| !v.is_finite()) {
        return Err(GmmError::Numerical {
            reason: format!(
                "the product of Gaussians gave {v}: the covariances span too many orders of \
                 magnitude for f64; rescale the data"
            ),
        });
    }
    Ok((mean, cov))
}
