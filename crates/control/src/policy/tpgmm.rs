//! The TP-GMM policies (docs/method.md §18): the paper's time-indexed
//! tracking, with the target x̂ and its covariance Σ̂ from a task-parameterised
//! GMM (Calinon 2016) instead of the world-frame GMM of x.
//!
//! - [`TpGmmPolicy`] (`tpgmm`) is a [`SensorController`]. At reset it builds
//!   the frames of the motion from what the robot knows: the **start** frame
//!   from the odometry pose of the first view (origin and heading), the
//!   **goal** frame from the view's goal (origin, heading from the start
//!   towards it) ([`frames_for`]).
//! - [`TpGmmMapPolicy`] (`tpgmm-map`) is the same policy with one more
//!   translation frame per static obstacle, at the obstacle's centre read
//!   from the map. It is a [`MapAwareController`]: the map reaches it
//!   through the map-aware path of the episode loop, it uses the map only
//!   for the obstacle centres at reset, never the [`Localisation`], and its
//!   name says it is map-aware.
//!
//! Each control step, at the observation of step k:
//! 1. **Stop** once the goal is within `stop_tolerance_m` of the odometry
//!    position: (0, 0) from then on (latched), as the paper policy.
//! 2. **Time**: the clock, τ = time since reset, and the query t_q =
//!    min(τ + h, D̄), h = `horizon_steps`·Δt: the paper policy's defaults
//!    ([`PolicyConfig::for_world`], `TimeIndexing::Clock`).
//! 3. **TP-GMR** ([`gmm_core::tpgmm::TpGmm::predict_into`], no allocation):
//!    GMR on t_q in each frame, each result mapped to the world with the
//!    frame's (A, b), and the product of the Gaussians gives x̂ and Σ̂.
//! 4. **The paper's solve and conversion**, shared code
//!    ([`solve_and_convert`]): the targets are x̂ with W_x = Σ̂⁻¹ and no goal
//!    or obstacle term (the goal and the obstacles are already frames of the
//!    product, so a d_rg or d_ro term would count them twice), so x* = x̂
//!    and ẋ* = (x̂ − x_k)/h; the heading target is the motion direction
//!    (the TP-GMM has no θ̂); then the differential-drive conversion, the
//!    saturation and the goal slow-down of the paper policy.

use gmm_core::tpgmm::{Frame, TpPrediction};
use gmm_core::tracking::{TrackingSolve, TrackingState, TrackingTargets, weight_from_covariance};
use nalgebra::Matrix2;
use sim2d::Twist;
use sim2d::map::Map;

use crate::controller::{
    Access, Controller, Localisation, MapAwareController, SensorController, SensorView,
};
use crate::error::{ControlError, Result};
use crate::learn::policy_model::PolicyModel;
use crate::learn::tpgmm_data::{TpFrames, TpGmmModel, frames_for, obstacle_centre};
use crate::policy::tracking::{PolicyConfig, SolvedCommand, solve_and_convert};

/// The report name of [`TpGmmPolicy`].
pub const TPGMM_NAME: &str = "tpgmm";
/// The report name of [`TpGmmMapPolicy`]: it says the policy reads the map.
pub const TPGMM_MAP_NAME: &str = "tpgmm-map";

/// What the policy computed at its last step (for plots, reports, tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TpStep {
    /// The query time t_q (s on the model's axis).
    pub t_query: f64,
    /// x̂, the product's mean (world frame).
    pub x_hat: [f64; 2],
    /// Σ̂, the product's covariance.
    pub sigma: Matrix2<f64>,
    /// x* of the solve (= x̂: the only term).
    pub x_star: [f64; 2],
    /// ẋ* (world frame).
    pub x_dot: [f64; 2],
    /// The heading target.
    pub heading_target: f64,
    /// The command.
    pub cmd: Twist,
}

/// The `tpgmm` policy (module docs).
#[derive(Debug, Clone)]
pub struct TpGmmPolicy {
    model: TpGmmModel,
    mean_duration: f64,
    config: PolicyConfig,
    solve: TrackingSolve,
    pred: TpPrediction,
    /// The frames of the current motion (built at reset).
    frames: Vec<Frame>,
    goal: Option<[f64; 2]>,
    stopped: bool,
    last: Option<TpStep>,
}

fn m2(cov: &nalgebra::DMatrix<f64>) -> Matrix2<f64> {
    // Symmetrise: the product's covariance is symmetric up to rounding.
    let off = 0.5 * (cov[(0, 1)] + cov[(1, 0)]);
    Matrix2::new(cov[(0, 0)], off, off, cov[(1, 1)])
}

fn missing(name: &str, section: &str) -> ControlError {
    ControlError::InvalidArgument {
        name: "--policy",
        reason: format!(
            "the model has no `{section}` section for the {name} policy (trained with \
             `train --no-tpgmm`, by an older build{}?): retrain with this build without \
             --no-tpgmm, or choose another --policy (paper, state)",
            if section == "tpgmm_map" {
                ", or on a map without static obstacles"
            } else {
                ""
            }
        ),
    }
}

impl TpGmmPolicy {
    /// A policy from a TP-GMM with the start and goal frames, over a
    /// time axis [0, `mean_duration`] (s).
    ///
    /// # Errors
    /// A bad `config`, a non-positive `mean_duration`, or a model with
    /// other frames (the map-aware one is [`TpGmmMapPolicy`]).
    pub fn new(model: TpGmmModel, mean_duration: f64, config: PolicyConfig) -> Result<Self> {
        if model.frames != TpFrames::StartGoal {
            return Err(ControlError::InvalidArgument {
                name: "TpGmmModel.frames",
                reason: format!(
                    "are {:?}; the tpgmm policy needs the start and goal frames (the map-aware \
                     model is for TpGmmMapPolicy, `tpgmm-map`)",
                    model.frames
                ),
            });
        }
        Self::with_frames(model, mean_duration, config)
    }

    /// The `tpgmm` policy of a trained bundle.
    ///
    /// # Errors
    /// The bundle has no `tpgmm` section (the message names `--policy` and
    /// how to retrain), or [`TpGmmPolicy::new`]'s.
    pub fn from_bundle(bundle: &PolicyModel, config: PolicyConfig) -> Result<Self> {
        let model = bundle
            .tpgmm
            .clone()
            .ok_or_else(|| missing(TPGMM_NAME, "tpgmm"))?;
        Self::new(model, bundle.mean_duration, config)
    }

    fn with_frames(model: TpGmmModel, mean_duration: f64, config: PolicyConfig) -> Result<Self> {
        config.validate()?;
        if !(mean_duration.is_finite() && mean_duration > 0.0) {
            return Err(ControlError::InvalidArgument {
                name: "mean_duration",
                reason: format!(
                    "is {mean_duration}; the model's time axis [0, D̄] needs a finite D̄ > 0 s"
                ),
            });
        }
        Ok(Self {
            pred: model.model.new_prediction(),
            solve: TrackingSolve::new(config.dt * config.horizon_steps as f64)?,
            model,
            mean_duration,
            config,
            frames: Vec::new(),
            goal: None,
            stopped: false,
            last: None,
        })
    }

    /// The model.
    pub fn model(&self) -> &TpGmmModel {
        &self.model
    }

    /// The parameters.
    pub fn config(&self) -> &PolicyConfig {
        &self.config
    }

    /// The frames of the current motion, in model order (empty before reset).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// What the last step computed.
    pub fn last_step(&self) -> Option<&TpStep> {
        self.last.as_ref()
    }

    /// The last TP-GMR result: the product and each frame's Gaussian in the
    /// world (meaningful after a step that was not a stop).
    pub fn prediction(&self) -> &TpPrediction {
        &self.pred
    }

    /// Builds the frames from the first view and the obstacle centres.
    fn reset_with(&mut self, view: &SensorView<'_>, obstacles: &[[f64; 2]]) -> Result<()> {
        let p = view.odom.pose;
        self.frames = frames_for([p.x, p.y], p.theta, view.goal, obstacles).map_err(|e| {
            ControlError::InvalidArgument {
                name: "goal",
                reason: format!("the TP-GMM frames of this start and goal: {e}"),
            }
        })?;
        self.goal = Some(view.goal);
        self.stopped = false;
        self.last = None;
        Ok(())
    }

    fn step(&mut self, view: &SensorView<'_>, name: &str) -> Result<Twist> {
        let goal = self
            .goal
            .ok_or_else(|| ControlError::NotReset(name.into()))?;
        let pose = view.odom.pose;
        let x_k = [pose.x, pose.y];
        if (goal[0] - x_k[0]).hypot(goal[1] - x_k[1]) <= self.config.stop_tolerance_m {
            self.stopped = true;
        }
        if self.stopped {
            return Ok(Twist { v: 0.0, omega: 0.0 });
        }
        let end = self.mean_duration;
        let h = self.config.dt * self.config.horizon_steps as f64;
        let tq = (view.t.min(end) + h).min(end);
        self.model
            .model
            .predict_into(&[tq], &self.frames, &mut self.pred)?;
        let x_hat = [self.pred.mean[0], self.pred.mean[1]];
        let sigma = m2(&self.pred.cov);
        let state = TrackingState {
            x_k,
            theta_k: pose.theta,
            goal,
            obstacle_point: None,
        };
        let targets = TrackingTargets {
            x_hat,
            w_x: weight_from_covariance(&sigma)?,
            theta_hat: pose.theta,
            d_rg_hat: [0.0; 2],
            w_rg: Matrix2::zeros(),
            d_ro_hat: [0.0; 2],
            w_ro: Matrix2::zeros(),
        };
        let SolvedCommand {
            solution,
            heading_target,
            cmd,
        } = solve_and_convert(&self.solve, &state, &targets, None, &self.config)?;
        self.last = Some(TpStep {
            t_query: tq,
            x_hat,
            sigma,
            x_star: solution.x_star,
            x_dot: solution.x_dot,
            heading_target,
            cmd,
        });
        Ok(cmd)
    }
}

impl Controller for TpGmmPolicy {
    fn name(&self) -> &str {
        TPGMM_NAME
    }

    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}

impl SensorController for TpGmmPolicy {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.reset_with(view, &[])
    }

    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        self.step(view, TPGMM_NAME)
    }
}

/// The map-aware `tpgmm-map` policy (module docs): [`TpGmmPolicy`] with an
/// obstacle frame per static obstacle of the map it is reset on.
#[derive(Debug, Clone)]
pub struct TpGmmMapPolicy {
    inner: TpGmmPolicy,
    n_obstacles: usize,
}

impl TpGmmMapPolicy {
    /// A policy from a TP-GMM with the start, goal and obstacle frames.
    ///
    /// # Errors
    /// A bad `config` or `mean_duration`, or a model without obstacle
    /// frames (that one is for [`TpGmmPolicy`]).
    pub fn new(model: TpGmmModel, mean_duration: f64, config: PolicyConfig) -> Result<Self> {
        let TpFrames::StartGoalObstacles { n_obstacles } = model.frames else {
            return Err(ControlError::InvalidArgument {
                name: "TpGmmModel.frames",
                reason: format!(
                    "are {:?}; the tpgmm-map policy needs obstacle frames (the start and goal \
                     model is for TpGmmPolicy, `tpgmm`)",
                    model.frames
                ),
            });
        };
        Ok(Self {
            inner: TpGmmPolicy::with_frames(model, mean_duration, config)?,
            n_obstacles,
        })
    }

    /// The `tpgmm-map` policy of a trained bundle.
    ///
    /// # Errors
    /// The bundle has no `tpgmm_map` section (the message names `--policy`
    /// and how to retrain), or [`TpGmmMapPolicy::new`]'s.
    pub fn from_bundle(bundle: &PolicyModel, config: PolicyConfig) -> Result<Self> {
        let model = bundle
            .tpgmm_map
            .clone()
            .ok_or_else(|| missing(TPGMM_MAP_NAME, "tpgmm_map"))?;
        Self::new(model, bundle.mean_duration, config)
    }

    /// The policy without the map access (its frames, last step, prediction).
    pub fn policy(&self) -> &TpGmmPolicy {
        &self.inner
    }
}

impl Controller for TpGmmMapPolicy {
    fn name(&self) -> &str {
        TPGMM_MAP_NAME
    }

    fn access(&mut self) -> Access<'_> {
        Access::MapAware(self)
    }
}

impl MapAwareController for TpGmmMapPolicy {
    fn reset(&mut self, map: &Map, view: &SensorView<'_>, _loc: &Localisation) -> Result<()> {
        if map.obstacles.len() != self.n_obstacles {
            return Err(ControlError::InvalidArgument {
                name: "map",
                reason: format!(
                    "map `{}` has {} static obstacles, the tpgmm-map model was trained with {}; \
                     train on demonstrations of this map",
                    map.name,
                    map.obstacles.len(),
                    self.n_obstacles
                ),
            });
        }
        let centres: Vec<[f64; 2]> = map.obstacles.iter().map(obstacle_centre).collect();
        self.inner.reset_with(view, &centres)
    }

    /// The localisation is not used: the pose comes from odometry, as for
    /// the sensor-side policies.
    fn command(&mut self, view: &SensorView<'_>, _loc: &Localisation) -> Result<Twist> {
        self.inner.step(view, TPGMM_MAP_NAME)
    }
}
