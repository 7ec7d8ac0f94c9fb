//! The numbers each figure draws, computed apart from the drawing so that
//! tests can check them against the data (and so that they need no plotting
//! library): the GMM's 2σ ellipses and the GMR band of figs. 7–10, the aligned
//! velocity series of fig. 12, and the path clean-up used by every map figure.

use gmm_core::GaussianMixture;
use gmm_core::gmr::Gmr;

use crate::error::{ControlError, Result};
use crate::eval::tracking_experiment::{TrackingRun, aligned_pairs};

pub(crate) fn fig_err(what: &str, reason: impl std::fmt::Display) -> ControlError {
    ControlError::InvalidArgument {
        name: "figure",
        reason: format!("{what}: {reason}"),
    }
}

/// Points of the `n_sigma` ellipse of a 2-D Gaussian (`n` points, closed).
pub fn ellipse_points(mean: [f64; 2], cov: [[f64; 2]; 2], n_sigma: f64, n: usize) -> Vec<[f64; 2]> {
    // Cholesky of the 2×2 covariance: x = μ + n_sigma · L · (cos a, sin a).
    let a = cov[0][0].max(0.0);
    let l11 = a.sqrt();
    let l21 = if l11 > 0.0 { cov[1][0] / l11 } else { 0.0 };
    let l22 = (cov[1][1] - l21 * l21).max(0.0).sqrt();
    (0..=n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let (s, c) = t.sin_cos();
            [
                mean[0] + n_sigma * l11 * c,
                mean[1] + n_sigma * (l21 * c + l22 * s),
            ]
        })
        .collect()
}

/// The 2σ ellipses of every component of `gmm` in the plane (feature 0, feature `dim`).
pub fn component_ellipses(gmm: &GaussianMixture, dim: usize) -> Result<Vec<Vec<[f64; 2]>>> {
    if dim == 0 || dim >= gmm.n_features() {
        return Err(ControlError::InvalidArgument {
            name: "dim",
            reason: format!(
                "{dim} is not an output feature of a {}-feature model (1..{})",
                gmm.n_features(),
                gmm.n_features()
            ),
        });
    }
    Ok(gmm
        .means()
        .iter()
        .zip(gmm.covariances())
        .map(|(m, c)| {
            ellipse_points(
                [m[0], m[dim]],
                [[c[(0, 0)], c[(0, dim)]], [c[(dim, 0)], c[(dim, dim)]]],
                2.0,
                64,
            )
        })
        .collect())
}

/// One point of a GMR band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// The input (time, s).
    pub t: f64,
    /// GMR mean of the output.
    pub mean: f64,
    /// GMR standard deviation of the output.
    pub sd: f64,
}

/// GMR of feature `dim` on feature 0 of `gmm` at each `t`: mean and standard deviation.
pub fn gmr_band(gmm: &GaussianMixture, dim: usize, ts: &[f64]) -> Result<Vec<BandPoint>> {
    let gmr = Gmr::new(gmm, &[0], &[dim]).map_err(|e| fig_err("GMR band", e))?;
    let mut p = gmr.new_prediction();
    ts.iter()
        .map(|&t| {
            gmr.predict_into(&[t], &mut p)
                .map_err(|e| fig_err("GMR band", e))?;
            Ok(BandPoint {
                t,
                mean: p.mean[0],
                sd: p.cov[(0, 0)].max(0.0).sqrt(),
            })
        })
        .collect()
}

/// `n` evenly spaced points over [lo, hi].
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// `pts` without consecutive repeats and without immediate reversals, so a
/// thick polyline's mitre joins stay finite (a robot turning in place repeats
/// its position).
pub fn thick_path(pts: &[[f64; 2]]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    for p in pts {
        let q = (p[0], p[1]);
        if let Some(&l) = out.last() {
            if (q.0 - l.0).hypot(q.1 - l.1) < 1e-3 {
                continue;
            }
            if out.len() >= 2 {
                let k = out[out.len() - 2];
                let (ax, ay) = (l.0 - k.0, l.1 - k.1);
                let (bx, by) = (q.0 - l.0, q.1 - l.1);
                // A turn sharper than ~170° is drawn as a restart at q's side.
                if ax * bx + ay * by < -0.985 * ax.hypot(ay) * bx.hypot(by) {
                    out.pop();
                }
            }
        }
        out.push(q);
    }
    out
}

/// The aligned series of fig. 12: per panel (u_x vs v, u_y vs 0, ω vs ω),
/// the (computed, recorded) pairs along the DTW alignment. u_y is aligned
/// with v's alignment (a differential drive records no lateral velocity).
pub fn velocity_series(run: &TrackingRun) -> [Vec<[f64; 2]>; 3] {
    let ux: Vec<f64> = run.computed.iter().map(|c| c[0]).collect();
    let uy: Vec<f64> = run.computed.iter().map(|c| c[1]).collect();
    let w: Vec<f64> = run.computed.iter().map(|c| c[2]).collect();
    let rv: Vec<f64> = run.recorded.iter().map(|c| c[0]).collect();
    let rw: Vec<f64> = run.recorded.iter().map(|c| c[1]).collect();
    let zeros = vec![0.0; rv.len()];
    [
        aligned_pairs(&ux, &rv, &run.align_v),
        aligned_pairs(&uy, &zeros, &run.align_v),
        aligned_pairs(&w, &rw, &run.align_omega),
    ]
}
