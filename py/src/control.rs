//! The control crate for Python: the controllers the binaries use and the
//! closed-loop episode.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use control::learn::dataset::{PreprocessConfig, load_dataset};
use control::learn::policy_model::PolicyModel;
use control::learn::training::{TrainConfig, train};
use control::policy::tracking::{PolicyConfig, TrackingPolicy as RsTrackingPolicy};

use control::demonstrator::{Demonstrator as RsDemonstrator, DemonstratorConfig};
use control::episode::{Controller as RsController, EpisodeLimits, Outcome, run_episode as run};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::byo::PyController;
use crate::conv::{Int, Seed, rows_out, vec_out, vector_len};
use crate::errors::{IntoPyResult, ParameterError, guard, lock};
use crate::sim::{World, pose_in};

/// Anything that can drive the robot, behind one mutex.
pub type BoxedController = Box<dyn RsController + Send>;

/// A controller for `run_episode` (base class of Demonstrator and TrackingPolicy).
#[pyclass(module = "gmrnav._gmrnav", subclass, frozen)]
pub struct Controller {
    /// The Rust controller.
    pub inner: Mutex<BoxedController>,
}

#[pymethods]
impl Controller {
    /// The controller's short name ("demonstrator", "paper", ...).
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
#[pyclass(module = "gmrnav._gmrnav", extends = Controller, frozen)]
pub struct Demonstrator;

#[pymethods]
impl Demonstrator {
    #[new]
    #[pyo3(signature = (world_map = None))]
    fn new(world_map: Option<&World>) -> PyResult<PyClassInitializer<Self>> {
        let cfg = match world_map {
            Some(w) => DemonstratorConfig::for_world(w.lock()?.world.config()),
            None => DemonstratorConfig::default(),
        };
        let d = guard(|| RsDemonstrator::new(cfg).py())?;
        Ok(PyClassInitializer::from(Controller {
            inner: Mutex::new(Box::new(d)),
        })
        .add_subclass(Demonstrator))
    }
}

/// A controller argument: a built-in controller or a Python object with
/// `reset(view, obs)` and `command(obs)` (see `byo.rs`).
pub enum AnyController<'a> {
    /// A `Controller` (the demonstrator, a learned policy).
    Builtin(&'a Controller),
    /// A Python object.
    Python(PyController),
}

impl<'a> AnyController<'a> {
    /// Reads `obj`, or says what a controller must be.
    pub fn from_py(obj: &'a Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(c) = obj.cast::<Controller>() {
            return Ok(AnyController::Builtin(c.get()));
        }
        match PyController::new(obj)? {
            Some(p) => Ok(AnyController::Python(p)),
            // A wrong type is a TypeError, as pyo3's own argument checks.
            None => Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "controller is a {}: pass a gmrnav.control.Controller (Demonstrator, TrackingPolicy) \
                 or an object with methods reset(view, obs) and command(obs) -> (v, omega)",
                obj.get_type().qualname()?
            ))),
        }
    }

    /// Runs `f` on the Rust controller (the built-in one locked).
    pub fn with<T>(&mut self, f: impl FnOnce(&mut dyn RsController) -> PyResult<T>) -> PyResult<T> {
        match self {
            AnyController::Builtin(c) => {
                let mut g = lock(&c.inner, "controller")?;
                f(g.as_mut())
            }
            AnyController::Python(p) => f(p),
        }
    }

    /// Turns a failed call into the Python controller's own error when
    /// the failure was its exception.
    pub fn explain<T>(&mut self, py: Python<'_>, r: PyResult<T>) -> PyResult<T> {
        match (r, self) {
            (Err(e), AnyController::Python(p)) => Err(p.take_error(py).unwrap_or(e)),
            (r, _) => r,
        }
    }
}

/// Marks a world busy until dropped (also on a panic caught by `guard`).
struct Busy<'a>(&'a AtomicBool);

impl<'a> Busy<'a> {
    fn set(flag: &'a AtomicBool) -> Self {
        flag.store(true, Ordering::Release);
        Busy(flag)
    }
}

impl Drop for Busy<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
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
/// `controller` is a built-in `Controller` or any object with
/// `reset(view, obs)` and `command(obs) -> (v, omega)` (see `byo.rs`).
/// Returns a dict: outcome, reached, t, pose (n, 3), cmd (n, 2), and the
/// episode's metrics.
#[pyfunction]
#[pyo3(signature = (world, controller, max_time = 60.0, *, start = None, seed = Seed(0),
    goal_tolerance = 0.10, stop_speed = 0.02),
    text_signature = "(world, controller, max_time=60.0, *, start=None, seed=0, goal_tolerance=0.10, stop_speed=0.02)")]
#[allow(clippy::too_many_arguments)]
pub fn run_episode<'py>(
    py: Python<'py>,
    world: &World,
    controller: &Bound<'py, PyAny>,
    max_time: f64,
    start: Option<&Bound<'py, PyAny>>,
    seed: Seed,
    goal_tolerance: f64,
    stop_speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let Seed(seed) = seed;
    use rand::SeedableRng;
    let start = start.map(|p| pose_in(p, "start")).transpose()?;
    let limits = EpisodeLimits {
        max_time_s: max_time,
        goal_tolerance_m: goal_tolerance,
        stop_speed_mps: stop_speed,
    };
    let mut ctl = AnyController::from_py(controller)?;
    // Locks are taken without the GIL (see World.reset).
    let ep = py.detach(|| {
        guard(|| {
            let mut s = world.lock()?;
            let start = start.unwrap_or_else(|| {
                s.world
                    .map()
                    .sample_start(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed))
            });
            let s = &mut *s;
            // A Python controller runs on this thread, which holds the lock.
            let _busy = matches!(ctl, AnyController::Python(_)).then(|| Busy::set(&world.busy));
            ctl.with(|c| run(&mut s.world, c, start, seed, limits, s.recorder.as_mut()).py())
        })
    });
    let ep = ctl.explain(py, ep)?;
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

/// The GMR tracking policy of a trained policy model file (written by the
/// `train` binary or `train_policy`), with defaults matched to `world`.
#[pyclass(module = "gmrnav._gmrnav", extends = Controller, frozen)]
pub struct TrackingPolicy {
    map_name: String,
    goal: [f64; 2],
    mean_duration: f64,
}

#[pymethods]
impl TrackingPolicy {
    /// `goal`, when given, must be the goal the model was trained for (the
    /// policy steers to the goal of the map it is reset on); `world`, when
    /// given, must have the map the model was trained on.
    #[new]
    #[pyo3(signature = (model, goal = None, world = None))]
    fn new(
        model: PathBuf,
        goal: Option<&Bound<'_, PyAny>>,
        world: Option<&World>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let goal = goal.map(|g| vector_len(g, "goal", 2)).transpose()?;
        let (cfg, map) = match world {
            Some(w) => {
                let s = w.lock()?;
                (
                    PolicyConfig::for_world(s.world.config()),
                    Some(s.world.map().clone()),
                )
            }
            None => (
                PolicyConfig::for_world(&sim2d::world::WorldConfig::default()),
                None,
            ),
        };
        guard(|| {
            let pm = PolicyModel::load(&model).py()?;
            if let Some(map) = &map {
                pm.check_map(map).py()?;
            }
            if let Some(g) = &goal
                && (g[0] - pm.goal[0]).hypot(g[1] - pm.goal[1]) > 1e-9
            {
                return Err(ParameterError::new_err(format!(
                    "goal ({}, {}) is not the goal ({}, {}) the model {} was trained for: train a model for this goal",
                    g[0],
                    g[1],
                    pm.goal[0],
                    pm.goal[1],
                    model.display()
                )));
            }
            let info = TrackingPolicy {
                map_name: pm.map_name.clone(),
                goal: pm.goal,
                mean_duration: pm.mean_duration,
            };
            let p = RsTrackingPolicy::new(pm, cfg).py()?;
            Ok(PyClassInitializer::from(Controller {
                inner: Mutex::new(Box::new(p)),
            })
            .add_subclass(info))
        })
    }

    /// The map the model was trained on.
    #[getter]
    fn map_name(&self) -> String {
        self.map_name.clone()
    }

    /// The goal the model was trained for (x, y).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        vec_out(py, &self.goal)
    }

    /// Mean duration of the demonstrations (s): the model's time axis.
    #[getter]
    fn mean_duration(&self) -> f64 {
        self.mean_duration
    }
}

/// Trains a policy model from the demonstrations (`*.mcap`) in
/// `runs_dir/demos/` (as the `train` binary) and saves it to `path`.
/// Returns a dict per variable: chosen k and the selection table.
#[pyfunction]
#[pyo3(signature = (runs_dir, path, *, k = None, ks = None, n_folds = Int(5), seed = Seed(0)),
    text_signature = "(runs_dir, path, *, k=None, ks=None, n_folds=5, seed=0)")]
pub fn train_policy<'py>(
    py: Python<'py>,
    runs_dir: PathBuf,
    path: PathBuf,
    k: Option<Int>,
    ks: Option<Vec<Int>>,
    n_folds: Int,
    seed: Seed,
) -> PyResult<Bound<'py, PyDict>> {
    let Seed(seed) = seed;
    let mut cfg = TrainConfig {
        forced_k: k.map(|k| crate::gmm::count("k", k, 1)).transpose()?,
        n_folds: crate::gmm::count("n_folds", n_folds, 2)?,
        seed,
        ..TrainConfig::default()
    };
    if let Some(ks) = ks {
        cfg.ks = ks
            .into_iter()
            .map(|k| crate::gmm::count("ks", k, 1))
            .collect::<PyResult<_>>()?;
    }
    let model = py.detach(|| {
        guard(|| {
            let ds = load_dataset(&runs_dir, &PreprocessConfig::default()).py()?;
            let fits = train(&ds, &cfg, &mut |_| {}).py()?;
            let model = PolicyModel::from_training(&ds, &cfg, fits);
            model.save(&path).py()?;
            Ok(model)
        })
    })?;
    let d = PyDict::new(py);
    for v in &model.variables {
        let e = PyDict::new(py);
        e.set_item("k", v.chosen_k)?;
        let ks: Vec<usize> = v.selection.iter().map(|s| s.k).collect();
        let cv: Vec<f64> = v.selection.iter().map(|s| s.cv_loglik).collect();
        let bic: Vec<f64> = v.selection.iter().map(|s| s.bic).collect();
        e.set_item("ks", ks)?;
        e.set_item("cv_loglik", cv)?;
        e.set_item("bic", bic)?;
        d.set_item(v.variable.name(), e)?;
    }
    Ok(d)
}
