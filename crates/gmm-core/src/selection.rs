//! Choosing the number of components K (paper §5.1): for each candidate
//! K, the BIC of a fit on all the data and the k-fold cross-validated
//! held-out log-likelihood, with folds made of whole demonstrations
//! (a group label per row), so that held-out data are never neighbours in
//! time of training data.

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::checks;
use crate::em::GmmParams;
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
    let row_fold: Vec<usize> = groups.iter().map(|&g| fold_of(g)).collect();
    let wrap = |k: usize, fold: String| {
        move |e: GmmError| GmmError::Selection {
            k,
            fold,
            source: Box::new(e),
        }
    };

    let mut rows = Vec::with_capacity(ks.len());
    for &k in ks {
        let p = params.clone().with_n_components(k);
        let full = p.fit(data).map_err(wrap(k, String::new()))?;
        let bic = full.model().bic(data)?;
        let mut held_out = 0.0;
        for f in 0..n_folds {
            let train: Vec<usize> = (0..data.nrows()).filter(|&i| row_fold[i] != f).collect();
            let test: Vec<usize> = (0..data.nrows()).filter(|&i| row_fold[i] == f).collect();
            let fit = p
                .fit(&rows_of(data, &train))
                .map_err(wrap(k, format!(" (cross-validation fold {f})")))?;
            held_out += fit.model().score_samples(&rows_of(data, &test))?.sum();
        }
        rows.push(SelectionRow {
            k,
            bic,
            cv_loglik: held_out / data.nrows() as f64,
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
