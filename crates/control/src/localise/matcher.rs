//! Scan-to-map matching: the pose at which a scan's returns fall best on
//! the map's Gaussians, by Gauss–Newton from a predicted pose, with a prior
//! that holds the prediction in the directions the scan does not constrain.
//!
//! For returns `q_i` in the robot frame and pose `ξ = (x, y, θ)`, the world
//! points are `e_i(ξ) = R(θ) q_i + (x, y)`. With `μ_i, Σ_i⁻¹` the Gaussian
//! nearest to `e_i` ([`super::ndt::NdtMap::nearest`]) and `d_i² = (e_i −
//! μ_i)ᵀ Σ_i⁻¹ (e_i − μ_i)`, the matcher minimises
//!
//! `Σ_i ρ(d_i²) + (ξ − ξ_pred)ᵀ Λ (ξ − ξ_pred)`
//!
//! with the Cauchy loss `ρ(s) = c² ln(1 + s / c²)`, by iteratively reweighted
//! Gauss–Newton: `w_i = 1 / (1 + d_i² / c²)`, `J_i = [I | R'(θ) q_i]`,
//! `(Σ w_i J_iᵀ Σ_i⁻¹ J_i + Λ) Δ = −Σ w_i J_iᵀ Σ_i⁻¹ (e_i − μ_i) − Λ (ξ − ξ_pred)`.
//! The Cauchy weight makes a return that fits no Gaussian (a moving
//! obstacle, a corner first seen) pull little; the prior keeps a corridor's
//! along-wall direction (no information) at the odometry's prediction.

use nalgebra::{Matrix3, Vector3};
use sim2d::Pose2;

use super::ndt::NdtMap;

/// How the matcher runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchConfig {
    /// Gauss–Newton iterations.
    pub iterations: usize,
    /// Prior weight on x and y (per m²).
    pub prior_xy: f64,
    /// Prior weight on θ (per rad²).
    pub prior_theta: f64,
    /// Scale `c²` of the Cauchy loss, in squared Mahalanobis units.
    pub cauchy: f64,
    /// Largest squared Mahalanobis distance of a return that counts as
    /// fitting the map (for [`MatchResult::inliers`]).
    pub inlier_d2: f64,
}

/// The matched pose, how many returns fit the map there, and what the
/// returns say of the pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResult {
    /// The pose found.
    pub pose: Pose2,
    /// Returns within `inlier_d2` of a Gaussian at that pose.
    pub inliers: usize,
    /// The returns' information about (x, y, θ) at the last step, `Σ w_i
    /// J_iᵀ Σ_i⁻¹ J_i` without the prior: near-singular in a direction no
    /// wall in view constrains.
    pub information: Matrix3<f64>,
}

/// Matches `points` (robot frame) against `map` from `predicted`.
pub fn match_scan(
    map: &NdtMap,
    points: &[[f64; 2]],
    predicted: Pose2,
    cfg: &MatchConfig,
) -> MatchResult {
    let mut xi = Vector3::new(predicted.x, predicted.y, predicted.theta);
    let xi0 = xi;
    let mut information = Matrix3::zeros();
    let prior = Matrix3::from_diagonal(&Vector3::new(cfg.prior_xy, cfg.prior_xy, cfg.prior_theta));
    for _ in 0..cfg.iterations {
        let (s, c) = xi[2].sin_cos();
        let mut h = prior;
        let mut g = -(prior * (xi - xi0));
        for q in points {
            let e = [c * q[0] - s * q[1] + xi[0], s * q[0] + c * q[1] + xi[1]];
            let Some((gauss, d2)) = map.nearest(e) else {
                continue;
            };
            let w = 1.0 / (1.0 + d2 / cfg.cauchy);
            let [a, b, cc] = gauss.info;
            let r = [e[0] - gauss.mean[0], e[1] - gauss.mean[1]];
            // ∂e/∂θ = R'(θ) q.
            let dth = [-s * q[0] - c * q[1], c * q[0] - s * q[1]];
            // Columns of J: ∂e/∂x = (1, 0), ∂e/∂y = (0, 1), ∂e/∂θ.
            let wr = [a * r[0] + b * r[1], b * r[0] + cc * r[1]];
            let wt = [a * dth[0] + b * dth[1], b * dth[0] + cc * dth[1]];
            h[(0, 0)] += w * a;
            h[(0, 1)] += w * b;
            h[(1, 0)] += w * b;
            h[(1, 1)] += w * cc;
            h[(0, 2)] += w * wt[0];
            h[(2, 0)] += w * wt[0];
            h[(1, 2)] += w * wt[1];
            h[(2, 1)] += w * wt[1];
            h[(2, 2)] += w * (dth[0] * wt[0] + dth[1] * wt[1]);
            g[0] -= w * wr[0];
            g[1] -= w * wr[1];
            g[2] -= w * (dth[0] * wr[0] + dth[1] * wr[1]);
        }
        information = h - prior;
        let Some(step) = h.lu().solve(&g) else {
            break;
        };
        if !step.iter().all(|v| v.is_finite()) {
            break;
        }
        xi += step;
        if step[0].abs() + step[1].abs() < 1e-6 && step[2].abs() < 1e-6 {
            break;
        }
    }
    let pose = Pose2 {
        x: xi[0],
        y: xi[1],
        theta: xi[2],
    };
    let (s, c) = pose.theta.sin_cos();
    let inliers = points
        .iter()
        .filter(|q| {
            let e = [c * q[0] - s * q[1] + pose.x, s * q[0] + c * q[1] + pose.y];
            map.nearest(e).is_some_and(|(_, d2)| d2 <= cfg.inlier_d2)
        })
        .count();
    MatchResult {
        pose,
        inliers,
        information,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A room's walls seen from the origin (robot frame = world frame).
    fn room() -> Vec<[f64; 2]> {
        let mut pts = Vec::new();
        for k in 0..360 {
            let a = f64::from(k) * std::f64::consts::TAU / 360.0 + 0.001;
            let (c, s) = (a.cos(), a.sin());
            // Walls at x = −2.5, 3.0 and y = −1.5, 2.0.
            let tx = if c > 0.0 { 3.0 / c } else { -2.5 / c };
            let ty = if s > 0.0 { 2.0 / s } else { -1.5 / s };
            let t = tx.min(ty);
            pts.push([t * c, t * s]);
        }
        pts
    }

    fn config() -> MatchConfig {
        MatchConfig {
            iterations: 10,
            prior_xy: 1.0,
            prior_theta: 1.0,
            cauchy: 9.0,
            inlier_d2: 9.0,
        }
    }

    #[test]
    fn a_shifted_prediction_is_pulled_back_onto_the_walls() {
        let mut map = NdtMap::new([0.0, 0.0], 10.0, 0.25, 0.01, 3, 100);
        let pts = room();
        map.insert(&pts);
        let guess = Pose2 {
            x: 0.04,
            y: -0.03,
            theta: 0.02,
        };
        let r = match_scan(&map, &pts, guess, &config());
        assert!(
            r.pose.x.abs() < 0.003 && r.pose.y.abs() < 0.003,
            "{:?}",
            r.pose
        );
        assert!(r.pose.theta.abs() < 0.002, "{:?}", r.pose);
        assert!(r.inliers > 300, "{}", r.inliers);
    }

    #[test]
    fn a_direction_the_walls_do_not_fix_keeps_the_prediction() {
        // Two parallel walls (a corridor along x): x is unconstrained.
        let mut map = NdtMap::new([0.0, 0.0], 10.0, 0.25, 0.01, 3, 100);
        let pts: Vec<[f64; 2]> = (0..200)
            .map(|k| {
                let x = -2.0 + 0.02 * f64::from(k);
                [x, if k % 2 == 0 { 1.0 } else { -1.0 }]
            })
            .collect();
        map.insert(&pts);
        let guess = Pose2 {
            x: 0.05,
            y: 0.02,
            theta: 0.0,
        };
        let r = match_scan(&map, &pts, guess, &config());
        assert!(r.pose.y.abs() < 0.003, "{:?}", r.pose);
        assert!((r.pose.x - 0.05).abs() < 0.03, "{:?}", r.pose);
    }
}
