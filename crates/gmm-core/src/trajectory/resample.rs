//! Uniform resampling by linear interpolation.

use nalgebra::DMatrix;

use crate::checks;
use crate::error::{GmmError, Result};

/// Resamples `values` (one row per time in `t`) to `n_points` times spaced
/// uniformly over the run's own duration [t₀, t_end], by linear
/// interpolation. Returns the new times (the first and last equal t₀ and
/// t_end exactly) and the resampled rows.
///
/// Errors when `n_points` < 2, there are fewer than two samples, `t` and
/// `values` disagree in length, `t` does not increase strictly or a value is
/// not finite.
pub fn resample_uniform(
    t: &[f64],
    values: &DMatrix<f64>,
    n_points: usize,
) -> Result<(Vec<f64>, DMatrix<f64>)> {
    if n_points < 2 {
        return Err(GmmError::InvalidParameter {
            name: "n_points",
            reason: format!("is {n_points}; resampling needs at least 2 points (default 200)"),
        });
    }
    checks::timed_rows(t, "values", values, "resampling")?;
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let step = (t1 - t0) / (n_points - 1) as f64;
    let times: Vec<f64> = (0..n_points)
        .map(|i| {
            if i + 1 == n_points {
                t1
            } else {
                t0 + step * i as f64
            }
        })
        .collect();
    let mut out = DMatrix::zeros(n_points, values.ncols());
    let mut seg = 0;
    for (r, &tq) in times.iter().enumerate() {
        while seg + 2 < t.len() && t[seg + 1] < tq {
            seg += 1;
        }
        let a = ((tq - t[seg]) / (t[seg + 1] - t[seg])).clamp(0.0, 1.0);
        for c in 0..values.ncols() {
            out[(r, c)] = values[(seg, c)] + a * (values[(seg + 1, c)] - values[(seg, c)]);
        }
    }
    Ok((times, out))
}
