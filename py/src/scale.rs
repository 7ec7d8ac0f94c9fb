//! The Rust side of `gmrnav.scale`: the generalisation suite cut into
//! batches of runs that any process can run, and the report assembled from
//! the batches.
//!
//! # Rules
//! - A batch is (case, controller, runs `[start, end)`) of the suite that
//!   `track --eval --no-record` runs with the same seed, noise and time
//!   limit: [`eval_batch`] runs it through the control crate's
//!   `run_case_range`, the same code path as `track`'s `run_case`, so run
//!   `k` has the same setup, seed and outcome whichever batch and process it
//!   is in.
//! - [`assemble_report`] builds `report.json`'s dictionary from the batches
//!   with the control crate's own report types (`CaseReport::from_entries`),
//!   after checking that each (case, controller) has exactly its runs
//!   `0..runs`, once each.
//! - The model and the map travel as their JSON text, not as paths, so a
//!   worker on another machine needs no shared file system.
//! - A batch releases the GIL and runs on rayon: on the global pool, or on
//!   a pool of `num_threads` (a Ray task that was given one CPU asks for 1).
//!
//! # Choices
//! - **A batch result is a [`RunBatch`] of report entries**, not the runs'
//!   trajectories: it is what the report needs, and it pickles to a few
//!   hundred bytes per run (Ray ships it back to the driver).
//! - **A Python controller is copied per run** (`copy.deepcopy` of the
//!   object given): a controller keeps state between steps, as each
//!   built-in controller is made fresh per run by its factory.

use std::sync::{Arc, Mutex};

use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{Controller as RsController, EpisodeLimits};
use control::eval::report::{CaseReport, FORMAT, Report, RunEntry, SuiteSection, VERSION};
use control::eval::{Case, SuiteConfig, run_case_range};
use control::learn::policy_model::PolicyModel;
use control::localise::{ScanMatched, ScanOdometryConfig};
use control::safety::{SUFFIX, SafetyConfig, SafetyLayer};
use control::{ControlError, baselines::BaselineKind, policy::PolicyKind};
use pyo3::prelude::*;
use pyo3::types::PyType;
use sim2d::map::Map;
use sim2d::world::{World, WorldConfig};

use crate::byo::{ErrorSink, PyController};
use crate::control::Controller;
use crate::conv::{Int, Seed};
use crate::errors::{ControllerError, InternalError, IntoPyResult, ParameterError, guard};
use crate::gmm::count;

/// The names of every case, for messages.
fn case_names() -> String {
    Case::ALL
        .iter()
        .map(|c| c.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The case named `name`, or a `ParameterError` listing the cases.
fn case_of(name: &str) -> PyResult<Case> {
    Case::from_name(name).ok_or_else(|| {
        ParameterError::new_err(format!(
            "case {name:?} is not a case of the suite; the cases are {}",
            case_names()
        ))
    })
}

/// The suite `track --eval` runs with these options (jobs/track.rs).
fn suite(seed: u64, runs: usize, noise: bool, max_time: f64) -> PyResult<SuiteConfig> {
    if !(max_time.is_finite() && max_time > 0.0) {
        return Err(ParameterError::new_err(format!(
            "max_time is {max_time}; it must be a number of seconds > 0"
        )));
    }
    let mut s = SuiteConfig {
        seed,
        runs,
        limits: EpisodeLimits {
            max_time_s: max_time,
            ..SuiteConfig::default().limits
        },
        ..SuiteConfig::default()
    };
    if !noise {
        s = s.noise_free();
    }
    s.validate().py()?;
    Ok(s)
}

/// The map of `map_json` (a map's JSON text), checked to make a world.
fn map_of(map_json: &str) -> PyResult<Map> {
    let map = Map::from_json(map_json, "map_json").py()?;
    World::new(&map, WorldConfig::default()).py()?;
    Ok(map)
}

/// The model of `model_json` (a model file's text), checked against `map`.
fn model_of(model_json: &str, map: &Map) -> PyResult<PolicyModel> {
    let model = PolicyModel::from_json(model_json, "model_json").py()?;
    model.check_map(map).py()?;
    Ok(model)
}

/// Makes a fresh controller for each run.
type Factory<'a> = Box<dyn Fn() -> control::Result<Box<dyn RsController>> + Send + Sync + 'a>;

/// The factory of the built-in controller `name` (`track`'s names: a
/// learned policy, a baseline or `demonstrator`; a policy without a map or
/// a baseline optionally with `+slam`; any of them optionally with
/// `+safety` last),
/// or None for an unknown name.
fn builtin<'a>(name: &str, model: &'a PolicyModel, world: &'a WorldConfig) -> Option<Factory<'a>> {
    let (base, safe) = match name.strip_suffix(SUFFIX) {
        Some(b) => (b, true),
        None => (name, false),
    };
    let (base, slam) = match base.strip_suffix(control::localise::SUFFIX) {
        Some(b) => (b, true),
        None => (base, false),
    };
    let plain: Factory<'a> = if let Some(kind) = PolicyKind::from_name(base) {
        if slam && kind.map_aware() {
            return None;
        }
        Box::new(move || kind.make(model, world))
    } else if let Some(b) = BaselineKind::from_name(base) {
        Box::new(move || b.make(world))
    } else if base == "demonstrator" && !slam {
        let conf = DemonstratorConfig::for_world(world);
        Box::new(move || -> control::Result<Box<dyn RsController>> {
            Ok(Box::new(Demonstrator::new(conf)?))
        })
    } else {
        return None;
    };
    let localised: Factory<'a> = if slam {
        Box::new(move || -> control::Result<Box<dyn RsController>> {
            Ok(Box::new(ScanMatched::new(
                plain()?,
                ScanOdometryConfig::default(),
            )?))
        })
    } else {
        plain
    };
    if !safe {
        return Some(localised);
    }
    Some(Box::new(
        move || -> control::Result<Box<dyn RsController>> {
            Ok(Box::new(SafetyLayer::new(
                localised()?,
                SafetyConfig::default(),
            )?))
        },
    ))
}

/// The names `track` knows, for messages.
fn builtin_names() -> String {
    let mut names: Vec<&str> = PolicyKind::ALL.iter().map(|k| k.name()).collect();
    names.extend(BaselineKind::ALL.iter().map(|b| b.name()));
    names.push("demonstrator");
    format!(
        "{} (each also with {SUFFIX}; paper, state, tpgmm, dwa and apf also with {slam} and {slam}{SUFFIX})",
        names.join(", "),
        slam = control::localise::SUFFIX
    )
}

/// The name a controller argument has in the report: the built-in's own
/// name, or the Python controller's (its `name` attribute, else its class).
fn controller_name(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = obj.extract::<String>() {
        return Ok(s);
    }
    if obj.cast::<Controller>().is_ok() {
        return Err(ParameterError::new_err(
            "controller is a built-in Controller object: a batch needs a fresh controller per run, \
             so give the built-in controller by its name (e.g. 'paper', 'demonstrator', \
             'paper+safety')",
        ));
    }
    match PyController::new(obj)? {
        Some(p) => Ok(p.name().to_string()),
        None => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "controller is a {}: give a built-in controller's name ({}) or an object with \
             methods reset(view, obs) and command(obs) -> (v, omega)",
            obj.get_type().qualname()?,
            builtin_names()
        ))),
    }
}

/// The report entries of one batch: runs `[start, end)` of one case by one
/// controller (module docs). Pickles (for Ray) as its JSON.
#[pyclass(module = "gmrnav._gmrnav", frozen)]
pub struct RunBatch {
    case: Case,
    controller: String,
    start: usize,
    end: usize,
    entries: Vec<RunEntry>,
}

/// What a [`RunBatch`] pickles to.
#[derive(serde::Serialize, serde::Deserialize)]
struct BatchDoc {
    case: String,
    controller: String,
    start: usize,
    end: usize,
    entries: Vec<RunEntry>,
}

impl RunBatch {
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&BatchDoc {
            case: self.case.name().to_string(),
            controller: self.controller.clone(),
            start: self.start,
            end: self.end,
            entries: self.entries.clone(),
        })
        .map_err(|e| InternalError::new_err(format!("cannot serialise a RunBatch: {e}")))
    }
}

#[pymethods]
impl RunBatch {
    /// The case's name.
    #[getter]
    fn case(&self) -> &'static str {
        self.case.name()
    }
    /// The controller's name in the report.
    #[getter]
    fn controller(&self) -> String {
        self.controller.clone()
    }
    /// The first run index of the batch.
    #[getter]
    fn start(&self) -> usize {
        self.start
    }
    /// One past the last run index of the batch.
    #[getter]
    fn end(&self) -> usize {
        self.end
    }
    /// The runs as report.json's `run_list` entries (dicts), in run order.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.entries)
            .map_err(|e| InternalError::new_err(format!("cannot serialise runs: {e}")))?;
        py.import("json")?.call_method1("loads", (text,))
    }
    fn __len__(&self) -> usize {
        self.entries.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "RunBatch(case={:?}, controller={:?}, runs=[{}, {}))",
            self.case.name(),
            self.controller,
            self.start,
            self.end
        )
    }
    /// Pickling: the batch is rebuilt from its JSON.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let json = slf.get().to_json()?;
        Ok((slf.get_type().getattr("_from_json")?, (json,)))
    }
    /// Not part of the API: the batch of `text` (what `__reduce__` wrote).
    #[classmethod]
    fn _from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
        let d: BatchDoc = serde_json::from_str(text)
            .map_err(|e| ParameterError::new_err(format!("not a pickled RunBatch ({e})")))?;
        Ok(Self {
            case: case_of(&d.case)?,
            controller: d.controller,
            start: d.start,
            end: d.end,
            entries: d.entries,
        })
    }
}

/// Runs one batch of the suite (module docs): runs `[start, end)` of
/// `case` by `controller`, with the seeds, noise and limits of `track
/// --eval` (`runs` per case, `seed`, `noise`, `max_time`). `controller` is a
/// built-in name (`track --policy`'s, or `demonstrator`, each optionally
/// `+safety`) or a Python controller (copied per run). `model_json` and
/// `map_json` are the model file's and the map's JSON text.
#[pyfunction]
#[pyo3(signature = (model_json, map_json, case, controller, start, end, *, runs, seed = Seed(0),
    noise = true, max_time = 60.0, num_threads = None),
    text_signature = "(model_json, map_json, case, controller, start, end, *, runs, seed=0, noise=True, max_time=60.0, num_threads=None)")]
#[allow(clippy::too_many_arguments)]
pub fn eval_batch(
    py: Python<'_>,
    model_json: &str,
    map_json: &str,
    case: &str,
    controller: &Bound<'_, PyAny>,
    start: Int,
    end: Int,
    runs: Int,
    seed: Seed,
    noise: bool,
    max_time: f64,
    num_threads: Option<Int>,
) -> PyResult<RunBatch> {
    let case = case_of(case)?;
    let runs = count("runs", runs, 1)?;
    let (start, end) = (count("start", start, 0)?, count("end", end, 0)?);
    let threads = num_threads
        .map(|n| count("num_threads", n, 1))
        .transpose()?;
    let suite = suite(seed.0, runs, noise, max_time)?;
    let map = map_of(map_json)?;
    let model = model_of(model_json, &map)?;
    let world = suite.world_config(&WorldConfig::default());
    let name = controller_name(controller)?;
    let sink: ErrorSink = Arc::new(Mutex::new(None));
    let make: Factory<'_> = if let Ok(s) = controller.extract::<String>() {
        builtin(&s, &model, &world).ok_or_else(|| {
            ParameterError::new_err(format!(
                "controller {s:?} is not a built-in controller; the built-in ones are {}",
                builtin_names()
            ))
        })?
    } else {
        let obj = controller.clone().unbind();
        let deepcopy = py.import("copy")?.getattr("deepcopy")?.unbind();
        let sink = sink.clone();
        Box::new(move || -> control::Result<Box<dyn RsController>> {
            Python::attach(|py| {
                let made = deepcopy
                    .call1(py, (obj.bind(py),))
                    .and_then(|c| PyController::new(c.bind(py)));
                match made {
                    Ok(Some(c)) => Ok(Box::new(c.with_sink(sink.clone())) as Box<dyn RsController>),
                    Ok(None) => Err(ControlError::InvalidArgument {
                        name: "controller",
                        reason: "its copy has no reset and command methods".into(),
                    }),
                    Err(e) => {
                        if let Ok(mut slot) = sink.lock()
                            && slot.is_none()
                        {
                            *slot = Some(("copy.deepcopy() of it failed".into(), e));
                        }
                        Err(ControlError::InvalidArgument {
                            name: "controller",
                            reason: "copy.deepcopy() of it failed".into(),
                        })
                    }
                }
            })
        })
    };
    // A controller the model cannot make is the caller's to fix, before any run.
    if controller.extract::<String>().is_ok() {
        make().map_err(|e| ParameterError::new_err(format!("controller {name:?}: {e}")))?;
    }
    let result = py.detach(|| {
        guard(|| {
            let go = || {
                run_case_range(&map, case, &suite, start..end, &*make, &world, None, &|| {}).py()
            };
            match threads {
                None => go(),
                Some(n) => rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| InternalError::new_err(format!("cannot start {n} threads: {e}")))?
                    .install(go),
            }
        })
    });
    let taken = sink.lock().ok().and_then(|mut s| s.take());
    let results = match (result, taken) {
        (Ok(r), _) => r,
        (Err(_), Some((what, cause))) => {
            let err = ControllerError::new_err(format!(
                "controller `{name}` on case {}, runs [{start}, {end}): {what}",
                case.name()
            ));
            err.set_cause(py, Some(cause));
            return Err(err);
        }
        (Err(e), None) => return Err(e),
    };
    Ok(RunBatch {
        case,
        controller: name,
        start,
        end,
        entries: results.iter().map(RunEntry::from_run).collect(),
    })
}

/// The report dictionary (`report.json`'s, as `track --eval --no-record`
/// writes it, without the tracking experiment) from `batches`: for each
/// case of `cases` and each controller of `controllers` (report names, in
/// report order), the batches that together hold its runs `0..runs` once
/// each. `model` is what the report names as the model.
#[pyfunction]
#[pyo3(signature = (map_json, batches, *, cases, controllers, runs, seed = Seed(0), noise = true,
    max_time = 60.0, model = String::new()),
    text_signature = "(map_json, batches, *, cases, controllers, runs, seed=0, noise=True, max_time=60.0, model='')")]
#[allow(clippy::too_many_arguments)]
pub fn assemble_report<'py>(
    py: Python<'py>,
    map_json: &str,
    batches: Vec<PyRef<'py, RunBatch>>,
    cases: Vec<String>,
    controllers: Vec<String>,
    runs: Int,
    seed: Seed,
    noise: bool,
    max_time: f64,
    model: String,
) -> PyResult<Bound<'py, PyAny>> {
    let runs = count("runs", runs, 1)?;
    let suite = suite(seed.0, runs, noise, max_time)?;
    let map = map_of(map_json)?;
    let cases: Vec<Case> = cases.iter().map(|c| case_of(c)).collect::<PyResult<_>>()?;
    for (i, c) in controllers.iter().enumerate() {
        if controllers[..i].contains(c) {
            return Err(ParameterError::new_err(format!(
                "controller name {c:?} appears twice; each controller needs its own name in the report \
                 (give a Python controller a `name` attribute)"
            )));
        }
    }
    let mut reports = Vec::with_capacity(cases.len());
    for &case in &cases {
        let mut per = Vec::with_capacity(controllers.len());
        for ctl in &controllers {
            let mut mine: Vec<&RunBatch> = batches
                .iter()
                .map(|b| &**b)
                .filter(|b| b.case == case && &b.controller == ctl)
                .collect();
            mine.sort_by_key(|b| b.start);
            let mut next = 0;
            let mut entries = Vec::with_capacity(runs);
            for b in mine {
                if b.start != next || b.entries.len() != b.end - b.start {
                    return Err(ParameterError::new_err(format!(
                        "the batches of {ctl:?} on case {} do not hold each run once: expected a batch from run {next}, \
                         got runs [{}, {})",
                        case.name(),
                        b.start,
                        b.end
                    )));
                }
                entries.extend(b.entries.iter().cloned());
                next = b.end;
            }
            if next != runs {
                return Err(ParameterError::new_err(format!(
                    "the batches of {ctl:?} on case {} stop at run {next} of {runs}: runs [{next}, {runs}) are missing",
                    case.name()
                )));
            }
            per.push((ctl.clone(), entries));
        }
        reports.push(CaseReport::from_entries(case, &suite, &per));
    }
    let report = Report {
        format: FORMAT,
        version: VERSION,
        map: map.name.clone(),
        model,
        eval: Case::ALL.iter().all(|c| cases.contains(c)),
        suite: SuiteSection::new(suite),
        cases: reports,
        tracking: Vec::new(),
    };
    let text = report.to_json().py()?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The report names of `controllers` (built-in names as given, Python
/// controllers by their `name` attribute or class), checked as
/// [`eval_batch`] checks them, before any batch runs.
#[pyfunction]
#[pyo3(text_signature = "(controllers)")]
pub fn controller_names(controllers: Vec<Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    controllers
        .iter()
        .map(|c| {
            let name = controller_name(c)?;
            if c.extract::<String>().is_ok() && builtin_names_list().iter().all(|n| *n != name) {
                return Err(ParameterError::new_err(format!(
                    "controller {name:?} is not a built-in controller; the built-in ones are {}",
                    builtin_names()
                )));
            }
            Ok(name)
        })
        .collect()
}

/// Every built-in name, with and without the safety suffix.
fn builtin_names_list() -> Vec<String> {
    let mut base: Vec<String> = PolicyKind::ALL
        .iter()
        .map(|k| k.name().to_string())
        .collect();
    base.extend(BaselineKind::ALL.iter().map(|b| b.name().to_string()));
    base.push("demonstrator".into());
    let slam: Vec<String> = PolicyKind::ALL
        .iter()
        .filter(|k| !k.map_aware())
        .map(|k| k.name())
        .chain(BaselineKind::ALL.iter().map(|b| b.name()))
        .map(|n| format!("{n}{}", control::localise::SUFFIX))
        .collect();
    base.extend(slam);
    let safe: Vec<String> = base.iter().map(|b| format!("{b}{SUFFIX}")).collect();
    base.extend(safe);
    base
}

/// The cases of the suite, in report order.
#[pyfunction]
#[pyo3(text_signature = "()")]
pub fn suite_cases() -> Vec<&'static str> {
    Case::ALL.iter().map(|c| c.name()).collect()
}

/// The demonstrations `demo` records (control's demo job, as is): `n`
/// demonstrations of the demonstrator on `map` (a built-in name or a map
/// file) into `out/demos`, with `demo`'s options and defaults. Returns
/// `demos/index.json` as a dict.
#[pyfunction]
#[pyo3(signature = (map, out, n, *, seed = Seed(0), max_time = 60.0, max_failures = Int(20),
    sensor_noise = false, odom_slip = 0.0, vary_goal = None, vary_obstacle = None),
    text_signature = "(map, out, n, *, seed=0, max_time=60.0, max_failures=20, sensor_noise=False, odom_slip=0.0, vary_goal=None, vary_obstacle=None)")]
#[allow(clippy::too_many_arguments)]
pub fn record_demos<'py>(
    py: Python<'py>,
    map: String,
    out: std::path::PathBuf,
    n: Int,
    seed: Seed,
    max_time: f64,
    max_failures: Int,
    sensor_noise: bool,
    odom_slip: f64,
    vary_goal: Option<f64>,
    vary_obstacle: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    use control::jobs::JobError;
    use control::jobs::demo::{Options, run};
    let n = u32::try_from(count("n", n, 1)?)
        .map_err(|_| ParameterError::new_err("n is beyond 2**32: ask for fewer demonstrations"))?;
    let max_failures = u32::try_from(count("max_failures", max_failures, 0)?)
        .map_err(|_| ParameterError::new_err("max_failures is beyond 2**32"))?;
    let defaults = Options::new(&map, &out);
    let opts = Options {
        n,
        seed: seed.0,
        max_time,
        max_failures,
        sensor_noise,
        odom_slip,
        vary_goal: vary_goal.unwrap_or(defaults.vary_goal),
        vary_obstacle: vary_obstacle.unwrap_or(defaults.vary_obstacle),
        ..defaults
    };
    let output = py.detach(|| {
        guard(|| {
            run(&opts, &mut ()).map_err(|e| match e {
                JobError::BadInput(m) => ParameterError::new_err(m),
                JobError::Failed(source) => match source.downcast::<ControlError>() {
                    Ok(c) => crate::errors::control(*c),
                    Err(other) => crate::errors::PlanningError::new_err(other.to_string()),
                },
            })
        })
    })?;
    py.import("json")?
        .call_method1("loads", (output.index.to_json(),))
}

/// Registers this module's classes and functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RunBatch>()?;
    m.add_function(wrap_pyfunction!(eval_batch, m)?)?;
    m.add_function(wrap_pyfunction!(assemble_report, m)?)?;
    m.add_function(wrap_pyfunction!(controller_names, m)?)?;
    m.add_function(wrap_pyfunction!(suite_cases, m)?)?;
    m.add_function(wrap_pyfunction!(record_demos, m)?)?;
    Ok(())
}
