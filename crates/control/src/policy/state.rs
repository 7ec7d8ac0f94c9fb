//! The time-free state policy (the paper's future work ii, docs/method.md §15): GMR
//! from what the robot perceives to what it commands, with no clock.
//!
//! # Inputs (the features), and why
//! Each control step the policy builds, from the [`SensorView`] alone
//! (odometry pose, the latest scan, the goal it was told):
//!
//! | column | feature | unit |
//! |---|---|---|
//! | 0 | d_g, the goal's distance from the odometry position | m |
//! | 1 | β_g, the goal's bearing in the body frame, wrap(atan2(o − x) − θ) ∈ (−π, π] | rad |
//! | 2 … 1+S | the minimum range of each of S equal sectors of the scan (default S = 3, ≈ 19° each across the Kinect's 57° fan), right to left, capped at `range_cap_m` (default 1.5 m) | m |
//! | 2+S, 3+S | with `side_memory` (`train --state-side-memory`; off by default): the nearest remembered return beside the robot, right then left: the distance from the robot's centre to the closest point of the short-term obstacle memory ([`crate::perception`], returns kept 2.5 s in the odometry frame) whose body-frame bearing is outside the fan, within ±135°, capped at `range_cap_m` | m |
//!
//! - **Goal as (distance, bearing)**, not the world position: a moved goal
//!   changes these inputs directly, so the policy steers to wherever the goal
//!   is (the paper's time-indexed policy cannot: docs/method.md §14.2). Distance also
//!   plays the role the clock played: it orders the motion (the EM start
//!   bins it, as the time-indexed fits bin t) and tells the policy when to
//!   slow down. The bearing's wrap at ±π is behind the robot, which the
//!   demonstrations (starts facing +x, goal ahead) never visit.
//! - **Scan-sector minima** rather than the single closest return's (range,
//!   bearing): the closest return's bearing jumps from one side to the other
//!   when two surfaces are equally close, and is undefined when nothing is
//!   in range; sector minima are continuous in the robot's pose and always
//!   defined. Three sectors say "ahead, left or right", which is what the
//!   demonstrator's turn around the obstacle depends on; more sectors add
//!   input dimensions (each costs data and K) for little more information in
//!   a 57° fan.
//! - **Capped at 1.5 m** (the model's [`crate::learn::state_data::StateDataConfig::range_cap_m`]):
//!   what the demonstrator reacts to is the obstacle it is passing, not
//!   walls 4 m away. With one obstacle layout in every demonstration the
//!   uncapped ranges are a fixed function of the pose, so GMR learns that
//!   coupling and a moved goal (whose bearings come with other ranges) falls
//!   off the data. Measured on task1 (10 demonstrations, 10 unseen starts,
//!   `tests/state_policy.rs`): cap 4 m 8/10 in-region and 0/10 goal_moved;
//!   cap 2 m 6/10; cap 1.5 m 10/10 and 6/10; cap 1 m 7/10 in-region.
//! - **The sides from memory**: the Kinect sees 57°, so an obstacle the
//!   robot is passing leaves the fan while it is still beside it. Without
//!   the side features the state at a wall corner reads "nothing in range",
//!   the same as open floor, and the policy's turn there is the mean of the
//!   demonstrations at that goal distance and bearing, whose corners were
//!   elsewhere (the layouts and goals are varied independently): on task2
//!   it cut the second wall's corner in 28 of 40 in-region runs
//!   (docs/method.md §21). The remembered returns keep the wall in the
//!   inputs until the robot has passed it; the demonstrations' rows replay
//!   the same memory over their recorded scans and odometry. Measured
//!   (§21, 40 runs per case): on task2 the in-region collisions fall from
//!   28 to 0 and the success rises from 10 % to 52 %, but on task1 the
//!   success falls from 57 % to 45 % (runs stand at the box's face, outside
//!   the support, where the fallback deadlocks), so it is off by default.
//! - **Always finite**: a beam with no return within range (+∞, or NaN)
//!   counts as `range_max`; a beam closer than `range_min` (the simulator's
//!   −∞: something is there, closer than the Kinect can measure) counts as
//!   `range_min`. A sector with no beam (more sectors than beams) is
//!   `range_max`.
//!
//! # Output
//! The demonstrator's recorded command (v, ω): what the policy imitates is
//! exactly what was commanded, with no differential-drive conversion to
//! design (a body-frame velocity would need one, docs/method.md §10).
//!
//! # The command
//! 1. **Stop** once the goal is within `stop_tolerance_m` of the odometry
//!    position: (0, 0) from then on (latched), as the tracking policy does.
//! 2. **Support check**: the features' squared Mahalanobis distance to the
//!    nearest component's input marginal; beyond `support_gate` (default 50)
//!    the query is outside what the demonstrations covered, where GMR only
//!    extrapolates one component's linear regression. Measured as above
//!    (cap 1.5 m): gate 25 9/10 in-region, 50 10/10, 100 9/10, none (1e300)
//!    7/10 with 3 collisions.
//! 3. **GMR** (gmm-core's [`Gmr::predict_into`]): the conditional mean of
//!    (v, ω) given the features.
//! 4. **Fallback** when the query is outside the support, GMR fails (all
//!    weights underflow) or its mean is not finite: turn toward the goal,
//!    ω = `fallback_gain`·β_g, and creep, v = `fallback_v`·max(0, cos 2β_g)
//!    (forward only within 45° of the goal). While any sector is nearer
//!    than `fallback_clearance_m` it stands and turns at `fallback_gain`·π/4:
//!    the way GMR last turned, if its latest step (inside the support) was
//!    at most `model_side_s` (1 s) ago and turned (|ω| ≥ 0.05 rad/s), else
//!    toward the freer side (rightmost sector against leftmost). The model
//!    has just turned on data it was fitted to; the fan's edges say only
//!    which side reads farther now. Measured on task1's six static cases
//!    (1 200 runs) it takes the collisions from 12 to 2; an older or an
//!    extrapolated turn deadlocked or cost the corridor (docs/method.md
//!    §17). Once clear it drives straight on at `fallback_v` for
//!    `detour_s` before it turns to the goal again (a GMR step ends the detour). Turning to the
//!    goal while blocked faced the obstacle between them again and stood
//!    there: the stalls measured in docs/method.md §17. It is slow and never
//!    drives at a seen obstacle; the count of such steps is
//!    [`StatePolicy::fallback_steps`].
//! 5. **Saturate** to the robot's limits: v ∈ [0, max_v] (forward only: the
//!    Kinect looks forward and the demonstrations never reverse), |ω| ≤
//!    max_ω, and v ≤ √(2·`brake_decel`·d_g) so the latched stop does not
//!    overshoot (as in the tracking policy). Within `approach_m` of the
//!    goal also v ≤ max_v·max(0, cos β_g), and with the goal more than 45°
//!    off the heading ω = `fallback_gain`·β_g: the demonstrations approach
//!    the goal head-on, so GMR has no data for a goal beside or behind the
//!    robot and extrapolated a forward speed that orbited it (§17).
//!
//! The policy is a [`SensorController`]: it never reads the ground-truth
//! pose, the simulator's closest point or the map (see [`crate::controller`]).

use base::angle::wrap_angle;
use gmm_core::gmr::{Gmr, GmrPrediction};
use nalgebra::{DMatrix, DVector};
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Pose2, Twist};

use crate::controller::{Access, Controller, SensorController, SensorView};
use crate::error::{ControlError, Result, non_negative, positive};
use crate::learn::state_data::StateModel;
use crate::perception::{Perception, PerceptionConfig};

/// Number of feature columns before the scan sectors (goal distance, bearing).
pub const GOAL_FEATURES: usize = 2;

/// The goal's (distance, bearing) from a robot at `pose`: the distance in m,
/// the bearing in the body frame in (−π, π] rad (0 straight ahead, positive
/// to the left).
pub fn goal_polar(pose: &Pose2, goal: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (goal[0] - pose.x, goal[1] - pose.y);
    let d = dx.hypot(dy);
    let bearing = if d > 0.0 {
        wrap_angle(dy.atan2(dx) - pose.theta)
    } else {
        0.0
    };
    [d, bearing]
}

/// A beam's range as a finite feature: +∞ or NaN (nothing within range) is
/// `range_max`, −∞ or anything closer than `range_min` is `range_min`.
pub fn clamp_range(r: f64, range_min: f64, range_max: f64) -> f64 {
    if r.is_nan() {
        range_max
    } else {
        r.clamp(range_min, range_max)
    }
}

/// The minimum (clamped, [`clamp_range`]) range of each of `out.len()` equal
/// sectors of `scan`'s beams, in beam order (right to left), capped at
/// `cap` (m): beam i is in sector ⌊i·S/n⌋. A sector with no beam is the cap
/// (or `range_max` when that is smaller).
pub fn sector_minima(scan: &LaserScan, cap: f64, out: &mut [f64]) {
    let s = out.len();
    let top = scan.range_max.min(cap);
    out.fill(top);
    let n = scan.ranges.len();
    for (i, &r) in scan.ranges.iter().enumerate() {
        let j = i * s / n;
        out[j] = out[j].min(clamp_range(r, scan.range_min, top));
    }
}

/// The whole feature vector (module docs): `out` has 2 + S entries; the
/// sectors are capped at `cap` (m).
pub fn features_into(pose: &Pose2, goal: [f64; 2], scan: &LaserScan, cap: f64, out: &mut [f64]) {
    let [d, b] = goal_polar(pose, goal);
    out[0] = d;
    out[1] = b;
    sector_minima(scan, cap, &mut out[GOAL_FEATURES..]);
}

/// Number of side features of a model with `side_memory` (right, left).
pub const SIDE_FEATURES: usize = 2;

/// The side features' band: remembered returns beside the robot up to this
/// bearing either side (rad, 135°), beyond the fan's half-angle.
pub const SIDE_BAND_RAD: f64 = 0.75 * std::f64::consts::PI;

/// The side features (module docs) of a robot at the odometry pose `pose`:
/// the distance from its centre to the nearest of `points` (odometry frame)
/// whose body-frame bearing b is in [−135°, −`half_fov`) (right, `out[0]`)
/// or in (`half_fov`, 135°] (left, `out[1]`), each capped at `cap` (m).
/// Non-finite points are skipped.
pub fn side_minima(
    points: impl IntoIterator<Item = [f64; 2]>,
    pose: &Pose2,
    half_fov: f64,
    cap: f64,
    out: &mut [f64],
) {
    out[0] = cap;
    out[1] = cap;
    for p in points {
        let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
        let d = dx.hypot(dy);
        if !d.is_finite() || d >= cap {
            continue;
        }
        let b = wrap_angle(dy.atan2(dx) - pose.theta);
        if b.abs() <= half_fov || b.abs() > SIDE_BAND_RAD {
            continue;
        }
        let j = usize::from(b > 0.0);
        out[j] = out[j].min(d);
    }
}

/// The half-angle of `scan`'s fan (rad): the larger of |first| and |last|
/// beam angle.
pub fn half_fov(scan: &LaserScan) -> f64 {
    let last = scan.angle_min + scan.angle_increment * (scan.ranges.len().max(1) - 1) as f64;
    scan.angle_min.abs().max(last.abs())
}

/// Parameters of the state policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateConfig {
    /// |v| limit (m/s).
    pub max_v: f64,
    /// |ω| limit (rad/s).
    pub max_omega: f64,
    /// Stop within this distance of the goal (m; default 0.05, as the tracking policy).
    pub stop_tolerance_m: f64,
    /// Braking deceleration of the goal slow-down (m/s²).
    pub brake_decel: f64,
    /// Squared Mahalanobis distance to the nearest component's input
    /// marginal beyond which the features count as outside the training
    /// support (default 50, measured: module docs; the χ²₅ quantile 0.9999
    /// is 25.7, but the components are fitted to a thin manifold of the
    /// 5-D feature space and a query just off it is still well predicted).
    pub support_gate: f64,
    /// Forward speed of the fallback (m/s; default 0.1·max_v).
    pub fallback_v: f64,
    /// Heading gain of the fallback, ω = gain·β_g (1/s; default 1.0).
    pub fallback_gain: f64,
    /// The fallback stands (v = 0, turning only) while any sector is nearer
    /// than this (m; default 0.6, above the Kinect's 0.45 m range_min).
    pub fallback_clearance_m: f64,
    /// After the fallback found its way blocked and turned clear, it drives
    /// straight on for this long before it turns to the goal again (s;
    /// default 2; module docs, step 4).
    pub detour_s: f64,
    /// Within this distance of the goal, v ≤ max_v·max(0, cos β_g) (m;
    /// default 1; module docs, step 5).
    pub approach_m: f64,
    /// A blockage met within this long after the latest GMR step (inside
    /// the support), if that step turned (|ω| ≥ [`MODEL_TURN_MIN`]), is
    /// turned round the way that step turned, not toward the freer side
    /// (s; default 1; 0: always the freer side; module docs, step 4, and
    /// docs/method.md §17).
    pub model_side_s: f64,
}

/// The least |ω| (rad/s) of a GMR step that counts as a turn for
/// [`StateConfig::model_side_s`].
pub const MODEL_TURN_MIN: f64 = 0.05;

impl StateConfig {
    /// Defaults matched to a world's robot limits (module docs).
    pub fn for_world(world: &WorldConfig) -> Self {
        Self {
            max_v: world.robot.max_v,
            max_omega: world.robot.max_omega,
            stop_tolerance_m: 0.05,
            brake_decel: 0.5 * world.robot.max_accel,
            support_gate: 50.0,
            fallback_v: 0.1 * world.robot.max_v,
            fallback_gain: 1.0,
            fallback_clearance_m: 0.6,
            detour_s: 2.0,
            approach_m: 1.0,
            model_side_s: 1.0,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("StateConfig.max_v", self.max_v)?;
        positive("StateConfig.max_omega", self.max_omega)?;
        positive("StateConfig.stop_tolerance_m", self.stop_tolerance_m)?;
        positive("StateConfig.brake_decel", self.brake_decel)?;
        positive("StateConfig.support_gate", self.support_gate)?;
        positive("StateConfig.fallback_gain", self.fallback_gain)?;
        positive(
            "StateConfig.fallback_clearance_m",
            self.fallback_clearance_m,
        )?;
        non_negative("StateConfig.detour_s", self.detour_s)?;
        non_negative("StateConfig.approach_m", self.approach_m)?;
        non_negative("StateConfig.model_side_s", self.model_side_s)?;
        if !(self.fallback_v.is_finite() && (0.0..=self.max_v).contains(&self.fallback_v)) {
            return Err(ControlError::InvalidArgument {
                name: "StateConfig.fallback_v",
                reason: format!(
                    "is {}; must be in [0, max_v = {}] m/s (e.g. 0.1·max_v)",
                    self.fallback_v, self.max_v
                ),
            });
        }
        Ok(())
    }
}

/// Why the last command was not the GMR mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fallback {
    /// The features were beyond `support_gate` of every component.
    OutsideSupport,
    /// GMR failed (every weight underflowed) or gave a non-finite mean.
    GmrFailed,
}

/// What the policy computed at its last step (for plots and reports).
#[derive(Debug, Clone, PartialEq)]
pub struct StateStep {
    /// The features (module docs).
    pub features: Vec<f64>,
    /// The smallest squared Mahalanobis distance to a component's input marginal.
    pub support_d2: f64,
    /// The GMR mean (v, ω) before saturation (None when it fell back).
    pub gmr_mean: Option<[f64; 2]>,
    /// Why it fell back, if it did.
    pub fallback: Option<Fallback>,
    /// The command.
    pub cmd: Twist,
}

/// The learned time-free state policy (module docs).
#[derive(Debug, Clone)]
pub struct StatePolicy {
    model: StateModel,
    config: StateConfig,
    gmr: Gmr,
    pred: GmrPrediction,
    /// Per component: the input marginal's mean and lower Cholesky factor.
    support: Vec<(DVector<f64>, DMatrix<f64>)>,
    features: Vec<f64>,
    scratch: DVector<f64>,
    /// The obstacle memory behind the side features (None: a model without them).
    perception: Option<Perception>,
    goal: Option<[f64; 2]>,
    stopped: bool,
    fallback_steps: usize,
    /// Control steps of straight driving left in the fallback's detour.
    detour_left: usize,
    last: Option<StateStep>,
    /// The time (s) and ω of the latest GMR step.
    last_gmr: Option<(f64, f64)>,
}

impl StatePolicy {
    /// A policy from a fitted state model (the `state` section of the
    /// policy bundle, [`crate::learn::policy_model::PolicyModel::state`]).
    ///
    /// # Errors
    /// A bad `config`, or a model whose GMM does not have 2 + S + 2 features
    /// or whose input block is not positive definite.
    pub fn new(model: StateModel, config: StateConfig) -> Result<Self> {
        config.validate()?;
        let d_in = model.n_inputs();
        let gmm = &model.gmm;
        if gmm.n_features() != d_in + 2 {
            return Err(ControlError::InvalidArgument {
                name: "StateModel.gmm",
                reason: format!(
                    "has {} features; a state model with {} sectors needs {} inputs + 2 outputs (v, ω); retrain",
                    gmm.n_features(),
                    model.config.n_sectors,
                    d_in
                ),
            });
        }
        let input: Vec<usize> = (0..d_in).collect();
        let gmr = Gmr::new(gmm, &input, &[d_in, d_in + 1])?;
        let mut support = Vec::with_capacity(gmm.n_components());
        for (mu, cov) in gmm.means().iter().zip(gmm.covariances()) {
            let block = cov.view((0, 0), (d_in, d_in)).into_owned();
            let chol = block
                .cholesky()
                .ok_or_else(|| ControlError::InvalidArgument {
                    name: "StateModel.gmm",
                    reason: "a component's input covariance is not positive definite; retrain"
                        .into(),
                })?;
            support.push((mu.rows(0, d_in).into_owned(), chol.l()));
        }
        let perception = if model.config.side_memory {
            Some(Perception::new(PerceptionConfig::default())?)
        } else {
            None
        };
        Ok(Self {
            pred: gmr.new_prediction(),
            gmr,
            support,
            features: vec![0.0; d_in],
            scratch: DVector::zeros(d_in),
            perception,
            model,
            config,
            goal: None,
            stopped: false,
            fallback_steps: 0,
            detour_left: 0,
            last: None,
            last_gmr: None,
        })
    }

    /// The model.
    pub fn model(&self) -> &StateModel {
        &self.model
    }

    /// The parameters.
    pub fn config(&self) -> &StateConfig {
        &self.config
    }

    /// What the last step computed.
    pub fn last_step(&self) -> Option<&StateStep> {
        self.last.as_ref()
    }

    /// Steps of this episode that used the fallback instead of the GMR mean.
    pub fn fallback_steps(&self) -> usize {
        self.fallback_steps
    }

    /// The smallest squared Mahalanobis distance of `self.features` to a
    /// component's input marginal.
    fn support_distance(&mut self) -> f64 {
        let mut best = f64::INFINITY;
        for (mu, l) in &self.support {
            for (i, s) in self.scratch.iter_mut().enumerate() {
                *s = self.features[i] - mu[i];
            }
            // Solve L z = x − μ in place; ‖z‖² is the squared distance.
            if l.solve_lower_triangular_mut(&mut self.scratch) {
                best = best.min(self.scratch.norm_squared());
            }
        }
        best
    }

    /// The fallback command (module docs, step 4) at time `t`; `dt` is the
    /// control period.
    fn fallback_command(&mut self, t: f64, dt: f64) -> Twist {
        let bearing = self.features[1];
        // The fan's sectors only: the side features see what is beside the
        // robot, which a turn in place does not run into.
        let sectors = &self.features[GOAL_FEATURES..GOAL_FEATURES + self.model.config.n_sectors];
        let clear = sectors
            .iter()
            .all(|&r| r >= self.config.fallback_clearance_m);
        if !clear {
            // Blocked: turn in place, then drive straight on for `detour_s`
            // once clear. Turning to the goal here would face the obstacle
            // between them again, and stand there (measured: the deadlock of
            // the earlier fallback). The side: the way GMR turned if it
            // turned within `model_side_s` (it was on its data a moment ago
            // and steering round the obstacle as the demonstrations did,
            // while the fan's edges only say which side reads farther now),
            // else the freer side (rightmost sector against leftmost; a tie
            // turns toward the goal's side, or left).
            let (right, left) = (sectors[0], sectors[sectors.len() - 1]);
            let side = match self.last_gmr {
                Some((t0, w))
                    if t - t0 <= self.config.model_side_s && w.abs() >= MODEL_TURN_MIN =>
                {
                    w.signum()
                }
                _ if left > right || (left == right && bearing >= 0.0) => 1.0,
                _ => -1.0,
            };
            self.detour_left = (self.config.detour_s / dt).round() as usize;
            return Twist {
                v: 0.0,
                omega: side * self.config.fallback_gain * std::f64::consts::FRAC_PI_4,
            };
        }
        if self.detour_left > 0 {
            self.detour_left -= 1;
            return Twist {
                v: self.config.fallback_v,
                omega: 0.0,
            };
        }
        // cos 2β is 1 facing the goal and 0 at 45° off it; beyond, turn only.
        let v = if bearing.abs() < std::f64::consts::FRAC_PI_4 {
            self.config.fallback_v * (2.0 * bearing).cos()
        } else {
            0.0
        };
        Twist {
            v,
            omega: self.config.fallback_gain * bearing,
        }
    }
}

impl Controller for StatePolicy {
    fn name(&self) -> &str {
        "state"
    }

    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}

impl SensorController for StatePolicy {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.goal = Some(view.goal);
        self.stopped = false;
        self.fallback_steps = 0;
        self.detour_left = 0;
        self.last = None;
        self.last_gmr = None;
        if let Some(p) = self.perception.as_mut() {
            p.reset();
        }
        Ok(())
    }

    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        let goal = self
            .goal
            .ok_or_else(|| ControlError::NotReset(self.name().into()))?;
        let pose = view.odom.pose;
        let cap = self.model.config.range_cap_m;
        let n_fan = GOAL_FEATURES + self.model.config.n_sectors;
        features_into(&pose, goal, view.scan, cap, &mut self.features[..n_fan]);
        if let Some(p) = self.perception.as_mut() {
            // Every step, so that the memory has each scan, even once
            // stopped. A view it cannot place (non-finite odometry or scan
            // header) empties it: the points' frame is then unknown.
            if p.update(view).is_err() {
                p.reset();
            }
            side_minima(
                p.memory().points().iter().map(|m| m.p),
                &pose,
                half_fov(view.scan),
                cap,
                &mut self.features[n_fan..],
            );
        }
        let d_goal = self.features[0];
        if d_goal <= self.config.stop_tolerance_m {
            self.stopped = true;
        }
        if self.stopped {
            return Ok(Twist { v: 0.0, omega: 0.0 });
        }
        let support_d2 = self.support_distance();
        // False for NaN too: anything not provably inside falls back.
        let inside = support_d2 <= self.config.support_gate;
        let (t, dt) = (view.t, view.spec.control_dt);
        let (raw, gmr_mean, fallback) = if !inside {
            (
                self.fallback_command(t, dt),
                None,
                Some(Fallback::OutsideSupport),
            )
        } else {
            match self.gmr.predict_into(&self.features, &mut self.pred) {
                Ok(()) if self.pred.mean.iter().all(|m| m.is_finite()) => {
                    let m = [self.pred.mean[0], self.pred.mean[1]];
                    self.last_gmr = Some((t, m[1]));
                    (
                        Twist {
                            v: m[0],
                            omega: m[1],
                        },
                        Some(m),
                        None,
                    )
                }
                // Underflow of every weight (or a non-finite mean): the
                // documented safe command, never an error that ends the run.
                _ => (
                    self.fallback_command(t, dt),
                    None,
                    Some(Fallback::GmrFailed),
                ),
            }
        };
        if fallback.is_some() {
            self.fallback_steps += 1;
        } else {
            // Back on the data: a detour the fallback began is over.
            self.detour_left = 0;
        }
        let mut v_cap = self
            .config
            .max_v
            .min((2.0 * self.config.brake_decel * d_goal).sqrt());
        if d_goal < self.config.approach_m {
            // The demonstrations approach the goal head-on; with the goal
            // beside or behind, GMR extrapolates a forward speed that orbits it.
            v_cap = v_cap.min(self.config.max_v * self.features[1].cos().max(0.0));
        }
        let bearing = self.features[1];
        let omega =
            if d_goal < self.config.approach_m && bearing.abs() > std::f64::consts::FRAC_PI_4 {
                // ... and turns to a goal beside or behind it, which GMR (no data
                // there) need not do.
                self.config.fallback_gain * bearing
            } else {
                raw.omega
            };
        let cmd = Twist {
            v: raw.v.clamp(0.0, v_cap),
            omega: omega.clamp(-self.config.max_omega, self.config.max_omega),
        };
        self.last = Some(StateStep {
            features: self.features.clone(),
            support_d2,
            gmr_mean,
            fallback,
            cmd,
        });
        Ok(cmd)
    }
}
