//! A closed-loop episode: a [`Controller`] drives the robot in a
//! [`World`] from a start pose until it reaches the goal or runs out of time.
//!
//! # Rules
//! - Each control step: the controller sees what its [`Controller::access`]
//!   allows (a [`SensorView`](crate::controller::SensorView) of the observation; the map and a ground-truth
//!   [`Localisation`] only for a
//!   [`MapAwareController`](crate::controller::MapAwareController), see
//!   [`crate::controller`]), returns a command, the frame (the whole
//!   observation + command) is recorded, then the world advances one control
//!   period with that command. The last observation is recorded too.
//! - The view's scan is the world's scan **sanitised** at the sensor-side
//!   boundary ([`crate::sanitise`]: impossible ranges and unsupported
//!   returns of a faulty scan become NaN, "no information"), the same for
//!   every controller; the recording keeps the raw scan.
//! - The goal counts as *reached* when the ground-truth centre is within
//!   `goal_tolerance_m` of it and the measured speed is at most `stop_speed_mps`
//!   (set it to `f64::INFINITY` to accept passing through); the episode ends there.
//! - A collision does **not** end the episode: every contact is counted (the
//!   world's contact-started events) and the run goes on to the goal or the time
//!   limit, because a robot that brushes a wall and carries on is what a user sees.
//!   Any contact makes the outcome [`Outcome::Collided`], even if the goal is reached
//!   (see [`Episode::reached`] for that).
//! - Minimum clearance: robot surface to the nearest static geometry
//!   (`Map::distance_to_obstacles` of the ground-truth centre minus the radius) and,
//!   when the map has moving obstacles, to those too (the world's
//!   physical clearance query), over every recorded pose.

use serde::Serialize;
use sim2d::map::Map;
use sim2d::record::{Frame, Recorder};
use sim2d::world::World;
use sim2d::{Observation, Pose2, Twist};

// Re-exported: `run_episode` takes it, and its users import it from here.
pub use crate::controller::Controller;
use crate::controller::{Access, Localisation, RobotSpec};
use crate::error::{ControlError, Result, positive};
use crate::sanitise::{ScanCheckConfig, ScanSanitiser};

/// When an episode ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EpisodeLimits {
    /// Simulated time limit (s); default 60.
    pub max_time_s: f64,
    /// Distance from the goal that counts as reached (m); default 0.10.
    pub goal_tolerance_m: f64,
    /// Measured speed below which the robot counts as stopped (m/s); default 0.02.
    pub stop_speed_mps: f64,
}

impl Default for EpisodeLimits {
    fn default() -> Self {
        Self {
            max_time_s: 60.0,
            goal_tolerance_m: 0.10,
            stop_speed_mps: 0.02,
        }
    }
}

impl EpisodeLimits {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("EpisodeLimits.max_time_s", self.max_time_s)?;
        positive("EpisodeLimits.goal_tolerance_m", self.goal_tolerance_m)?;
        if self.stop_speed_mps.is_nan() || self.stop_speed_mps < 0.0 {
            return Err(ControlError::InvalidArgument {
                name: "EpisodeLimits.stop_speed_mps",
                reason: format!("{} must be >= 0 (or +inf)", self.stop_speed_mps),
            });
        }
        Ok(())
    }
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Reached the goal without touching anything.
    Reached,
    /// Touched something (whether or not it reached the goal afterwards).
    Collided,
    /// Neither reached the goal nor collided within the time limit.
    TimedOut,
}

/// What happened in one episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Episode {
    /// The controller's name.
    pub controller: String,
    /// How it ended.
    pub outcome: Outcome,
    /// Whether the goal was reached (with or without contact).
    pub reached: bool,
    /// The start pose.
    pub start: Pose2,
    /// The world's seed.
    pub seed: u64,
    /// Time of each recorded step (s).
    pub t: Vec<f64>,
    /// Ground-truth pose at each step.
    pub poses: Vec<Pose2>,
    /// Command issued at each step.
    pub cmds: Vec<Twist>,
    /// Minimum distance from the robot's surface to any obstacle (m).
    pub min_clearance_m: f64,
    /// Length of the ground-truth path (m).
    pub path_length_m: f64,
    /// Duration (s).
    pub time_s: f64,
    /// Contacts started during the episode.
    pub collisions: u64,
    /// Distance from the goal at the end (m).
    pub final_goal_distance_m: f64,
}

/// Resets `controller` with what its access allows of `obs` (module docs),
/// its scan sanitised by `sanitiser`.
fn reset(
    controller: &mut dyn Controller,
    sanitiser: &mut ScanSanitiser,
    map: &Map,
    obs: &Observation,
    goal: [f64; 2],
    spec: &RobotSpec,
) -> Result<()> {
    let view = sanitiser.view(obs, goal, spec);
    match controller.access() {
        Access::Sensors(c) => c.reset(&view),
        Access::MapAware(c) => c.reset(map, &view, &Localisation::ground_truth(obs)),
    }
}

/// The command of `controller` for what its access allows of `obs`, its
/// scan sanitised by `sanitiser`.
fn command(
    controller: &mut dyn Controller,
    sanitiser: &mut ScanSanitiser,
    obs: &Observation,
    goal: [f64; 2],
    spec: &RobotSpec,
) -> Result<Twist> {
    let view = sanitiser.view(obs, goal, spec);
    match controller.access() {
        Access::Sensors(c) => c.command(&view),
        Access::MapAware(c) => c.command(&view, &Localisation::ground_truth(obs)),
    }
}

/// Runs `controller` in `world` from `start` (world reset with `seed`) until the
/// goal is reached or `limits.max_time_s` passes; records every frame to
/// `recorder` when given (the caller finishes it).
///
/// Errors come from the world (a bad start pose), the controller (e.g. a start
/// the demonstrator cannot plan from), a non-finite command
/// ([`ControlError::NonFiniteCommand`], naming the controller), or the recorder.
///
/// ```
/// use control::demonstrator::{Demonstrator, DemonstratorConfig};
/// use control::episode::{EpisodeLimits, Outcome, run_episode};
/// use sim2d::world::{World, WorldConfig};
/// use sim2d::{Map, Pose2};
///
/// let map = Map::builtin("task1")?;
/// let config = WorldConfig::default();
/// let mut world = World::new(&map, config)?;
/// let mut demonstrator = Demonstrator::new(DemonstratorConfig::for_world(&config))?;
/// let start = Pose2 { x: 1.5, y: 3.0, theta: 0.0 };
/// let ep = run_episode(&mut world, &mut demonstrator, start, 0, EpisodeLimits::default(), None)?;
/// assert_eq!(ep.outcome, Outcome::Reached);
/// assert!(ep.final_goal_distance_m <= 0.10 && ep.collisions == 0);
/// # Ok::<(), control::ControlError>(())
/// ```
pub fn run_episode(
    world: &mut World,
    controller: &mut dyn Controller,
    start: Pose2,
    seed: u64,
    limits: EpisodeLimits,
    mut recorder: Option<&mut Recorder>,
) -> Result<Episode> {
    limits.validate()?;
    let mut obs = world.reset(start, seed)?;
    let map = world.map().clone();
    let radius = world.config().robot.radius;
    let goal = map.goal;
    let has_moving = !map.moving.is_empty();
    let spec = RobotSpec::from_world(world.config());
    let mut sanitiser = ScanSanitiser::new(ScanCheckConfig::default())?;
    reset(controller, &mut sanitiser, &map, &obs, goal, &spec)?;
    let contacts0 = obs.contact_count;
    let (mut t, mut poses, mut cmds) = (Vec::new(), Vec::new(), Vec::new());
    let mut min_clearance = f64::INFINITY;
    let mut path_length = 0.0;
    let mut reached = false;
    loop {
        let cmd = command(controller, &mut sanitiser, &obs, goal, &spec)?;
        // Asserted here for every controller (learned, wrapped, baseline,
        // demonstrator): a broken command is an error naming it, never a
        // panic and never a NaN reaching the world.
        if !(cmd.v.is_finite() && cmd.omega.is_finite()) {
            return Err(ControlError::NonFiniteCommand {
                controller: controller.name().to_string(),
                t_s: obs.t,
                v: cmd.v,
                omega: cmd.omega,
            });
        }
        if let Some(rec) = recorder.as_deref_mut() {
            rec.write(&Frame::from_observation(&obs, cmd, goal))?;
        }
        let p = obs.pose;
        let mut clearance = map.distance_to_obstacles([p.x, p.y]) - radius;
        if has_moving {
            clearance = clearance.min(world.clearance());
        }
        min_clearance = min_clearance.min(clearance);
        if let Some(q) = poses.last() {
            let q: &Pose2 = q;
            path_length += (p.x - q.x).hypot(p.y - q.y);
        }
        t.push(obs.t);
        poses.push(p);
        cmds.push(cmd);
        let d_goal = (goal[0] - p.x).hypot(goal[1] - p.y);
        if d_goal <= limits.goal_tolerance_m && obs.odom.twist.v.abs() <= limits.stop_speed_mps {
            reached = true;
            break;
        }
        if obs.t >= limits.max_time_s - 1e-9 {
            break;
        }
        obs = world.step(cmd)?;
    }
    let collisions = obs.contact_count - contacts0;
    let last = poses[poses.len() - 1];
    let outcome = if collisions > 0 {
        Outcome::Collided
    } else if reached {
        Outcome::Reached
    } else {
        Outcome::TimedOut
    };
    Ok(Episode {
        controller: controller.name().to_string(),
        outcome,
        reached,
        start,
        seed,
        time_s: obs.t,
        t,
        poses,
        cmds,
        min_clearance_m: min_clearance,
        path_length_m: path_length,
        collisions,
        final_goal_distance_m: (goal[0] - last.x).hypot(goal[1] - last.y),
    })
}
