//! TP-GMR: retrieval in a new situation, and the product of Gaussians
//! that fuses the frames.
//!
//! # Choices
//! - Each frame's GMR is [`crate::gmr::Gmr`] on that frame's mixture
//!   (outputs: every column after the inputs), so it inherits the exact
//!   law of total covariance and its checks on the query.
//! - Precisions come from Cholesky factors, never from a general inverse;
//!   a Gaussian that is not positive definite is an error naming the frame.
//! - [`TpGmm::predict_into`] allocates nothing: the per-frame GMR scratch
//!   and the factorisations live in the [`TpPrediction`] the caller
//!   reuses (`tests/tpgmm_no_alloc.rs`).

use nalgebra::{DMatrix, DVector};

use super::{Frame, TpGmm};
use crate::error::{GmmError, Result};
use crate::gmr::GmrPrediction;

/// The result of [`TpGmm::predict`]: the fused Gaussian and each frame's
/// Gaussian in the world, over the spatial columns (length m = D − n_in),
/// and the scratch that makes [`TpGmm::predict_into`] allocation-free.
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
    /// Each frame's GMR result in frame coordinates (and its scratch).
    local: Vec<GmrPrediction>,
    /// m×m scratch for R Σ̂.
    tmp: DMatrix<f64>,
    /// The product's scratch.
    product: ProductScratch,
}

/// Scratch of the product: a Cholesky factor, the summed precision and
/// information vector, and vectors for triangular solves.
#[derive(Debug, Clone, PartialEq)]
struct ProductScratch {
    /// Row-major m×m lower factor.
    chol: Vec<f64>,
    /// Row-major m×m summed precision.
    precision: Vec<f64>,
    info: Vec<f64>,
    /// A unit vector, for inverting column by column.
    unit: Vec<f64>,
    y: Vec<f64>,
    x: Vec<f64>,
}

impl ProductScratch {
    fn new(m: usize) -> Self {
        Self {
            chol: vec![0.0; m * m],
            precision: vec![0.0; m * m],
            info: vec![0.0; m],
            unit: vec![0.0; m],
            y: vec![0.0; m],
            x: vec![0.0; m],
        }
    }
}

impl TpGmm {
    /// A zeroed prediction (and scratch) sized for this model.
    pub fn new_prediction(&self) -> TpPrediction {
        let m = self.n_features() - self.n_in;
        let p = self.n_frames();
        TpPrediction {
            mean: DVector::zeros(m),
            cov: DMatrix::zeros(m, m),
            frame_means: vec![DVector::zeros(m); p],
            frame_covs: vec![DMatrix::zeros(m, m); p],
            local: self.gmr.iter().map(|g| g.new_prediction()).collect(),
            tmp: DMatrix::zeros(m, m),
            product: ProductScratch::new(m),
        }
    }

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
        let mut out = self.new_prediction();
        self.predict_into(x_in, frames, &mut out)?;
        Ok(out)
    }

    /// Like [`TpGmm::predict`], writing into `out` without allocating.
    /// `out` must come from this model's [`TpGmm::new_prediction`].
    pub fn predict_into(
        &self,
        x_in: &[f64],
        frames: &[Frame],
        out: &mut TpPrediction,
    ) -> Result<()> {
        if frames.len() != self.n_frames() {
            return Err(GmmError::ShapeMismatch {
                what: "frames of the query situation".into(),
                expected: format!("{} frames, in the order of training", self.n_frames()),
                got: format!("{} frames", frames.len()),
            });
        }
        let d = self.n_features();
        let m = d - self.n_in;
        for (j, f) in frames.iter().enumerate() {
            if f.n_in() != self.n_in || f.n_features() != d {
                return Err(GmmError::ShapeMismatch {
                    what: format!("frame {j} of the query situation"),
                    expected: format!("{} inputs and {m} spatial columns", self.n_in),
                    got: format!(
                        "{} inputs and {} spatial columns",
                        f.n_in(),
                        f.n_features() - f.n_in()
                    ),
                });
            }
        }
        if out.local.len() != self.n_frames() || out.mean.len() != m {
            return Err(GmmError::ShapeMismatch {
                what: "TP-GMR output buffer".into(),
                expected: format!(
                    "{} frames of {m} outputs (TpGmm::new_prediction)",
                    self.n_frames()
                ),
                got: format!("{} frames of {}", out.local.len(), out.mean.len()),
            });
        }
        for (j, (g, f)) in self.gmr.iter().zip(frames).enumerate() {
            g.predict_into(x_in, &mut out.local[j])?;
            f.gaussian_to_world_into(
                &out.local[j].mean,
                &out.local[j].cov,
                &mut out.frame_means[j],
                &mut out.frame_covs[j],
                &mut out.tmp,
            );
        }
        product_into(
            &out.frame_means,
            &out.frame_covs,
            &mut out.product,
            &mut out.mean,
            &mut out.cov,
        )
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
    }
    let mut mean = DVector::zeros(m);
    let mut cov = DMatrix::zeros(m, m);
    product_into(
        means,
        covs,
        &mut ProductScratch::new(m),
        &mut mean,
        &mut cov,
    )?;
    Ok((mean, cov))
}

/// Lower Cholesky factor of the symmetric m×m matrix `a` (read through
/// `at(r, c)`) into `l` (row-major); false unless every pivot is positive
/// and finite.
fn cholesky(m: usize, at: impl Fn(usize, usize) -> f64, l: &mut [f64]) -> bool {
    for j in 0..m {
        let mut s = at(j, j);
        for p in 0..j {
            s -= l[j * m + p] * l[j * m + p];
        }
        if !(s.is_finite() && s > 0.0) {
            return false;
        }
        let ljj = s.sqrt();
        l[j * m + j] = ljj;
        for i in (j + 1)..m {
            let mut s = at(i, j);
            for p in 0..j {
                s -= l[i * m + p] * l[j * m + p];
            }
            l[i * m + j] = s / ljj;
        }
    }
    true
}

/// Solves L Lᵀ x = b (`y` is scratch for the forward substitution).
fn solve(m: usize, l: &[f64], b: &[f64], y: &mut [f64], x: &mut [f64]) {
    for i in 0..m {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i * m + p] * y[p];
        }
        y[i] = s / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = y[i];
        for p in (i + 1)..m {
            s -= l[p * m + i] * x[p];
        }
        x[i] = s / l[i * m + i];
    }
}

/// Makes the row-major m×m `a` exactly symmetric (it is in exact
/// arithmetic), so the Cholesky factorisation downstream sees one.
fn symmetrise(m: usize, a: &mut [f64]) {
    for r in 0..m {
        for c in (r + 1)..m {
            let v = 0.5 * (a[r * m + c] + a[c * m + r]);
            a[r * m + c] = v;
            a[c * m + r] = v;
        }
    }
}

/// The product of the Gaussians into `mean` and `cov`, without
/// allocating; the inputs are trusted to be of matching sizes and finite.
fn product_into(
    means: &[DVector<f64>],
    covs: &[DMatrix<f64>],
    w: &mut ProductScratch,
    mean: &mut DVector<f64>,
    cov: &mut DMatrix<f64>,
) -> Result<()> {
    let m = mean.len();
    w.precision.fill(0.0);
    w.info.fill(0.0);
    for (j, (mu, s)) in means.iter().zip(covs).enumerate() {
        if !cholesky(m, |r, c| s[(r, c)], &mut w.chol) {
            return Err(GmmError::Singular {
                what: format!("covariance {j} of the product (frame {j})"),
                hint: "it is not positive definite; fit with a larger reg_covar".into(),
            });
        }
        // info += Σ_j⁻¹ μ_j; precision += Σ_j⁻¹, column by column.
        solve(m, &w.chol, mu.as_slice(), &mut w.y, &mut w.x);
        for (acc, v) in w.info.iter_mut().zip(&w.x) {
            *acc += v;
        }
        for c in 0..m {
            w.unit.fill(0.0);
            w.unit[c] = 1.0;
            solve(m, &w.chol, &w.unit, &mut w.y, &mut w.x);
            for (r, v) in w.x.iter().enumerate() {
                w.precision[r * m + c] += v;
            }
        }
    }
    symmetrise(m, &mut w.precision);
    let prec = &w.precision;
    if !cholesky(m, |r, c| prec[r * m + c], &mut w.chol) {
        return Err(GmmError::Singular {
            what: "the summed precision of the product".into(),
            hint: "no Gaussian constrains some direction; fit with a larger reg_covar".into(),
        });
    }
    solve(m, &w.chol, &w.info, &mut w.y, mean.as_mut_slice());
    for c in 0..m {
        w.unit.fill(0.0);
        w.unit[c] = 1.0;
        solve(m, &w.chol, &w.unit, &mut w.y, &mut w.x);
        for (r, v) in w.x.iter().enumerate() {
            cov[(r, c)] = *v;
        }
    }
    // nalgebra stores column-major; symmetrising the slice is the same.
    symmetrise(m, cov.as_mut_slice());
    if let Some(v) = mean.iter().chain(cov.iter()).find(|v| !v.is_finite()) {
        return Err(GmmError::Numerical {
            reason: format!(
                "the product of Gaussians gave {v}: the covariances span too many orders of \
                 magnitude for f64; rescale the data"
            ),
        });
    }
    Ok(())
}
