//! Dynamic time warping, with an optional Sakoe–Chiba band.
//!
//! Used to compare the policy's commands with the demonstrator's recorded
//! ones (docs/method.md §12): the alignment absorbs differences in timing, and the
//! correlation of the aligned signals measures how alike their shapes are.
//!
//! The local cost is |a_i − b_j| for scalar series and the Euclidean
//! distance between rows for multivariate ones; the distance is the sum of
//! the local costs along the optimal path (not normalised by its length).
//! Steps are (1, 1), (1, 0) and (0, 1). Time and memory are O(n·m).
//!
//! ```
//! use gmm_core::dtw::dtw;
//! let r = dtw(&[0.0, 1.0, 2.0], &[0.0, 0.0, 1.0, 2.0], None)?;
//! assert_eq!(r.distance, 0.0);
//! assert_eq!(r.path, vec![(0, 0), (0, 1), (1, 2), (2, 3)]);
//! # Ok::<(), gmm_core::GmmError>(())
//! ```

use nalgebra::DMatrix;

use crate::checks;
use crate::error::{GmmError, Result};

/// Result of [`dtw`].
#[derive(Debug, Clone, PartialEq)]
pub struct DtwResult {
    /// Sum of |a_i − b_j| along the optimal path.
    pub distance: f64,
    /// The alignment: index pairs (i, j) from (0, 0) to (n−1, m−1), each step
    /// advancing i, j or both by one.
    pub path: Vec<(usize, usize)>,
    /// Pearson correlation of a and b sampled along the path; `None` when
    /// either aligned signal is constant (the correlation is undefined).
    pub correlation: Option<f64>,
}

/// Result of [`dtw_multi`].
#[derive(Debug, Clone, PartialEq)]
pub struct DtwMultiResult {
    /// Sum of the Euclidean row distances along the optimal path.
    pub distance: f64,
    /// The alignment, as in [`DtwResult::path`].
    pub path: Vec<(usize, usize)>,
    /// Per column, the Pearson correlation of the aligned signals (`None`
    /// where undefined).
    pub correlations: Vec<Option<f64>>,
}

/// DTW between two scalar series. `band`: Sakoe–Chiba half-width w, so
/// only cells with |i − j| ≤ w are allowed (`None` = unconstrained).
///
/// Errors when a series is empty or has a non-finite value, or when the
/// band is narrower than the length difference (no path would fit).
pub fn dtw(a: &[f64], b: &[f64], band: Option<usize>) -> Result<DtwResult> {
    checks::series("a", a)?;
    checks::series("b", b)?;
    let (distance, path) = align(a.len(), b.len(), band, |i, j| (a[i] - b[j]).abs())?;
    let correlation = pearson(path.iter().map(|&(i, j)| (a[i], b[j])));
    Ok(DtwResult {
        distance,
        path,
        correlation,
    })
}

/// DTW between two multivariate series (one row per time step, the same
/// number of columns), with the Euclidean distance between rows.
///
/// Errors like [`dtw`], and when the column counts differ or are zero.
pub fn dtw_multi(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    band: Option<usize>,
) -> Result<DtwMultiResult> {
    for (name, m) in [("a", a), ("b", b)] {
        if m.nrows() == 0 || m.ncols() == 0 {
            return Err(GmmError::InvalidParameter {
                name,
                reason: format!(
                    "series is {}x{}; it needs at least one row and one column",
                    m.nrows(),
                    m.ncols()
                ),
            });
        }
        checks::matrix(name, m)?;
    }
    checks::count("columns of b (must match a)", b.ncols(), a.ncols())?;
    let d = a.ncols();
    let (distance, path) = align(a.nrows(), b.nrows(), band, |i, j| {
        (0..d)
            .map(|c| (a[(i, c)] - b[(j, c)]).powi(2))
            .sum::<f64>()
            .sqrt()
    })?;
    let correlations = (0..d)
        .map(|c| pearson(path.iter().map(|&(i, j)| (a[(i, c)], b[(j, c)]))))
        .collect();
    Ok(DtwMultiResult {
        distance,
        path,
        correlations,
    })
}

/// The cumulative-cost recursion and the backtrack.
fn align(
    n: usize,
    m: usize,
    band: Option<usize>,
    cost: impl Fn(usize, usize) -> f64,
) -> Result<(f64, Vec<(usize, usize)>)> {
    let w = band.unwrap_or(usize::MAX);
    let diff = n.abs_diff(m);
    if w < diff {
        return Err(GmmError::InvalidParameter {
            name: "band",
            reason: format!(
                "Sakoe–Chiba band {w} is narrower than the length difference {diff} ({n} vs {m} samples): no alignment fits; use a band ≥ {diff}"
            ),
        });
    }
    let inside = |i: usize, j: usize| i.abs_diff(j) <= w;
    let mut acc = vec![f64::INFINITY; n * m];
    let at = |i: usize, j: usize| i * m + j;
    for i in 0..n {
        let (lo, hi) = (i.saturating_sub(w), i.saturating_add(w).min(m - 1));
        for j in lo..=hi {
            let best = if i == 0 && j == 0 {
                0.0
            } else {
                let mut b = f64::INFINITY;
                if i > 0 && j > 0 {
                    b = b.min(acc[at(i - 1, j - 1)]);
                }
                if i > 0 {
                    b = b.min(acc[at(i - 1, j)]);
                }
                if j > 0 {
                    b = b.min(acc[at(i, j - 1)]);
                }
                b
            };
            acc[at(i, j)] = best + cost(i, j);
        }
    }
    let distance = acc[at(n - 1, m - 1)];
    if !distance.is_finite() {
        return Err(GmmError::InvalidParameter {
            name: "a, b",
            reason: "the DTW distance overflows; rescale the series".into(),
        });
    }
    // Backtrack, preferring the diagonal on ties so the path is as short as
    // the optimum allows, then the step in i, then the step in j.
    let mut path = Vec::with_capacity(n + m);
    let (mut i, mut j) = (n - 1, m - 1);
    path.push((i, j));
    while i > 0 || j > 0 {
        let mut next = None;
        let mut best = f64::INFINITY;
        let candidates = [
            (i > 0 && j > 0).then(|| (i - 1, j - 1)),
            (i > 0).then(|| (i - 1, j)),
            (j > 0).then(|| (i, j - 1)),
        ];
        for (ci, cj) in candidates.into_iter().flatten() {
            if inside(ci, cj) && acc[at(ci, cj)] < best {
                best = acc[at(ci, cj)];
                next = Some((ci, cj));
            }
        }
        // Some predecessor is always finite: the cell itself was reached.
        let (ni, nj) = next.unwrap_or((i.saturating_sub(1), j.saturating_sub(1)));
        i = ni;
        j = nj;
        path.push((i, j));
    }
    path.reverse();
    Ok((distance, path))
}

/// Pearson correlation of the pairs; `None` when either side has zero
/// variance.
fn pearson(pairs: impl Iterator<Item = (f64, f64)> + Clone) -> Option<f64> {
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (x, y) in pairs.clone() {
        n += 1.0;
        sx += x;
        sy += y;
    }
    let (mx, my) = (sx / n, sy / n);
    let (mut cxy, mut cxx, mut cyy) = (0.0, 0.0, 0.0);
    for (x, y) in pairs {
        let (dx, dy) = (x - mx, y - my);
        cxy += dx * dy;
        cxx += dx * dx;
        cyy += dy * dy;
    }
    let denom = (cxx * cyy).sqrt();
    (denom > 0.0 && denom.is_finite()).then(|| (cxy / denom).clamp(-1.0, 1.0))
}
