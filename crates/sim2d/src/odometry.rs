//! Wheel odometry: the body's actual velocity after each physics step is
//! turned into wheel speeds (what encoders would measure), optionally
//! corrupted by seeded slip noise, and integrated into a pose.
//!
//! Slip model: each wheel's measured speed is its true speed times
//! `1 + slip · z` with `z ~ N(0, 1)` drawn per wheel per physics step.
//! With `slip = 0` odometry follows the ground truth up to the integration
//! scheme (exact arcs for constant twist over a step), plus any sideways
//! sliding along walls, which wheels cannot measure.

use base::angle::wrap_angle;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::robot::RobotConfig;
use crate::types::{Odometry, Pose2, Twist};

/// Integrates wheel motion into an [`Odometry`] estimate.
#[derive(Debug, Clone)]
pub struct OdometryIntegrator {
    odom: Odometry,
    slip: f64,
    rng: ChaCha8Rng,
    /// Systematic encoder factor per wheel (`crate::fault`).
    wheel_scale: [f64; 2],
}

impl OdometryIntegrator {
    /// Starts at `pose` at rest; `slip` is the relative wheel-speed noise σ
    /// (0 for none); `rng` drives it.
    pub fn new(pose: Pose2, slip: f64, rng: ChaCha8Rng) -> Self {
        OdometryIntegrator {
            odom: Odometry {
                pose,
                twist: Twist::default(),
            },
            slip,
            rng,
            wheel_scale: [1.0, 1.0],
        }
    }

    /// The same integrator whose encoders read `scale` `[left, right]` times
    /// each wheel's true travel (a systematic slip, [`crate::fault`]).
    pub fn with_wheel_scale(self, scale: [f64; 2]) -> Self {
        Self {
            wheel_scale: scale,
            ..self
        }
    }

    /// Moves the estimate's position by `d` (m, odometry frame): a sudden
    /// odometry jump ([`crate::fault`]).
    pub fn jump(&mut self, d: [f64; 2]) {
        self.odom.pose.x += d[0];
        self.odom.pose.y += d[1];
    }

    /// The current estimate.
    pub fn odometry(&self) -> Odometry {
        self.odom
    }

    /// Integrates one physics step of length `dt` in which the body moved
    /// with body-frame twist `actual`.
    pub fn update(&mut self, cfg: &RobotConfig, actual: Twist, dt: f64) {
        let (mut left, mut right) = cfg.wheel_speeds(actual);
        if self.slip > 0.0 {
            let zl: f64 = StandardNormal.sample(&mut self.rng);
            let zr: f64 = StandardNormal.sample(&mut self.rng);
            left *= 1.0 + self.slip * zl;
            right *= 1.0 + self.slip * zr;
        }
        if self.wheel_scale != [1.0, 1.0] {
            left *= self.wheel_scale[0];
            right *= self.wheel_scale[1];
        }
        let tw = cfg.twist_from_wheels(left, right);
        let mut pose = integrate_arc(self.odom.pose, tw, dt);
        pose.theta = wrap_angle(pose.theta);
        self.odom.pose = pose;
        self.odom.twist = tw;
    }
}

/// Exact pose after moving with constant body twist `tw` for `dt`
/// (a straight segment or a circular arc).
pub fn integrate_arc(p: Pose2, tw: Twist, dt: f64) -> Pose2 {
    let dth = tw.omega * dt;
    let (dx, dy) = if dth.abs() < 1e-9 {
        // Second-order series of the arc, exact to rounding for tiny turns.
        let mid = p.theta + 0.5 * dth;
        (tw.v * dt * mid.cos(), tw.v * dt * mid.sin())
    } else {
        let r = tw.v / tw.omega;
        let th1 = p.theta + dth;
        (
            r * (th1.sin() - p.theta.sin()),
            -r * (th1.cos() - p.theta.cos()),
        )
    };
    Pose2 {
        x: p.x + dx,
        y: p.y + dy,
        theta: p.theta + dth,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_circle() {
        let p = integrate_arc(
            Pose2::default(),
            Twist { v: 1.0, omega: 1.0 },
            std::f64::consts::FRAC_PI_2,
        );
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
    }
}
