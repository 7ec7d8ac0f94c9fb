//! Gaussian mixture models for learning from demonstration.
//!
//! The math of gmrnav (see `docs/method.md` §4–9): EM for Gaussian
//! mixtures, choosing the number of components, Gaussian mixture regression
//! (GMR), task-parameterised mixtures (TP-GMM), the covariance-weighted
//! tracking solve, dynamic time warping and
//! trajectory preprocessing. Built on nalgebra only: no IO beyond the model
//! file, no Python.
//!
//! Conventions: a data set is a `DMatrix<f64>` of shape (n_samples,
//! n_features), one sample per row, as in scikit-learn.
//!
//! # Where things live
//! - [`em`]: fitting, from the parameters ([`em::GmmParams`]) through the
//!   EM loop to the result ([`em::FittedGmm`]).
//! - `kernel` (crate-private): the per-sample numeric passes that EM, the
//!   queries and GMR's batch of means share.
//! - `checks` (crate-private): every input check of shape and
//!   finiteness, so that one mistake gives one error everywhere.
//! - [`tpgmm`]: the task-parameterised GMM (frames, tensor EM, the product
//!   of the frames' GMR Gaussians), its own types beside [`GaussianMixture`].
//!
//! [`GaussianMixture`] is one type with its `impl` blocks by topic:
//! - [`model`]: construction ([`GaussianMixture::from_params`], which
//!   validates) and the read-only accessors;
//! - [`queries`]: `score_samples`, `score`, `predict_proba`, `predict`,
//!   `sample`, `bic`, `aic`;
//! - [`gmr`]: `condition`, the conditional mixture (with [`gmr::Gmr`] for
//!   repeated regression);
//! - [`model_file`]: `to_json`, `from_json`, `save`, `load`.

mod checks;
pub mod dtw;
pub mod em;
pub mod error;
pub mod gmr;
mod kernel;
pub mod model;
pub mod model_file;
pub mod queries;
pub mod selection;
pub mod tpgmm;
pub mod tracking;
pub mod trajectory;

pub use error::GmmError;
pub use model::{CovarianceType, GaussianMixture};
