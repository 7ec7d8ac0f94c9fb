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
use gmm_core::em::{FittedGmm, GmmParams, InitMethod};
use gmm_core::selection::{
    SelectionRow, selection_folds, selection_from_tasks, selection_task_with_fit,
};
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

/// One data set for [`fit_all`]: its rows, the demonstration of each row,
/// the number of demonstrations, and the column whose K equal bins start
/// EM.
#[derive(Debug, Clone, Copy)]
pub struct FitJob<'a> {
    /// The rows to fit.
    pub data: &'a DMatrix<f64>,
    /// The demonstration of each row.
    pub groups: &'a [usize],
    /// The number of demonstrations.
    pub n_demos: usize,
    /// The column binned for EM's start.
    pub bin_column: usize,
}

/// A job's sweep: its candidates, folds and the fold of each row.
struct Sweep {
    ks: Vec<usize>,
    folds: usize,
    row_fold: Vec<usize>,
}

/// One fit of the batch: a job, a candidate K, and a cross-validation fold
/// (`None`: the fit on all data, whose BIC the sweep reports and which is
/// the job's model when K is chosen).
type Task = (usize, usize, Option<usize>);

/// A task's value (a BIC or a held-out sum) and, for the fit on all data,
/// the fit.
type TaskResult = std::result::Result<(f64, Option<FittedGmm>), gmm_core::GmmError>;

/// Fits one GMM per job as [`fit_data`] does, every fit of every job's
/// sweep in one parallel batch on rayon's pool: no job or candidate waits
/// for another, and the fit on all data for the chosen K, already made by
/// the sweep, is the model (not fitted again). The result is the same bit
/// for bit as fitting the jobs one by one, on any thread count.
///
/// `on_candidate(job, k, is_final)` is called (from any thread, one call
/// at a time) when candidate `k` of `job` has all its fits, and once the
/// job's K is chosen.
///
/// # Errors
/// Fewer than 2 demonstrations in a job that sweeps, and the first fit
/// error in the order job, candidate, fold (the error a sequential sweep
/// reports).
pub fn fit_all(
    jobs: &[FitJob<'_>],
    cfg: &TrainConfig,
    on_candidate: &mut (dyn FnMut(usize, usize, bool) + Send),
) -> Result<Vec<DataFit>> {
    use rayon::prelude::*;
    use std::sync::Mutex;

    cfg.validate()?;
    let params = |j: &FitJob<'_>, k| {
        em_params(cfg, j.data, k).init(InitMethod::KBins {
            column: j.bin_column,
        })
    };
    let sweeps = jobs
        .iter()
        .map(|j| {
            let Some(k) = cfg.forced_k else {
                if j.n_demos < 2 {
                    return Err(ControlError::InvalidArgument {
                        name: "n_folds",
                        reason: format!(
                            "cross-validation over whole demonstrations needs at least 2 runs, there is {}; record more or force K (--k)",
                            j.n_demos
                        ),
                    });
                }
                let folds = cfg.n_folds.min(j.n_demos);
                let row_fold =
                    selection_folds(j.data, j.groups, &cfg.ks, folds, &params(j, cfg.ks[0]))?;
                return Ok(Sweep {
                    ks: cfg.ks.clone(),
                    folds,
                    row_fold,
                });
            };
            Ok(Sweep {
                ks: vec![k],
                folds: 0,
                row_fold: vec![0; j.data.nrows()],
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let tasks: Vec<Task> = sweeps
        .iter()
        .enumerate()
        .flat_map(|(j, s)| {
            s.ks.iter().flat_map(move |&k| {
                std::iter::once(None)
                    .chain((0..s.folds).map(Some))
                    .map(move |f| (j, k, f))
            })
        })
        .collect();
    // Fits still missing per (job, candidate), to report a candidate done.
    let left = Mutex::new((
        sweeps
            .iter()
            .map(|s| vec![s.folds + 1; s.ks.len()])
            .collect::<Vec<_>>(),
        on_candidate,
    ));
    // The costliest fits (the most components) first: the last fits to
    // start are then the short ones, and neither core waits long for the
    // other at the end of the batch. Each fit's value does not depend on
    // when it runs, and the values are put back in task order.
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(tasks[i].1));
    let mut done: Vec<(usize, TaskResult)> = order
        .par_iter()
        .map(|&i| {
            let (j, k, fold) = tasks[i];
            let (job, sweep) = (&jobs[j], &sweeps[j]);
            let p = params(job, k);
            let r = if cfg.forced_k.is_some() {
                p.fit(job.data).map(|f| (f64::NAN, Some(f)))
            } else {
                selection_task_with_fit(job.data, &sweep.row_fold, sweep.folds, &p, k, fold)
            };
            let mut guard = left.lock().unwrap_or_else(|e| e.into_inner());
            let (left, report) = &mut *guard;
            let c = sweep.ks.iter().position(|&c| c == k).expect("a candidate");
            left[j][c] -= 1;
            if left[j][c] == 0 && cfg.forced_k.is_none() {
                report(j, k, false);
            }
            (i, r)
        })
        .collect();
    done.sort_by_key(|(i, _)| *i);
    let mut results = done.into_iter().map(|(_, r)| r);
    let on_candidate = left.into_inner().unwrap_or_else(|e| e.into_inner()).1;
    let mut out = Vec::with_capacity(jobs.len());
    for (j, (job, sweep)) in jobs.iter().zip(&sweeps).enumerate() {
        let per_k = sweep.folds + 1;
        let mine: Vec<(f64, Option<FittedGmm>)> = results
            .by_ref()
            .take(sweep.ks.len() * per_k)
            .collect::<std::result::Result<_, gmm_core::GmmError>>(
        )?;
        let (chosen_k, selection) = if cfg.forced_k.is_some() {
            (sweep.ks[0], Vec::new())
        } else {
            let values: Vec<f64> = mine.iter().map(|(v, _)| *v).collect();
            let sel = selection_from_tasks(&sweep.ks, sweep.folds, job.data.nrows(), &values)?;
            (sel.chosen_k, sel.rows)
        };
        on_candidate(j, chosen_k, true);
        let at = sweep
            .ks
            .iter()
            .position(|&c| c == chosen_k)
            .expect("chosen among ks");
        let fit = mine
            .into_iter()
            .nth(at * per_k)
            .and_then(|(_, f)| f)
            .expect("the fit on all data of every candidate is kept");
        out.push(DataFit {
            chosen_k,
            forced: cfg.forced_k.is_some(),
            selection,
            reg_covar: cfg.reg_covar_rel * mean_column_variance(job.data),
            converged: fit.converged(),
            n_iter: fit.n_iter(),
            gmm: fit.into_model(),
        });
    }
    Ok(out)
}

/// Fits one GMM on `data` (rows labelled by demonstration in `groups`, `n`
/// demonstrations), with K chosen as the module docs say; EM starts from K
/// equal bins of column `bin_column`. `on_candidate(k, is_final)` is called
/// when each candidate's fits are done and once K is chosen
/// ([`fit_all`] with one job).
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
    on_candidate: &mut (dyn FnMut(usize, bool) + Send),
) -> Result<DataFit> {
    let job = FitJob {
        data,
        groups,
        n_demos: n,
        bin_column,
    };
    let mut fits = fit_all(&[job], cfg, &mut |_, k, is_final| on_candidate(k, is_final))?;
    Ok(fits.remove(0))
}

/// Fits one variable (see the module docs).
pub fn fit_variable(
    dataset: &Dataset,
    variable: Variable,
    cfg: &TrainConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<VariableFit> {
    Ok(train_variables(dataset, &[variable], cfg, progress)?.remove(0))
}

/// Fits all four variables, in the order of [`Variable::ALL`], their
/// sweeps in one parallel batch ([`fit_all`]).
pub fn train(
    dataset: &Dataset,
    cfg: &TrainConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Vec<VariableFit>> {
    train_variables(dataset, &Variable::ALL, cfg, progress)
}

fn train_variables(
    dataset: &Dataset,
    variables: &[Variable],
    cfg: &TrainConfig,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Vec<VariableFit>> {
    let data: Vec<DMatrix<f64>> = variables.iter().map(|&v| dataset.data(v)).collect();
    let groups = dataset.groups();
    let jobs: Vec<FitJob<'_>> = data
        .iter()
        .map(|d| FitJob {
            data: d,
            groups: &groups,
            n_demos: dataset.n_demos(),
            bin_column: 0,
        })
        .collect();
    let fits = fit_all(&jobs, cfg, &mut |j, k, is_final| {
        let variable = variables[j];
        progress(if is_final {
            Progress::Final { variable, k }
        } else {
            Progress::Candidate { variable, k }
        })
    })?;
    Ok(variables
        .iter()
        .zip(fits)
        .map(|(&variable, fit)| VariableFit { variable, fit })
        .collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use gmm_core::selection::select_n_components;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `demos` demonstrations of `per` rows each, [t, v]: v follows a curve
    /// of t with noise, differently per data set.
    fn job_data(seed: u64, demos: usize, per: usize) -> (DMatrix<f64>, Vec<usize>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = demos * per;
        let data = DMatrix::from_fn(n, 2, |i, j| {
            let t = (i % per) as f64 / per as f64;
            if j == 0 {
                t
            } else {
                (3.0 * t + seed as f64).sin() + 0.05 * (rng.random::<f64>() - 0.5)
            }
        });
        (data, (0..n).map(|i| i / per).collect())
    }

    /// The batch gives each job what the plain sweep and a final fit give
    /// (the path `fit_data` took before the batch), bit for bit, on one
    /// thread and on two, and reports each candidate once and each final K
    /// once.
    #[test]
    fn the_batch_equals_a_sweep_and_a_final_fit_per_job() {
        let cfg = TrainConfig {
            ks: vec![1, 2, 3],
            n_folds: 3,
            ..TrainConfig::default()
        };
        let sets = [job_data(1, 4, 60), job_data(2, 5, 50)];
        let jobs: Vec<FitJob<'_>> = sets
            .iter()
            .map(|(d, g)| FitJob {
                data: d,
                groups: g,
                n_demos: g[g.len() - 1] + 1,
                bin_column: 0,
            })
            .collect();
        let mut runs = Vec::new();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            let mut calls = Vec::new();
            let fits = pool
                .install(|| fit_all(&jobs, &cfg, &mut |j, k, f| calls.push((j, k, f))))
                .expect("fits");
            calls.sort_unstable();
            let mut want: Vec<(usize, usize, bool)> = (0..2)
                .flat_map(|j| cfg.ks.iter().map(move |&k| (j, k, false)))
                .chain(fits.iter().enumerate().map(|(j, f)| (j, f.chosen_k, true)))
                .collect();
            want.sort_unstable();
            assert_eq!(calls, want, "{threads} threads");
            runs.push(
                fits.iter()
                    .map(|f| format!("{:?} {:?} {}", f.gmm, f.selection, f.n_iter))
                    .collect::<Vec<_>>(),
            );
        }
        assert_eq!(runs[0], runs[1], "one thread and two");
        for (job, got) in jobs.iter().zip(&runs[0]) {
            let params = |k| em_params(&cfg, job.data, k);
            let sel =
                select_n_components(job.data, job.groups, &cfg.ks, 3, &params(1)).expect("sweep");
            let fit = params(sel.chosen_k).fit(job.data).expect("fit");
            let n_iter = fit.n_iter();
            let want = format!("{:?} {:?} {}", fit.into_model(), sel.rows, n_iter);
            assert_eq!(got, &want);
        }
    }

    #[test]
    fn a_forced_k_fits_once_per_job_and_one_demonstration_cannot_sweep() {
        let (data, groups) = job_data(3, 3, 40);
        let job = FitJob {
            data: &data,
            groups: &groups,
            n_demos: 3,
            bin_column: 0,
        };
        let forced = TrainConfig {
            forced_k: Some(2),
            ..TrainConfig::default()
        };
        let mut calls = Vec::new();
        let fits = fit_all(&[job, job], &forced, &mut |j, k, f| calls.push((j, k, f))).unwrap();
        assert_eq!(calls, [(0, 2, true), (1, 2, true)]);
        assert!(
            fits.iter()
                .all(|f| f.forced && f.selection.is_empty() && f.chosen_k == 2)
        );
        let one = FitJob { n_demos: 1, ..job };
        let e = fit_all(&[one], &TrainConfig::default(), &mut |_, _, _| {}).unwrap_err();
        assert!(e.to_string().contains("at least 2 runs"), "{e}");
    }
}
