//! Noise filters: centred moving average and Savitzky–Golay.

use nalgebra::{DMatrix, DVector};

use crate::checks;
use crate::error::{GmmError, Result};

fn check_window(window: usize, n: usize) -> Result<()> {
    if window.is_multiple_of(2) {
        return Err(GmmError::InvalidParameter {
            name: "window",
            reason: format!("is {window}; a centred window must be odd and ≥ 1 (e.g. 5)"),
        });
    }
    if window > n {
        return Err(GmmError::InvalidParameter {
            name: "window",
            reason: format!(
                "is {window} but the series has only {n} samples; use a smaller window"
            ),
        });
    }
    Ok(())
}

/// Centred moving average over `window` samples (odd, ≤ the length).
///
/// Near the ends the window shrinks symmetrically (sample i averages
/// x[i−h..=i+h] with h = min(window/2, i, n−1−i)), so the end points are
/// kept and a linear trend passes through unchanged, instead of being bent
/// toward the interior as a one-sided window would.
///
/// Errors on an empty series, a non-finite value or a bad window.
pub fn moving_average(x: &[f64], window: usize) -> Result<Vec<f64>> {
    checks::series("x", x)?;
    check_window(window, x.len())?;
    let n = x.len();
    // Prefix sums make every window O(1).
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    let mut s = 0.0;
    for v in x {
        s += v;
        prefix.push(s);
    }
    Ok((0..n)
        .map(|i| {
            let h = (window / 2).min(i).min(n - 1 - i);
            (prefix[i + h + 1] - prefix[i - h]) / (2 * h + 1) as f64
        })
        .collect())
}

/// Savitzky–Golay smoothing with an odd `window` and polynomial order
/// `polyorder` < `window`, equal to `scipy.signal.savgol_filter(x, window,
/// polyorder, mode="interp")`: the interior samples are the value at the
/// centre of the least-squares polynomial fitted to each window; the first
/// and last window/2 samples are that of the polynomial fitted to the first
/// and last full window.
///
/// Errors on an empty series, a non-finite value, a bad window (even, zero
/// or longer than the series) or `polyorder ≥ window`.
pub fn savitzky_golay(x: &[f64], window: usize, polyorder: usize) -> Result<Vec<f64>> {
    checks::series("x", x)?;
    check_window(window, x.len())?;
    if polyorder >= window {
        return Err(GmmError::InvalidParameter {
            name: "polyorder",
            reason: format!("is {polyorder}; it must be smaller than window ({window})"),
        });
    }
    let h = hat_matrix(window, polyorder);
    let (n, m) = (x.len(), window / 2);
    let mut y = vec![0.0; n];
    let dot =
        |row: usize, start: usize| -> f64 { (0..window).map(|j| h[(row, j)] * x[start + j]).sum() };
    for (i, yi) in y.iter_mut().enumerate() {
        *yi = if i < m {
            dot(i, 0)
        } else if i + m >= n {
            dot(i + window - n, n - window)
        } else {
            dot(m, i - m)
        };
    }
    Ok(y)
}

/// The projection onto polynomials of degree ≤ p sampled at the window's
/// positions: row r gives the fitted value at position r as a combination
/// of the window's samples. Computed from a QR factorisation of the
/// Vandermonde matrix on positions scaled to [−1, 1], which keeps it well
/// conditioned for long windows.
fn hat_matrix(window: usize, polyorder: usize) -> DMatrix<f64> {
    let m = window / 2;
    let scale = m.max(1) as f64;
    let v = DMatrix::from_fn(window, polyorder + 1, |r, c| {
        ((r as f64 - m as f64) / scale).powi(c as i32)
    });
    let q = v.qr().q();
    &q * q.transpose()
}

/// [`moving_average`] applied to every column of `x` (one row per sample).
pub fn moving_average_columns(x: &DMatrix<f64>, window: usize) -> Result<DMatrix<f64>> {
    map_columns(x, |c| moving_average(c, window))
}

/// [`savitzky_golay`] applied to every column of `x` (one row per sample).
pub fn savitzky_golay_columns(
    x: &DMatrix<f64>,
    window: usize,
    polyorder: usize,
) -> Result<DMatrix<f64>> {
    map_columns(x, |c| savitzky_golay(c, window, polyorder))
}

fn map_columns(x: &DMatrix<f64>, f: impl Fn(&[f64]) -> Result<Vec<f64>>) -> Result<DMatrix<f64>> {
    checks::matrix("x", x)?;
    let mut out = DMatrix::zeros(x.nrows(), x.ncols());
    for c in 0..x.ncols() {
        let col: Vec<f64> = x.column(c).iter().copied().collect();
        out.set_column(c, &DVector::from_vec(f(&col)?));
    }
    Ok(out)
}
