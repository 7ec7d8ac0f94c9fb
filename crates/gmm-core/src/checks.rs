//! Input checks shared by the series tools (trajectory preprocessing, DTW):
//! every one names the argument or the entry at fault.

use nalgebra::DMatrix;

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

/// Errors when a matrix has a non-finite entry (naming row and column).
pub(crate) fn check_matrix(m: &DMatrix<f64>) -> Result<()> {
    match m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((idx, v)) => Err(GmmError::NonFinite {
            row: idx % m.nrows(),
            col: idx / m.nrows(),
            value: *v,
        }),
        None => Ok(()),
    }
}
