//! The covariance-weighted tracking solve (docs/method.md §9, paper eqs. 16–22).
//!
//! Several Gaussian estimates v̂_i (precision W_i = Σ_i⁻¹) each describe a
//! quantity v_i tied to the unknown x by an affine constraint. Maximising
//! the imitation metric P = −Σ_i (v_i − v̂_i)ᵀ W_i (v_i − v̂_i) subject to the
//! constraints has the closed form x* = (Σ W̃_i)⁻¹ Σ W̃_i m_i, where W̃_i and m_i
//! are the estimate mapped through its constraint.
//!
//! [`ConstrainedFusion`] is the generic form; [`TrackingSolve`] is the
//! paper's instance for the planar position x with the goal term
//! d_rg = o − x and the obstacle term d_ro = p_k − x.
//!
//! ```
//! use gmm_core::tracking::{TrackingSolve, TrackingState, TrackingTargets};
//! use nalgebra::Matrix2;
//!
//! let solve = TrackingSolve::new(0.05)?;
//! let state = TrackingState { x_k: [1.0, 1.0], theta_k: 0.0, goal: [6.0, 3.0], obstacle_point: None };
//! let targets = TrackingTargets {
//!     x_hat: [1.1, 1.0], w_x: Matrix2::identity(), theta_hat: 0.1,
//!     d_rg_hat: [4.9, 2.0], w_rg: Matrix2::identity(),
//!     d_ro_hat: [0.0, 0.0], w_ro: Matrix2::zeros(),
//! };
//! let s = solve.solve(&state, &targets)?;
//! assert!((s.x_star[0] - 1.1).abs() < 1e-12 && (s.x_star[1] - 1.0).abs() < 1e-12);
//! # Ok::<(), gmm_core::GmmError>(())
//! ```

use base::angle::wrap_angle;
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

use crate::checks;
use crate::error::{GmmError, Result};

/// Relative tolerance on the symmetry of a precision matrix.
const SYMMETRY_TOL: f64 = 1e-9;
/// A total weight whose reciprocal condition number is below this is
/// treated as singular: x* would be dominated by rounding.
const SINGULAR_RCOND: f64 = 1e-12;

/// A Gaussian estimate of a quantity: its mean and its precision (inverse
/// covariance, the weight W of docs/method.md §9, eq. 23).
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianEstimate {
    /// Mean (length n).
    pub mean: DVector<f64>,
    /// Precision W = Σ⁻¹ (n×n, symmetric positive semi-definite; a zero
    /// direction means "no information").
    pub precision: DMatrix<f64>,
}

impl GaussianEstimate {
    /// Checks and wraps a mean and a precision: shapes agree, values are
    /// finite, the precision is symmetric and positive semi-definite.
    pub fn new(mean: DVector<f64>, precision: DMatrix<f64>) -> Result<Self> {
        let e = Self { mean, precision };
        e.validate("estimate")?;
        Ok(e)
    }

    /// An estimate from a mean and a covariance (e.g. a GMR prediction); the
    /// covariance must be positive definite.
    pub fn from_covariance(mean: DVector<f64>, covariance: &DMatrix<f64>) -> Result<Self> {
        checks::square("covariance", covariance, mean.len())?;
        checks::matrix("covariance", covariance)?;
        let chol = covariance
            .clone()
            .cholesky()
            .ok_or_else(|| GmmError::InvalidParameter {
                name: "covariance",
                reason: "not positive definite, so it has no precision; regularise it (add a small multiple of I)".into(),
            })?;
        Self::new(mean, chol.inverse())
    }

    fn validate(&self, what: &'static str) -> Result<()> {
        let n = self.mean.len();
        if n == 0 {
            return Err(GmmError::InvalidParameter {
                name: what,
                reason: "the mean is empty".into(),
            });
        }
        checks::finite(what, self.mean.as_slice())?;
        checks::square(what, &self.precision, n)?;
        checks::matrix(what, &self.precision)?;
        check_symmetric(what, &self.precision)?;
        // Fast path: a Cholesky factor exists exactly when the matrix is
        // positive definite, the usual case; only a semi-definite or
        // indefinite one needs the eigenvalues.
        if self.precision.clone().cholesky().is_some() {
            return Ok(());
        }
        let eig = self.precision.clone().symmetric_eigenvalues();
        let scale = self.precision.amax();
        if let Some(l) = eig.iter().find(|l| **l < -SYMMETRY_TOL * scale) {
            return Err(GmmError::InvalidParameter {
                name: what,
                reason: format!(
                    "precision has a negative eigenvalue {l}; a weight must be positive semi-definite"
                ),
            });
        }
        Ok(())
    }
}

/// Fusion of Gaussian estimates tied to one unknown x (dimension n) by
/// affine constraints: accumulates Σ W̃_i and Σ W̃_i m_i, then solves.
///
/// Each term enters the metric as (v_i − v̂_i)ᵀ W_i (v_i − v̂_i); with the
/// constraint written as v_i = C_i x + c_i this contributes
/// W̃_i = C_iᵀ W_i C_i and W̃_i m_i = C_iᵀ W_i (v̂_i − c_i). The constraint
/// x = A_i v_i + b_i of docs/method.md §9 is the case C_i = A_i⁻¹, c_i = −A_i⁻¹ b_i,
/// i.e. W̃_i = A_i⁻ᵀ W_i A_i⁻¹ and m_i = A_i v̂_i + b_i.
#[derive(Debug, Clone)]
pub struct ConstrainedFusion {
    weight: DMatrix<f64>,
    rhs: DVector<f64>,
    n_terms: usize,
}

/// One term of [`fuse`]: an estimate of v with the constraint x = a v + b.
#[derive(Debug, Clone)]
pub struct AffineTerm {
    /// The estimate of v.
    pub estimate: GaussianEstimate,
    /// A (n×n, invertible).
    pub a: DMatrix<f64>,
    /// b (length n).
    pub b: DVector<f64>,
}

impl ConstrainedFusion {
    /// An empty fusion for an unknown of dimension `dim` ≥ 1.
    pub fn new(dim: usize) -> Result<Self> {
        if dim == 0 {
            return Err(GmmError::InvalidParameter {
                name: "dim",
                reason: "the fused quantity needs at least one dimension".into(),
            });
        }
        Ok(Self {
            weight: DMatrix::zeros(dim, dim),
            rhs: DVector::zeros(dim),
            n_terms: 0,
        })
    }

    /// Dimension of the unknown x.
    pub fn dim(&self) -> usize {
        self.rhs.len()
    }

    /// Number of terms added so far.
    pub fn n_terms(&self) -> usize {
        self.n_terms
    }

    /// Adds an estimate of x itself (the constraint x = v).
    pub fn add_direct(&mut self, estimate: &GaussianEstimate) -> Result<&mut Self> {
        let n = self.dim();
        self.add_observation(estimate, &DMatrix::identity(n, n), &DVector::zeros(n))
    }

    /// Adds an estimate of v tied to x by x = `a` v + `b` (`a` square and
    /// invertible).
    pub fn add_affine(
        &mut self,
        estimate: &GaussianEstimate,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
    ) -> Result<&mut Self> {
        let n = self.dim();
        checks::square("a", a, n)?;
        checks::matrix("a", a)?;
        checks::len("b", b.len(), n)?;
        checks::finite("b", b.as_slice())?;
        let a_inv = a.clone().try_inverse().ok_or_else(|| GmmError::Singular {
            what: "constraint matrix `a`".into(),
            hint:
                "x = a v + b must determine v from x; for a non-invertible map use add_observation"
                    .into(),
        })?;
        let c0 = -(&a_inv * b);
        self.add_observation(estimate, &a_inv, &c0)
    }

    /// Adds an estimate of v (dimension m) tied to x by v = `c` x + `c0`
    /// (`c` is m×n, any rank). This is the most general form: a term that
    /// observes only part of x is fine as long as the terms together
    /// constrain every direction.
    pub fn add_observation(
        &mut self,
        estimate: &GaussianEstimate,
        c: &DMatrix<f64>,
        c0: &DVector<f64>,
    ) -> Result<&mut Self> {
        estimate.validate("estimate")?;
        let (m, n) = (estimate.mean.len(), self.dim());
        if c.nrows() != m || c.ncols() != n {
            return Err(GmmError::ShapeMismatch {
                what: "constraint matrix `c`".into(),
                expected: format!("{m}x{n} (estimate dimension x fused dimension)"),
                got: format!("{}x{}", c.nrows(), c.ncols()),
            });
        }
        checks::matrix("c", c)?;
        checks::len("c0", c0.len(), m)?;
        checks::finite("c0", c0.as_slice())?;
        let wc = &estimate.precision * c;
        self.weight += c.tr_mul(&wc);
        self.rhs += wc.tr_mul(&(&estimate.mean - c0));
        self.n_terms += 1;
        Ok(self)
    }

    /// The fused estimate: mean x* = (Σ W̃_i)⁻¹ Σ W̃_i m_i and precision
    /// Σ W̃_i. Errors when the total weight is singular (some direction of x
    /// is constrained by no term).
    pub fn solve(&self) -> Result<GaussianEstimate> {
        let mut w = self.weight.clone();
        symmetrise(&mut w);
        let chol = w.clone().cholesky().ok_or_else(singular_total)?;
        let diag = chol.l_dirty().diagonal();
        let (lo, hi) = diag.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
        if !lo.is_finite() || lo <= 0.0 || (lo / hi).powi(2) < SINGULAR_RCOND {
            return Err(singular_total());
        }
        let mean = chol.solve(&self.rhs);
        Ok(GaussianEstimate { mean, precision: w })
    }
}

/// Fuses `terms` (each an estimate of v_i with x = A_i v_i + b_i) into x*.
/// See [`ConstrainedFusion`].
pub fn fuse(terms: &[AffineTerm]) -> Result<GaussianEstimate> {
    let first = terms.first().ok_or_else(|| GmmError::InvalidParameter {
        name: "terms",
        reason: "nothing to fuse: give at least one estimate".into(),
    })?;
    let mut f = ConstrainedFusion::new(first.b.len())?;
    for t in terms {
        f.add_affine(&t.estimate, &t.a, &t.b)?;
    }
    f.solve()
}

fn singular_total() -> GmmError {
    GmmError::Singular {
        what: "total weight Σ W_i of the fusion".into(),
        hint: "no estimate constrains some direction of x; add a term (e.g. a direct estimate of x) or check the precisions".into(),
    }
}

/// The paper's solve (docs/method.md §9) for a planar robot, with a fixed control
/// period. Cheap: a handful of 2×2 operations, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingSolve {
    dt: f64,
}

/// The measured state at control step k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingState {
    /// Position x_k (world frame, m).
    pub x_k: [f64; 2],
    /// Heading θ_k (rad).
    pub theta_k: f64,
    /// Goal o (world frame, m).
    pub goal: [f64; 2],
    /// Closest obstacle point p_k = x_k + d_ro (world frame), `None` when
    /// the sensor sees nothing; the obstacle term is then dropped.
    pub obstacle_point: Option<[f64; 2]>,
}

/// The GMR targets at t_{k+1}: desired means and weights W = Σ̂⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingTargets {
    /// x̂: desired position.
    pub x_hat: [f64; 2],
    /// W_x.
    pub w_x: Matrix2<f64>,
    /// θ̂: desired heading (may be unwrapped; the solve wraps the error).
    pub theta_hat: f64,
    /// d̂_rg: desired robot→goal vector.
    pub d_rg_hat: [f64; 2],
    /// W_rg.
    pub w_rg: Matrix2<f64>,
    /// d̂_ro: desired robot→obstacle vector (ignored without an obstacle).
    pub d_ro_hat: [f64; 2],
    /// W_ro (ignored without an obstacle).
    pub w_ro: Matrix2<f64>,
}

/// Result of [`TrackingSolve::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingSolution {
    /// x* = (W_x + W_rg + W_ro)⁻¹ [W_x x̂ + W_rg (o − d̂_rg) + W_ro (p_k − d̂_ro)].
    pub x_star: [f64; 2],
    /// ẋ* = (x* − x_k)/Δt (world frame, m/s).
    pub x_dot: [f64; 2],
    /// θ̇* = wrap(θ̂ − θ_k)/Δt (rad/s), wrap to (−π, π].
    pub theta_dot: f64,
    /// Total weight W_x + W_rg (+ W_ro): the precision of x*.
    pub total_weight: Matrix2<f64>,
}

impl TrackingSolve {
    /// A solve with control period `dt` (s, finite and > 0).
    pub fn new(dt: f64) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(GmmError::InvalidParameter {
                name: "dt",
                reason: format!(
                    "control period is {dt}; it must be finite and positive (e.g. 0.05 s at 20 Hz)"
                ),
            });
        }
        Ok(Self { dt })
    }

    /// The control period Δt.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Solves for x*, ẋ* and θ̇*. Errors on a non-finite input, a weight
    /// that is not symmetric positive semi-definite, or a singular total
    /// weight.
    pub fn solve(
        &self,
        state: &TrackingState,
        targets: &TrackingTargets,
    ) -> Result<TrackingSolution> {
        checks::finite("x_k", &state.x_k)?;
        checks::finite("theta_k", &[state.theta_k])?;
        checks::finite("goal", &state.goal)?;
        checks::finite("x_hat", &targets.x_hat)?;
        checks::finite("theta_hat", &[targets.theta_hat])?;
        checks::finite("d_rg_hat", &targets.d_rg_hat)?;
        check_weight2("w_x", &targets.w_x)?;
        check_weight2("w_rg", &targets.w_rg)?;
        let v = |a: [f64; 2]| Vector2::new(a[0], a[1]);
        let mut w = targets.w_x + targets.w_rg;
        let mut rhs =
            targets.w_x * v(targets.x_hat) + targets.w_rg * (v(state.goal) - v(targets.d_rg_hat));
        if let Some(p) = state.obstacle_point {
            checks::finite("obstacle_point", &p)?;
            checks::finite("d_ro_hat", &targets.d_ro_hat)?;
            check_weight2("w_ro", &targets.w_ro)?;
            w += targets.w_ro;
            rhs += targets.w_ro * (v(p) - v(targets.d_ro_hat));
        }
        // W is symmetric PSD: it is singular exactly when its determinant
        // vanishes relative to its scale.
        let sym = 0.5 * (w[(0, 1)] + w[(1, 0)]);
        let det = w[(0, 0)] * w[(1, 1)] - sym * sym;
        let scale = w[(0, 0)] + w[(1, 1)];
        if !(det.is_finite() && scale.is_finite())
            || scale <= 0.0
            || det <= SINGULAR_RCOND * scale * scale
        {
            return Err(singular_total());
        }
        let x = Vector2::new(
            (w[(1, 1)] * rhs[0] - sym * rhs[1]) / det,
            (w[(0, 0)] * rhs[1] - sym * rhs[0]) / det,
        );
        let x_star = [x[0], x[1]];
        let x_dot = [
            (x_star[0] - state.x_k[0]) / self.dt,
            (x_star[1] - state.x_k[1]) / self.dt,
        ];
        let theta_dot = wrap_angle(targets.theta_hat - state.theta_k) / self.dt;
        Ok(TrackingSolution {
            x_star,
            x_dot,
            theta_dot,
            total_weight: Matrix2::new(w[(0, 0)], sym, sym, w[(1, 1)]),
        })
    }
}

/// The precision of a 2×2 covariance (e.g. a GMR prediction's block), for
/// [`TrackingTargets`]. Errors when it is not positive definite.
pub fn weight_from_covariance(covariance: &Matrix2<f64>) -> Result<Matrix2<f64>> {
    checks::finite_in("covariance", covariance.as_slice(), 2)?;
    let chol = covariance.cholesky().ok_or_else(|| GmmError::InvalidParameter {
        name: "covariance",
        reason: "not positive definite, so it has no precision; regularise it (add a small multiple of I)".into(),
    })?;
    Ok(chol.inverse())
}

fn check_weight2(name: &'static str, w: &Matrix2<f64>) -> Result<()> {
    checks::finite_in(name, w.as_slice(), 2)?;
    let scale = w.amax();
    if (w[(0, 1)] - w[(1, 0)]).abs() > SYMMETRY_TOL * scale {
        return Err(GmmError::InvalidParameter {
            name,
            reason: "weight matrix is not symmetric".into(),
        });
    }
    let det = w[(0, 0)] * w[(1, 1)] - w[(0, 1)] * w[(1, 0)];
    if w[(0, 0)] < 0.0 || w[(1, 1)] < 0.0 || det < -SYMMETRY_TOL * scale * scale {
        return Err(GmmError::InvalidParameter {
            name,
            reason: "weight matrix is not positive semi-definite; use the inverse of a covariance"
                .into(),
        });
    }
    Ok(())
}

fn symmetrise(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

fn check_symmetric(name: &'static str, m: &DMatrix<f64>) -> Result<()> {
    let scale = m.amax();
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            if (m[(i, j)] - m[(j, i)]).abs() > SYMMETRY_TOL * scale {
                return Err(GmmError::InvalidParameter {
                    name,
                    reason: format!("precision is not symmetric at ({i}, {j})"),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn equal_weights_average_the_targets() {
        let s = TrackingSolve::new(0.1).unwrap();
        let state = TrackingState {
            x_k: [0.0, 0.0],
            theta_k: 3.0,
            goal: [4.0, 0.0],
            obstacle_point: Some([1.0, 1.0]),
        };
        let t = TrackingTargets {
            x_hat: [0.3, 0.0],
            w_x: Matrix2::identity(),
            theta_hat: -3.0,
            d_rg_hat: [3.6, 0.0], // goal term says x = (0.4, 0)
            w_rg: Matrix2::identity(),
            d_ro_hat: [0.5, 1.3], // obstacle term says x = (0.5, −0.3)
            w_ro: Matrix2::identity(),
        };
        let r = s.solve(&state, &t).unwrap();
        assert!((r.x_star[0] - 0.4).abs() < 1e-15 && (r.x_star[1] + 0.1).abs() < 1e-15);
        assert!((r.x_dot[0] - 4.0).abs() < 1e-12 && (r.x_dot[1] + 1.0).abs() < 1e-12);
        // −3 − 3 = −6 wraps to 2π − 6.
        assert!((r.theta_dot - (2.0 * PI - 6.0) / 0.1).abs() < 1e-12);
    }
}
