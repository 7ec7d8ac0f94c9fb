//! The result of an EM fit.

use crate::model::GaussianMixture;

/// The result of [`super::GmmParams::fit`]: the model and how EM went.
#[derive(Debug, Clone)]
pub struct FittedGmm {
    pub(super) model: GaussianMixture,
    pub(super) converged: bool,
    pub(super) n_iter: usize,
    pub(super) trace: Vec<f64>,
    pub(super) lower_bound: f64,
    pub(super) failed_restarts: usize,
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
