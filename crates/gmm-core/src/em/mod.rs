//! Expectation–maximisation for Gaussian mixtures (docs/method.md §6).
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
//!
//! [`GmmError::EmptyComponent`]: crate::GmmError::EmptyComponent
//! [`GmmError::NotPositiveDefinite`]: crate::GmmError::NotPositiveDefinite
//!
//! # Layout
//! - `params.rs`: [`GmmParams`] (the consuming builder and its
//!   validation) and [`InitMethod`];
//! - `fit.rs`: [`GmmParams::fit`], the EM loop and the M-step;
//! - `init.rs`: the initial parameters of each method;
//! - `result.rs`: [`FittedGmm`], the fitted model and how EM went;
//! - `bench.rs`: [`bench`](mod@bench), entry points into the fast pass's bodies and
//!   steps for the benchmarks (x86-64).
//!
//! The per-sample passes (E-step and M-step statistics) are in
//! the crate-private `kernel` module.

#[cfg(target_arch = "x86_64")]
pub mod bench;
pub(crate) mod fit;
pub(crate) mod init;
pub(crate) mod params;
pub(crate) mod result;

pub use fit::MIN_COMPONENT_MASS;
pub use params::{GmmParams, InitMethod};
pub use result::FittedGmm;
