//! What a controller may see: the sensor-side [`SensorView`] for every
//! controller, and the map with a [`Localisation`] only for a controller that
//! declares it needs them ([`MapAwareController`]).
//!
//! The world's [`Observation`] mixes what the robot measures (clock,
//! odometry, scan) with what only the simulator knows (the ground-truth pose,
//! the exact closest point, contacts). The episode loop
//! ([`crate::episode::run_episode`]) keeps the observation and hands each
//! controller only what [`Controller::access`] says it may see:
//!
//! | access | at reset | each step |
//! |---|---|---|
//! | [`Access::Sensors`] (the learned policy) | [`SensorView`] | [`SensorView`] |
//! | [`Access::MapAware`] (the demonstrator) | [`Map`], [`SensorView`], [`Localisation`] | [`SensorView`], [`Localisation`] |
//!
//! # Rules
//! - A [`SensorView`] holds the clock, the odometry, the latest scan, the
//!   navigation goal and the robot's [`RobotSpec`]: nothing else. The
//!   ground-truth pose, `closest_point`, `collided` and `contact_count` stay
//!   with the episode loop and the evaluator.
//! - A [`SensorController`] never receives a [`Map`] or a [`Localisation`]:
//!   no method of its trait takes one.
//! - A controller that needs the map implements [`MapAwareController`] and
//!   says so in [`Controller::access`]. Its [`Localisation`] is the simulator's
//!   ground-truth pose, the stand-in for what a localisation stack such as
//!   AMCL would supply on a real robot; it is labelled as such and reaches no
//!   other controller.
//!
//! # Choices
//! - **One umbrella trait with an [`Access`] enum**, rather than one trait
//!   with an optional `map_access()` hook: each controller implements exactly
//!   the reset and command it is driven by, so a map-aware controller has no
//!   sensor-only `reset` that could only fail, and a sensor-only one has no
//!   method a map could be passed through. `run_episode` keeps taking
//!   `&mut dyn Controller`, so the demonstrator and the policy still share one
//!   boxed type (the evaluation's factories, the Python `Controller`).
//! - **The view borrows** the scan and the spec: it is built every control
//!   step, and copying the scan's ranges each time would be waste.
//! - **The goal is in the view**: a robot is told where to go (a ROS
//!   `move_base` goal); it is not a measurement of the robot's state.
//! - **[`RobotSpec`] reuses sim2d's [`RobotConfig`] and [`SensorConfig`]**:
//!   they are the robot's data sheet (radius, wheels, limits; field of view,
//!   beams, ranges, mount offset, rate). The world's odometry slip and physics
//!   rate are the simulator's and stay out.

use sim2d::map::Map;
use sim2d::robot::RobotConfig;
use sim2d::sensor::SensorConfig;
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Observation, Odometry, Pose2, Twist};

use crate::error::Result;

/// What the robot knows about itself: built once per episode from the
/// world's configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSpec {
    /// The body: radius, wheels, speed and acceleration limits.
    pub body: RobotConfig,
    /// The depth sensor: field of view, beams, ranges, mount offset, rate.
    pub sensor: SensorConfig,
    /// The control period Δt (s): one command lasts this long.
    pub control_dt: f64,
}

impl RobotSpec {
    /// The specification of the robot of `world`.
    pub fn from_world(world: &WorldConfig) -> Self {
        Self {
            body: world.robot,
            sensor: world.sensor,
            control_dt: 1.0 / world.control_hz,
        }
    }
}

/// What a robot measures at one control step, plus its goal and its own
/// specification: everything a [`SensorController`] is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorView<'a> {
    /// Simulated time (s since reset).
    pub t: f64,
    /// Odometry: the integrated pose in the odometry frame (the world frame at
    /// reset) and the measured body twist.
    pub odom: Odometry,
    /// The latest scan (refreshed at the sensor's rate).
    pub scan: &'a LaserScan,
    /// The navigation goal (m, world frame).
    pub goal: [f64; 2],
    /// The robot's specification.
    pub spec: &'a RobotSpec,
}

impl<'a> SensorView<'a> {
    /// The robot's side of `obs`: its clock, odometry and scan, with `goal`
    /// and `spec`. The ground-truth pose, `closest_point`, `collided` and
    /// `contact_count` are left behind.
    pub fn from_observation(obs: &'a Observation, goal: [f64; 2], spec: &'a RobotSpec) -> Self {
        Self {
            t: obs.t,
            odom: obs.odom,
            scan: &obs.scan,
            goal,
            spec,
        }
    }
}

/// The robot's pose in the map, for a [`MapAwareController`].
///
/// In this simulator it is the ground-truth pose: the stand-in for what a
/// localisation stack such as AMCL would supply on a real robot (the paper's
/// demonstrations were driven by the ROS navigation stack with AMCL). Only
/// the map-aware path of the episode loop builds one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localisation {
    /// The pose in the map frame.
    pub pose: Pose2,
}

impl Localisation {
    /// The ground-truth pose of `obs`, as a perfect localisation.
    pub fn ground_truth(obs: &Observation) -> Self {
        Self { pose: obs.pose }
    }
}

/// A controller driven by the sensor view alone (the learned policies).
pub trait SensorController {
    /// Prepares for an episode from the first view.
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()>;
    /// The command for the current view.
    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist>;
}

/// A controller that needs the map and a localisation (the demonstrator;
/// map-aware baselines).
pub trait MapAwareController {
    /// Prepares for an episode on `map` from the first view and pose.
    fn reset(&mut self, map: &Map, view: &SensorView<'_>, loc: &Localisation) -> Result<()>;
    /// The command for the current view and pose.
    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> Result<Twist>;
}

/// How a controller is driven, and so what it may see (see the module docs).
pub enum Access<'a> {
    /// The sensor view only.
    Sensors(&'a mut dyn SensorController),
    /// The sensor view, and the map with a [`Localisation`].
    MapAware(&'a mut dyn MapAwareController),
}

/// Something that drives the robot: the demonstrator, the GMR policy, …
///
/// A controller implements [`SensorController`] or [`MapAwareController`]
/// and names the one in [`Controller::access`]:
///
/// ```
/// use control::controller::{Access, Controller, SensorController, SensorView};
/// use sim2d::Twist;
///
/// /// Drives straight on.
/// struct Straight;
///
/// impl SensorController for Straight {
///     fn reset(&mut self, _view: &SensorView<'_>) -> control::Result<()> {
///         Ok(())
///     }
///     fn command(&mut self, view: &SensorView<'_>) -> control::Result<Twist> {
///         Ok(Twist { v: 0.5 * view.spec.body.max_v, omega: 0.0 })
///     }
/// }
///
/// impl Controller for Straight {
///     fn name(&self) -> &str {
///         "straight"
///     }
///     fn access(&mut self) -> Access<'_> {
///         Access::Sensors(self)
///     }
/// }
/// ```
pub trait Controller {
    /// A short name for reports ("demonstrator", "paper").
    fn name(&self) -> &str;
    /// What the controller is driven by: the episode loop resets and
    /// commands it through this.
    fn access(&mut self) -> Access<'_>;
}

/// The error of a wrapper (`wrapper`: the safety layer, scan-matched
/// odometry) whose wrapped controller `inner` declared another access than
/// the one it was reset or driven through.
pub(crate) fn access_changed(wrapper: &'static str, inner: &str) -> crate::error::ControlError {
    crate::error::ControlError::InvalidArgument {
        name: wrapper,
        reason: format!(
            "the wrapped controller `{inner}` changed its access between calls: a controller must declare one access"
        ),
    }
}

/// Commands the same twist at every step, whatever it sees: the open-loop
/// driver of the safety layer's tests and bench (`SafetyLayer::new(Box::new(
/// ConstantCommand(cmd)), …)`), and a baseline of nothing for experiments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantCommand(pub Twist);

impl SensorController for ConstantCommand {
    fn reset(&mut self, _view: &SensorView<'_>) -> Result<()> {
        Ok(())
    }
    fn command(&mut self, _view: &SensorView<'_>) -> Result<Twist> {
        Ok(self.0)
    }
}

impl Controller for ConstantCommand {
    fn name(&self) -> &str {
        "constant"
    }
    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}
