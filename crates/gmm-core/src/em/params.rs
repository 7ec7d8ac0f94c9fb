//! The parameters of an EM fit: a consuming builder whose values are
//! checked, naming the bad field, when [`GmmParams::fit`] runs.

use nalgebra::{DMatrix, DVector};

use crate::error::{GmmError, Result};
use crate::model::CovarianceType;

/// The builder setters of the parameters every EM fit has (plain and
/// TP-GMM): `tol`, `reg_covar` (documented by the given string, since what
/// it regularises differs) and `max_iter`. Used inside the `impl` of a
/// struct with fields of those names.
macro_rules! stopping_setters {
    ($reg_covar_doc:literal) => {
        /// Stop when the mean log-likelihood changes by less than this (≥ 0).
        pub fn tol(mut self, tol: f64) -> Self {
            self.tol = tol;
            self
        }
        #[doc = $reg_covar_doc]
        pub fn reg_covar(mut self, r: f64) -> Self {
            self.reg_covar = r;
            self
        }
        /// Maximum number of iterations (≥ 1).
        pub fn max_iter(mut self, m: usize) -> Self {
            self.max_iter = m;
            self
        }
    };
}
pub(crate) use stopping_setters;

/// How EM starts.
#[derive(Debug, Clone, PartialEq)]
pub enum InitMethod {
    /// k-means++ seeding (from the seed) refined by Lloyd's k-means; the
    /// components start from the clusters' weights, means and covariances
    /// (like scikit-learn's default `init_params="kmeans"`).
    KMeansPlusPlus,
    /// K equal-width bins of one column (e.g. time): the usual start for
    /// time-indexed demonstrations. Every bin must hold a sample.
    KBins {
        /// The column that is cut into bins.
        column: usize,
    },
    /// Random responsibilities, uniform and normalised per sample
    /// (scikit-learn's `init_params="random"`).
    Random,
    /// Start from these parameters (covariances, not precisions).
    Given {
        /// Mixing weights (length K, summing to 1).
        weights: DVector<f64>,
        /// K means of length D.
        means: Vec<DVector<f64>>,
        /// K covariances D×D (diagonal when fitting a diagonal model).
        covariances: Vec<DMatrix<f64>>,
    },
}

/// Parameters of an EM fit: a consuming builder, checked in [`GmmParams::fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct GmmParams {
    pub(super) n_components: usize,
    pub(super) covariance_type: CovarianceType,
    pub(super) tol: f64,
    pub(super) reg_covar: f64,
    pub(super) max_iter: usize,
    pub(super) n_init: usize,
    pub(super) init: InitMethod,
    pub(super) seed: u64,
}

impl GmmParams {
    /// `k` components; defaults as scikit-learn: full covariances,
    /// `tol = 1e-3`, `reg_covar = 1e-6`, `max_iter = 100`, `n_init = 1`,
    /// k-means++ init, seed 0.
    pub fn new(k: usize) -> Self {
        Self {
            n_components: k,
            covariance_type: CovarianceType::Full,
            tol: 1e-3,
            reg_covar: 1e-6,
            max_iter: 100,
            n_init: 1,
            init: InitMethod::KMeansPlusPlus,
            seed: 0,
        }
    }
    /// Full or diagonal covariances.
    pub fn covariance_type(mut self, t: CovarianceType) -> Self {
        self.covariance_type = t;
        self
    }
    stopping_setters!("Added to every covariance diagonal in the M-step (≥ 0).");
    /// Number of restarts; the one with the best lower bound is kept (≥ 1).
    pub fn n_init(mut self, n: usize) -> Self {
        self.n_init = n;
        self
    }
    /// Initialisation method.
    pub fn init(mut self, init: InitMethod) -> Self {
        self.init = init;
        self
    }
    /// Seed of every random choice (same seed → bit-identical model).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// The number of components K.
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// Same parameters with another number of components.
    pub fn with_n_components(mut self, k: usize) -> Self {
        self.n_components = k;
        self
    }
    /// The seed.
    pub fn get_seed(&self) -> u64 {
        self.seed
    }
    /// The initialisation method.
    pub fn get_init(&self) -> &InitMethod {
        &self.init
    }

    pub(super) fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(GmmError::InvalidParameter { name, reason });
        if self.n_components == 0 {
            return bad("n_components", "must be at least 1".into());
        }
        check_stopping(self.tol, self.reg_covar, self.max_iter)?;
        if self.n_init == 0 {
            return bad("n_init", "must be at least 1".into());
        }
        Ok(())
    }
}

/// Checks the parameters every EM fit has (plain and TP-GMM), in this
/// order: `tol` and `reg_covar` finite and ≥ 0, `max_iter` ≥ 1.
pub(crate) fn check_stopping(tol: f64, reg_covar: f64, max_iter: usize) -> Result<()> {
    let bad = |name, reason: String| Err(GmmError::InvalidParameter { name, reason });
    if !(tol.is_finite() && tol >= 0.0) {
        return bad("tol", format!("is {tol}; must be finite and ≥ 0"));
    }
    if !(reg_covar.is_finite() && reg_covar >= 0.0) {
        return bad(
            "reg_covar",
            format!("is {reg_covar}; must be finite and ≥ 0 (e.g. 1e-6)"),
        );
    }
    if max_iter == 0 {
        return bad("max_iter", "must be at least 1".into());
    }
    Ok(())
}
