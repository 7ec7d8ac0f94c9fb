//! Trajectory preprocessing (METHOD §5): trim the still head and tail of a
//! run, filter noise (moving average or Savitzky–Golay), unwrap the heading
//! and resample to T points uniformly over the run's own duration.
//!
//! Series are slices (one value per sample) or `DMatrix<f64>` with one row
//! per sample, like every data set in gmm-core. Every function validates its
//! input (lengths, NaN, window sizes) and returns an error that names the
//! argument instead of producing NaN.

mod filter;
mod resample;
mod trim;
mod unwrap;

pub use filter::{moving_average, moving_average_columns, savitzky_golay, savitzky_golay_columns};
pub use resample::resample_uniform;
pub use trim::trim_still;
pub use unwrap::unwrap_angles;

use crate::error::{GmmError, Result};

/// Errors on an empty series or a non-finite value (naming the sample).
pub(crate) fn check_series(name: &'static str, x: &[f64]) -> Result<()> {
    if x.is_empty() {
        return Err(GmmError::InvalidParameter {
            name,
            reason: "the series is empty".into(),
        });
    }
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(GmmError::InvalidParameter {
            name,
            reason: format!("sample {i} is {v}; remove or interpolate non-finite samples first"),
        });
    }
    Ok(())
}

/// Errors unless `t` is finite and strictly increasing.
pub(crate) fn check_times(t: &[f64]) -> Result<()> {
    check_series("t", t)?;
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(GmmError::InvalidParameter {
            name: "t",
            reason: format!(
                "times must increase strictly, but t[{i}] = {} follows t[{}] = {}",
                t[i],
                i - 1,
                t[i - 1]
            ),
        });
    }
    Ok(())
}

/// Errors when a matrix has a non-finite entry (naming row and column).
pub(crate) fn check_matrix(m: &nalgebra::DMatrix<f64>) -> Result<()> {
    match m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((idx, v)) => Err(GmmError::NonFinite {
            row: idx % m.nrows(),
            col: idx / m.nrows(),
            value: *v,
        }),
        None => Ok(()),
    }
}
