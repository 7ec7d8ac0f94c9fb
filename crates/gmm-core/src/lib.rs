//! Gaussian mixture models for learning from demonstration.
//!
//! The math of gmrnav (see `METHOD.md` §5–8 of the design): EM for Gaussian
//! mixtures, choosing the number of components, Gaussian mixture regression
//! (GMR), the covariance-weighted tracking solve, dynamic time warping and
//! trajectory preprocessing. Built on nalgebra only: no IO beyond the model
//! file, no Python.
//!
//! Conventions: a data set is a `DMatrix<f64>` of shape (n_samples,
//! n_features), one sample per row, as in scikit-learn.

mod checks;
pub mod dtw;
pub mod em;
pub mod error;
pub mod gmr;
pub mod model;
pub mod model_file;
pub mod queries;
pub mod selection;
pub mod tpgmm;
pub mod tracking;
pub mod trajectory;

pub use error::GmmError;
pub use model::{CovarianceType, GaussianMixture};
