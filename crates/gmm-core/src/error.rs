//! The one error type of gmm-core. Every message says what is wrong and,
//! where there is one, how to fix it.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong in gmm-core.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GmmError {
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name, as the user spelled it.
        name: &'static str,
        /// What is wrong with it and what would be valid.
        reason: String,
    },
    /// An argument contains NaN or an infinity.
    #[error(
        "{what} contains {value} at row {row}, column {col}: remove or impute non-finite values"
    )]
    NonFinite {
        /// The argument, as the user spelled it (e.g. `data`, `x_in`).
        what: &'static str,
        /// Row (sample) index.
        row: usize,
        /// Column (feature) index.
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// Array shapes do not agree.
    #[error("shape mismatch in {what}: expected {expected}, got {got}")]
    ShapeMismatch {
        /// Which argument or quantity.
        what: String,
        /// The expected size or shape.
        expected: String,
        /// The size or shape that was given.
        got: String,
    },
    /// Not enough samples for the requested model.
    #[error(
        "{n_samples} samples are fewer than n_components = {n_components}: give more data or fewer components"
    )]
    TooFewSamples {
        /// Rows given.
        n_samples: usize,
        /// Components requested.
        n_components: usize,
    },
    /// A covariance matrix is not positive definite.
    #[error(
        "covariance of component {component} is not positive definite{context}: increase reg_covar (e.g. 1e-6) or check for constant or duplicated columns"
    )]
    NotPositiveDefinite {
        /// Component index.
        component: usize,
        /// Where it happened (e.g. " after EM iteration 3").
        context: String,
    },
    /// A component lost (numerically) all its responsibility mass during EM.
    #[error(
        "component {component} lost all its mass (n_k = {mass:e}) in EM iteration {iteration}: use fewer components, another init or seed, or more data"
    )]
    EmptyComponent {
        /// Component index.
        component: usize,
        /// 1-based EM iteration whose E-step emptied it.
        iteration: usize,
        /// Its summed responsibility n_k.
        mass: f64,
    },
    /// A computation left the range of finite floating-point numbers.
    #[error("numerical failure: {reason}")]
    Numerical {
        /// What overflowed or underflowed and what to do about it.
        reason: String,
    },
    /// A fit inside the model-selection sweep failed.
    #[error("select_n_components: fit with k = {k}{fold} failed: {source}")]
    Selection {
        /// The number of components being tried.
        k: usize,
        /// Which fit: empty for the fit on all data, " (cross-validation fold f)" otherwise.
        fold: String,
        /// The error of that fit.
        source: Box<GmmError>,
    },
    /// A model file could not be read or is invalid.
    #[error("model file {}: {reason}", path.display())]
    ModelFile {
        /// The file's path (or what stands for it, e.g. `<string>`).
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A linear system has no unique solution (e.g. the total weight of a
    /// fusion is singular).
    #[error("{what} is singular: {hint}")]
    Singular {
        /// Which matrix or system.
        what: String,
        /// Why it happens and how to avoid it.
        hint: String,
    },
}

/// Result alias of gmm-core.
pub type Result<T> = std::result::Result<T, GmmError>;
