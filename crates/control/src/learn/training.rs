//! Fitting one GMM per variable on [t, v] (docs/method.md §6–7), with K chosen by
//! cross-validation over whole demonstrations.
//!
//! Choices (also in the crate README, "Training"):
//! - For each variable v ∈ {x, θ, d_ro, d_rg} the data are [t, v] (N×(1+dim v)),
//!   full covariances, one GMM each, so GMR conditions v on t alone.
//! - K from `ks` (default 1..=12): for each K, the mean held-out
//!   log-likelihood over `n_folds` folds of whole demonstrations (default 5,
//!   or n when there are fewer runs) and the BIC of the fit on all data, by
//!   [`gmm_core::selection::select_n_components`]'s rules (the folds depend
//!   only on the seed). The K with the best held-out log-likelihood is kept
//!   (the smallest on a tie); `forced_k` skips the sweep.
//! - Initialisation: K equal time bins of column 0 (t), so components start
//!   ordered along the trajectory; EM is then deterministic given the data.
//! - reg_covar = 1e-6 × the mean variance of the data's columns: the columns
//!   are in s, m and rad with variances from ~1e-2 to ~1e1, so a fixed 1e-6
//!   would be a different relative floor per variable; scaled, it is a
//!   relative 1e-6 for every one (it only guards against singular
//!   covariances, e.g. d_rg near the goal, where all runs agree).
//! - tol 1e-4 on the mean log-likelihood, at most 500 iterations, one start.

use gmm_core::GaussianMixture;
use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::selection::{SelectionRow, select_n_components};
use nalgebra::DMatrix;

use crate::error::{ControlError, Result};
use crate::learn::dataset::{Dataset, Variable};

/// Parameters of the training.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// Candidate K (default 1..=12).
    pub ks: Vec<usize>,
    /// Force this K for every variable (no sweep).
    pub forced_k: Option<usize>,
    /// Cross-validation folds (default 5; capped at the number of runs).
    pub n_folds: usize,
    /// Seed of the folds and of EM (default 0).
    pub seed: u64,
    /// reg_covar relative to the mean column variance (default 1e-6).
    pub reg_covar_rel: f64,
    /// EM tolerance on the mean log-likelihood (default 1e-4).
    pub tol: f64,
    /// EM iteration limit (default 500).
    pub max_iter: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            ks: (1..=12).collect(),
            forced_k: None,
            n_folds: 5,
            seed: 0,
            reg_covar_rel: 1e-6,
            tol: 1e-4,
            max_iter: 500,
        }
    }
}

impl TrainConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(ControlError::InvalidArgument { name, reason });
        if self.forced_k.is_none() && self.ks.is_empty() {
            return bad("ks", "is empty; give candidate K such as 1..=12".into());
        }
        if self.ks.contains(&0) || self.forced_k == Some(0) {
            return bad("ks", "K = 0 is not a mixture; K must be >= 1".into());
        }
        if self.forced_k.is_none() && self.n_folds < 2 {
            return bad(
                "n_folds",
                format!("is {}; cross-validation needs at least 2", self.n_folds),
            );
        }
        if !(self.reg_covar_rel.is_finite() && self.reg_covar_rel >= 0.0) {
            return bad(
                "reg_covar_rel",
                format!("is {}; must be finite and >= 0", self.reg_covar_rel),
            );
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return bad("tol", format!("is {}; must be finite and >= 0", self.tol));
        }
        if self.max_iter == 0 {
            return bad("max_iter", "must be >= 1".into());
        }
        Ok(())
    }
}

/// The fitted GMM of one variable and how its K was chosen.
#[derive(Debug, Clone)]
pub struct VariableFit {
    /// The variable.
    pub variable: Variable,
    /// Its mixture over [t, v] and how K was chosen.
    pub fit: DataFit,
}

/// What [`train`] reports while it works.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Cross-validating candidate `k` of a variable.
    Candidate {
        /// The variable.
        variable: Variable,
        /// The candidate K.
        k: usize,
    },
    /// Fitting the chosen K.
    Final {
        /// The variable.
        variable: Variable,
        /// The chosen K.
        k: usize,
    },
}

pub(crate) fn mean_column_variance(data: &DMatrix<f64>) -> f64 {
    let n = data.nrows() as f64;
    let mut total = 0.0;
    for c in data.column_iter() {
        let m = c.sum() / n;
        total += c.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
    }
    total / data.ncols() as f64
}

/// EM parameters for `data` with `k` components.
pub fn em_params(cfg: &TrainConfig, data: &DMatrix<f64>, k: usize) -> GmmParams {
    GmmParams::new(k)
        .init(InitMethod::KBins { column: 0 })
        .reg_covar(cfg.reg_covar_rel * mean_column_variance(data))
        .tol(cfg.tol)
        .max_iter(cfg.max_iter)
        .seed(cfg.seed)
}

/// A GMM fitted on one data matrix by [`fit_data`], and how its K was chosen.
#[derive(Debug, Clone)]
pub struct DataFit {
    /// The mixture over the data's columns.
    pub gmm: GaussianMixture,
    /// The K of `gmm`.
    pub chosen_k: usize,
    /// Whether K was forced (then `selection` is empty).
    pub forced: bool,
    /// The sweep: K × (held-out log-likelihood, BIC).
    pub selection: Vec<SelectionRow>,
    /// The reg_covar used (absolute).
    pub reg_covar: f64,
    /// Whether the final EM fit converged within `max_iter`.
    pub converged: bool,
    /// Iterations of the final fit.
    pub n_iter: usize,
}

/// Fits one GMM on `data` (rows labelled by demonstration in `groups`, `n`
/// demonstrations), with K chosen as the module docs say; EM starts from K
/// equal bins of column `bin_column`. `on_candidate(k, is_final)` is called
/// before each candidate's cross-validation and before the final fit.
///
/// This is the one sweep behind every model of the bundle: the per-variable
/// [t, v] fits ([`fit_variable`], bins of t) and the time-free state model
/// (bins of the goal distance, [`crate::learn::state_data`]).
pub fn fit_data(
    data: &DMatrix<f64>,
    groups: &[usize],
    n: usize,
    bin_column: usize,
    cfg: &TrainConfig,
    on_candidate: &mut dyn FnMut(usize, bool),
) -> Result<DataFit> {
    cfg.validate()?;
    let params = |k| em_params(cfg, data, k).init(InitMethod::KBins { column: bin_column });
    let mut selection = Vec::new();
    let chosen_k = match cfg.forced_k {
        Some(k) => k,
        None => {
            if n < 2 {
                return Err(ControlError::InvalidArgument {
                    name: "n_folds",
                    reason: format!(
                        "cross-validation over whole demonstrations needs at least 2 runs, there is {n}; record more or force K (--k)"
                    ),
                });
            }
            let folds = cfg.n_folds.min(n);
            // One candidate at a time (the folds depend only on the seed and
            // the labels, so this equals one sweep) to report progress; a
            // candidate's fits (all data, then each fold) run in parallel
            // inside `select_n_components`.
            for &k in &cfg.ks {
                on_candidate(k, false);
                let sel = select_n_components(data, groups, &[k], folds, &params(k))?;
                selection.extend(sel.rows);
            }
            let mut best = 0;
            for (i, r) in selection.iter().enumerate() {
                if r.cv_loglik > selection[best].cv_loglik {
                    best = i;
                }
            }
            selection[best].k
        }
    };
    on_candidate(chosen_k, true);
    let reg_covar = cfg.reg_covar_rel * mean_column_variance(data);
    let fit = params(chosen_k).fit(data)?;
    Ok(DataFit {
        chosen_k,
        forced: cfg.forced_k.is_some(),
        selection,
        reg_covar,
        converged: fit.converged(),
        n_iter: fit.n_iter(),
        gmm: fit.into_model(),
    })
}

/// Fits one variable (see the module docs).
pub fn fit_variable(
    dataset: &Dataset,
    variable: Variable,
    cfg: &TrainConfig,
    progress: &mut dyn FnMut(Progress),
) -> Result<VariableFit> {
    let data = dataset.data(variable);
    let fit = fit_data(
        &data,
        &dataset.groups(),
        dataset.n_demos(),
        0,
        cfg,
        &mut |k, is_final| {
            progress(if is_final {
                Progress::Final { variable, k }
            } else {
                Progress::Candidate { variable, k }
            })
        },
    )?;
    Ok(VariableFit { variable, fit })
}

/// Fits all four variables, in the order of [`Variable::ALL`].
pub fn train(
    dataset: &Dataset,
    cfg: &TrainConfig,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<VariableFit>> {
    Variable::ALL
        .iter()
        .map(|&v| fit_variable(dataset, v, cfg, progress))
        .collect()
}

/// The selection table of one variable as text: K, held-out log-likelihood
/// per sample, BIC, with the chosen K marked `*`.
pub fn format_table(vf: &VariableFit) -> String {
    let fit = &vf.fit;
    let mut s = format!(
        "{} ({} dims + t): K = {}{}\n",
        vf.variable.name(),
        vf.variable.dim(),
        fit.chosen_k,
        if fit.forced { " (forced)" } else { "" }
    );
    if fit.selection.is_empty() {
        return s;
    }
    s.push_str("     K   cv loglik/sample           BIC\n");
    for r in &fit.selection {
        s.push_str(&format!(
            "  {} {:>3}   {:>16.4}  {:>12.1}\n",
            if r.k == fit.chosen_k { '*' } else { ' ' },
            r.k,
            r.cv_loglik,
            r.bic
        ));
    }
    s
}
