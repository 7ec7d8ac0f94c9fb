//! The differential-drive robot: its parameters, and the velocity and
//! acceleration limits applied to a (v, ω) command at the physics rate.

use rapier2d_f64::prelude::*;

use crate::error::{Result, SimError};
use crate::types::{Pose2, Twist};

/// Physical parameters and limits of a differential-drive robot.
/// [`Default`] is a TurtleBot 2 (Kobuki base).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotConfig {
    /// Body radius (m); the collider is a disc of this radius.
    pub radius: f64,
    /// Distance between the wheels (m).
    pub wheel_separation: f64,
    /// Wheel radius (m).
    pub wheel_radius: f64,
    /// Maximum |v| (m/s).
    pub max_v: f64,
    /// Maximum |ω| (rad/s).
    pub max_omega: f64,
    /// Maximum |dv/dt| (m/s²).
    pub max_accel: f64,
    /// Maximum |dω/dt| (rad/s²).
    pub max_alpha: f64,
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            radius: crate::map::DEFAULT_ROBOT_RADIUS,
            wheel_separation: 0.230,
            wheel_radius: 0.035,
            max_v: 0.7,
            max_omega: std::f64::consts::PI,
            max_accel: 1.0,
            max_alpha: 3.0,
        }
    }
}

fn positive(name: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(SimError::InvalidArgument {
            name,
            reason: format!("must be a finite number > 0, found {x}"),
        })
    }
}

impl RobotConfig {
    /// Checks that every parameter is finite and positive.
    pub fn validate(&self) -> Result<()> {
        positive("robot.radius", self.radius)?;
        positive("robot.wheel_separation", self.wheel_separation)?;
        positive("robot.wheel_radius", self.wheel_radius)?;
        positive("robot.max_v", self.max_v)?;
        positive("robot.max_omega", self.max_omega)?;
        positive("robot.max_accel", self.max_accel)?;
        positive("robot.max_alpha", self.max_alpha)?;
        Ok(())
    }

    /// Wheel angular speeds `(left, right)` (rad/s) for a body twist.
    pub fn wheel_speeds(&self, t: Twist) -> (f64, f64) {
        let half = 0.5 * self.wheel_separation;
        (
            (t.v - t.omega * half) / self.wheel_radius,
            (t.v + t.omega * half) / self.wheel_radius,
        )
    }

    /// Body twist for wheel angular speeds `(left, right)` (rad/s).
    pub fn twist_from_wheels(&self, left: f64, right: f64) -> Twist {
        Twist {
            v: 0.5 * self.wheel_radius * (left + right),
            omega: self.wheel_radius * (right - left) / self.wheel_separation,
        }
    }
}

/// Checks a command: both components must be finite.
pub fn check_command(cmd: Twist) -> Result<()> {
    for (name, x) in [("cmd.v", cmd.v), ("cmd.omega", cmd.omega)] {
        if !x.is_finite() {
            return Err(SimError::InvalidArgument {
                name,
                reason: format!("command must be finite (m/s, rad/s), found {x}"),
            });
        }
    }
    Ok(())
}

/// Turns commands into the velocities the base actually tracks: saturated
/// to the velocity limits, then slewed toward at most the acceleration
/// limits per physics step (like the Kobuki's velocity smoother).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CommandLimiter {
    current: Twist,
}

impl CommandLimiter {
    /// The limited twist of the last step.
    pub fn current(&self) -> Twist {
        self.current
    }

    /// Resets the tracked twist (to rest, typically).
    pub fn reset(&mut self, twist: Twist) {
        self.current = twist;
    }

    /// Advances one physics step of length `dt` toward `cmd`.
    pub fn step(&mut self, cfg: &RobotConfig, cmd: Twist, dt: f64) -> Twist {
        let target_v = cmd.v.clamp(-cfg.max_v, cfg.max_v);
        let target_w = cmd.omega.clamp(-cfg.max_omega, cfg.max_omega);
        let dv = cfg.max_accel * dt;
        let dw = cfg.max_alpha * dt;
        self.current = Twist {
            v: self.current.v + (target_v - self.current.v).clamp(-dv, dv),
            omega: self.current.omega + (target_w - self.current.omega).clamp(-dw, dw),
        };
        self.current
    }
}

/// The robot's rigid body: dynamic, no gravity, no damping, CCD on, never
/// asleep (its velocity is set every step).
pub(crate) fn body_builder(pose: Pose2) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .pose(Pose::new(Vector::new(pose.x, pose.y), pose.theta))
        .gravity_scale(0.0)
        .linear_damping(0.0)
        .angular_damping(0.0)
        .ccd_enabled(true)
        .can_sleep(false)
}

/// The robot's collider: a frictionless disc, so it slides along what it
/// touches instead of climbing or spinning on it.
pub(crate) fn collider_builder(cfg: &RobotConfig) -> ColliderBuilder {
    ColliderBuilder::ball(cfg.radius)
        .friction(0.0)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .restitution(0.0)
        .restitution_combine_rule(CoefficientCombineRule::Min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheels_round_trip() {
        let cfg = RobotConfig::default();
        let t = Twist {
            v: 0.3,
            omega: -1.2,
        };
        let (l, r) = cfg.wheel_speeds(t);
        let back = cfg.twist_from_wheels(l, r);
        assert!((back.v - t.v).abs() < 1e-12 && (back.omega - t.omega).abs() < 1e-12);
    }

    #[test]
    fn limiter_respects_accel_and_speed() {
        let cfg = RobotConfig::default();
        let mut lim = CommandLimiter::default();
        let out = lim.step(
            &cfg,
            Twist {
                v: 5.0,
                omega: -9.0,
            },
            0.01,
        );
        assert!((out.v - 0.01).abs() < 1e-15);
        assert!((out.omega + 0.03).abs() < 1e-15);
        for _ in 0..1000 {
            lim.step(
                &cfg,
                Twist {
                    v: 5.0,
                    omega: -9.0,
                },
                0.01,
            );
        }
        assert_eq!(lim.current().v, 0.7);
        assert_eq!(lim.current().omega, -std::f64::consts::PI);
    }
}
