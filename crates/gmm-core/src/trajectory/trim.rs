//! Trimming the still head and tail of a run.

use std::ops::Range;

use nalgebra::DMatrix;

use crate::checks;
use crate::error::{GmmError, Result};

/// The index range of `positions` (one row per sample, any number of
/// coordinates) to keep once the still head and tail are cut.
///
/// The speed of segment i is ‖p_{i+1} − p_i‖ / (t_{i+1} − t_i). The kept
/// range starts at the first sample of the first segment whose speed is at
/// least `speed_threshold` and ends with the last sample of the last such
/// segment, so the first kept sample is the last still one (where the motion
/// begins). Still stretches in the middle of a run are kept.
///
/// Errors when there are fewer than two samples, `t` and `positions`
/// disagree in length, `t` does not increase strictly, a value is not
/// finite, the threshold is negative or not finite, or no segment moves.
pub fn trim_still(
    t: &[f64],
    positions: &DMatrix<f64>,
    speed_threshold: f64,
) -> Result<Range<usize>> {
    if !(speed_threshold.is_finite() && speed_threshold >= 0.0) {
        return Err(GmmError::InvalidParameter {
            name: "speed_threshold",
            reason: format!("is {speed_threshold}; it must be finite and ≥ 0 (e.g. 0.01 m/s)"),
        });
    }
    checks::timed_rows(t, "positions", positions, "trimming")?;
    let moving = |i: usize| {
        let step = (positions.row(i + 1) - positions.row(i)).norm();
        step / (t[i + 1] - t[i]) >= speed_threshold
    };
    let segments = t.len() - 1;
    let first = (0..segments).find(|&i| moving(i));
    let last = (0..segments).rev().find(|&i| moving(i));
    match (first, last) {
        (Some(s), Some(e)) => Ok(s..e + 2),
        _ => Err(GmmError::InvalidParameter {
            name: "speed_threshold",
            reason: format!(
                "no segment of the run moves at {speed_threshold} or faster; lower the threshold or drop the run"
            ),
        }),
    }
}
