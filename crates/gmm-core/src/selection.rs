//! Choosing the number of components K (paper §5.1): for each candidate
//! K, the BIC of a fit on all the data and the k-fold cross-validated
//! held-out log-likelihood, with folds made of whole demonstrations
//! (a group label per row), so that held-out data are never neighbours in
//! time of training data.

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::checks;
use crate::em::{FittedGmm, GmmParams};
use crate::error::{GmmError, Result};

/// One candidate K of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SelectionRow {
    /// Number of components.
    pub k: usize,
    /// BIC of the fit on all data (lower is better).
    pub bic: f64,
    /// Mean held-out log-likelihood per sample over the folds (higher is better).
    pub cv_loglik: f64,
}

/// The result of [`select_n_components`].
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// One row per candidate, in the order of `ks`.
    pub rows: Vec<SelectionRow>,
    /// The K with the best `cv_loglik` (the smallest such K on a tie).
    pub chosen_k: usize,
}

/// Fold of each distinct group: the sorted distinct labels are shuffled
/// with `seed` and dealt round-robin, so folds differ in size by at most
/// one group and the assignment depends only on the seed and the labels.
fn group_folds(groups: &[usize], n_folds: usize, seed: u64) -> Vec<(usize, usize)> {
    let mut labels: Vec<usize> = groups.to_vec();
    labels.sort_unstable();
    labels.dedup();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    labels.shuffle(&mut rng);
    let mut folds: Vec<(usize, usize)> = labels
        .into_iter()
        .enumerate()
        .map(|(i, g)| (g, i % n_folds))
        .collect();
    folds.sort_unstable();
    folds
}

fn rows_of(data: &DMatrix<f64>, rows: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), data.ncols(), |i, j| data[(rows[i], j)])
}

/// Sweeps `ks`: for each k, fits `params` (with k components) on all data
/// for the BIC, and on each training split of `n_folds` group folds for
/// the held-out log-likelihood. `groups[i]` is the demonstration of row i.
///
/// It is [`selection_folds`], then [`selection_task`] for each k (the fit
/// on all data, then each fold; the tasks run in parallel on rayon's pool,
/// the result is the same for any thread count), then [`selection_from_tasks`]:
/// the tasks can run anywhere (Python's `gmrnav.scale` sends them to Ray)
/// and give this result bit for bit.
///
/// Errors: `groups` not one label per row, empty `ks`, `n_folds < 2`,
/// more folds than distinct groups, a `Given` initialisation (it fixes
/// K), and any fit's error (wrapped in [`GmmError::Selection`] naming k
/// and the fold).
pub fn select_n_components(
    data: &DMatrix<f64>,
    groups: &[usize],
    ks: &[usize],
    n_folds: usize,
    params: &GmmParams,
) -> Result<Selection> {
    let row_fold = selection_folds(data, groups, ks, n_folds, params)?;
    // The fits are independent: they run on rayon's pool, each task's value
    // is the one it would have alone, and they are summed in the fixed order
    // below, so the result does not depend on the thread count. A sweep's
    // data are typically a few thousand rows (one EM chunk), so this is
    // where a sweep finds its parallelism.
    let tasks: Vec<(usize, Option<usize>)> = ks
        .iter()
        .flat_map(|&k| {
            std::iter::once(None)
                .chain((0..n_folds).map(Some))
                .map(move |f| (k, f))
        })
        .collect();
    let results: Vec<Result<f64>> = tasks
        .par_iter()
        .map(|&(k, fold)| selection_task(data, &row_fold, n_folds, params, k, fold))
        .collect();
    // The first error in the sweep's order, as a sequential sweep reports it.
    let values = results.into_iter().collect::<Result<Vec<f64>>>()?;
    selection_from_tasks(ks, n_folds, data.nrows(), &values)
}

/// The checks of [`select_n_components`], and the fold of each row (folds
/// of whole groups, dealt from `params`' seed).
///
/// # Errors
/// As [`select_n_components`]'s, but for the fits'.
pub fn selection_folds(
    data: &DMatrix<f64>,
    groups: &[usize],
    ks: &[usize],
    n_folds: usize,
    params: &GmmParams,
) -> Result<Vec<usize>> {
    checks::count(
        "groups labels (one demonstration label per data row)",
        groups.len(),
        data.nrows(),
    )?;
    if ks.is_empty() {
        return Err(GmmError::InvalidParameter {
            name: "ks",
            reason: "is empty; give the candidate numbers of components".into(),
        });
    }
    if n_folds < 2 {
        return Err(GmmError::InvalidParameter {
            name: "n_folds",
            reason: format!("is {n_folds}; cross-validation needs at least 2 folds"),
        });
    }
    if matches!(params.get_init(), crate::em::InitMethod::Given { .. }) {
        return Err(GmmError::InvalidParameter {
            name: "params",
            reason:
                "a Given initialisation fixes K; use KMeansPlusPlus, KBins or Random for a sweep"
                    .into(),
        });
    }
    let folds = group_folds(groups, n_folds, params.get_seed());
    if folds.len() < n_folds {
        return Err(GmmError::InvalidParameter {
            name: "n_folds",
            reason: format!(
                "is {n_folds} but there are only {} distinct groups; folds are made of whole groups",
                folds.len()
            ),
        });
    }
    let fold_of = |g: usize| folds[folds.binary_search_by_key(&g, |p| p.0).expect("label seen")].1;
    Ok(groups.iter().map(|&g| fold_of(g)).collect())
}

/// One task of the sweep for `k` components: with `fold` None, the BIC of
/// the fit on all data; with `Some(f)`, the held-out log-likelihood (summed
/// over fold f's rows) of the fit on the other folds. `row_fold` is
/// [`selection_folds`]'s.
///
/// # Errors
/// `row_fold` not one fold per row or `fold` not below `n_folds`
/// ([`GmmError::InvalidParameter`]), and the fit's error, wrapped in
/// [`GmmError::Selection`] naming k and the fold.
pub fn selection_task(
    data: &DMatrix<f64>,
    row_fold: &[usize],
    n_folds: usize,
    params: &GmmParams,
    k: usize,
    fold: Option<usize>,
) -> Result<f64> {
    selection_task_with_fit(data, row_fold, n_folds, params, k, fold).map(|(v, _)| v)
}

/// [`selection_task`], also returning the fit on all data when `fold` is
/// None: for the chosen K it is the model the sweep ends with, the same
/// bits as fitting `params` with `k` components again (a caller that keeps
/// it saves that fit).
///
/// # Errors
/// As [`selection_task`].
pub fn selection_task_with_fit(
    data: &DMatrix<f64>,
    row_fold: &[usize],
    n_folds: usize,
    params: &GmmParams,
    k: usize,
    fold: Option<usize>,
) -> Result<(f64, Option<FittedGmm>)> {
    checks::count(
        "row_fold (one fold per data row)",
        row_fold.len(),
        data.nrows(),
    )?;
    let wrap = |fold: String| {
        move |e: GmmError| GmmError::Selection {
            k,
            fold,
            source: Box::new(e),
        }
    };
    let p = params.clone().with_n_components(k);
    match fold {
        None => {
            let full = p.fit(data).map_err(wrap(String::new()))?;
            Ok((full.model().bic(data)?, Some(full)))
        }
        Some(f) => {
            if f >= n_folds {
                return Err(GmmError::InvalidParameter {
                    name: "fold",
                    reason: format!("is {f}; the folds are 0..{n_folds}"),
                });
            }
            let train: Vec<usize> = (0..data.nrows()).filter(|&i| row_fold[i] != f).collect();
            let test: Vec<usize> = (0..data.nrows()).filter(|&i| row_fold[i] == f).collect();
            let fit = p
                .fit(&rows_of(data, &train))
                .map_err(wrap(format!(" (cross-validation fold {f})")))?;
            Ok((
                fit.model().score_samples(&rows_of(data, &test))?.sum(),
                None,
            ))
        }
    }
}

/// The selection from the tasks' values, in [`select_n_components`]'s
/// order: for each k of `ks`, its BIC, then its `n_folds` held-out sums.
/// The folds are added in order, as the sweep adds them.
///
/// # Errors
/// Not `ks.len() * (n_folds + 1)` values, or empty `ks`.
pub fn selection_from_tasks(
    ks: &[usize],
    n_folds: usize,
    n_rows: usize,
    values: &[f64],
) -> Result<Selection> {
    if ks.is_empty() {
        return Err(GmmError::InvalidParameter {
            name: "ks",
            reason: "is empty; give the candidate numbers of components".into(),
        });
    }
    checks::count(
        "values (a BIC and one held-out sum per fold, for each k)",
        values.len(),
        ks.len() * (n_folds + 1),
    )?;
    let mut rows = Vec::with_capacity(ks.len());
    for (&k, v) in ks.iter().zip(values.chunks_exact(n_folds + 1)) {
        let mut held_out = 0.0;
        for x in &v[1..] {
            held_out += x;
        }
        rows.push(SelectionRow {
            k,
            bic: v[0],
            cv_loglik: held_out / n_rows as f64,
        });
    }
    let mut best = 0;
    for (i, r) in rows.iter().enumerate() {
        if r.cv_loglik > rows[best].cv_loglik {
            best = i;
        }
    }
    Ok(Selection {
        chosen_k: rows[best].k,
        rows,
    })
}
