//! Task-parameterised Gaussian mixtures (TP-GMM) and their retrieval by
//! TP-GMR and a product of Gaussians (docs/method.md §15; Calinon 2016, "A
//! tutorial on task-parameterized movement learning and retrieval";
//! pbdlib).
//!
//! A demonstration ξ (one row per sample, D columns) is observed from P
//! task frames, each an affine map (A_j, b_j) given per demonstration.
//! The first `n_in` columns (the regression inputs, usually time) are
//! never transformed: A_j = blkdiag(I, R_j), b_j = [0; o_j] with R_j the
//! frame's spatial block and o_j its origin. Each demonstration is
//! projected into each of its frames, X⁽ʲ⁾ = A_j⁻¹(ξ − b_j)
//! ([`Frame::project`]), and one mixture is fitted jointly to all frames
//! ([`TpGmmParams::fit`]): the components share their weights π_i and
//! their responsibilities, and each component has one Gaussian
//! (μ_i⁽ʲ⁾, Σ_i⁽ʲ⁾) per frame. A frame in which the demonstrations agree
//! gets tight Gaussians; one in which they vary gets wide ones.
//!
//! In a new situation (new frames), [`TpGmm::predict`] conditions each
//! frame's mixture on the inputs (GMR), maps each result to the world,
//! μ̃_j = A_j μ̂⁽ʲ⁾ + b_j and Σ̃_j = A_j Σ̂⁽ʲ⁾ A_jᵀ, and multiplies the P
//! Gaussians: Σ = (Σ_j Σ̃_j⁻¹)⁻¹, μ = Σ Σ_j Σ̃_j⁻¹ μ̃_j
//! ([`product_of_gaussians`]). The tightest frame wins, per direction.
//!
//! ```
//! use gmm_core::tpgmm::{Frame, TpGmmParams};
//! use nalgebra::DMatrix;
//! // Four demonstrations [t, x, y] from different start poses to
//! // different goals, each a straight line travelled with a smooth time
//! // law; the robot's start heading is off the line by `turn`.
//! let demos_at = [((0.0, 0.0), (2.0, 1.0), 0.3), ((0.3, -0.2), (2.4, 0.7), -0.4),
//!                 ((-0.2, 0.4), (1.8, 1.5), 0.1), ((0.1, 0.3), (2.2, 1.2), -0.2)];
//! let mut demos = Vec::new();
//! let mut frames = Vec::new();
//! for &((sx, sy), (gx, gy), turn) in &demos_at {
//!     demos.push(DMatrix::from_fn(50, 3, |i, j| {
//!         let t = i as f64 / 49.0;
//!         let s = t * t * (3.0 - 2.0 * t);
//!         [t, sx + s * (gx - sx), sy + s * (gy - sy)][j]
//!     }));
//!     let heading = (gy - sy).atan2(gx - sx) + turn;
//!     frames.push(vec![
//!         Frame::pose(1, [sx, sy], heading)?,
//!         Frame::goal(1, [sx, sy], [gx, gy])?,
//!     ]);
//! }
//! let model = TpGmmParams::new(3, 1).fit(&demos, &frames)?.into_model();
//! // A new start and goal: at the end of the motion the goal frame, in
//! // which every demonstration ends at the origin, wins.
//! let new = [Frame::pose(1, [0.5, 0.5], 0.3)?, Frame::goal(1, [0.5, 0.5], [3.0, 1.0])?];
//! let p = model.predict(&[1.0], &new)?;
//! assert!((p.mean[0] - 3.0).abs() < 0.05 && (p.mean[1] - 1.0).abs() < 0.05);
//! assert!(p.frame_covs[1].trace() < 0.01 * p.frame_covs[0].trace());
//! # Ok::<(), gmm_core::GmmError>(())
//! ```
//!
//! # Choices
//! - Only the spatial block is transformed; the inputs stay as they are,
//!   so the GMR of every frame is conditioned on the same query.
//! - Initialisation is by `K` equal slices of the first input column over
//!   all demonstrations (the usual start for time-driven data), so a fit
//!   is deterministic: no seed, same input → bit-identical model.
//! - The E-step is exact EM for the mixture of products
//!   Σ_i π_i Π_j N(X⁽ʲ⁾ | μ_i⁽ʲ⁾, Σ_i⁽ʲ⁾), in the log domain (log-sum-exp);
//!   the M-step is ordinary EM's per frame, with scikit-learn's n_i + 10ε
//!   and `reg_covar` on every diagonal. With one identity frame it is the
//!   plain [`crate::em`] fit from the same k-bins start (to rounding;
//!   `tests/tpgmm.rs`).
//! - The log-likelihood counts the inputs once per frame (they appear in
//!   every frame's data); it is the objective of the joint model, not
//!   comparable with a plain GMM's.
//! - Retrieval reuses [`GaussianMixture`] and [`Gmr`] per frame: the
//!   fitted model stores one validated mixture per frame, all with the
//!   same weights.
//!
//! # Rules
//! - Every input is checked before any arithmetic; errors name the
//!   argument (`demos`, `frames`, `x_in`, …), the demonstration or frame,
//!   and how to fix it. Nothing panics on bad input and no NaN escapes.
//! - A covariance must be positive definite to working precision (pivot
//!   test of the plain EM): a collinear or constant column with
//!   `reg_covar = 0` is an error, not a near-singular model.

mod em;
mod gmr;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{GmmError, Result};
use crate::gmr::Gmr;
use crate::model::{CovarianceType, GaussianMixture};

pub use em::{FittedTpGmm, TpGmmParams};
pub use gmr::{TpPrediction, product_of_gaussians};

/// A frame whose spatial block has a condition number above this is
/// refused: its inverse would carry almost no correct digits.
const MAX_FRAME_CONDITION: f64 = 1e12;

/// A task frame (A, b) of one demonstration or of a new situation.
///
/// A = blkdiag(I_{n_in}, R), b = [0; o]: the first `n_in` columns (the
/// inputs, e.g. time) are untouched, the m = D − n_in spatial columns are
/// mapped by an invertible R and shifted by o. A point x_local in the
/// frame is A x_local + b in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    n_in: usize,
    /// R (m×m).
    rotation: DMatrix<f64>,
    /// R⁻¹, computed once.
    inverse: DMatrix<f64>,
    /// Rᵀ, kept so that R Σ Rᵀ needs no allocation per query.
    transpose: DMatrix<f64>,
    /// o (m).
    origin: DVector<f64>,
}

/// The 2×2 rotation by `heading` (radians, counter-clockwise).
fn rotation_2d(heading: f64) -> DMatrix<f64> {
    let (s, c) = heading.sin_cos();
    DMatrix::from_row_slice(2, 2, &[c, -s, s, c])
}

impl Frame {
    /// A frame with spatial block `rotation` (R, m×m, invertible) and
    /// origin `origin` (o, length m) after `n_in` untransformed inputs.
    ///
    /// R need not be a rotation: any well-conditioned invertible matrix
    /// (e.g. blkdiag(R, R) for position and velocity columns, or a
    /// scaling) is accepted. Errors when m = 0, the shapes disagree, a
    /// value is not finite, or R is singular or has a condition number
    /// above 1e12.
    pub fn new(n_in: usize, rotation: DMatrix<f64>, origin: DVector<f64>) -> Result<Self> {
        let m = origin.len();
        if m == 0 {
            return Err(GmmError::InvalidParameter {
                name: "origin",
                reason: "a frame needs at least one spatial dimension".into(),
            });
        }
        if rotation.nrows() != m || rotation.ncols() != m {
            return Err(GmmError::ShapeMismatch {
                what: "frame matrix (spatial block R)".into(),
                expected: format!("{m}x{m}, as the origin's length"),
                got: format!("{}x{}", rotation.nrows(), rotation.ncols()),
            });
        }
        if let Some(v) = rotation
            .iter()
            .chain(origin.iter())
            .find(|v| !v.is_finite())
        {
            return Err(GmmError::InvalidParameter {
                name: "frame",
                reason: format!("its matrix or origin contains {v}; give finite values"),
            });
        }
        let singular = || GmmError::Singular {
            what: "the frame's spatial block R".into(),
            hint: "a frame must map the spatial columns one to one; give an invertible \
                   matrix (a rotation, or a rotation times a non-zero scale)"
                .into(),
        };
        let inverse = rotation.clone().try_inverse().ok_or_else(singular)?;
        let cond = rotation.norm() * inverse.norm();
        if !(cond.is_finite() && cond <= MAX_FRAME_CONDITION) {
            return Err(singular());
        }
        Ok(Self {
            n_in,
            transpose: rotation.transpose(),
            rotation,
            inverse,
            origin,
        })
    }

    /// A planar pose frame: origin `origin`, x axis along `heading`
    /// (radians), R = R(heading). The data have `n_in` inputs then x, y.
    /// The start frame of a motion is `Frame::pose(n_in, p0, θ0)`.
    pub fn pose(n_in: usize, origin: [f64; 2], heading: f64) -> Result<Self> {
        if !heading.is_finite() {
            return Err(GmmError::InvalidParameter {
                name: "heading",
                reason: format!("is {heading}; give a finite angle in radians"),
            });
        }
        Self::new(n_in, rotation_2d(heading), DVector::from_row_slice(&origin))
    }

    /// The goal frame of a planar motion from `start` to `goal`: origin
    /// `goal`, x axis along the direction start → goal. Errors when the
    /// two points coincide (the direction is undefined).
    pub fn goal(n_in: usize, start: [f64; 2], goal: [f64; 2]) -> Result<Self> {
        let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
        if !(dx.is_finite() && dy.is_finite()) {
            return Err(GmmError::InvalidParameter {
                name: "goal",
                reason: format!(
                    "start {start:?} or goal {goal:?} is not finite; give finite coordinates"
                ),
            });
        }
        if dx == 0.0 && dy == 0.0 {
            return Err(GmmError::InvalidParameter {
                name: "goal",
                reason: format!(
                    "equals the start {start:?}, so the start → goal heading is undefined; \
                     use Frame::pose with an explicit heading or Frame::translation"
                ),
            });
        }
        Self::pose(n_in, goal, dy.atan2(dx))
    }

    /// A translation-only frame (R = I) at `origin`, after `n_in` inputs
    /// (e.g. an obstacle's centre).
    pub fn translation(n_in: usize, origin: &[f64]) -> Result<Self> {
        let m = origin.len();
        Self::new(
            n_in,
            DMatrix::identity(m, m),
            DVector::from_row_slice(origin),
        )
    }

    /// The world frame itself (A = I, b = 0) for `n_in` inputs and `m`
    /// spatial columns.
    pub fn identity(n_in: usize, m: usize) -> Result<Self> {
        Self::new(n_in, DMatrix::identity(m, m), DVector::zeros(m))
    }

    /// Number of untransformed input columns.
    pub fn n_in(&self) -> usize {
        self.n_in
    }

    /// Total number of columns D = n_in + m of the data it maps.
    pub fn n_features(&self) -> usize {
        self.n_in + self.origin.len()
    }

    /// The spatial block R (m×m).
    pub fn rotation(&self) -> &DMatrix<f64> {
        &self.rotation
    }

    /// The origin o (length m).
    pub fn origin(&self) -> &DVector<f64> {
        &self.origin
    }

    /// The full A = blkdiag(I_{n_in}, R) (D×D).
    pub fn matrix(&self) -> DMatrix<f64> {
        let (n, d) = (self.n_in, self.n_features());
        let mut a = DMatrix::identity(d, d);
        a.view_mut((n, n), (d - n, d - n)).copy_from(&self.rotation);
        a
    }

    /// The full b = [0; o] (length D).
    pub fn offset(&self) -> DVector<f64> {
        let mut b = DVector::zeros(self.n_features());
        b.rows_mut(self.n_in, self.origin.len())
            .copy_from(&self.origin);
        b
    }

    /// Checks the width of `data` and that every value is finite.
    fn check_width(&self, data: &DMatrix<f64>, what: &str) -> Result<()> {
        if data.ncols() != self.n_features() {
            return Err(GmmError::ShapeMismatch {
                what: format!("{what} columns"),
                expected: format!(
                    "{} columns ({} inputs + {} spatial, as the frame)",
                    self.n_features(),
                    self.n_in,
                    self.origin.len()
                ),
                got: format!("{} columns", data.ncols()),
            });
        }
        for c in 0..data.ncols() {
            for r in 0..data.nrows() {
                let value = data[(r, c)];
                if !value.is_finite() {
                    return Err(GmmError::NonFinite {
                        what: "data",
                        row: r,
                        col: c,
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// Each row ξ of `data` (N×D, world coordinates) seen from the frame:
    /// X = A⁻¹(ξ − b), i.e. the inputs unchanged and R⁻¹(ξ_s − o) for the
    /// spatial part. Errors on a width other than D or a non-finite value.
    pub fn project(&self, data: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        self.check_width(data, "data")?;
        Ok(self.map_rows(data, &self.inverse, true))
    }

    /// The inverse of [`Frame::project`]: each row X of `local` (N×D,
    /// frame coordinates) in the world, ξ = A X + b. Errors as `project`.
    pub fn to_world(&self, local: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        self.check_width(local, "local data")?;
        Ok(self.map_rows(local, &self.rotation, false))
    }

    /// Rows mapped by `m` on the spatial block, about the origin: either
    /// m (x − o) (`subtract_first`) or m x + o.
    fn map_rows(
        &self,
        data: &DMatrix<f64>,
        m: &DMatrix<f64>,
        subtract_first: bool,
    ) -> DMatrix<f64> {
        let (n_in, s) = (self.n_in, self.origin.len());
        let mut out = data.clone();
        let mut x = DVector::zeros(s);
        for r in 0..data.nrows() {
            for c in 0..s {
                x[c] = data[(r, n_in + c)] - if subtract_first { self.origin[c] } else { 0.0 };
            }
            let y = m * &x;
            for c in 0..s {
                out[(r, n_in + c)] = y[c] + if subtract_first { 0.0 } else { self.origin[c] };
            }
        }
        out
    }

    /// A Gaussian over the spatial columns, given in the frame (mean
    /// length m, covariance m×m), in the world: (R μ + o, R Σ Rᵀ).
    /// Errors on other sizes or a non-finite value.
    pub fn gaussian_to_world(
        &self,
        mean: &DVector<f64>,
        cov: &DMatrix<f64>,
    ) -> Result<(DVector<f64>, DMatrix<f64>)> {
        let m = self.origin.len();
        if mean.len() != m || cov.nrows() != m || cov.ncols() != m {
            return Err(GmmError::ShapeMismatch {
                what: "Gaussian mapped to the world".into(),
                expected: format!(
                    "a mean of {m} and a {m}x{m} covariance (the frame's spatial size)"
                ),
                got: format!("{} and {}x{}", mean.len(), cov.nrows(), cov.ncols()),
            });
        }
        if let Some(v) = mean.iter().chain(cov.iter()).find(|v| !v.is_finite()) {
            return Err(GmmError::InvalidParameter {
                name: "mean",
                reason: format!(
                    "the Gaussian mapped to the world contains {v}; give finite values"
                ),
            });
        }
        let mut mu = DVector::zeros(m);
        let mut s = DMatrix::zeros(m, m);
        let mut tmp = DMatrix::zeros(m, m);
        self.gaussian_to_world_into(mean, cov, &mut mu, &mut s, &mut tmp);
        Ok((mu, s))
    }

    /// [`Frame::gaussian_to_world`] into preallocated buffers of the right
    /// sizes (`tmp` is m×m scratch), without allocating or checking.
    pub(crate) fn gaussian_to_world_into(
        &self,
        mean: &DVector<f64>,
        cov: &DMatrix<f64>,
        mu: &mut DVector<f64>,
        s: &mut DMatrix<f64>,
        tmp: &mut DMatrix<f64>,
    ) {
        mu.copy_from(&self.origin);
        mu.gemv(1.0, &self.rotation, mean, 1.0);
        tmp.gemm(1.0, &self.rotation, cov, 0.0);
        s.gemm(1.0, tmp, &self.transpose, 0.0);
        // R Σ Rᵀ is symmetric in exact arithmetic; make it so in f64 so
        // the Cholesky factorisations downstream see a symmetric matrix.
        let m = s.nrows();
        for a in 0..m {
            for b in (a + 1)..m {
                let v = 0.5 * (s[(a, b)] + s[(b, a)]);
                s[(a, b)] = v;
                s[(b, a)] = v;
            }
        }
    }
}

/// A fitted TP-GMM: K components with shared weights, each with one
/// Gaussian per frame, in the frame's coordinates.
///
/// Built by [`TpGmmParams::fit`] or [`TpGmm::from_params`]; every
/// constructor validates, so queries can trust it. Serialises (serde) as
/// plain numbers (`n_in`, `weights`, `means[frame][component]`,
/// `covariances[frame][component]` row by row) and validates again on
/// deserialisation.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "TpGmmData", into = "TpGmmData")]
pub struct TpGmm {
    n_in: usize,
    /// One mixture per frame, all with the same weights.
    frames: Vec<GaussianMixture>,
    /// Each frame's mixture prepared for the GMR of the spatial columns on
    /// the inputs.
    gmr: Vec<Gmr>,
}

/// The serialised form of a [`TpGmm`].
#[derive(Debug, Clone, Serialize, Deserialize)]
struct TpGmmData {
    n_in: usize,
    weights: Vec<f64>,
    /// `[frame][component][feature]`.
    means: Vec<Vec<Vec<f64>>>,
    /// `[frame][component][row][col]`.
    covariances: Vec<Vec<Vec<Vec<f64>>>>,
}

impl From<TpGmm> for TpGmmData {
    fn from(m: TpGmm) -> Self {
        let w = m.weights().iter().copied().collect();
        let means = m
            .frames
            .iter()
            .map(|g| {
                g.means()
                    .iter()
                    .map(|v| v.iter().copied().collect())
                    .collect()
            })
            .collect();
        let covariances = m
            .frames
            .iter()
            .map(|g| {
                g.covariances()
                    .iter()
                    .map(|s| s.row_iter().map(|r| r.iter().copied().collect()).collect())
                    .collect()
            })
            .collect();
        TpGmmData {
            n_in: m.n_in,
            weights: w,
            means,
            covariances,
        }
    }
}

impl TryFrom<TpGmmData> for TpGmm {
    type Error = GmmError;
    fn try_from(d: TpGmmData) -> Result<Self> {
        let means = d
            .means
            .into_iter()
            .map(|f| f.into_iter().map(DVector::from_vec).collect())
            .collect();
        let mut covs = Vec::with_capacity(d.covariances.len());
        for (j, f) in d.covariances.into_iter().enumerate() {
            let mut fc = Vec::with_capacity(f.len());
            for (c, rows) in f.into_iter().enumerate() {
                let n = rows.len();
                if let Some(r) = rows.iter().position(|r| r.len() != n) {
                    return Err(GmmError::ShapeMismatch {
                        what: format!("covariance of component {c} in frame {j}"),
                        expected: format!("{n} values per row (a square matrix)"),
                        got: format!("{} values in row {r}", rows[r].len()),
                    });
                }
                fc.push(DMatrix::from_row_iterator(n, n, rows.into_iter().flatten()));
            }
            covs.push(fc);
        }
        TpGmm::from_params(d.n_in, DVector::from_vec(d.weights), means, covs)
    }
}

impl TpGmm {
    /// Builds a TP-GMM from its parameters: `weights` (K, summing to 1),
    /// `means[j][i]` (length D) and `covariances[j][i]` (D×D, symmetric
    /// positive definite) of component i in frame j, with the first
    /// `n_in` columns the inputs (1 ≤ n_in < D).
    ///
    /// Errors name the frame and component that fail a check of
    /// [`GaussianMixture::from_params`] or [`Gmr::new`].
    pub fn from_params(
        n_in: usize,
        weights: DVector<f64>,
        means: Vec<Vec<DVector<f64>>>,
        covariances: Vec<Vec<DMatrix<f64>>>,
    ) -> Result<Self> {
        let p = means.len();
        if p == 0 {
            return Err(GmmError::InvalidParameter {
                name: "means",
                reason: "a TP-GMM needs at least one frame".into(),
            });
        }
        if covariances.len() != p {
            return Err(GmmError::ShapeMismatch {
                what: "number of frames (means, covariances)".into(),
                expected: format!("{p} frames of covariances, as of means"),
                got: format!("{}", covariances.len()),
            });
        }
        let mut frames: Vec<GaussianMixture> = Vec::with_capacity(p);
        let mut gmr = Vec::with_capacity(p);
        for (j, (m, s)) in means.into_iter().zip(covariances).enumerate() {
            let in_frame = |e: GmmError| match e {
                GmmError::NotPositiveDefinite { component, context } => {
                    GmmError::NotPositiveDefinite {
                        component,
                        context: format!(" in frame {j}{context}"),
                    }
                }
                GmmError::InvalidParameter { name, reason } => GmmError::InvalidParameter {
                    name,
                    reason: format!("frame {j}: {reason}"),
                },
                GmmError::ShapeMismatch {
                    what,
                    expected,
                    got,
                } => GmmError::ShapeMismatch {
                    what: format!("frame {j}: {what}"),
                    expected,
                    got,
                },
                other => other,
            };
            let g = GaussianMixture::from_params(weights.clone(), m, s, CovarianceType::Full)
                .map_err(in_frame)?;
            if j > 0 && g.n_features() != frames[0].n_features() {
                return Err(GmmError::ShapeMismatch {
                    what: format!("dimension of frame {j}"),
                    expected: format!("{} features, as frame 0", frames[0].n_features()),
                    got: format!("{}", g.n_features()),
                });
            }
            let d = g.n_features();
            if n_in == 0 || n_in >= d {
                return Err(GmmError::InvalidParameter {
                    name: "n_in",
                    reason: format!(
                        "is {n_in} for {d} features; the inputs are the first n_in columns, so \
                         1 ≤ n_in < {d}"
                    ),
                });
            }
            let input: Vec<usize> = (0..n_in).collect();
            let output: Vec<usize> = (n_in..d).collect();
            gmr.push(Gmr::new(&g, &input, &output).map_err(in_frame)?);
            frames.push(g);
        }
        Ok(Self { n_in, frames, gmr })
    }

    /// Number of components K.
    pub fn n_components(&self) -> usize {
        self.frames[0].n_components()
    }

    /// Number of frames P.
    pub fn n_frames(&self) -> usize {
        self.frames.len()
    }

    /// Number of columns D of the data (inputs and spatial).
    pub fn n_features(&self) -> usize {
        self.frames[0].n_features()
    }

    /// Number of input columns (the first `n_in` columns).
    pub fn n_in(&self) -> usize {
        self.n_in
    }

    /// The shared mixing weights π (length K).
    pub fn weights(&self) -> &DVector<f64> {
        self.frames[0].weights()
    }

    /// Frame j's mixture (the shared weights and that frame's means and
    /// covariances, in frame coordinates), or `None` when j ≥ P.
    pub fn frame_model(&self, j: usize) -> Option<&GaussianMixture> {
        self.frames.get(j)
    }

    /// Mean log-likelihood per sample of demonstrations under the joint
    /// model, ln Σ_i π_i Π_j N(X⁽ʲ⁾ | μ_i⁽ʲ⁾, Σ_i⁽ʲ⁾), with the same checks
    /// as [`TpGmmParams::fit`].
    pub fn score(&self, demos: &[DMatrix<f64>], frames: &[Vec<Frame>]) -> Result<f64> {
        let data = em::project_all(
            demos,
            frames,
            Some((self.n_frames(), self.n_features())),
            self.n_in,
        )?;
        em::score(&self.frames, &data)
    }
}

/// Lower Cholesky factor (row-major) of a symmetric D×D matrix, or `None`
/// when it is not positive definite to working precision: each pivot
/// must exceed both 1e-13 of its diagonal entry (collinear columns) and
/// `floor[j]` (a variance at the rounding-noise level of the data). The
/// same test as the plain EM's.
pub(crate) fn cholesky_checked(a: &[f64], d: usize, floor: &[f64]) -> Option<Vec<f64>> {
    const REL_PIVOT: f64 = 1e-13;
    let mut l = vec![0.0; d * d];
    for j in 0..d {
        let ajj = a[j * d + j];
        if !(ajj.is_finite() && ajj > floor[j]) {
            return None;
        }
        let mut s = ajj;
        for p in 0..j {
            s -= l[j * d + p] * l[j * d + p];
        }
        if s.is_nan() || s <= REL_PIVOT * ajj {
            return None;
        }
        let ljj = s.sqrt();
        l[j * d + j] = ljj;
        for i in (j + 1)..d {
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= l[i * d + p] * l[j * d + p];
            }
            l[i * d + j] = s / ljj;
        }
    }
    Some(l)
}
