//! The `track` job (the binary and the end-to-end test both call [`run`]).
//!
//! 1. Loads the map and the model bundle, and checks that the model was
//!    trained for this map (by digest).
//! 2. Runs the selected learned policies, then the selected classical
//!    baselines ([`crate::baselines`], map-aware), and, side by side, the
//!    demonstrator on the in-region case (or, with `eval`, on every case of
//!    [`crate::eval`]), `n` seeded runs each, in parallel; the policies' and
//!    baselines' runs are recorded to MCAP.
//! 3. Runs the paper's tracking experiment on the second demonstration of the
//!    model's runs folder (the first if there is only one).
//! 4. Writes `report.json` and the figures.
//!
//! Everything goes to [`Staged`] folders next to the outputs
//! (`.track.tmp-<pid>`, `.figures.tmp-<pid>`) that replace `track/` and
//! `figures/` only at the end: an interrupted or failed run leaves the previous
//! outputs intact (the next run removes such leftovers).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use sim2d::map::Map;
use sim2d::read::RecordedRun;
use sim2d::world::{World, WorldConfig};

use gmm_core::gmr::Gmr;

use crate::demonstrator::{Demonstrator, DemonstratorConfig};
use crate::episode::Controller;
use crate::error::ControlError;
use crate::eval::report::{CaseReport, FORMAT, Report, SuiteSection, VERSION};
use crate::eval::tracking_experiment::{DemoReference, TrackingRun, mean_commands, run_tracking};
use crate::eval::{Case, RecordTo, RunResult, SuiteConfig, run_case};
use crate::jobs::cli::load_map;
use crate::jobs::staging::{Staged, StagingError};
use crate::jobs::{Event, JobError, Progress};
use crate::learn::dataset::{Dataset, Variable, build_dataset, read_runs};
use crate::learn::policy_model::PolicyModel;
use crate::localise::{ScanMatched, ScanOdometryConfig};
use crate::policy::kind::PolicySelection;
use crate::policy::reference::RecordedReference;
use crate::policy::tracking::{PolicyConfig, TrackingPolicy};
use crate::safety::{SafetyConfig, SafetyLayer, SafetyMode};

/// The runs of one case, per controller (name, runs).
type CaseRuns = (Case, Vec<(String, Vec<RunResult>)>);

/// Makes a fresh controller for each run.
type Factory<'a> = Box<dyn Fn() -> crate::error::Result<Box<dyn Controller>> + Send + Sync + 'a>;

/// One controller of the suite: its report name, its factory, and whether
/// its runs are recorded.
struct Entry<'a> {
    name: String,
    make: Factory<'a>,
    record: bool,
}

/// Wraps a freshly made controller (the safety layer, scan-matched odometry).
type Wrap = fn(Box<dyn Controller>) -> crate::error::Result<Box<dyn Controller>>;

/// `base` as `mode` asks: itself, wrapped by `wrap` (`<name><suffix>`,
/// recorded as `base` is), or both in that order.
fn with_wrapper<'a>(base: Entry<'a>, mode: SafetyMode, suffix: &str, wrap: Wrap) -> Vec<Entry<'a>> {
    let mut out = Vec::new();
    if mode.wrapped() {
        let make = std::sync::Arc::new(base.make);
        let inner = make.clone();
        let wrapped = Entry {
            name: format!("{}{suffix}", base.name),
            make: Box::new(move || wrap(inner()?)),
            record: base.record,
        };
        if mode.plain() {
            out.push(Entry {
                name: base.name,
                make: Box::new(move || make()),
                record: base.record,
            });
        }
        out.push(wrapped);
    } else {
        out.push(base);
    }
    out
}

/// `base` as `mode` asks: itself, wrapped in the safety layer
/// (`<name>+safety`), or both in that order.
fn with_safety<'a>(base: Entry<'a>, mode: SafetyMode) -> Vec<Entry<'a>> {
    with_wrapper(base, mode, crate::safety::SUFFIX, |c| {
        Ok(Box::new(SafetyLayer::new(c, SafetyConfig::default())?))
    })
}

/// `base` as `mode` asks: itself, driven on scan-matched odometry
/// (`<name>+slam`, [`crate::localise`]), or both in that order.
fn with_slam<'a>(base: Entry<'a>, mode: SafetyMode) -> Vec<Entry<'a>> {
    with_wrapper(base, mode, crate::localise::SUFFIX, |c| {
        Ok(Box::new(ScanMatched::new(
            c,
            ScanOdometryConfig::default(),
        )?))
    })
}

/// Options of [`run`] (the binary's arguments).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The model bundle (`runs/task1/model.json`).
    pub model: PathBuf,
    /// A builtin map name or a map file.
    pub map: String,
    /// Runs per case and controller; `None`: [`DEFAULT_EVAL_RUNS`] with
    /// `eval`, [`DEFAULT_MAIN_RUNS`] without.
    pub n: Option<usize>,
    /// Base seed.
    pub seed: u64,
    /// Run the whole suite (else only the in-region case).
    pub eval: bool,
    /// Output folder (default: `<model's folder>/track`).
    pub out: Option<PathBuf>,
    /// Figure folder (default: `<model's folder>/figures`); `None` with
    /// `figures = false` draws none.
    pub figures_dir: Option<PathBuf>,
    /// Whether to draw the figures.
    pub figures: bool,
    /// Time limit of one run (s).
    pub max_time: f64,
    /// Also record the demonstrator's runs to MCAP.
    pub record_demonstrator: bool,
    /// Record no run at all (`--no-record`): a 200-run suite of every
    /// controller writes tens of GB of MCAP; the report and the figures
    /// need none of it.
    pub no_record: bool,
    /// The learned policies to run (`--policy`).
    pub policy: PolicySelection,
    /// Sensor noise and odometry slip on (the default); `false` (`--no-noise`)
    /// gives the exact noise-free runs.
    pub noise: bool,
    /// The safety layer (`--safety off|on|both`) for every controller (the
    /// learned policies and the demonstrator); `None`: [`SafetyMode::Both`]
    /// with `eval` (the suite compares each controller with and without it),
    /// [`SafetyMode::Off`] without.
    pub safety: Option<SafetyMode>,
    /// The cases to run (`--cases`); `None`: every case ([`Case::ALL`], the
    /// fault cases included) with `eval`, the in-region case without.
    pub cases: Option<Vec<Case>>,
    /// Scan-matched odometry (`--slam off|on|both`, [`crate::localise`])
    /// for every controller that navigates on its odometry: the learned
    /// policies without a map and the baselines, `<name>+slam`; `None`:
    /// [`SafetyMode::Both`] with `eval` (the suite compares each of them on
    /// wheel odometry and on scan-matched odometry), [`SafetyMode::Off`]
    /// without.
    pub slam: Option<SafetyMode>,
}

/// Runs per case and controller of `track --eval` (`SuiteConfig::default().runs`).
pub const DEFAULT_EVAL_RUNS: usize = 200;
/// Runs of the in-region case of the plain `track` (the main job: kept fast).
pub const DEFAULT_MAIN_RUNS: usize = 50;

impl Options {
    /// The safety mode these options ask for ([`Options::safety`]).
    pub fn safety_mode(&self) -> SafetyMode {
        self.safety.unwrap_or(if self.eval {
            SafetyMode::Both
        } else {
            SafetyMode::Off
        })
    }

    /// The scan-matched odometry mode these options ask for ([`Options::slam`]).
    pub fn slam_mode(&self) -> SafetyMode {
        self.slam.unwrap_or(if self.eval {
            SafetyMode::Both
        } else {
            SafetyMode::Off
        })
    }

    /// The cases these options ask for ([`Options::cases`]).
    pub fn case_list(&self) -> Vec<Case> {
        match &self.cases {
            Some(c) => c.clone(),
            None if self.eval => Case::ALL.to_vec(),
            None => vec![Case::InRegion],
        }
    }

    /// The runs per case and controller these options ask for.
    pub fn runs(&self) -> usize {
        self.n.unwrap_or(if self.eval {
            DEFAULT_EVAL_RUNS
        } else {
            DEFAULT_MAIN_RUNS
        })
    }
}

impl Options {
    /// The defaults of the binary for `model` and `map`.
    pub fn new(model: impl Into<PathBuf>, map: &str) -> Self {
        Self {
            model: model.into(),
            map: map.to_string(),
            n: None,
            seed: 0,
            eval: false,
            out: None,
            figures_dir: None,
            figures: true,
            max_time: 60.0,
            record_demonstrator: false,
            no_record: false,
            policy: PolicySelection::default(),
            noise: true,
            safety: None,
            cases: None,
            slam: None,
        }
    }
}

/// What [`run`] produced.
#[derive(Debug, Clone)]
pub struct Output {
    /// The report (also in `report.json`).
    pub report: Report,
    /// The track folder.
    pub out_dir: PathBuf,
    /// `report.json`.
    pub report_path: PathBuf,
    /// The figures written.
    pub figures: Vec<PathBuf>,
    /// Notes for the user (e.g. what was skipped and why).
    pub notes: Vec<String>,
}

fn bad(msg: impl Into<String>) -> JobError {
    JobError::bad(msg)
}

/// An output folder that cannot be staged or swapped in is the user's to
/// fix (an unwritable or odd `--out` / `--figures`).
fn staging_err(e: StagingError) -> JobError {
    bad(e.to_string())
}

/// Loads the model and checks it against `map`.
///
/// # Errors
/// [`JobError::BadInput`] naming `--model`: missing, unreadable, corrupt,
/// or trained for another map.
pub fn load_model(path: &Path, map: &Map) -> Result<PolicyModel, JobError> {
    if !path.exists() {
        return Err(bad(format!(
            "--model {}: no such file; train one first (`train --runs <folder>`) or pass --model",
            path.display()
        )));
    }
    let model =
        PolicyModel::load(path).map_err(|e| bad(format!("--model {}: {e}", path.display())))?;
    model
        .check_map(map)
        .map_err(|e| bad(format!("--model {}: {e}", path.display())))?;
    Ok(model)
}

/// The model's runs folder (where `demos/` is).
fn runs_dir(model: &Path) -> PathBuf {
    model
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// The index of the demonstration the tracking experiment follows: the
/// second (the paper's), or the first.
fn reference_index(runs: &[(String, RecordedRun)]) -> Option<usize> {
    match runs.len() {
        0 => None,
        1 => Some(0),
        _ => Some(1),
    }
}

/// The demonstration the tracking experiment follows ([`reference_index`]).
fn reference_demo(runs: &[(String, RecordedRun)], seed: u64) -> Option<DemoReference> {
    let (name, run) = runs.get(reference_index(runs)?)?;
    let start = *run.pose.first()?;
    Some(DemoReference {
        name: Path::new(name)
            .file_name()
            .map_or_else(|| name.clone(), |f| f.to_string_lossy().to_string()),
        start,
        seed,
        recorded: run.cmd.iter().map(|c| [c.v, c.omega]).collect(),
        path: run.pose.iter().map(|p| [p.x, p.y]).collect(),
    })
}

/// The GMR mean path x̂(t) over the model's duration, one point per control period.
pub fn expected_path(policy: &mut TrackingPolicy) -> Result<Vec<[f64; 2]>, ControlError> {
    let d = policy.model().mean_duration;
    let dt = policy.config().dt;
    let n = (d / dt).ceil() as usize;
    (0..=n)
        .map(|i| policy.expected_position((i as f64 * dt).min(d)))
        .collect()
}

/// The tracking experiment (docs/method.md §12) for the policy and the demonstrator:
/// the desired trajectory is the followed demonstration's own preprocessed
/// one (`desired`, x̂, θ̂, d̂_rg, d̂_ro of its rows), weighted by the model's
/// GMR covariances, from the demonstration's start, in its own layout
/// (`demo_map`, the map its recording carries): a replay check of the
/// controller. The model's own tracking (the policy following its GMR mean)
/// is reported as the `model_*` fields.
fn tracking(
    map: &Map,
    demo_map: &Map,
    model: &PolicyModel,
    world_config: &WorldConfig,
    reference: &DemoReference,
    desired: &crate::learn::dataset::Demo,
    limits: crate::episode::EpisodeLimits,
) -> Result<(Vec<TrackingRun>, TrackingRun), ControlError> {
    let pconf = PolicyConfig::for_world(world_config);
    let recorded = std::sync::Arc::new(RecordedReference::from_demo(desired, model.mean_duration)?);
    let desired_path = recorded.path();
    let mut policy = TrackingPolicy::new(model.clone(), pconf)?;
    let expected = expected_path(&mut policy)?;
    // The replay check and the demonstrator run in the followed
    // demonstration's own layout (its goal and obstacles, as recorded; the
    // base map when the demonstrations were not varied): its rows refer to
    // that layout. The model's own tracking runs in the base map, the one
    // the model is queried for.
    let mut world = World::new(map, *world_config)?;
    let mut demo_world = World::new(demo_map, *world_config)?;
    let probe = |p: &TrackingPolicy, cmd: &sim2d::Twist| {
        // v is the issued u_x (saturated: what the robot was told); u_y the
        // lateral part of ẋ* that a differential drive cannot follow.
        let u_y = p.last_step().map_or(0.0, |s| s.u[1]);
        [cmd.v, u_y, cmd.omega]
    };
    // Following a fully given trajectory: the paper's one-step horizon
    // (t_{k+1}), and no obstacle term. Its p_k − d̂_ro restates x̂ through the
    // scan's closest point, which jumps between beams and surfaces; over one
    // step (ẋ* = (x* − x_k)/Δt) that noise dominates v (README "Tracking
    // experiment"). The run with the term is reported as `with_obstacle_*`.
    let fconf = PolicyConfig {
        horizon_steps: 1,
        use_obstacle: false,
        ..pconf
    };
    let mut with_obstacle = TrackingPolicy::new(
        model.clone(),
        PolicyConfig {
            use_obstacle: true,
            ..fconf
        },
    )?
    .with_reference(recorded.clone());
    let obs_run = run_tracking(
        &mut demo_world,
        &mut with_obstacle,
        reference,
        desired_path.clone(),
        limits,
        probe,
    )?;
    let mut follow = TrackingPolicy::new(model.clone(), fconf)?.with_reference(recorded);
    let mut out = run_tracking(
        &mut demo_world,
        &mut follow,
        reference,
        desired_path.clone(),
        limits,
        probe,
    )?;
    // The model's own tracking: the policy following its GMR mean from the
    // mean's own start (x̂(0), θ̂(0)), its commands against the command
    // profile the mean implies.
    let theta_gmr = Gmr::new(&model.variable(Variable::Theta).gmm, &[0], &[1])?;
    let dt = policy.config().dt;
    let d = model.mean_duration;
    let theta = (0..expected.len())
        .map(|i| Ok(theta_gmr.predict(&[(i as f64 * dt).min(d)])?.mean[0]))
        .collect::<Result<Vec<f64>, ControlError>>()?;
    let own = DemoReference {
        name: "GMR mean".into(),
        start: sim2d::Pose2 {
            x: expected[0][0],
            y: expected[0][1],
            theta: theta[0],
        },
        recorded: mean_commands(&expected, &theta, dt)?,
        path: expected.clone(),
        ..reference.clone()
    };
    let own_run = run_tracking(
        &mut world,
        &mut policy,
        &own,
        expected.clone(),
        limits,
        probe,
    )?;
    let m = &own_run.metrics;
    out.metrics.with_obstacle_path_rmse_m = Some(obs_run.metrics.path_rmse_m);
    out.metrics.with_obstacle_corr_v = obs_run.metrics.corr_v;
    out.metrics.with_obstacle_corr_omega = obs_run.metrics.corr_omega;
    out.metrics.model_path_rmse_m = Some(m.path_rmse_m);
    out.metrics.model_corr_v = m.corr_v;
    out.metrics.model_corr_omega = m.corr_omega;
    out.metrics.model_banded_corr_v = m.banded_corr_v;
    out.metrics.model_banded_corr_omega = m.banded_corr_omega;
    out.metrics.model_same_clock_corr_v = m.same_clock_corr_v;
    out.metrics.model_same_clock_corr_omega = m.same_clock_corr_omega;
    // The same from the demonstration's start, against its commands (the
    // paper's comparison): the mean does not know that start.
    let m = run_tracking(
        &mut world,
        &mut policy,
        reference,
        expected.clone(),
        limits,
        probe,
    )?
    .metrics;
    out.metrics.model_from_demo_start_path_rmse_m = Some(m.path_rmse_m);
    out.metrics.model_from_demo_start_banded_corr_v = m.banded_corr_v;
    out.metrics.model_from_demo_start_banded_corr_omega = m.banded_corr_omega;
    out.metrics.model_from_demo_start_same_clock_corr_v = m.same_clock_corr_v;
    out.metrics.model_from_demo_start_same_clock_corr_omega = m.same_clock_corr_omega;
    let mut demo = Demonstrator::new(DemonstratorConfig::for_world(world_config))?;
    let dem = run_tracking(
        &mut demo_world,
        &mut demo,
        reference,
        desired_path,
        limits,
        |_, cmd| [cmd.v, 0.0, cmd.omega],
    )?;
    Ok((vec![out, dem], own_run))
}

/// Names of a variable's components for the figures.
#[cfg(feature = "figures")]
fn component_names(v: Variable) -> &'static [&'static str] {
    match v {
        Variable::X => &["x (m)", "y (m)"],
        Variable::Theta => &["θ (rad)"],
        Variable::DRo => &["d_ro,x (m)", "d_ro,y (m)"],
        Variable::DRg => &["d_rg,x (m)", "d_rg,y (m)"],
    }
}

/// Figures 6–10 (need the demonstrations), 11–12 (tracking), overview.
#[cfg(feature = "figures")]
fn draw_figures(
    dir: &Path,
    map: &Map,
    model: &PolicyModel,
    demos: Option<(&[(String, RecordedRun)], &Dataset)>,
    tracking: &[TrackingRun],
    model_run: Option<&TrackingRun>,
    cases: &[CaseRuns],
) -> Result<Vec<PathBuf>, ControlError> {
    use crate::figures;
    let mut out = Vec::new();
    if let Some((runs, dataset)) = demos {
        let p = dir.join("fig06_demonstrations.png");
        let paths: Vec<Vec<[f64; 2]>> = runs
            .iter()
            .map(|(_, r)| r.pose.iter().map(|q| [q.x, q.y]).collect())
            .collect();
        figures::demonstrations(&p, map, &paths)?;
        out.push(p);
        for (i, v) in Variable::ALL.iter().enumerate() {
            let p = dir.join(format!("fig{:02}_{}.png", 7 + i, v.name()));
            figures::variable_figure(
                &p,
                v.name(),
                component_names(*v),
                &dataset.data(*v),
                &model.variable(*v).gmm,
            )?;
            out.push(p);
        }
    }
    // The model's own tracking first (the policy following its GMR mean),
    // then the replay check of the controller, labelled as such.
    if let Some(own) = model_run {
        let p = dir.join("fig11_model_tracking_path.png");
        let title = format!(
            "{}: the model's own tracking (the policy following its GMR mean, from its start)",
            map.name
        );
        figures::tracking_paths(&p, map, &title, own)?;
        out.push(p);
        let p = dir.join("fig12_model_velocities.png");
        let title = format!("{}: the model's own tracking", map.name);
        figures::velocities(&p, &title, "the GMR mean's own profile", own)?;
        out.push(p);
    }
    if let Some(gmr) = tracking.first() {
        let p = dir.join("fig11_tracking_path.png");
        let title = format!(
            "{}: replay check of the controller, following {}",
            map.name, gmr.metrics.demo
        );
        figures::tracking_paths(&p, map, &title, gmr)?;
        out.push(p);
        let p = dir.join("fig12_velocities.png");
        let title = format!("{}: replay check, {}", map.name, gmr.metrics.demo);
        figures::velocities(&p, &title, "recorded (demonstration)", gmr)?;
        out.push(p);
    }
    // Every controller that ran, in report order.
    let mut names: Vec<&str> = Vec::new();
    for (_, per) in cases {
        for (n, _) in per {
            if !names.contains(&n.as_str()) {
                names.push(n);
            }
        }
    }
    for ctrl in names {
        let per_case: Vec<(String, Vec<RunResult>)> = cases
            .iter()
            .filter_map(|(case, per)| {
                per.iter()
                    .find(|(n, _)| n == ctrl)
                    .map(|(_, runs)| (case.name().to_string(), runs.clone()))
            })
            .collect();
        if per_case.is_empty() {
            continue;
        }
        let p = dir.join(format!("eval_overview_{ctrl}.png"));
        figures::eval_overview(
            &p,
            &format!(
                "{}: {ctrl} — runs by outcome (green reached, red collided, orange timed out)",
                map.name
            ),
            &per_case,
        )?;
        out.push(p);
    }
    Ok(out)
}

/// Without the `figures` feature there is nothing to draw with: asking for
/// figures is an error that says how to get them.
#[cfg(not(feature = "figures"))]
fn draw_figures(
    _dir: &Path,
    _map: &Map,
    _model: &PolicyModel,
    _demos: Option<(&[(String, RecordedRun)], &Dataset)>,
    _tracking: &[TrackingRun],
    _model_run: Option<&TrackingRun>,
    _cases: &[CaseRuns],
) -> Result<Vec<PathBuf>, ControlError> {
    Err(ControlError::InvalidArgument {
        name: "figures",
        reason: "this build of `control` has no figures: enable its `figures` feature, or set figures = false".into(),
    })
}

/// Runs the `track` job (module docs). `progress` gets one step per run.
///
/// # Errors
/// [`JobError::BadInput`]: bad options, an unknown or invalid map, a
/// missing or corrupt model or one of another map, an unwritable output
/// folder. [`JobError::Failed`]: a run or a figure failed; the previous
/// outputs are then intact.
pub fn run(opts: &Options, progress: &mut dyn Progress) -> Result<Output, JobError> {
    let n = opts.runs();
    if n == 0 {
        return Err(bad("--n 0: ask for at least 1 run"));
    }
    if !(opts.max_time.is_finite() && opts.max_time > 0.0) {
        return Err(bad(format!(
            "--max-time {}: must be a number of seconds > 0",
            opts.max_time
        )));
    }
    let map = load_map(&opts.map)?;
    let model = load_model(&opts.model, &map)?;
    // The tracking experiment is the paper's, noise-free; the suite's worlds
    // add its noise and slip.
    let world_config = WorldConfig::default();
    World::new(&map, world_config).map_err(|e| bad(format!("--map {}: {e}", opts.map)))?;
    let runs_folder = runs_dir(&opts.model);
    let out_dir = opts
        .out
        .clone()
        .unwrap_or_else(|| runs_folder.join("track"));
    let fig_dir = opts
        .figures_dir
        .clone()
        .unwrap_or_else(|| runs_folder.join("figures"));
    let mut notes = Vec::new();

    let mut suite = SuiteConfig {
        seed: opts.seed,
        runs: n,
        limits: crate::episode::EpisodeLimits {
            max_time_s: opts.max_time,
            ..SuiteConfig::default().limits
        },
        ..SuiteConfig::default()
    };
    if !opts.noise {
        suite = suite.noise_free();
    }
    let suite_world = suite.world_config(&world_config);
    let cases = opts.case_list();
    if cases.is_empty() {
        return Err(bad(
            "--cases names no case: use all, nominal, faults or case names",
        ));
    }
    let staged = Staged::new(&out_dir).map_err(staging_err)?;
    let kinds = opts.policy.kinds();
    // A policy the model cannot make (e.g. a bundle trained without its
    // section) is the user's to fix, before any run: build each once.
    for &kind in &kinds {
        kind.make(&model, &suite_world)
            .map_err(|e| bad(format!("--model {}: {e}", opts.model.display())))?;
    }
    let baselines = opts.policy.baselines();
    let dconf = DemonstratorConfig::for_world(&suite_world);
    let safety = opts.safety_mode();
    // The learned policies (recorded), then the demonstrator, each as the
    // safety mode asks.
    let mut entries: Vec<Entry<'_>> = Vec::new();
    for &kind in &kinds {
        let (model, world) = (&model, &suite_world);
        let base = Entry {
            name: kind.name().to_string(),
            make: Box::new(move || kind.make(model, world)),
            record: !opts.no_record,
        };
        let bases = if kind.map_aware() {
            vec![base]
        } else {
            with_slam(base, opts.slam_mode())
        };
        for base in bases {
            entries.extend(with_safety(base, safety));
        }
    }
    // The classical baselines (map-aware, not learned), recorded as the
    // learned policies are. They run unwrapped: the safety layer's job in
    // the suite is to show what it adds to the learned policies, and a
    // DWA step already costs milliseconds.
    // They navigate on their odometry, so they are run on scan-matched
    // odometry as the learned policies are.
    for &b in &baselines {
        let world = &suite_world;
        let base = Entry {
            name: b.name().to_string(),
            make: Box::new(move || b.make(world)),
            record: !opts.no_record,
        };
        entries.extend(with_slam(base, opts.slam_mode()));
    }
    let demo = Entry {
        name: "demonstrator".to_string(),
        make: Box::new(move || -> crate::error::Result<Box<dyn Controller>> {
            Ok(Box::new(Demonstrator::new(dconf)?))
        }),
        record: opts.record_demonstrator && !opts.no_record,
    };
    entries.extend(with_safety(demo, safety));
    progress.event(Event::Begin {
        label: "track".into(),
        total: (cases.len() * n * entries.len()) as u64,
        unit: "runs",
    });
    // The runs of a case report from rayon's threads.
    let progress = Mutex::new(progress);
    let report_event = |e: Event| {
        // A sink that panicked poisoned the lock; its events no longer matter.
        if let Ok(mut p) = progress.lock() {
            p.event(e);
        }
    };
    let tick = || report_event(Event::Step);
    let rec = RecordTo {
        dir: staged.path().to_path_buf(),
    };
    let mut results: Vec<CaseRuns> = Vec::new();
    for &case in &cases {
        report_event(Event::Doing(case.name().to_string()));
        let mut per = Vec::new();
        for e in &entries {
            let to = e.record.then_some(&rec);
            let runs = run_case(&map, case, &suite, &*e.make, &suite_world, to, &tick)?;
            per.push((e.name.clone(), runs));
        }
        results.push((case, per));
    }

    // The tracking experiment and figures 6-10 need the demonstrations.
    let demos = match read_runs(&runs_folder) {
        Ok(runs) => match build_dataset(&runs, &model.preprocess) {
            Ok(ds) => Some((runs, ds)),
            Err(e) => {
                notes.push(format!("demonstrations in {} not usable ({e}): tracking experiment and figures 6-10 skipped", runs_folder.display()));
                None
            }
        },
        Err(e) => {
            notes.push(format!("no demonstrations next to the model ({e}): tracking experiment and figures 6-10 skipped"));
            None
        }
    };
    let (tracking_runs, model_run) = match demos.as_ref().and_then(|(runs, ds)| {
        let i = reference_index(runs)?;
        Some((
            reference_demo(runs, opts.seed)?,
            ds.demos.get(i)?,
            &runs.get(i)?.1.map,
        ))
    }) {
        Some((reference, desired, demo_map)) => {
            let (runs, own) = tracking(
                &map,
                demo_map,
                &model,
                &world_config,
                &reference,
                desired,
                suite.limits,
            )?;
            (runs, Some(own))
        }
        None => (Vec::new(), None),
    };
    let report = Report {
        format: FORMAT,
        version: VERSION,
        map: map.name.clone(),
        model: opts.model.display().to_string(),
        eval: opts.eval,
        suite: SuiteSection::new(suite),
        cases: results
            .iter()
            .map(|(case, per)| CaseReport::new(*case, &suite, per))
            .collect(),
        tracking: tracking_runs.iter().map(|t| t.metrics.clone()).collect(),
    };
    report.write(&staged.path().join("report.json"))?;
    let mut figures = Vec::new();
    if opts.figures {
        let fig_staged = Staged::new(&fig_dir).map_err(staging_err)?;
        let drawn = draw_figures(
            fig_staged.path(),
            &map,
            &model,
            demos.as_ref().map(|(r, d)| (r.as_slice(), d)),
            &tracking_runs,
            model_run.as_ref(),
            &results,
        )?;
        fig_staged.commit().map_err(staging_err)?;
        figures = drawn
            .iter()
            .filter_map(|p| p.file_name().map(|f| fig_dir.join(f)))
            .collect();
    }
    staged.commit().map_err(staging_err)?;
    Ok(Output {
        report,
        report_path: out_dir.join("report.json"),
        out_dir,
        figures,
        notes,
    })
}
