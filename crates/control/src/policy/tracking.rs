//! The GMR tracking policy (docs/method.md §9–10): a [`Controller`] that drives the
//! robot along the learned trajectory.
//!
//! Each control step, at the observation of step k:
//! 1. **Time index.** The policy keeps its own time τ on the model's time axis
//!    [0, D̄] and queries GMR at τ + h (h = `horizon_steps` · Δt; the paper's
//!    t_{k+1} is one step). How τ advances is [`TimeIndexing`]:
//!    the clock (τ = time since reset, the paper), a phase that pauses while
//!    the robot lags behind x̂(τ), or the nearest point of the GMR mean curve.
//!    The default, chosen by measuring closed-loop success (README "Tracking
//!    policy"), is the clock with a 0.5 s look-ahead (h = 10 steps).
//! 2. **GMR** of every variable at τ + h gives x̂, θ̂, d̂_ro, d̂_rg with
//!    covariances; weights W = Σ̂⁻¹.
//! 3. **Solve** (gmm-core's [`TrackingSolve`]): x* fuses x̂, o − d̂_rg (o the
//!    goal of the view the policy was reset with) and p_k − d̂_ro, where p_k is
//!    the closest point of the current scan (the shortest valid beam, put in
//!    the world with the odometry pose). The obstacle term is dropped without
//!    a valid beam, and when the measured d_ro = p_k − x_k falls outside the
//!    Mahalanobis gate `obstacle_gate` of d̂_ro (it is then another surface
//!    than the one the demonstrations saw). ẋ* = (x* − x_k)/h.
//! 4. **Non-holonomic conversion** ([`diff_drive_command`]): v = u_x with
//!    u = R(θ_k)ᵀ ẋ* (forward only: the demonstrations never reverse);
//!    the heading target fuses the motion direction φ = atan2(ẋ*_y, ẋ*_x)
//!    (variance σ_⊥²/‖x* − x_k‖², the spread of x* across the motion over the
//!    step length) with θ̂ (the GMR variance plus (‖x_k − x̂(τ)‖/`rejoin_m`)²:
//!    θ̂ is the heading *on* the path) by their precisions; ω =
//!    dθ̂/dt (feed-forward, the GMR mean's derivative) + k_θ · wrap(target − θ_k).
//!    Then both are saturated to the robot's limits; v is also scaled down
//!    while the heading error is large, so the robot turns before it drives
//!    off sideways, and capped by √(2·`brake_decel`·d_goal) near the goal.
//! 5. **Stop** once the goal is within `stop_tolerance_m` of the odometry
//!    position: (0, 0) from then on (latched). Past the end of the learned
//!    trajectory the query is clamped to D̄, whose x̂ and o − d̂_rg both sit at
//!    the goal, so a robot that is late still converges and stops.
//!
//! The policy only uses what the robot measures: it is a
//! [`SensorController`], so it is given the [`SensorView`] (clock, odometry,
//! scan, goal) and never the map, the ground-truth pose or the simulator's
//! closest point (see [`crate::controller`]).

use base::angle::wrap_angle;
use gmm_core::gmr::{Gmr, GmrPrediction};
use gmm_core::tracking::{
    TrackingSolution, TrackingSolve, TrackingState, TrackingTargets, weight_from_covariance,
};
use nalgebra::Matrix2;
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Pose2, Twist};

use crate::controller::{Access, Controller, SensorController, SensorView};
use crate::error::{ControlError, Result, positive};
use crate::learn::dataset::Variable;
use crate::learn::policy_model::PolicyModel;
use crate::policy::reference::Reference;

/// Spacing of the samples of the mean curve x̂(·) that the `Nearest` time
/// index searches, in control steps: finer than a step, so that the time
/// index found advances smoothly from one step to the next.
const CURVE_SPACING_STEPS: f64 = 0.25;

/// How the policy's time τ advances (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeIndexing {
    /// τ = time since reset (the paper's pure time indexing).
    Clock,
    /// τ advances by Δt·s per step, s = clamp(1 − (e − `lag_free_m`)/(`lag_stop_m` − `lag_free_m`), 0, 1)
    /// with e = ‖x̂(τ) − x_k‖: the reference waits for a robot that lags.
    Phase {
        /// Lag below which time runs at full speed (m).
        lag_free_m: f64,
        /// Lag at which time stops (m).
        lag_stop_m: f64,
    },
    /// The clock, but never behind the robot: τ = max(τ_prev + Δt, the time
    /// of the nearest point of the GMR mean curve within `window_s` ahead),
    /// so a robot that starts (or gets) ahead of x̂ is not sent back.
    ClockCatchUp {
        /// Search window ahead of the previous τ (s).
        window_s: f64,
    },
    /// τ = the time of the nearest point of the GMR mean curve x̂(·) to x_k,
    /// searched forward from the previous τ over `window_s` seconds (never
    /// backwards, so the robot cannot be sent back along the path).
    Nearest {
        /// Search window ahead of the previous τ (s).
        window_s: f64,
    },
}

/// Parameters of the policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyConfig {
    /// How τ advances.
    pub time_indexing: TimeIndexing,
    /// Look-ahead h in control steps (≥ 1; the paper: 1).
    pub horizon_steps: usize,
    /// Heading feedback gain k_θ (1/s).
    pub heading_gain: f64,
    /// Heading error (rad) at which v is scaled to 0 (cos-like taper below it).
    pub turn_in_place_rad: f64,
    /// Distance over which a robot off the path rejoins it (m), see the module docs.
    pub rejoin_m: f64,
    /// Braking deceleration of the goal slow-down (m/s²).
    pub brake_decel: f64,
    /// Stop within this distance of the goal (m).
    pub stop_tolerance_m: f64,
    /// Mahalanobis² gate of the obstacle term (default 4.0, the χ²₂ 86 % quantile).
    pub obstacle_gate: f64,
    /// Whether to use the obstacle term at all.
    pub use_obstacle: bool,
    /// |v| limit (m/s).
    pub max_v: f64,
    /// |ω| limit (rad/s).
    pub max_omega: f64,
    /// Control period Δt (s).
    pub dt: f64,
    /// Sensor mount offset ahead of the centre (m).
    pub sensor_offset: f64,
}

impl PolicyConfig {
    /// Defaults matched to a world: its robot limits, control period and sensor offset.
    pub fn for_world(world: &WorldConfig) -> Self {
        Self {
            time_indexing: TimeIndexing::Clock,
            horizon_steps: 10,
            heading_gain: 4.0,
            turn_in_place_rad: std::f64::consts::FRAC_PI_2,
            rejoin_m: 0.3,
            brake_decel: 0.5 * world.robot.max_accel,
            stop_tolerance_m: 0.05,
            obstacle_gate: 4.0,
            use_obstacle: true,
            max_v: world.robot.max_v,
            max_omega: world.robot.max_omega,
            dt: 1.0 / world.control_hz,
            sensor_offset: world.sensor.mount_offset,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("PolicyConfig.heading_gain", self.heading_gain)?;
        positive("PolicyConfig.turn_in_place_rad", self.turn_in_place_rad)?;
        positive("PolicyConfig.stop_tolerance_m", self.stop_tolerance_m)?;
        positive("PolicyConfig.rejoin_m", self.rejoin_m)?;
        positive("PolicyConfig.obstacle_gate", self.obstacle_gate)?;
        positive("PolicyConfig.brake_decel", self.brake_decel)?;
        positive("PolicyConfig.max_v", self.max_v)?;
        positive("PolicyConfig.max_omega", self.max_omega)?;
        positive("PolicyConfig.dt", self.dt)?;
        if !self.sensor_offset.is_finite() {
            return Err(ControlError::InvalidArgument {
                name: "PolicyConfig.sensor_offset",
                reason: format!("{} must be finite", self.sensor_offset),
            });
        }
        if self.horizon_steps == 0 {
            return Err(ControlError::InvalidArgument {
                name: "PolicyConfig.horizon_steps",
                reason: "must be >= 1 (1 = the paper's next step)".into(),
            });
        }
        match self.time_indexing {
            TimeIndexing::Clock => {}
            TimeIndexing::Phase {
                lag_free_m,
                lag_stop_m,
            } => {
                if !(lag_free_m.is_finite() && lag_free_m >= 0.0 && lag_stop_m > lag_free_m) {
                    return Err(ControlError::InvalidArgument {
                        name: "PolicyConfig.time_indexing",
                        reason: format!(
                            "Phase lags {lag_free_m} / {lag_stop_m}: need 0 <= lag_free_m < lag_stop_m"
                        ),
                    });
                }
                positive("PolicyConfig.time_indexing.lag_stop_m", lag_stop_m)?;
            }
            TimeIndexing::Nearest { window_s } | TimeIndexing::ClockCatchUp { window_s } => {
                positive("PolicyConfig.time_indexing.window_s", window_s)?
            }
        }
        Ok(())
    }
}

/// What the policy computed at its last step (for plots and reports).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// The query time τ + h (s on the model's axis).
    pub t_query: f64,
    /// x̂.
    pub x_hat: [f64; 2],
    /// θ̂.
    pub theta_hat: f64,
    /// x*.
    pub x_star: [f64; 2],
    /// ẋ* (world frame).
    pub x_dot: [f64; 2],
    /// Body-frame desired velocity u = R(θ)ᵀẋ*.
    pub u: [f64; 2],
    /// The heading target after fusion.
    pub heading_target: f64,
    /// Whether the obstacle term was used.
    pub obstacle_used: bool,
    /// The command.
    pub cmd: Twist,
}

/// The learned GMR tracking policy.
#[derive(Debug, Clone)]
pub struct TrackingPolicy {
    model: PolicyModel,
    config: PolicyConfig,
    gmr: [Gmr; 4],
    pred: [GmrPrediction; 4],
    solve: TrackingSolve,
    /// GMR mean curve x̂ on a fine grid (for `Nearest`).
    curve: Vec<(f64, [f64; 2])>,
    goal: Option<[f64; 2]>,
    tau: f64,
    /// x̂(τ), the reference point of the current time.
    reference: [f64; 2],
    /// dτ/dt of the last step (1 for the clock).
    rate: f64,
    stopped: bool,
    last: Option<StepInfo>,
    /// A desired trajectory replacing the GMR means (None: the GMR's own).
    desired: Option<std::sync::Arc<dyn Reference>>,
}

/// The command for a desired world-frame velocity `x_dot` of a robot at
/// heading `theta`, steering to `heading_target` with feed-forward
/// `omega_ff` (module docs, step 4): v = u_x (≥ 0) tapered by the heading
/// error, ω = ω_ff + k_θ·wrap(target − θ), both saturated.
pub fn diff_drive_command(
    x_dot: [f64; 2],
    theta: f64,
    heading_target: f64,
    omega_ff: f64,
    config: &PolicyConfig,
) -> Twist {
    let (s, c) = theta.sin_cos();
    let u_x = c * x_dot[0] + s * x_dot[1];
    let err = wrap_angle(heading_target - theta);
    let taper = (1.0 - err.abs() / config.turn_in_place_rad).clamp(0.0, 1.0);
    let v = (u_x * taper).clamp(0.0, config.max_v);
    let omega = (omega_ff + config.heading_gain * err).clamp(-config.max_omega, config.max_omega);
    Twist { v, omega }
}

/// The heading target: the motion direction φ (variance `var_phi`) fused
/// with θ̂ (variance `var_theta`) by their precisions, on the circle.
pub fn fuse_heading(phi: f64, var_phi: f64, theta_hat: f64, var_theta: f64) -> f64 {
    if !var_phi.is_finite() {
        return theta_hat;
    }
    let w = var_theta / (var_theta + var_phi);
    theta_hat + w * wrap_angle(phi - theta_hat)
}

/// The heading the demonstrations had on the path at the query time, for
/// [`solve_and_convert`] (docs/method.md §10, step 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingPrior {
    /// θ̂ (rad, may be unwrapped).
    pub theta_hat: f64,
    /// Its variance σ_θ² (rad²), already grown by how far the robot is off the path.
    pub var_theta: f64,
    /// The feed-forward turn rate ω_ff (rad/s), already scaled by dτ/dt.
    pub omega_ff: f64,
}

/// What [`solve_and_convert`] computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolvedCommand {
    /// The §9 solve: x*, ẋ* and the total weight.
    pub solution: TrackingSolution,
    /// The heading target after fusion.
    pub heading_target: f64,
    /// The command, saturated and slowed near the goal.
    pub cmd: Twist,
}

/// The METHOD §8 solve and the differential-drive conversion that every
/// time-indexed policy shares (docs/method.md §9–10, steps 3–4 of the module
/// docs): x* and ẋ* from `targets` at `state`; the heading target, the motion
/// direction φ = atan2(ẋ*) with variance σ_⊥²/‖x* − x_k‖² fused with
/// `heading` by their precisions; [`diff_drive_command`]; and the goal
/// slow-down v ≤ √(2·`brake_decel`·d_goal).
///
/// Without a heading prior (a model with no θ̂, e.g. the TP-GMM policy) the
/// target is φ itself, or the robot's own heading when x* = x_k, with no
/// feed-forward.
///
/// # Errors
/// The solve's: a non-finite input, a weight that is not positive
/// semi-definite, or a singular total weight.
pub fn solve_and_convert(
    solve: &TrackingSolve,
    state: &TrackingState,
    targets: &TrackingTargets,
    heading: Option<HeadingPrior>,
    config: &PolicyConfig,
) -> Result<SolvedCommand> {
    let x_k = state.x_k;
    let sol = solve.solve(state, targets)?;
    let step = [sol.x_star[0] - x_k[0], sol.x_star[1] - x_k[1]];
    let len2 = step[0] * step[0] + step[1] * step[1];
    let phi = step[1].atan2(step[0]);
    let (heading_target, omega_ff) = match heading {
        Some(prior) => {
            let var_phi = if len2 > 0.0 {
                // Spread of x* across the motion direction, over the step length².
                let cov = sol
                    .total_weight
                    .try_inverse()
                    .unwrap_or_else(|| Matrix2::from_diagonal_element(f64::INFINITY));
                let n = [-phi.sin(), phi.cos()];
                let perp = n[0] * (cov[(0, 0)] * n[0] + cov[(0, 1)] * n[1])
                    + n[1] * (cov[(1, 0)] * n[0] + cov[(1, 1)] * n[1]);
                perp / len2
            } else {
                f64::INFINITY
            };
            (
                fuse_heading(phi, var_phi, prior.theta_hat, prior.var_theta),
                prior.omega_ff,
            )
        }
        None if len2 > 0.0 => (phi, 0.0),
        None => (state.theta_k, 0.0),
    };
    let mut cmd = diff_drive_command(sol.x_dot, state.theta_k, heading_target, omega_ff, config);
    // Goal slow-down: never faster than what stops at the goal with the
    // braking deceleration, so the latched stop does not overshoot.
    let d_goal = (state.goal[0] - x_k[0]).hypot(state.goal[1] - x_k[1]);
    cmd.v = cmd.v.min((2.0 * config.brake_decel * d_goal).sqrt());
    Ok(SolvedCommand {
        solution: sol,
        heading_target,
        cmd,
    })
}

/// The closest valid return of `scan` in the world frame for a robot at
/// `pose` whose sensor sits `offset` ahead (None when every beam is out of range).
pub fn closest_scan_point(scan: &LaserScan, pose: &Pose2, offset: f64) -> Option<[f64; 2]> {
    let mut best: Option<(f64, [f64; 2])> = None;
    for (i, &r) in scan.ranges.iter().enumerate() {
        if r.is_finite() && r >= scan.range_min && r <= scan.range_max {
            let a = scan.angle_min + i as f64 * scan.angle_increment;
            // Body frame: the sensor origin is `offset` ahead of the centre.
            let b = [offset + r * a.cos(), r * a.sin()];
            let d2 = b[0] * b[0] + b[1] * b[1];
            if best.is_none_or(|(bd, _)| d2 < bd) {
                best = Some((d2, b));
            }
        }
    }
    best.map(|(_, b)| {
        let (s, c) = pose.theta.sin_cos();
        [pose.x + c * b[0] - s * b[1], pose.y + s * b[0] + c * b[1]]
    })
}

fn m2(cov: &nalgebra::DMatrix<f64>) -> Matrix2<f64> {
    // Symmetrise: GMR's covariance is symmetric up to rounding.
    let off = 0.5 * (cov[(0, 1)] + cov[(1, 0)]);
    Matrix2::new(cov[(0, 0)], off, off, cov[(1, 1)])
}

impl TrackingPolicy {
    /// A policy from a model bundle.
    pub fn new(model: PolicyModel, config: PolicyConfig) -> Result<Self> {
        config.validate()?;
        let gmr: [Gmr; 4] = [
            Gmr::new(&model.variable(Variable::X).gmm, &[0], &[1, 2])?,
            Gmr::new(&model.variable(Variable::Theta).gmm, &[0], &[1])?,
            Gmr::new(&model.variable(Variable::DRo).gmm, &[0], &[1, 2])?,
            Gmr::new(&model.variable(Variable::DRg).gmm, &[0], &[1, 2])?,
        ];
        let pred = [
            gmr[0].new_prediction(),
            gmr[1].new_prediction_with_derivative(),
            gmr[2].new_prediction(),
            gmr[3].new_prediction(),
        ];
        let n = (model.mean_duration / (CURVE_SPACING_STEPS * config.dt)).ceil() as usize + 1;
        let mut curve = Vec::with_capacity(n + 1);
        let mut p = gmr[0].new_prediction();
        for i in 0..=n {
            let t = model.mean_duration * i as f64 / n as f64;
            gmr[0].predict_into(&[t], &mut p)?;
            curve.push((t, [p.mean[0], p.mean[1]]));
        }
        Ok(Self {
            solve: TrackingSolve::new(config.dt * config.horizon_steps as f64)?,
            model,
            config,
            gmr,
            pred,
            curve,
            goal: None,
            tau: 0.0,
            rate: 1.0,
            reference: [0.0; 2],
            stopped: false,
            last: None,
            desired: None,
        })
    }

    /// The same policy tracking `reference` instead of the GMR means: x̂, θ̂
    /// (and its rate), d̂_rg and d̂_ro come from `reference` at the policy's
    /// time, the weights W = Σ̂⁻¹ from the model's GMR at
    /// [`Reference::model_time`]; everything else (time indexing, solve,
    /// differential-drive conversion, stop) is unchanged.
    pub fn with_reference(mut self, reference: std::sync::Arc<dyn Reference>) -> Self {
        let d = reference.duration();
        let n = (d / (CURVE_SPACING_STEPS * self.config.dt)).ceil() as usize + 1;
        self.curve = (0..=n)
            .map(|i| {
                let t = d * i as f64 / n as f64;
                (t, reference.at(t).x)
            })
            .collect();
        self.desired = Some(reference);
        self
    }

    /// The end of the tracked trajectory (s): D̄, or the reference's duration.
    pub fn end_time(&self) -> f64 {
        self.desired
            .as_ref()
            .map_or(self.model.mean_duration, |r| r.duration())
    }

    /// The model.
    pub fn model(&self) -> &PolicyModel {
        &self.model
    }

    /// The parameters.
    pub fn config(&self) -> &PolicyConfig {
        &self.config
    }

    /// The policy's current time τ on the model's axis (s).
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// What the last step computed.
    pub fn last_step(&self) -> Option<&StepInfo> {
        self.last.as_ref()
    }

    /// The desired x̂ at `t` (s; the GMR mean, or the reference's), for
    /// plots of the expected path.
    pub fn expected_position(&mut self, t: f64) -> Result<[f64; 2]> {
        if let Some(r) = &self.desired {
            return Ok(r.at(t).x);
        }
        let t = t.clamp(0.0, self.model.mean_duration);
        self.gmr[0].predict_into(&[t], &mut self.pred[0])?;
        Ok([self.pred[0].mean[0], self.pred[0].mean[1]])
    }

    /// Time of the point of the GMR mean curve nearest to `x_k` in
    /// [τ, τ + `window_s`].
    fn nearest_ahead(&self, x_k: [f64; 2], window_s: f64) -> f64 {
        let (lo, hi) = (self.tau, self.tau + window_s);
        let mut best = (f64::INFINITY, self.tau);
        for &(t, p) in &self.curve {
            if t >= lo && t <= hi {
                let d = (p[0] - x_k[0]).hypot(p[1] - x_k[1]);
                if d < best.0 {
                    best = (d, t);
                }
            }
        }
        best.1
    }

    fn advance_tau(&mut self, view: &SensorView<'_>, x_k: [f64; 2]) -> Result<()> {
        let dt = self.config.dt;
        let end = self.end_time();
        self.tau = match self.config.time_indexing {
            TimeIndexing::Clock => view.t,
            TimeIndexing::Phase {
                lag_free_m,
                lag_stop_m,
            } => {
                if self.last.is_none() {
                    0.0
                } else {
                    let x_ref = self.expected_position(self.tau)?;
                    let lag = (x_ref[0] - x_k[0]).hypot(x_ref[1] - x_k[1]);
                    let s = (1.0 - (lag - lag_free_m) / (lag_stop_m - lag_free_m)).clamp(0.0, 1.0);
                    self.rate = s;
                    self.tau + dt * s
                }
            }
            TimeIndexing::Nearest { window_s } => self.nearest_ahead(x_k, window_s),
            TimeIndexing::ClockCatchUp { window_s } => {
                let clock = if self.last.is_none() {
                    0.0
                } else {
                    self.tau + dt
                };
                clock.max(self.nearest_ahead(x_k, window_s))
            }
        }
        .min(end);
        Ok(())
    }
}

impl Controller for TrackingPolicy {
    fn name(&self) -> &str {
        "paper"
    }

    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}

impl SensorController for TrackingPolicy {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.goal = Some(view.goal);
        self.tau = 0.0;
        self.rate = 1.0;
        self.stopped = false;
        self.last = None;
        Ok(())
    }

    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        let goal = self
            .goal
            .ok_or_else(|| ControlError::NotReset(self.name().into()))?;
        let pose = view.odom.pose;
        let x_k = [pose.x, pose.y];
        if (goal[0] - x_k[0]).hypot(goal[1] - x_k[1]) <= self.config.stop_tolerance_m {
            self.stopped = true;
        }
        if self.stopped {
            return Ok(Twist { v: 0.0, omega: 0.0 });
        }
        self.advance_tau(view, x_k)?;
        self.reference = self.expected_position(self.tau)?;
        let h = self.config.dt * self.config.horizon_steps as f64;
        let end = self.end_time();
        let tq = (self.tau + h).min(end);
        let desired = self.desired.as_ref().map(|r| r.at(tq));
        let t_model = self.desired.as_ref().map_or(tq, |r| r.model_time(tq));
        for (g, p) in self.gmr.iter().zip(self.pred.iter_mut()) {
            g.predict_into(&[t_model], p)?;
        }
        let [px, pth, pro, prg] = &self.pred;
        // The means: the reference's when one is set, else the GMR's.
        let (x_hat, theta_hat, d_rg_hat, d_ro_hat) = match &desired {
            Some(d) => (d.x, d.theta, d.d_rg, d.d_ro),
            None => (
                [px.mean[0], px.mean[1]],
                pth.mean[0],
                [prg.mean[0], prg.mean[1]],
                [pro.mean[0], pro.mean[1]],
            ),
        };
        let w_ro = weight_from_covariance(&m2(&pro.cov))?;
        // Gate: the seen point must be one the demonstrations could have
        // seen here (measured d_ro within the chi-square gate of d̂_ro);
        // otherwise it is another obstacle and its term would drag x* away.
        let obstacle_point = if self.config.use_obstacle {
            closest_scan_point(view.scan, &pose, self.config.sensor_offset).filter(|p| {
                let e = nalgebra::Vector2::new(
                    p[0] - x_k[0] - d_ro_hat[0],
                    p[1] - x_k[1] - d_ro_hat[1],
                );
                (e.transpose() * w_ro * e)[(0, 0)] <= self.config.obstacle_gate
            })
        } else {
            None
        };
        let state = TrackingState {
            x_k,
            theta_k: pose.theta,
            goal,
            obstacle_point,
        };
        let targets = TrackingTargets {
            x_hat,
            w_x: weight_from_covariance(&m2(&px.cov))?,
            theta_hat,
            d_rg_hat,
            w_rg: weight_from_covariance(&m2(&prg.cov))?,
            d_ro_hat,
            w_ro,
        };
        // θ̂ is the demonstrations' heading *at x̂*: a robot a lateral
        // distance e⊥ off the path that rejoins it over `rejoin_m` must point
        // about e⊥/rejoin_m away from θ̂, so θ̂'s variance grows by that squared.
        let x_ref = self.reference;
        let off = (x_ref[0] - x_k[0]).hypot(x_ref[1] - x_k[1]);
        let var_theta = pth.cov[(0, 0)] + (off / self.config.rejoin_m).powi(2);
        // Feed-forward only while the reference moves (dθ̂/dt·dτ/dt is 0 at the end).
        let omega_ff = match &desired {
            _ if tq >= end => 0.0,
            Some(d) => d.theta_rate,
            None => pth.dmean.as_ref().map_or(0.0, |d| d[(0, 0)]),
        };
        let heading = HeadingPrior {
            theta_hat,
            var_theta,
            omega_ff: omega_ff * self.rate,
        };
        let SolvedCommand {
            solution: sol,
            heading_target,
            cmd,
        } = solve_and_convert(&self.solve, &state, &targets, Some(heading), &self.config)?;
        let (s, c) = pose.theta.sin_cos();
        self.last = Some(StepInfo {
            t_query: tq,
            x_hat: targets.x_hat,
            theta_hat: targets.theta_hat,
            x_star: sol.x_star,
            x_dot: sol.x_dot,
            u: [
                c * sol.x_dot[0] + s * sol.x_dot[1],
                -s * sol.x_dot[0] + c * sol.x_dot[1],
            ],
            heading_target,
            obstacle_used: obstacle_point.is_some(),
            cmd,
        });
        Ok(cmd)
    }
}
