//! The reinforcement-learning environment behind `gmrnav.gym`: one
//! [`EnvCore`] (a world, the reward and the episode's end) for the
//! single `gymnasium.Env`, and [`VecEnvState`], N cores stepped in parallel over
//! rayon with the GIL released, for `gmrnav.gym.VectorEnv`.
//!
//! # Rules
//! - **Observation** (float32, what a robot measures, never the ground
//!   truth): `scan` (n_beams,) ranges with +∞ (no return within range) read
//!   as `range_max` and −∞ (blocked closer than `range_min`) read as 0;
//!   `odom_pose` (x, y, θ) and `odom_twist` (v, ω) of the wheel odometry;
//!   `goal` (x, y) in the body frame of the odometry pose.
//! - **Reward** per step: `progress · (d_before − d_after) − time_cost · Δt`,
//!   plus `collision` (a penalty, ≤ 0) when the robot touched something in
//!   the step and `goal_bonus` when it reached the goal; d is the
//!   ground-truth distance of the centre to the goal (the reward may use the
//!   simulator's truth, the observation may not).
//! - **End**: `terminated` when the goal is reached (centre within
//!   `goal_tolerance`, measured speed at most `stop_speed`, as
//!   `run_episode`) or, with `terminate_on_collision`, on a contact;
//!   `truncated` at `max_time` otherwise.
//! - **Seeds**: `reset(seed=s)` plays the episode `World.reset(seed=s)`
//!   does (the start drawn from the map's start region with `s`, the world
//!   reseeded with `s`); each later reset without a seed plays episode k of
//!   that stream, seed `splitmix64(splitmix64(s) ^ k) >> 1`. The vector env
//!   seeds env i with `s + i`, as Gymnasium's vector envs do, so its env i
//!   plays exactly the episodes of a single env seeded `s + i`.
//! - **Autoreset** of the vector env is Gymnasium's next-step mode: the step
//!   after one that ended an env resets it (its action is ignored) and
//!   returns the first observation with reward 0, not terminated, not
//!   truncated.

use std::path::PathBuf;
use std::sync::Mutex;

use base::seed::splitmix64;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim2d::map::Map;
use sim2d::record::{Frame, Recorder};
use sim2d::world::World as SimWorld;
use sim2d::{Observation as SimObs, Pose2, Twist};

use control::controller::{
    Access, Controller as RsController, Localisation, RobotSpec, SensorView as RsView,
};
use control::sanitise::ScanCheckConfig;

use crate::control::AnyController;
use crate::conv::array;
use crate::errors::{IntoPyResult, ParameterError, RecordingError, guard, lock};
use crate::sim::{World, pose_in};

/// The reward's terms (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reward {
    /// Reward per metre of progress towards the goal.
    pub progress: f64,
    /// Added on a step with a contact (a penalty: ≤ 0).
    pub collision: f64,
    /// Added on the step that reaches the goal.
    pub goal_bonus: f64,
    /// Subtracted per simulated second.
    pub time_cost: f64,
}

/// How an episode of the environment ends (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvConfig {
    /// The reward.
    pub reward: Reward,
    /// Whether a contact ends the episode (`terminated`).
    pub terminate_on_collision: bool,
    /// Time limit (s): `truncated` there.
    pub max_time: f64,
    /// Distance from the goal that counts as reached (m).
    pub goal_tolerance: f64,
    /// Measured speed at most which the robot counts as stopped (m/s).
    pub stop_speed: f64,
}

impl EnvConfig {
    fn validate(&self) -> PyResult<()> {
        let r = self.reward;
        for (name, v) in [
            ("reward_progress", r.progress),
            ("reward_collision", r.collision),
            ("reward_goal", r.goal_bonus),
            ("reward_time", r.time_cost),
            ("max_time", self.max_time),
            ("goal_tolerance", self.goal_tolerance),
        ] {
            if !v.is_finite() {
                return Err(ParameterError::new_err(format!(
                    "{name} is {v}; it must be finite"
                )));
            }
        }
        for (name, v) in [
            ("max_time", self.max_time),
            ("goal_tolerance", self.goal_tolerance),
        ] {
            if v <= 0.0 {
                return Err(ParameterError::new_err(format!(
                    "{name} is {v}; it must be > 0"
                )));
            }
        }
        if self.stop_speed.is_nan() || self.stop_speed < 0.0 {
            return Err(ParameterError::new_err(format!(
                "stop_speed is {}; it must be >= 0 (or inf to accept passing through the goal)",
                self.stop_speed
            )));
        }
        Ok(())
    }
}

/// What one step returned (the observation is in the world).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepResult {
    /// The reward.
    pub reward: f64,
    /// The goal was reached, or a contact with `terminate_on_collision`.
    pub terminated: bool,
    /// The time limit, when not terminated.
    pub truncated: bool,
    /// The goal was reached in this step.
    pub reached: bool,
    /// The robot touched something in this step.
    pub collided: bool,
}

/// Observation sizes of a world: the number of beams.
fn n_beams(world: &SimWorld) -> usize {
    world.config().sensor.n_beams
}

/// One environment: a world, its episode stream, the reward and the end.
pub struct EnvCore {
    world: SimWorld,
    cfg: EnvConfig,
    /// The stream's base seed and the index of the next episode in it.
    base_seed: u64,
    next_episode: u64,
    /// The seed of the episode in progress.
    episode_seed: u64,
    /// Ground-truth distance to the goal after the last step.
    goal_distance: f64,
    /// The episode ended: the vector env resets before the next step.
    done: bool,
    /// Record each episode to `record_dir/episode_NNNNN.mcap`.
    record_dir: Option<PathBuf>,
    recorder: Option<Recorder>,
    recorded: u64,
}

impl EnvCore {
    /// An environment on `world`'s map and configuration (its own copy).
    pub fn new(map: &Map, world: &SimWorld, cfg: EnvConfig) -> PyResult<Self> {
        cfg.validate()?;
        let world = SimWorld::new(map, *world.config()).py()?;
        Ok(Self {
            world,
            cfg,
            base_seed: 0,
            next_episode: 0,
            episode_seed: 0,
            goal_distance: 0.0,
            done: true,
            record_dir: None,
            recorder: None,
            recorded: 0,
        })
    }

    /// The seed of episode k of the stream seeded `base` (module docs).
    pub fn episode_seed(base: u64, k: u64) -> u64 {
        if k == 0 {
            base
        } else {
            // 63 bits: Gymnasium's vector envs gather infos into int64 arrays.
            splitmix64(splitmix64(base) ^ k) >> 1
        }
    }

    /// Closes the episode's recording with its last observation (frames
    /// are written before each step, so that one is not yet in it), with a
    /// zero command: nothing acts on it.
    fn finish_recording(&mut self) -> PyResult<()> {
        if let Some(mut rec) = self.recorder.take() {
            let goal = self.world.map().goal;
            rec.write(&Frame::from_observation(
                self.world.observation(),
                Twist::default(),
                goal,
            ))
            .py()?;
            rec.finish().py()?;
        }
        Ok(())
    }

    /// Starts an episode: reseeds the stream with `seed` when given, then
    /// plays its next episode from `start` or a start drawn as
    /// `World.reset` does.
    pub fn reset(&mut self, seed: Option<u64>, start: Option<Pose2>) -> PyResult<()> {
        if let Some(s) = seed {
            self.base_seed = s;
            self.next_episode = 0;
        }
        let es = Self::episode_seed(self.base_seed, self.next_episode);
        self.next_episode += 1;
        let pose = start.unwrap_or_else(|| {
            self.world
                .map()
                .sample_start(&mut ChaCha8Rng::seed_from_u64(es))
        });
        self.finish_recording()?;
        let obs = self.world.reset(pose, es).py()?;
        self.episode_seed = es;
        self.goal_distance = goal_distance(self.world.map().goal, &obs);
        self.done = false;
        if let Some(dir) = &self.record_dir {
            let path = dir.join(format!("episode_{:05}.mcap", self.recorded));
            self.recorder = Some(Recorder::create(&path, self.world.map()).py()?);
            self.recorded += 1;
        }
        Ok(())
    }

    /// One control period with `cmd`.
    pub fn step(&mut self, cmd: Twist) -> PyResult<StepResult> {
        if self.done {
            return Err(ParameterError::new_err(
                "the episode has ended (or never started): call reset() before step()",
            ));
        }
        let goal = self.world.map().goal;
        if let Some(rec) = self.recorder.as_mut() {
            rec.write(&Frame::from_observation(
                self.world.observation(),
                cmd,
                goal,
            ))
            .py()?;
        }
        let obs = self.world.step(cmd).py()?;
        let d = goal_distance(goal, &obs);
        let c = &self.cfg;
        let mut reward =
            c.reward.progress * (self.goal_distance - d) - c.reward.time_cost / self.control_hz();
        self.goal_distance = d;
        let reached = d <= c.goal_tolerance && obs.odom.twist.v.abs() <= c.stop_speed;
        if obs.collided {
            reward += c.reward.collision;
        }
        if reached {
            reward += c.reward.goal_bonus;
        }
        let terminated = reached || (obs.collided && c.terminate_on_collision);
        let truncated = !terminated && obs.t >= c.max_time - 1e-9;
        if terminated || truncated {
            self.done = true;
            self.finish_recording()?;
        }
        Ok(StepResult {
            reward,
            terminated,
            truncated,
            reached,
            collided: obs.collided,
        })
    }

    fn control_hz(&self) -> f64 {
        self.world.config().control_hz
    }

    /// Writes the observation into the four float32 slices (module docs).
    pub fn write_obs(
        &self,
        scan: &mut [f32],
        pose: &mut [f32],
        twist: &mut [f32],
        goal: &mut [f32],
    ) {
        write_obs(
            self.world.observation(),
            self.world.map().goal,
            scan,
            pose,
            twist,
            goal,
        );
    }
}

/// Writes the sensor side of `obs` with `goal` (world frame) into the four
/// float32 slices of the observation (module docs).
pub fn write_obs(
    obs: &SimObs,
    goal: [f64; 2],
    scan: &mut [f32],
    pose: &mut [f32],
    twist: &mut [f32],
    goal_out: &mut [f32],
) {
    let s = &obs.scan;
    for (o, &r) in scan.iter_mut().zip(&s.ranges) {
        *o = scan_value(r, s.range_max) as f32;
    }
    let p = obs.odom.pose;
    pose.copy_from_slice(&[p.x as f32, p.y as f32, p.theta as f32]);
    twist.copy_from_slice(&[obs.odom.twist.v as f32, obs.odom.twist.omega as f32]);
    let g = goal_in_body(goal, p);
    goal_out.copy_from_slice(&[g[0] as f32, g[1] as f32]);
}

/// The observation's reading of one range (module docs).
pub fn scan_value(r: f64, range_max: f64) -> f64 {
    if r == f64::INFINITY {
        range_max
    } else if r == f64::NEG_INFINITY {
        0.0
    } else {
        r
    }
}

/// `goal` (world frame) in the body frame of `pose`.
pub fn goal_in_body(goal: [f64; 2], pose: Pose2) -> [f64; 2] {
    let (dx, dy) = (goal[0] - pose.x, goal[1] - pose.y);
    let (s, c) = pose.theta.sin_cos();
    [c * dx + s * dy, -s * dx + c * dy]
}

fn goal_distance(goal: [f64; 2], obs: &SimObs) -> f64 {
    (goal[0] - obs.pose.x).hypot(goal[1] - obs.pose.y)
}

/// The observation dict (numpy float32 arrays) of the sensor side of `obs`
/// with `goal` (world frame): what `gmrnav.gym` returns (module docs).
pub fn obs_dict<'py>(
    py: Python<'py>,
    obs: &SimObs,
    goal: [f64; 2],
) -> PyResult<Bound<'py, PyDict>> {
    let nb = obs.scan.ranges.len();
    let (mut scan, mut pose, mut twist, mut g) = (vec![0f32; nb], [0f32; 3], [0f32; 2], [0f32; 2]);
    write_obs(obs, goal, &mut scan, &mut pose, &mut twist, &mut g);
    let d = PyDict::new(py);
    d.set_item("scan", scan.into_pyarray(py))?;
    d.set_item("odom_pose", pose.to_vec().into_pyarray(py))?;
    d.set_item("odom_twist", twist.to_vec().into_pyarray(py))?;
    d.set_item("goal", g.to_vec().into_pyarray(py))?;
    Ok(d)
}

fn core_obs<'py>(py: Python<'py>, core: &EnvCore) -> PyResult<Bound<'py, PyDict>> {
    obs_dict(py, core.world.observation(), core.world.map().goal)
}

/// Reads a (v, ω) command, refusing a non-finite one.
fn command_in(v: f64, omega: f64) -> PyResult<Twist> {
    if !(v.is_finite() && omega.is_finite()) {
        return Err(ParameterError::new_err(format!(
            "action ({v}, {omega}) is not finite: actions are (v m/s, omega rad/s)"
        )));
    }
    Ok(Twist { v, omega })
}

/// Builds the config from the constructor's keywords.
#[allow(clippy::too_many_arguments)]
fn env_config(
    reward_progress: f64,
    reward_collision: f64,
    reward_goal: f64,
    reward_time: f64,
    terminate_on_collision: bool,
    max_time: f64,
    goal_tolerance: f64,
    stop_speed: f64,
) -> EnvConfig {
    EnvConfig {
        reward: Reward {
            progress: reward_progress,
            collision: reward_collision,
            goal_bonus: reward_goal,
            time_cost: reward_time,
        },
        terminate_on_collision,
        max_time,
        goal_tolerance,
        stop_speed,
    }
}

/// The Rust side of one `gmrnav.gym` environment (see `gmrnav.gym.NavEnv`).
#[pyclass(module = "gmrnav._gmrnav")]
pub struct EnvState {
    core: Mutex<EnvCore>,
}

#[pymethods]
impl EnvState {
    /// An environment on the map and configuration of `world` (copied).
    #[new]
    #[pyo3(signature = (world, *, reward_progress = 1.0, reward_collision = -10.0,
        reward_goal = 10.0, reward_time = 0.1, terminate_on_collision = true,
        max_time = 60.0, goal_tolerance = 0.10, stop_speed = 0.02, record_dir = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: &World,
        reward_progress: f64,
        reward_collision: f64,
        reward_goal: f64,
        reward_time: f64,
        terminate_on_collision: bool,
        max_time: f64,
        goal_tolerance: f64,
        stop_speed: f64,
        record_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let cfg = env_config(
            reward_progress,
            reward_collision,
            reward_goal,
            reward_time,
            terminate_on_collision,
            max_time,
            goal_tolerance,
            stop_speed,
        );
        let s = world.lock()?;
        let mut core = guard(|| EnvCore::new(s.world.map(), &s.world, cfg))?;
        if let Some(dir) = record_dir {
            if !dir.is_dir() {
                return Err(RecordingError::new_err(format!(
                    "record_dir {} is not a directory: create it first",
                    dir.display()
                )));
            }
            core.record_dir = Some(dir);
        }
        Ok(Self {
            core: Mutex::new(core),
        })
    }

    /// Starts an episode (module docs); returns the observation dict.
    #[pyo3(signature = (seed = None, start = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
        start: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let start = start
            .map(|p| pose_in(p, "options[\"start\"]"))
            .transpose()?;
        let mut c = lock(&self.core, "environment")?;
        guard(|| c.reset(seed, start))?;
        core_obs(py, &c)
    }

    /// One step with action (v, omega): (obs, reward, terminated, truncated).
    fn step<'py>(
        &self,
        py: Python<'py>,
        v: f64,
        omega: f64,
    ) -> PyResult<(Bound<'py, PyDict>, f64, bool, bool)> {
        let cmd = command_in(v, omega)?;
        // The lock is taken without the GIL (see World.reset).
        let r = py.detach(|| guard(|| lock(&self.core, "environment")?.step(cmd)))?;
        let c = lock(&self.core, "environment")?;
        Ok((core_obs(py, &c)?, r.reward, r.terminated, r.truncated))
    }

    /// What the last step or reset left: t, pose (ground truth), reached,
    /// collided, contact_count, goal_distance, episode_seed.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = lock(&self.core, "environment")?;
        let obs = c.world.observation();
        let d = PyDict::new(py);
        d.set_item("t", obs.t)?;
        let p = obs.pose;
        d.set_item("pose", vec![p.x, p.y, p.theta].into_pyarray(py))?;
        d.set_item("collided", obs.collided)?;
        d.set_item("contact_count", obs.contact_count)?;
        d.set_item("goal_distance", c.goal_distance)?;
        d.set_item(
            "reached",
            c.goal_distance <= c.cfg.goal_tolerance && obs.odom.twist.v.abs() <= c.cfg.stop_speed,
        )?;
        d.set_item("episode_seed", c.episode_seed)?;
        Ok(d)
    }

    /// An RGB image (height, width, 3) of the map, the robot and its scan,
    /// `scale` pixels per metre.
    #[pyo3(signature = (scale = 64.0))]
    fn render<'py>(&self, py: Python<'py>, scale: f64) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(scale.is_finite() && (4.0..=512.0).contains(&scale)) {
            return Err(ParameterError::new_err(format!(
                "scale is {scale}; it must be between 4 and 512 pixels per metre"
            )));
        }
        let c = lock(&self.core, "environment")?;
        Ok(render(&c.world, scale).into_pyarray(py))
    }

    /// Resets `controller` (a `Controller` or a Python controller) on the
    /// current observation: call it after `reset`.
    fn controller_reset(&self, py: Python<'_>, controller: &Bound<'_, PyAny>) -> PyResult<()> {
        self.drive_controller(py, controller, true).map(|_| ())
    }

    /// The command (v, omega) of `controller` for the current observation.
    fn controller_command(
        &self,
        py: Python<'_>,
        controller: &Bound<'_, PyAny>,
    ) -> PyResult<(f64, f64)> {
        let t = self.drive_controller(py, controller, false)?;
        Ok((t.v, t.omega))
    }

    /// Finishes a recording in progress, if any.
    fn close(&self) -> PyResult<()> {
        let mut c = lock(&self.core, "environment")?;
        guard(|| c.finish_recording())
    }

    /// Number of beams of the scan.
    #[getter]
    fn n_beams(&self) -> PyResult<usize> {
        Ok(n_beams(&lock(&self.core, "environment")?.world))
    }

    /// The robot's limits: (max_v, max_omega).
    #[getter]
    fn limits(&self) -> PyResult<(f64, f64)> {
        let c = lock(&self.core, "environment")?;
        let r = c.world.config().robot;
        Ok((r.max_v, r.max_omega))
    }

    /// The sensor's maximum range (m): what a beam without return reads.
    #[getter]
    fn range_max(&self) -> PyResult<f64> {
        Ok(lock(&self.core, "environment")?
            .world
            .config()
            .sensor
            .range_max)
    }

    /// The control rate (Hz): one step lasts 1 / control_hz.
    #[getter]
    fn control_hz(&self) -> PyResult<f64> {
        Ok(lock(&self.core, "environment")?.control_hz())
    }
}

/// Resets `controller` (when `reset`) or asks it for a command, on
/// `obs` with what its access allows (as the episode loop: a sensor view
/// of the sanitised scan, `control::sanitise`, plus the map and a
/// ground-truth localisation for a map-aware one).
fn drive(
    obs: &SimObs,
    map: &Map,
    spec: &RobotSpec,
    controller: &mut dyn RsController,
    reset: bool,
) -> control::Result<Twist> {
    // The same sensor-side sanitising as the episode loop's.
    let mut scan = sim2d::LaserScan::default();
    control::sanitise::sanitise_scan(&ScanCheckConfig::default(), &obs.scan, &mut scan);
    let view = RsView {
        t: obs.t,
        odom: obs.odom,
        scan: &scan,
        goal: map.goal,
        spec,
    };
    let loc = Localisation::ground_truth(obs);
    match (controller.access(), reset) {
        (Access::Sensors(c), true) => c.reset(&view).map(|_| Twist::default()),
        (Access::Sensors(c), false) => c.command(&view),
        (Access::MapAware(c), true) => c.reset(map, &view, &loc).map(|_| Twist::default()),
        (Access::MapAware(c), false) => c.command(&view, &loc),
    }
}

impl EnvState {
    fn drive_controller(
        &self,
        py: Python<'_>,
        controller: &Bound<'_, PyAny>,
        reset: bool,
    ) -> PyResult<Twist> {
        let mut ctl = AnyController::from_py(controller)?;
        // A copy, and the lock released: a Python controller may call the
        // env back without deadlocking on it.
        let (obs, map, spec) = {
            let c = lock(&self.core, "environment")?;
            (
                c.world.observation().clone(),
                c.world.map().clone(),
                RobotSpec::from_world(c.world.config()),
            )
        };
        let r = guard(|| ctl.with(|k| drive(&obs, &map, &spec, k, reset).py()));
        ctl.explain(py, r)
    }
}

/// N environments stepped in parallel (see `gmrnav.gym.VectorEnv`).
#[pyclass(module = "gmrnav._gmrnav")]
pub struct VecEnvState {
    envs: Mutex<Vec<EnvCore>>,
    pool: rayon::ThreadPool,
    n_beams: usize,
}

/// The batched outputs of a reset or step.
struct Batch {
    scan: Vec<f32>,
    pose: Vec<f32>,
    twist: Vec<f32>,
    goal: Vec<f32>,
    steps: Vec<StepResult>,
}

impl VecEnvState {
    /// Runs `f` on every env (with its index) over the pool, then writes
    /// every observation; the first error in env order is returned.
    fn batch(
        &self,
        py: Python<'_>,
        f: impl Fn(usize, &mut EnvCore) -> PyResult<StepResult> + Sync,
    ) -> PyResult<Batch> {
        let nb = self.n_beams;
        py.detach(|| {
            guard(|| {
                let mut held = lock(&self.envs, "vector environment")?;
                let envs: &mut Vec<EnvCore> = &mut held;
                let n = envs.len();
                let mut b = Batch {
                    scan: vec![0.0; n * nb],
                    pose: vec![0.0; n * 3],
                    twist: vec![0.0; n * 2],
                    goal: vec![0.0; n * 2],
                    steps: Vec::new(),
                };
                // Each env is independent and writes its own rows: the
                // results do not depend on how rayon splits the work.
                let results: Vec<PyResult<StepResult>> = self.pool.install(|| {
                    envs.par_iter_mut()
                        .zip(b.scan.par_chunks_mut(nb.max(1)))
                        .zip(b.pose.par_chunks_mut(3))
                        .zip(b.twist.par_chunks_mut(2))
                        .zip(b.goal.par_chunks_mut(2))
                        .enumerate()
                        .map(|(i, ((((e, s), p), t), g))| {
                            let r = f(i, e)?;
                            e.write_obs(s, p, t, g);
                            Ok(r)
                        })
                        .collect()
                });
                b.steps = results.into_iter().collect::<PyResult<_>>()?;
                Ok(b)
            })
        })
    }
}

/// The batch's observation dict.
fn batch_obs<'py>(
    py: Python<'py>,
    b: Batch,
    nb: usize,
) -> PyResult<(Bound<'py, PyDict>, Vec<StepResult>)> {
    let n = b.steps.len();
    let d = PyDict::new(py);
    let shaped = |v: Vec<f32>, w: usize| -> PyResult<Bound<'py, PyArray2<f32>>> {
        let a = Array2::from_shape_vec((n, w), v)
            .map_err(|e| crate::errors::InternalError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    };
    d.set_item("scan", shaped(b.scan, nb)?)?;
    d.set_item("odom_pose", shaped(b.pose, 3)?)?;
    d.set_item("odom_twist", shaped(b.twist, 2)?)?;
    d.set_item("goal", shaped(b.goal, 2)?)?;
    Ok((d, b.steps))
}

/// One bool per env as a numpy array.
fn flags<'py>(
    py: Python<'py>,
    s: &[StepResult],
    f: impl Fn(&StepResult) -> bool,
) -> Bound<'py, PyArray1<bool>> {
    Array1::from_iter(s.iter().map(f)).into_pyarray(py)
}

#[pymethods]
impl VecEnvState {
    /// `num_envs` environments on the map and configuration of `world`,
    /// stepped over `num_threads` threads (None: rayon's default, one per
    /// core). The keywords are `EnvState`'s.
    #[new]
    #[pyo3(signature = (world, num_envs, *, num_threads = None, reward_progress = 1.0,
        reward_collision = -10.0, reward_goal = 10.0, reward_time = 0.1,
        terminate_on_collision = true, max_time = 60.0, goal_tolerance = 0.10,
        stop_speed = 0.02))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: &World,
        num_envs: i64,
        num_threads: Option<i64>,
        reward_progress: f64,
        reward_collision: f64,
        reward_goal: f64,
        reward_time: f64,
        terminate_on_collision: bool,
        max_time: f64,
        goal_tolerance: f64,
        stop_speed: f64,
    ) -> PyResult<Self> {
        let n = usize::try_from(num_envs)
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(|| {
                ParameterError::new_err(format!("num_envs is {num_envs}; it must be >= 1"))
            })?;
        let threads = match num_threads {
            None => 0,
            Some(t) => usize::try_from(t).ok().filter(|&t| t >= 1).ok_or_else(|| {
                ParameterError::new_err(format!(
                    "num_threads is {t}; it must be >= 1 (or None for one per core)"
                ))
            })?,
        };
        let cfg = env_config(
            reward_progress,
            reward_collision,
            reward_goal,
            reward_time,
            terminate_on_collision,
            max_time,
            goal_tolerance,
            stop_speed,
        );
        let s = world.lock()?;
        let envs = guard(|| {
            (0..n)
                .map(|_| EnvCore::new(s.world.map(), &s.world, cfg))
                .collect::<PyResult<Vec<_>>>()
        })?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| {
                crate::errors::InternalError::new_err(format!("cannot start the thread pool: {e}"))
            })?;
        Ok(Self {
            n_beams: n_beams(&s.world),
            envs: Mutex::new(envs),
            pool,
        })
    }

    /// Resets every env; env i is seeded `seeds[i]` when given. Returns
    /// the observation dict of (num_envs, …) arrays.
    #[pyo3(signature = (seeds = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = lock(&self.envs, "vector environment")?.len();
        if let Some(s) = &seeds
            && s.len() != n
        {
            return Err(ParameterError::new_err(format!(
                "{} seeds for {n} environments: give one per environment, or one int",
                s.len()
            )));
        }
        let b = self.batch(py, |i, e| {
            e.reset(seeds.as_ref().and_then(|s| s[i]), None)?;
            Ok(StepResult::default())
        })?;
        Ok(batch_obs(py, b, self.n_beams)?.0)
    }

    /// One step of every env with `actions` (num_envs, 2), autoreset in
    /// next-step mode (module docs). Returns (obs, rewards, terminated,
    /// truncated, reached, collided).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyDict>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = lock(&self.envs, "vector environment")?.len();
        let a = array(actions, "actions", Some(2))?;
        if a.shape != [n, 2] {
            return Err(crate::errors::ShapeError::new_err(format!(
                "actions has shape {:?}; it must be (num_envs, 2) = ({n}, 2): one (v, omega) per environment",
                a.shape
            )));
        }
        let data = a.data;
        let b = self.batch(py, |i, e| {
            if e.done {
                e.reset(None, None)?;
                return Ok(StepResult::default());
            }
            e.step(Twist {
                v: data[2 * i],
                omega: data[2 * i + 1],
            })
        })?;
        let (obs, s) = batch_obs(py, b, self.n_beams)?;
        let rewards = Array1::from_iter(s.iter().map(|r| r.reward)).into_pyarray(py);
        Ok((
            obs,
            rewards,
            flags(py, &s, |r| r.terminated),
            flags(py, &s, |r| r.truncated),
            flags(py, &s, |r| r.reached),
            flags(py, &s, |r| r.collided),
        ))
    }

    /// The number of environments.
    fn __len__(&self) -> PyResult<usize> {
        Ok(lock(&self.envs, "vector environment")?.len())
    }

    /// The number of threads stepping them.
    #[getter]
    fn num_threads(&self) -> usize {
        self.pool.current_num_threads()
    }
}

// ---- rendering -----------------------------------------------------------

const FREE: [u8; 3] = [255, 255, 255];
const WALL: [u8; 3] = [90, 90, 90];
const MOVER: [u8; 3] = [200, 120, 40];
const GOAL: [u8; 3] = [40, 170, 60];
const ROBOT: [u8; 3] = [40, 90, 200];
const BEAM: [u8; 3] = [250, 190, 190];
const HIT: [u8; 3] = [220, 30, 30];

/// Draws the world: obstacles and walls grey, moving obstacles orange, the
/// goal green, the robot blue with its heading, scan beams light red with
/// their returns red. Row 0 is the top of the map (y = height).
fn render(world: &SimWorld, scale: f64) -> Array3<u8> {
    let map = world.map();
    let (w, h) = (
        (map.size[0] * scale).ceil() as usize,
        (map.size[1] * scale).ceil() as usize,
    );
    let mut img = Array3::<u8>::zeros((h, w, 3));
    let centre = |i: usize, j: usize| -> [f64; 2] {
        [
            (j as f64 + 0.5) / scale,
            map.size[1] - (i as f64 + 0.5) / scale,
        ]
    };
    let half_px = 0.5 / scale;
    for i in 0..h {
        for j in 0..w {
            let c = if map.distance_to_obstacles(centre(i, j)) <= half_px {
                WALL
            } else {
                FREE
            };
            put(&mut img, i, j, c);
        }
    }
    let to_px = |p: [f64; 2]| -> (f64, f64) { (p[0] * scale, (map.size[1] - p[1]) * scale) };
    let disc = |img: &mut Array3<u8>, p: [f64; 2], r: f64, col: [u8; 3]| {
        fill(
            img,
            scale,
            map.size[1],
            [p[0] - r, p[1] - r, p[0] + r, p[1] + r],
            col,
            |q| (q[0] - p[0]).hypot(q[1] - p[1]) <= r,
        );
    };
    for (m, at) in map.moving.iter().zip(world.moving_positions()) {
        let shape = m.shape.translated(at[0], at[1]);
        let b = shape.bounds();
        fill(&mut img, scale, map.size[1], b, MOVER, |q| {
            shape.distance(q) <= half_px
        });
    }
    disc(&mut img, map.goal, 0.10, GOAL);
    let obs = world.observation();
    let p = obs.pose;
    let s = &obs.scan;
    let mount = world.config().sensor.mount_offset;
    let origin = [p.x + mount * p.theta.cos(), p.y + mount * p.theta.sin()];
    for (k, &r) in s.ranges.iter().enumerate() {
        let a = p.theta + s.angle_min + k as f64 * s.angle_increment;
        let len = scan_value(r, s.range_max);
        let end = [origin[0] + len * a.cos(), origin[1] + len * a.sin()];
        line(&mut img, to_px(origin), to_px(end), BEAM);
        if r.is_finite() {
            disc(&mut img, end, 1.5 / scale, HIT);
        }
    }
    let radius = world.config().robot.radius;
    disc(&mut img, [p.x, p.y], radius, ROBOT);
    let nose = [p.x + radius * p.theta.cos(), p.y + radius * p.theta.sin()];
    line(&mut img, to_px([p.x, p.y]), to_px(nose), FREE);
    img
}

fn put(img: &mut Array3<u8>, i: usize, j: usize, c: [u8; 3]) {
    for (k, v) in c.into_iter().enumerate() {
        img[[i, j, k]] = v;
    }
}

/// Colours the pixels inside `bounds` (world frame) whose centre `inside` accepts.
fn fill(
    img: &mut Array3<u8>,
    scale: f64,
    height: f64,
    bounds: [f64; 4],
    col: [u8; 3],
    inside: impl Fn([f64; 2]) -> bool,
) {
    let (h, w) = (img.shape()[0] as f64, img.shape()[1] as f64);
    let j0 = (bounds[0] * scale).floor().clamp(0.0, w) as usize;
    let j1 = (bounds[2] * scale).ceil().clamp(0.0, w) as usize;
    let i0 = ((height - bounds[3]) * scale).floor().clamp(0.0, h) as usize;
    let i1 = ((height - bounds[1]) * scale).ceil().clamp(0.0, h) as usize;
    for i in i0..i1 {
        for j in j0..j1 {
            let q = [(j as f64 + 0.5) / scale, height - (i as f64 + 0.5) / scale];
            if inside(q) {
                put(img, i, j, col);
            }
        }
    }
}

/// A line between two pixel positions (x = column, y = row), clipped.
fn line(img: &mut Array3<u8>, a: (f64, f64), b: (f64, f64), col: [u8; 3]) {
    let (h, w) = (img.shape()[0] as f64, img.shape()[1] as f64);
    let n = (b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil().max(1.0) as usize;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        if x >= 0.0 && y >= 0.0 && x < w && y < h {
            put(img, y as usize, x as usize, col);
        }
    }
}
