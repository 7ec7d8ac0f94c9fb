//! Unwrapping angles, like `numpy.unwrap` with its defaults.

use std::f64::consts::PI;

use crate::checks;
use crate::error::Result;

/// Removes the 2π jumps from a series of angles (radians) so it is
/// continuous, exactly as `numpy.unwrap(x)` (discont = π, period = 2π):
/// each step is replaced by the equivalent step in [−π, π) — a step of
/// exactly +π stays +π — and steps smaller than π in magnitude are kept.
///
/// Errors on an empty series or a non-finite value.
pub fn unwrap_angles(x: &[f64]) -> Result<Vec<f64>> {
    checks::series("x", x)?;
    let mut out = Vec::with_capacity(x.len());
    out.push(x[0]);
    let mut correction = 0.0;
    for w in x.windows(2) {
        let dd = w[1] - w[0];
        let mut ddmod = (dd + PI).rem_euclid(2.0 * PI) - PI;
        if ddmod == -PI && dd > 0.0 {
            ddmod = PI;
        }
        if dd.abs() >= PI {
            correction += ddmod - dd;
        }
        out.push(w[1] + correction);
    }
    Ok(out)
}
