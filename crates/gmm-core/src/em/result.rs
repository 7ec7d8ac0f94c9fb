//! The result of an EM fit.

use crate::model::GaussianMixture;

/// The accessors every EM fit result has (plain and TP-GMM): the model
/// (of type `$model`, named `$what` in the docs) and how EM went. Used
/// inside the `impl` of a struct with fields `model`, `converged`,
/// `n_iter`, `trace` and `lower_bound`.
macro_rules! fit_result_accessors {
    ($model:ty, $what:literal) => {
        #[doc = concat!("The fitted ", $what, ".")]
        pub fn model(&self) -> &$model {
            &self.model
        }
        #[doc = concat!("The fitted ", $what, ", by value.")]
        pub fn into_model(self) -> $model {
            self.model
        }
        /// Whether the lower bound changed by less than `tol` before `max_iter`.
        pub fn converged(&self) -> bool {
            self.converged
        }
        /// Iterations (E-step + M-step) run (by the kept restart, when
        /// there were several).
        pub fn n_iter(&self) -> usize {
            self.n_iter
        }
        /// Mean log-likelihood of each iteration's E-step, in order (the
        /// kept restart's, when there were several).
        pub fn log_likelihood_trace(&self) -> &[f64] {
            &self.trace
        }
        /// The last entry of the trace: the mean log-likelihood of the
        /// parameters before the final M-step (scikit-learn's `lower_bound_`).
        pub fn lower_bound(&self) -> f64 {
            self.lower_bound
        }
    };
}
pub(crate) use fit_result_accessors;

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
    fit_result_accessors!(GaussianMixture, "mixture");
    /// Restarts (of `n_init`) that failed with a degenerate-case error and
    /// were skipped.
    pub fn failed_restarts(&self) -> usize {
        self.failed_restarts
    }
}
