//! The control crate for Python: the controllers the binaries use and the
//! closed-loop episode.

use std::sync::Mutex;

use control::demonstrator::{Demonstrator as RsDemonstrator, DemonstratorConfig};
use control::episode::{Controller as RsController, EpisodeLimits, Outcome, run_episode as run};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::conv::{rows_out, vec_out};
use crate::errors::{IntoPyResult, guard, lock};
use crate::sim::{World, pose_in};

/// Anything that can drive the robot, behind one mutex.
pub type BoxedController = Box<dyn RsController + Send>;

/// A controller for `run_episode` (base class of Demonstrator and TrackingPolicy).
#[pyclass(module = "gmrnav._gmrnav", subclass)]
pub struct Controller {
    /// The Rust controller.
    pub inner: Mutex<BoxedController>,
}

#[pymethods]
impl Controller {
    /// The controller's short name ("demonstrator", "gmr", ...).
    #[getter]
    fn name(&self) -> PyResult<String> {
        Ok(lock(&self.inner, "controller")?.name().to_string())
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "Controller({:?})",
            lock(&self.inner, "controller")?.name()
        ))
    }
}

/// The planner-and-follower demonstrator, with defaults matched to `world`
/// (its robot, sensor and control rate) or to the default world when None.
#[pyclass(module = "gmrnav._gmrnav", extends = Controller)]
pub struct Demonstrator;

#[pymethods]
impl Demonstrator {
    #[new]
    #[pyo3(signature = (world_map = None))]
    fn new(world_map: Option<&World>) -> PyResult<PyClassInitializer<Self>> {
        let cfg = match world_map {
            Some(w) => DemonstratorConfig::for_world(lock(&w.state, "World")?.world.config()),
            None => DemonstratorConfig::default(),
        };
        let d = guard(|| RsDemonstrator::new(cfg).py())?;
        Ok(PyClassInitializer::from(Controller {
            inner: Mutex::new(Box::new(d)),
        })
        .add_subclass(Demonstrator))
    }
}

fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Reached => "reached",
        Outcome::Collided => "collided",
        Outcome::TimedOut => "timed_out",
    }
}

/// Runs `controller` in `world` until the goal is reached or `max_time`
/// passes; records to the world's recording when one is in progress.
/// Returns a dict: outcome, reached, t, pose (n, 3), cmd (n, 2), and the
/// episode's metrics.
#[pyfunction]
#[pyo3(signature = (world, controller, max_time = 60.0, *, start = None, seed = 0,
    goal_tolerance = 0.10, stop_speed = 0.02))]
#[allow(clippy::too_many_arguments)]
pub fn run_episode<'py>(
    py: Python<'py>,
    world: &World,
    controller: &Controller,
    max_time: f64,
    start: Option<&Bound<'py, PyAny>>,
    seed: u64,
    goal_tolerance: f64,
    stop_speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use rand::SeedableRng;
    let start = start.map(|p| pose_in(p, "start")).transpose()?;
    let limits = EpisodeLimits {
        max_time_s: max_time,
        goal_tolerance_m: goal_tolerance,
        stop_speed_mps: stop_speed,
    };
    // Locks are taken without the GIL (see World.reset).
    let ep = py.detach(|| {
        guard(|| {
            let mut s = lock(&world.state, "World")?;
            let mut c = lock(&controller.inner, "controller")?;
            let start = start.unwrap_or_else(|| {
                s.world
                    .map()
                    .sample_start(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed))
            });
            let s = &mut *s;
            run(
                &mut s.world,
                c.as_mut(),
                start,
                seed,
                limits,
                s.recorder.as_mut(),
            )
            .py()
        })
    })?;
    let d = PyDict::new(py);
    d.set_item("controller", &ep.controller)?;
    d.set_item("outcome", outcome_name(ep.outcome))?;
    d.set_item("reached", ep.reached)?;
    d.set_item(
        "start",
        vec_out(py, &[ep.start.x, ep.start.y, ep.start.theta]),
    )?;
    d.set_item("seed", ep.seed)?;
    d.set_item("t", vec_out(py, &ep.t))?;
    let poses: Vec<[f64; 3]> = ep.poses.iter().map(|p| [p.x, p.y, p.theta]).collect();
    d.set_item("pose", rows_out(py, &poses))?;
    let cmds: Vec<[f64; 2]> = ep.cmds.iter().map(|c| [c.v, c.omega]).collect();
    d.set_item("cmd", rows_out(py, &cmds))?;
    d.set_item("min_clearance", ep.min_clearance_m)?;
    d.set_item("path_length", ep.path_length_m)?;
    d.set_item("time", ep.time_s)?;
    d.set_item("collisions", ep.collisions)?;
    d.set_item("final_goal_distance", ep.final_goal_distance_m)?;
    Ok(d)
}
