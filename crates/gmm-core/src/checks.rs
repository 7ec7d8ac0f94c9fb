//! The input checks of gmm-core, in one place: shapes and finite values.
//! Every error names the argument and the entry at fault, so that one
//! mistake gives the same error whichever function it is passed to.
//!
//! # Rules
//! - A non-finite value in a matrix, a query or a vector argument is
//!   [`GmmError::NonFinite`] with the argument, row and column. A slice is
//!   one row, as a GMR query is one row of a batch: `x_in = [NaN]` gives
//!   the same error through `Gmr::predict_into` as a batch whose row 0 is
//!   NaN through `Gmr::predict_batch`.
//! - A non-finite sample of a one-dimensional series (DTW, filters, angle
//!   unwrapping) is [`GmmError::InvalidParameter`] naming the sample, the
//!   word those tools use.
//! - A wrong size or width is [`GmmError::ShapeMismatch`]; an empty input
//!   where one is needed is [`GmmError::InvalidParameter`].
//!
//! The scans do not allocate: a GMR query checks its input on the
//! allocation-free path.

use nalgebra::DMatrix;

use crate::error::{GmmError, Result};

/// Whether every value is finite: a branch-free fold per chunk
/// vectorises, so the common all-finite case costs one pass.
fn all_finite(values: &[f64]) -> bool {
    values
        .chunks(4096)
        .all(|c| c.iter().fold(true, |ok, v| ok & v.is_finite()))
}

/// The first non-finite value and its index, if any.
pub(crate) fn first_non_finite(values: &[f64]) -> Option<(usize, f64)> {
    if all_finite(values) {
        return None;
    }
    values
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
}

/// Errors when a column-major block of `nrows` rows (`values`, e.g. a
/// matrix's `as_slice()`) holds a non-finite value, naming the first bad
/// row (sample) and, in it, the first bad column.
pub(crate) fn finite_in(what: &'static str, values: &[f64], nrows: usize) -> Result<()> {
    if all_finite(values) {
        return Ok(());
    }
    let (row, col, value) = values
        .iter()
        .enumerate()
        .filter(|(_, v)| !v.is_finite())
        .map(|(idx, v)| (idx % nrows, idx / nrows, *v))
        .min_by_key(|&(row, col, _)| (row, col))
        .expect("a non-finite value was found above");
    Err(GmmError::NonFinite {
        what,
        row,
        col,
        value,
    })
}

/// Errors when a row of values (a query, a point, a mean) holds a
/// non-finite value: row 0, the column of the value.
pub(crate) fn finite(what: &'static str, values: &[f64]) -> Result<()> {
    finite_in(what, values, 1)
}

/// Errors when a matrix has a non-finite entry (naming row and column).
pub(crate) fn matrix(what: &'static str, m: &DMatrix<f64>) -> Result<()> {
    finite_in(what, m.as_slice(), m.nrows())
}

/// Errors on an empty series or a non-finite value (naming the sample).
pub(crate) fn series(name: &'static str, x: &[f64]) -> Result<()> {
    if x.is_empty() {
        return Err(GmmError::InvalidParameter {
            name,
            reason: "the series is empty".into(),
        });
    }
    if let Some((i, v)) = first_non_finite(x) {
        return Err(GmmError::InvalidParameter {
            name,
            reason: format!("sample {i} is {v}; remove or interpolate non-finite samples first"),
        });
    }
    Ok(())
}

/// Errors unless the times `t` are finite and strictly increasing.
pub(crate) fn times(t: &[f64]) -> Result<()> {
    series("t", t)?;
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

/// Checks rows of `values` sampled at the times `t`, for a `task` that
/// needs at least two samples (e.g. "resampling"): one row per time,
/// strictly increasing finite times, finite values.
pub(crate) fn timed_rows(
    t: &[f64],
    what: &'static str,
    values: &DMatrix<f64>,
    task: &str,
) -> Result<()> {
    if t.len() != values.nrows() {
        return Err(GmmError::ShapeMismatch {
            what: format!("{what} rows (one per time in t)"),
            expected: t.len().to_string(),
            got: values.nrows().to_string(),
        });
    }
    if t.len() < 2 {
        return Err(GmmError::InvalidParameter {
            name: "t",
            reason: format!("{} samples; {task} needs at least 2", t.len()),
        });
    }
    times(t)?;
    matrix(what, values)
}

/// Checks that a data set `data` (one sample per row) has rows, the
/// expected width (when given; else at least one column) and only finite
/// values.
pub(crate) fn data(data: &DMatrix<f64>, width: Option<usize>) -> Result<()> {
    let what = "data";
    match width {
        Some(w) => count("data columns (n_features, as the model)", data.ncols(), w)?,
        None if data.ncols() == 0 => {
            return Err(GmmError::InvalidParameter {
                name: what,
                reason: "has no columns; give at least one feature".into(),
            });
        }
        None => {}
    }
    if data.nrows() == 0 {
        return Err(GmmError::InvalidParameter {
            name: what,
            reason: "has no rows; give at least one sample".into(),
        });
    }
    matrix(what, data)
}

/// Errors unless a count (of rows, columns, …) is `expected`; `what`
/// says what is counted and why, e.g. "x_in columns (one per GMR input
/// dimension)".
pub(crate) fn count(what: &str, got: usize, expected: usize) -> Result<()> {
    if got != expected {
        return Err(GmmError::ShapeMismatch {
            what: what.to_string(),
            expected: expected.to_string(),
            got: got.to_string(),
        });
    }
    Ok(())
}

/// Errors unless a vector argument has `expected` values.
pub(crate) fn len(what: &str, got: usize, expected: usize) -> Result<()> {
    if got != expected {
        return Err(GmmError::ShapeMismatch {
            what: what.to_string(),
            expected: format!("{expected} values"),
            got: format!("{got} values"),
        });
    }
    Ok(())
}

/// Errors unless `m` is `n`×`n`.
pub(crate) fn square(what: &str, m: &DMatrix<f64>, n: usize) -> Result<()> {
    if m.nrows() != n || m.ncols() != n {
        return Err(GmmError::ShapeMismatch {
            what: what.to_string(),
            expected: format!("{n}x{n}"),
            got: format!("{}x{}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_value_is_named_by_row_and_column() {
        let mut m = DMatrix::zeros(3, 4);
        m[(2, 1)] = f64::NAN;
        // Later in memory but in a later row: the first sample is named.
        m[(2, 3)] = f64::INFINITY;
        assert!(matches!(
            matrix("m", &m),
            Err(GmmError::NonFinite {
                what: "m",
                row: 2,
                col: 1,
                ..
            })
        ));
        // Past the first vectorised chunk too.
        let mut long = vec![0.0; 10_000];
        long[9_000] = f64::NEG_INFINITY;
        assert_eq!(first_non_finite(&long), Some((9_000, f64::NEG_INFINITY)));
        assert!(matches!(
            finite("x_in", &[0.0, 1.0, f64::INFINITY]),
            Err(GmmError::NonFinite { row: 0, col: 2, .. })
        ));
        assert!(finite("x_in", &[]).is_ok());
    }

    #[test]
    fn shape_errors_say_what_was_expected() {
        let e = count("x_in columns (one per GMR input dimension)", 2, 1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "shape mismatch in x_in columns (one per GMR input dimension): expected 1, got 2"
        );
        assert!(data(&DMatrix::zeros(0, 2), None).is_err());
        assert!(data(&DMatrix::zeros(2, 0), None).is_err());
        assert!(data(&DMatrix::zeros(2, 3), Some(2)).is_err());
        assert!(data(&DMatrix::zeros(2, 3), Some(3)).is_ok());
        assert!(square("a", &DMatrix::zeros(2, 3), 2).is_err());
        assert!(len("b", 3, 2).is_err());
    }
}
