//! Initial parameters for EM: k-means++ seeding refined by Lloyd's
//! k-means, equal-width bins of one column ("k-bins"), random
//! responsibilities, or parameters the user gives.

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fit::Params;
use crate::error::{GmmError, Result};

/// Lloyd iterations after k-means++ seeding (stops earlier when no label
/// changes).
const LLOYD_MAX_ITER: usize = 100;

/// Squared distance of every sample to `center`, column by column so the
/// inner loop runs over contiguous memory.
fn dist2_to(data: &DMatrix<f64>, center: &[f64], out: &mut [f64]) {
    let n = data.nrows();
    out.fill(0.0);
    for (j, c) in center.iter().enumerate() {
        let col = &data.as_slice()[j * n..(j + 1) * n];
        for (o, v) in out.iter_mut().zip(col) {
            let t = v - c;
            *o += t * t;
        }
    }
}

fn row(data: &DMatrix<f64>, i: usize) -> Vec<f64> {
    data.row(i).iter().copied().collect()
}

/// k-means++ seeding (each new centre drawn with probability ∝ squared
/// distance to the nearest chosen one), then Lloyd iterations. Returns a
/// hard label per sample; every one of the k clusters is non-empty.
pub(crate) fn kmeans_labels(data: &DMatrix<f64>, k: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let n = data.nrows();
    let mut centers = vec![row(data, rng.random_range(0..n))];
    let mut best = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    dist2_to(data, &centers[0], &mut best);
    while centers.len() < k {
        let total: f64 = best.iter().sum();
        let idx = if total > 0.0 && total.is_finite() {
            let r = rng.random::<f64>() * total;
            let mut acc = 0.0;
            let mut pick = n - 1;
            for (i, b) in best.iter().enumerate() {
                acc += b;
                if acc > r {
                    pick = i;
                    break;
                }
            }
            pick
        } else {
            // All samples coincide with chosen centres: any one will do.
            rng.random_range(0..n)
        };
        centers.push(row(data, idx));
        dist2_to(data, centers.last().expect("just pushed"), &mut tmp);
        for (b, t) in best.iter_mut().zip(&tmp) {
            *b = b.min(*t);
        }
    }

    let d = data.ncols();
    let mut labels = vec![usize::MAX; n];
    for _ in 0..LLOYD_MAX_ITER {
        best.fill(f64::INFINITY);
        let mut new_labels = vec![0usize; n];
        for (c, center) in centers.iter().enumerate() {
            dist2_to(data, center, &mut tmp);
            for ((b, l), t) in best.iter_mut().zip(new_labels.iter_mut()).zip(&tmp) {
                if *t < *b {
                    *b = *t;
                    *l = c;
                }
            }
        }
        // An empty cluster takes the sample farthest from its centre, from
        // a cluster that can spare one, so every component starts with data.
        let mut counts = vec![0usize; k];
        for &l in &new_labels {
            counts[l] += 1;
        }
        for c in 0..k {
            if counts[c] == 0 {
                let far = (0..n)
                    .filter(|&i| counts[new_labels[i]] > 1)
                    .max_by(|&a, &b| best[a].total_cmp(&best[b]).then(b.cmp(&a)));
                if let Some(i) = far {
                    counts[new_labels[i]] -= 1;
                    new_labels[i] = c;
                    counts[c] = 1;
                    best[i] = 0.0;
                }
            }
        }
        let changed = new_labels != labels;
        labels = new_labels;
        for (c, center) in centers.iter_mut().enumerate() {
            if counts[c] == 0 {
                continue;
            }
            center.fill(0.0);
            for (i, _) in labels.iter().enumerate().filter(|(_, l)| **l == c) {
                for (j, v) in center.iter_mut().enumerate().take(d) {
                    *v += data[(i, j)];
                }
            }
            for v in center.iter_mut() {
                *v /= counts[c] as f64;
            }
        }
        if !changed {
            break;
        }
    }
    labels
}

/// Equal-width bins of `column` between its minimum and maximum: the
/// usual start for time-indexed demonstrations (K equal time slices).
pub(crate) fn kbins_labels(data: &DMatrix<f64>, k: usize, column: usize) -> Result<Vec<usize>> {
    if column >= data.ncols() {
        return Err(GmmError::InvalidParameter {
            name: "init",
            reason: format!(
                "KBins column {column} is out of range for data with {} columns",
                data.ncols()
            ),
        });
    }
    // A column of a column-major matrix is contiguous.
    let n = data.nrows();
    let col = &data.as_slice()[column * n..(column + 1) * n];
    let bins = equal_width_bins(col, k);
    let (lo, hi) = (bins.lo, bins.hi);
    if let Some(empty) = bins.empty {
        return Err(GmmError::InvalidParameter {
            name: "init",
            reason: format!(
                "KBins: bin {empty} of {k} equal-width bins of column {column} (range {lo}..{hi}) holds no sample; use fewer components or another init"
            ),
        });
    }
    Ok(bins.labels)
}

/// `k` equal-width bins of a column: what [`equal_width_bins`] found.
pub(crate) struct Bins {
    /// The bin of each sample, in order.
    pub labels: Vec<usize>,
    /// The smallest value, where the first bin starts.
    pub lo: f64,
    /// The largest value, where the last bin ends.
    pub hi: f64,
    /// The first bin that holds no sample, if any.
    pub empty: Option<usize>,
}

/// Labels of the samples `col` (finite, at least one) in `k ≥ 1`
/// equal-width bins between their minimum and maximum (all in bin 0 when
/// the column is constant). Shared by the plain EM's `KBins` and the
/// TP-GMM's time slices, so both start from the same partition.
pub(crate) fn equal_width_bins(col: &[f64], k: usize) -> Bins {
    let lo = col.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = (hi - lo) / k as f64;
    let labels: Vec<usize> = col
        .iter()
        .map(|v| {
            if width > 0.0 {
                (((v - lo) / width) as usize).min(k - 1)
            } else {
                0
            }
        })
        .collect();
    let mut counts = vec![0usize; k];
    for &l in &labels {
        counts[l] += 1;
    }
    let empty = counts.iter().position(|&c| c == 0);
    Bins {
        labels,
        lo,
        hi,
        empty,
    }
}

/// One-hot responsibilities from hard labels.
pub(crate) fn one_hot(labels: &[usize], k: usize) -> DMatrix<f64> {
    let mut r = DMatrix::zeros(labels.len(), k);
    for (i, &l) in labels.iter().enumerate() {
        r[(i, l)] = 1.0;
    }
    r
}

/// Random responsibilities, uniform then normalised per row, as
/// scikit-learn's `init_params="random"`.
pub(crate) fn random_resp(n: usize, k: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    let mut r = DMatrix::from_fn(n, k, |_, _| rng.random::<f64>());
    for i in 0..n {
        let s: f64 = r.row(i).sum();
        for c in 0..k {
            r[(i, c)] /= s;
        }
    }
    r
}

/// Weights, means and covariances from responsibilities (N × K), the
/// two-pass formulas of scikit-learn's `_estimate_gaussian_parameters`
/// (10·ε added to each n_k; `reg_covar` on the diagonal).
pub(crate) fn params_from_resp(
    data: &DMatrix<f64>,
    resp: &DMatrix<f64>,
    reg: f64,
    diag: bool,
) -> Params {
    let (n, d) = (data.nrows(), data.ncols());
    let k = resp.ncols();
    let x = data.as_slice();
    let mut weights = Vec::with_capacity(k);
    let mut means = Vec::with_capacity(k);
    let mut covs = Vec::with_capacity(k);
    for c in 0..k {
        let r = resp.column(c);
        let nk = r.sum() + 10.0 * f64::EPSILON;
        let mean: Vec<f64> = (0..d)
            .map(|j| {
                let col = &x[j * n..(j + 1) * n];
                col.iter().zip(r.iter()).map(|(v, g)| v * g).sum::<f64>() / nk
            })
            .collect();
        let mut cov = vec![0.0; d * d];
        for a in 0..d {
            for b in a..d {
                if diag && a != b {
                    continue;
                }
                let (ca, cb) = (&x[a * n..(a + 1) * n], &x[b * n..(b + 1) * n]);
                let s: f64 = (0..n)
                    .map(|i| r[i] * (ca[i] - mean[a]) * (cb[i] - mean[b]))
                    .sum::<f64>()
                    / nk;
                cov[a * d + b] = s;
                cov[b * d + a] = s;
            }
            cov[a * d + a] += reg;
        }
        weights.push(nk);
        means.push(mean);
        covs.push(cov);
    }
    Params::from_masses(weights, means, covs)
}

/// A generator per restart, all from one seed: restart r always gets the
/// same stream whatever happened in the others.
pub(crate) fn restart_rng(seed: u64, restart: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(restart as u64);
    rng
}
