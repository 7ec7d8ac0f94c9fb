//! The local follower: pure pursuit along the planned path, within the
//! robot's velocity and acceleration limits, slowing on curves, near the goal
//! and for whatever the depth scan shows in the robot's way.
//!
//! # Choices
//! - Progress along the path only moves forward: the robot is projected on the
//!   path within a window ahead of the last progress, so a path that passes
//!   near itself cannot make the follower jump.
//! - Pure pursuit: the target is the path point `lookahead` metres ahead of the
//!   projection (the goal itself near the end); the arc through it has
//!   curvature κ = 2·y/(x² + y²) in the robot frame, and ω = κ·v.
//! - Speed: the cruise speed, capped by ω_max/|κ|, by the lateral acceleration
//!   on the arc, by `sqrt(2·decel·d)` with d the distance left to the stop radius
//!   round the goal, and by `sqrt(2·decel·(free − stop_gap))` with `free` the
//!   distance the body can travel along the current arc before it touches a
//!   scan point. Then v and ω are rate-limited by the acceleration limits.
//! - Scan: beams with a finite range ≥ `range_min` are points in the sensor
//!   frame (placed on the body by `sensor_offset`); a beam reporting −∞ or a
//!   finite value below `range_min` (REP 117 "too close") is taken as something
//!   anywhere on its ray up to `range_min`, so it stops the robot if that ray
//!   crosses the swept corridor; +∞ (no return) and NaN (invalid) are ignored.
//!   The corridor is the robot's disc grown by `side_margin`, swept along the arc.
//! - Giving way: if a measured point comes closer than half the stop gap (a
//!   moving obstacle walking into the waiting robot), the robot backs off at
//!   `reverse_v` along the way it came, until the gap is back.
//! - Turn in place: when the heading error to the target exceeds
//!   `turn_in_place_enter` (at the start the robot faces +x whatever the path),
//!   the robot stops and turns until the error falls below `turn_in_place_exit`.
//! - Arrival: within `stop_radius` of the goal the command is (0, 0), and the
//!   robot stays arrived unless pushed more than `rearm_radius` away.

use sim2d::{LaserScan, Pose2, Twist};

use super::path::Path;
use crate::error::{ControlError, Result, non_negative, positive};

/// How far behind its current progress (m of arc length) the robot is looked
/// for on the path: a little, so that odometry noise or a stop-and-back-off
/// can be followed, while the progress itself never decreases.
const PROJECTION_BEHIND_M: f64 = 0.1;
/// How far ahead of its current progress (m of arc length) the robot is
/// looked for: far enough for one control step at any speed, short enough
/// that a path passing near itself never makes the projection jump ahead.
const PROJECTION_AHEAD_M: f64 = 1.0;
/// Fraction of the angular acceleration limit a turn in place plans to brake
/// with (|ω| ≤ √(2·fraction·α·|error|)): less than 1, to leave the yaw-rate
/// limit some slack for its discrete steps when the turn ends.
const YAW_BRAKE_FRACTION: f64 = 0.8;

/// Parameters of the follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowerConfig {
    /// Robot's speed limit (m/s); default sim2d's `RobotConfig::default()` (0.7).
    pub max_v: f64,
    /// Robot's yaw-rate limit (rad/s); default sim2d's `RobotConfig::default()` (π).
    pub max_omega: f64,
    /// Robot's linear acceleration limit (m/s²); default sim2d's `RobotConfig::default()` (1.0).
    pub max_accel: f64,
    /// Robot's angular acceleration limit (rad/s²); default sim2d's `RobotConfig::default()` (3.0).
    pub max_alpha: f64,
    /// Robot body radius (m); default sim2d's `RobotConfig::default()` (0.177).
    pub robot_radius: f64,
    /// Sensor position on the body `[forward, left]` (m); default `[0, 0]`.
    pub sensor_offset: [f64; 2],
    /// Cruise speed (m/s); default 0.5.
    pub cruise_v: f64,
    /// Pure-pursuit lookahead (m); default 0.4.
    pub lookahead: f64,
    /// Deceleration the speed profile plans with (m/s²), ≤ max_accel; default 0.5.
    pub decel: f64,
    /// Lateral acceleration allowed on curves (m/s²); default 0.6.
    pub max_lateral_accel: f64,
    /// Stop radius round the goal (m); default 0.04.
    pub stop_radius: f64,
    /// Slowest approach speed while outside the stop radius (m/s); default 0.03.
    pub min_approach_v: f64,
    /// Distance from the goal beyond which an arrived robot drives again (m); default 0.15.
    pub rearm_radius: f64,
    /// Heading error that starts a turn in place (rad); default 0.8.
    pub turn_in_place_enter: f64,
    /// Heading error that ends a turn in place (rad); default 0.1.
    pub turn_in_place_exit: f64,
    /// Yaw-rate gain of a turn in place (1/s); default 2.5.
    pub turn_gain: f64,
    /// Corridor half-width beyond the robot radius (m); default 0.03.
    pub side_margin: f64,
    /// Gap kept between the body and a scan point when stopping (m); default 0.12.
    pub stop_gap: f64,
    /// How far ahead along the arc scan points matter (m); default 2.5.
    pub scan_horizon: f64,
    /// Speed of backing away from something that comes closer than half the
    /// stop gap while the robot waits (m/s, 0 = never reverse); default 0.15.
    pub reverse_v: f64,
}

impl Default for FollowerConfig {
    fn default() -> Self {
        // The robot's own limits, so that a follower built with defaults
        // drives the default simulated robot.
        let robot = sim2d::robot::RobotConfig::default();
        Self {
            max_v: robot.max_v,
            max_omega: robot.max_omega,
            max_accel: robot.max_accel,
            max_alpha: robot.max_alpha,
            robot_radius: robot.radius,
            sensor_offset: [0.0, 0.0],
            cruise_v: 0.5,
            lookahead: 0.4,
            decel: 0.5,
            max_lateral_accel: 0.6,
            stop_radius: 0.04,
            min_approach_v: 0.03,
            rearm_radius: 0.15,
            turn_in_place_enter: 0.8,
            turn_in_place_exit: 0.1,
            turn_gain: 2.5,
            side_margin: 0.03,
            stop_gap: 0.12,
            scan_horizon: 2.5,
            reverse_v: 0.15,
        }
    }
}

impl FollowerConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("FollowerConfig.max_v", self.max_v)?;
        positive("FollowerConfig.max_omega", self.max_omega)?;
        positive("FollowerConfig.max_accel", self.max_accel)?;
        positive("FollowerConfig.max_alpha", self.max_alpha)?;
        positive("FollowerConfig.robot_radius", self.robot_radius)?;
        if !(self.sensor_offset[0].is_finite() && self.sensor_offset[1].is_finite()) {
            return Err(ControlError::InvalidArgument {
                name: "FollowerConfig.sensor_offset",
                reason: format!("{:?} must be finite", self.sensor_offset),
            });
        }
        positive("FollowerConfig.cruise_v", self.cruise_v)?;
        positive("FollowerConfig.lookahead", self.lookahead)?;
        positive("FollowerConfig.decel", self.decel)?;
        if self.decel > self.max_accel {
            return Err(ControlError::InvalidArgument {
                name: "FollowerConfig.decel",
                reason: format!(
                    "{} exceeds max_accel {}: the robot could not brake that hard",
                    self.decel, self.max_accel
                ),
            });
        }
        positive("FollowerConfig.max_lateral_accel", self.max_lateral_accel)?;
        positive("FollowerConfig.stop_radius", self.stop_radius)?;
        non_negative("FollowerConfig.min_approach_v", self.min_approach_v)?;
        if self.rearm_radius.is_nan() || self.rearm_radius <= self.stop_radius {
            return Err(ControlError::InvalidArgument {
                name: "FollowerConfig.rearm_radius",
                reason: format!(
                    "{} must exceed stop_radius {}",
                    self.rearm_radius, self.stop_radius
                ),
            });
        }
        positive("FollowerConfig.turn_in_place_exit", self.turn_in_place_exit)?;
        if self.turn_in_place_enter.is_nan() || self.turn_in_place_enter <= self.turn_in_place_exit
        {
            return Err(ControlError::InvalidArgument {
                name: "FollowerConfig.turn_in_place_enter",
                reason: format!(
                    "{} must exceed turn_in_place_exit {}",
                    self.turn_in_place_enter, self.turn_in_place_exit
                ),
            });
        }
        positive("FollowerConfig.turn_gain", self.turn_gain)?;
        non_negative("FollowerConfig.side_margin", self.side_margin)?;
        non_negative("FollowerConfig.stop_gap", self.stop_gap)?;
        positive("FollowerConfig.scan_horizon", self.scan_horizon)?;
        non_negative("FollowerConfig.reverse_v", self.reverse_v)
    }
}

/// What the follower is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Turning on the spot toward the path.
    #[default]
    TurnInPlace,
    /// Following the path.
    Track,
    /// Stopped at the goal.
    Arrived,
}

/// The follower's memory between control steps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FollowerState {
    /// Arc length of the robot's projection on the path (m), never decreasing.
    pub progress: f64,
    /// The previous command (for the acceleration limits).
    pub last: Twist,
    /// Current mode.
    pub mode: Mode,
    /// Free distance along the arc found in the last scan (m; ∞ if nothing is
    /// in the way, 0 before the first step).
    pub free_distance: f64,
}

/// Distance the robot's centre can travel along the arc of curvature `kappa`
/// before its disc (radius `r`) touches the point `(x, y)` in the robot frame;
/// `None` if the point is not in the swept corridor within `horizon`.
fn travel_to_contact(x: f64, y: f64, kappa: f64, r: f64, horizon: f64) -> Option<f64> {
    if kappa.abs() < 1e-6 {
        if y.abs() >= r {
            return None;
        }
        let along = x - (r * r - y * y).sqrt();
        return (x > 0.0 && along <= horizon).then_some(along.max(0.0));
    }
    let rho = 1.0 / kappa.abs();
    // Mirror so the arc turns left round (0, ρ).
    let y = y * kappa.signum();
    let (dx, dy) = (x, y - rho);
    let lateral = (dx.hypot(dy) - rho).abs();
    if lateral >= r {
        return None;
    }
    // Angle swept from the robot (at angle −π/2 round the centre) to the point.
    let beta = (dy.atan2(dx) + std::f64::consts::FRAC_PI_2).rem_euclid(2.0 * std::f64::consts::PI);
    if beta > std::f64::consts::PI {
        // Behind the robot: it is already past, or the disc overlaps it now.
        return ((x.hypot(y)) < r).then_some(0.0);
    }
    let along = beta * rho - (r * r - lateral * lateral).sqrt();
    (along <= horizon).then_some(along.max(0.0))
}

/// The free travel along the arc of curvature `kappa` given the scan.
pub fn free_distance(config: &FollowerConfig, scan: &LaserScan, kappa: f64) -> f64 {
    let (measured, blind) = free_distances(config, scan, kappa);
    measured.min(blind)
}

/// The free travel along the arc, from measured points and from "too close"
/// beams separately.
fn free_distances(config: &FollowerConfig, scan: &LaserScan, kappa: f64) -> (f64, f64) {
    let r = config.robot_radius + config.side_margin;
    let [ox, oy] = config.sensor_offset;
    let (mut measured, mut blind) = (f64::INFINITY, f64::INFINITY);
    let horizon = config.scan_horizon;
    for (i, &range) in scan.ranges.iter().enumerate() {
        let phi = scan.angle_min + i as f64 * scan.angle_increment;
        let (c, s) = (phi.cos(), phi.sin());
        if range.is_nan() || range == f64::INFINITY {
            continue;
        }
        if range >= scan.range_min {
            if let Some(d) = travel_to_contact(ox + range * c, oy + range * s, kappa, r, horizon) {
                measured = measured.min(d);
            }
        } else {
            // Too close to measure: something lies somewhere on the ray up to range_min.
            const SAMPLES: usize = 8;
            for k in 0..=SAMPLES {
                let u = scan.range_min * k as f64 / SAMPLES as f64;
                if let Some(d) = travel_to_contact(ox + u * c, oy + u * s, kappa, r, horizon) {
                    blind = blind.min(d);
                }
            }
        }
    }
    (measured, blind)
}

/// Limits `target` to within `rate · dt` of `last` and to `±max`.
fn rate_limit(last: f64, target: f64, rate: f64, dt: f64, max: f64) -> f64 {
    target
        .clamp(last - rate * dt, last + rate * dt)
        .clamp(-max, max)
}

/// One control step: the command for `pose` following `path`, given the
/// latest `scan`; `dt` is the control period (s). Updates `state`.
pub fn follow(
    config: &FollowerConfig,
    state: &mut FollowerState,
    pose: &Pose2,
    path: &Path,
    scan: &LaserScan,
    dt: f64,
) -> Result<Twist> {
    positive("dt", dt)?;
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite()) {
        return Err(ControlError::InvalidArgument {
            name: "pose",
            reason: format!("{pose:?} is not finite"),
        });
    }
    let goal = path.end();
    let d_goal = (goal[0] - pose.x).hypot(goal[1] - pose.y);
    let stop = |state: &mut FollowerState| {
        let cmd = Twist {
            v: rate_limit(state.last.v, 0.0, config.max_accel, dt, config.max_v),
            omega: rate_limit(
                state.last.omega,
                0.0,
                config.max_alpha,
                dt,
                config.max_omega,
            ),
        };
        state.last = cmd;
        cmd
    };
    if (state.mode == Mode::Arrived && d_goal <= config.rearm_radius)
        || d_goal <= config.stop_radius
    {
        state.mode = Mode::Arrived;
        return Ok(stop(state));
    }
    if state.mode == Mode::Arrived {
        state.mode = Mode::TurnInPlace;
    }

    let (s, _) = path.project(
        [pose.x, pose.y],
        state.progress - PROJECTION_BEHIND_M,
        state.progress + PROJECTION_AHEAD_M,
    );
    state.progress = state.progress.max(s);
    let target = path.point_at(state.progress + config.lookahead);
    let (c, sn) = (pose.theta.cos(), pose.theta.sin());
    let (dx, dy) = (target[0] - pose.x, target[1] - pose.y);
    let (xt, yt) = (c * dx + sn * dy, -sn * dx + c * dy);
    let heading_error = yt.atan2(xt);

    if state.mode == Mode::TurnInPlace && heading_error.abs() < config.turn_in_place_exit {
        state.mode = Mode::Track;
    } else if heading_error.abs() > config.turn_in_place_enter {
        state.mode = Mode::TurnInPlace;
    }

    if state.mode == Mode::TurnInPlace {
        // Brake the yaw rate in time: |ω| ≤ sqrt(2·α·|error|).
        let w = (config.turn_gain * heading_error.abs())
            .min((2.0 * config.max_alpha * YAW_BRAKE_FRACTION * heading_error.abs()).sqrt())
            .min(config.max_omega);
        state.free_distance = free_distance(config, scan, 0.0);
        let cmd = Twist {
            v: rate_limit(state.last.v, 0.0, config.max_accel, dt, config.max_v),
            omega: rate_limit(
                state.last.omega,
                w * heading_error.signum(),
                config.max_alpha,
                dt,
                config.max_omega,
            ),
        };
        state.last = cmd;
        return Ok(cmd);
    }

    let l2 = xt * xt + yt * yt;
    let kappa = if l2 > 1e-12 { 2.0 * yt / l2 } else { 0.0 };
    let (measured, blind) = free_distances(config, scan, kappa);
    let free = measured.min(blind);
    state.free_distance = free;
    let mut v = config.cruise_v.min(config.max_v);
    if kappa.abs() > 1e-9 {
        v = v
            .min(config.max_omega / kappa.abs())
            .min((config.max_lateral_accel / kappa.abs()).sqrt());
    }
    let to_stop = (d_goal - config.stop_radius).max(0.0);
    v = v.min(
        (2.0 * config.decel * to_stop)
            .sqrt()
            .max(config.min_approach_v),
    );
    let room = (free - config.stop_gap).max(0.0);
    v = v.min((2.0 * config.decel * room).sqrt());
    if measured < 0.5 * config.stop_gap {
        // Something came at the waiting robot: give way, back along the path
        // it came by (which was free).
        v = -config.reverse_v;
    }
    let v = rate_limit(state.last.v, v, config.max_accel, dt, config.max_v).max(-config.reverse_v);
    let omega = rate_limit(
        state.last.omega,
        kappa * v,
        config.max_alpha,
        dt,
        config.max_omega,
    );
    let cmd = Twist { v, omega };
    state.last = cmd;
    Ok(cmd)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn empty_scan() -> LaserScan {
        LaserScan {
            stamp: 0.0,
            angle_min: -0.5,
            angle_max: 0.5,
            angle_increment: 1.0 / 63.0,
            range_min: 0.45,
            range_max: 4.0,
            ranges: vec![f64::INFINITY; 64],
        }
    }

    /// Integrates the unicycle exactly over `dt`.
    fn integrate(p: &mut Pose2, cmd: Twist, dt: f64) {
        if cmd.omega.abs() < 1e-9 {
            p.x += cmd.v * dt * p.theta.cos();
            p.y += cmd.v * dt * p.theta.sin();
        } else {
            let th = p.theta + cmd.omega * dt;
            p.x += cmd.v / cmd.omega * (th.sin() - p.theta.sin());
            p.y -= cmd.v / cmd.omega * (th.cos() - p.theta.cos());
            p.theta = th;
        }
    }

    #[test]
    fn follows_a_curved_path_within_limits_and_stops_at_the_goal() {
        // A quarter circle of radius 1.5 m, then a straight.
        let mut pts: Vec<[f64; 2]> = (0..=60)
            .map(|k| {
                let a = k as f64 / 60.0 * std::f64::consts::FRAC_PI_2;
                [1.5 * a.sin(), 1.5 - 1.5 * a.cos()]
            })
            .collect();
        pts.push([1.5, 3.0]);
        let path = Path::new(pts).unwrap();
        let cfg = FollowerConfig::default();
        let mut st = FollowerState::default();
        let mut pose = Pose2::default();
        let dt = 0.05;
        let mut last = Twist::default();
        let mut max_dev: f64 = 0.0;
        for _ in 0..400 {
            let cmd = follow(&cfg, &mut st, &pose, &path, &empty_scan(), dt).unwrap();
            assert!(cmd.v.abs() <= cfg.max_v + 1e-12 && cmd.omega.abs() <= cfg.max_omega + 1e-12);
            assert!((cmd.v - last.v).abs() <= cfg.max_accel * dt + 1e-12);
            assert!((cmd.omega - last.omega).abs() <= cfg.max_alpha * dt + 1e-12);
            last = cmd;
            integrate(&mut pose, cmd, dt);
            max_dev = max_dev.max(path.project([pose.x, pose.y], 0.0, 10.0).1);
        }
        assert_eq!(st.mode, Mode::Arrived);
        let d = (pose.x - 1.5).hypot(pose.y - 3.0);
        assert!(d <= cfg.stop_radius + 0.01, "stopped {d} m from the goal");
        assert!(max_dev < 0.05, "deviation {max_dev}");
        assert_eq!(last, Twist::default());
    }

    #[test]
    fn turns_in_place_first_when_the_path_is_behind() {
        let path = Path::new(vec![[0.0, 0.0], [0.0, -2.0]]).unwrap();
        let cfg = FollowerConfig::default();
        let mut st = FollowerState::default();
        let mut pose = Pose2::default();
        let mut turned = 0;
        for _ in 0..40 {
            let cmd = follow(&cfg, &mut st, &pose, &path, &empty_scan(), 0.05).unwrap();
            integrate(&mut pose, cmd, 0.05);
            if st.mode == Mode::TurnInPlace {
                turned += 1;
                assert_eq!(cmd.v, 0.0);
                assert!(cmd.omega < 0.0, "turns clockwise toward -y");
            }
        }
        assert!(turned > 5, "turned in place for {turned} steps");
        assert!(pose.x.abs() < 0.05 && pose.y < -0.1, "{pose:?}");
        assert!(
            (pose.theta + std::f64::consts::FRAC_PI_2).abs() < 0.15,
            "theta {}",
            pose.theta
        );
    }

    #[test]
    fn slows_and_stops_for_an_obstacle_in_the_way_and_ignores_one_beside() {
        let path = Path::new(vec![[0.0, 0.0], [5.0, 0.0]]).unwrap();
        let cfg = FollowerConfig::default();
        let mut scan = empty_scan();
        // A point 1.0 m dead ahead.
        scan.ranges[32] = 1.0 / (scan.angle_min + 32.0 * scan.angle_increment).cos();
        let mut st = FollowerState {
            mode: Mode::Track,
            ..Default::default()
        };
        let mut pose = Pose2::default();
        let obstacle_x = pose.x + 1.0;
        for _ in 0..200 {
            // Keep the scan consistent with the robot's motion.
            let r = obstacle_x - pose.x;
            scan.ranges[32] = if r < scan.range_min {
                f64::NEG_INFINITY
            } else {
                r
            };
            let cmd = follow(&cfg, &mut st, &pose, &path, &scan, 0.05).unwrap();
            integrate(&mut pose, cmd, 0.05);
            assert!(
                obstacle_x - pose.x > cfg.robot_radius,
                "touched the obstacle"
            );
        }
        assert!(st.last.v.abs() < 1e-9, "stopped");
        let gap = obstacle_x - pose.x - cfg.robot_radius;
        assert!(gap > 0.05 && gap < 0.3, "stopped {gap} m short");
        // A point 0.5 m to the side does not block.
        let mut side = empty_scan();
        side.ranges[0] = 0.5 / (-side.angle_min).sin();
        assert!(free_distance(&cfg, &side, 0.0).is_infinite());
    }

    #[test]
    fn backs_off_from_something_coming_at_it_but_not_from_a_blind_beam() {
        let path = Path::new(vec![[0.0, 0.0], [5.0, 0.0]]).unwrap();
        let cfg = FollowerConfig::default();
        let mut scan = empty_scan();
        scan.range_min = 0.05;
        // Measured 0.2 m ahead: 0.023 m from the body.
        scan.ranges[32] = 0.2;
        let mut st = FollowerState {
            mode: Mode::Track,
            ..Default::default()
        };
        let mut cmd = Twist::default();
        for _ in 0..10 {
            cmd = follow(&cfg, &mut st, &Pose2::default(), &path, &scan, 0.05).unwrap();
        }
        assert!((cmd.v + cfg.reverse_v).abs() < 1e-12, "{cmd:?}");
        // Too close to measure: stop, but do not reverse blindly.
        scan.range_min = 0.45;
        scan.ranges[32] = f64::NEG_INFINITY;
        let mut st = FollowerState {
            mode: Mode::Track,
            ..Default::default()
        };
        for _ in 0..10 {
            cmd = follow(&cfg, &mut st, &Pose2::default(), &path, &scan, 0.05).unwrap();
        }
        assert_eq!(cmd.v, 0.0);
    }

    #[test]
    fn too_close_beams_block_and_no_return_beams_do_not() {
        let cfg = FollowerConfig::default();
        let mut scan = empty_scan();
        assert!(free_distance(&cfg, &scan, 0.3).is_infinite());
        scan.ranges[32] = f64::NEG_INFINITY;
        assert_eq!(free_distance(&cfg, &scan, 0.0), 0.0);
        scan.ranges[32] = f64::NAN;
        assert!(free_distance(&cfg, &scan, 0.0).is_infinite());
    }

    #[test]
    fn contact_distance_on_an_arc_is_exact() {
        // Point on the arc of radius 1 (κ = 1) a quarter turn ahead: centre travels
        // π/2 minus the disc's reach.
        let d = travel_to_contact(1.0, 1.0, 1.0, 0.2, 5.0).unwrap();
        assert!(
            (d - (std::f64::consts::FRAC_PI_2 - 0.2)).abs() < 1e-12,
            "{d}"
        );
        // Mirrored for a right turn.
        let d = travel_to_contact(1.0, -1.0, -1.0, 0.2, 5.0).unwrap();
        assert!(
            (d - (std::f64::consts::FRAC_PI_2 - 0.2)).abs() < 1e-12,
            "{d}"
        );
        assert!(travel_to_contact(1.0, 1.0, -1.0, 0.2, 5.0).is_none());
    }

    #[test]
    fn bad_inputs_are_errors() {
        let path = Path::new(vec![[0.0, 0.0], [1.0, 0.0]]).unwrap();
        let cfg = FollowerConfig::default();
        let mut st = FollowerState::default();
        let bad = Pose2 {
            x: f64::NAN,
            ..Default::default()
        };
        assert!(follow(&cfg, &mut st, &bad, &path, &empty_scan(), 0.05).is_err());
        assert!(follow(&cfg, &mut st, &Pose2::default(), &path, &empty_scan(), 0.0).is_err());
        let e = FollowerConfig { decel: 2.0, ..cfg }
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("decel"), "{e}");
        let e = FollowerConfig {
            lookahead: -1.0,
            ..cfg
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("lookahead"), "{e}");
    }
}
