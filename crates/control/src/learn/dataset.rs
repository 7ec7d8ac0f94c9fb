//! Recorded demonstrations → the preprocessed training arrays (docs/method.md §4–5).
//!
//! Per run, in this order:
//! 1. **Trim** the still head and tail: a segment moves when the wheel motion
//!    it implies, ‖Δ(x, y, b·θ)‖/Δt with b = half the wheel separation, is at
//!    least [`PreprocessConfig::speed_threshold`]. Counting the heading keeps
//!    a turn in place at the start (the demonstrator's first move) in the run.
//! 2. **Unwrap** θ (before filtering, so the filter never averages across a 2π jump).
//! 3. **Fill d_ro** where the sensor saw nothing (`closest_point = None`, e.g. the
//!    obstacle is closer than the Kinect's 0.45 m `range_min` or outside its
//!    57° fan): the last seen closest point is held fixed in the world and
//!    d_ro = p_last − x (before the first sighting, the first seen point). Why:
//!    the obstacle does not vanish when the sensor loses it, the vector stays
//!    continuous, and the GMM is not pulled towards the recorder's artificial
//!    `range_max` ahead value (a 4 m jump). A run that never sees anything
//!    uses that recorder value. The flag [`Demo::seen`] keeps which rows were
//!    measured.
//! 4. **Filter** x, y, θ and d_ro (Savitzky–Golay by default, window 9 frames
//!    = 0.45 s at 20 Hz, order 3; or a moving average, or none). d_rg is then
//!    computed from the filtered position, d_rg = o − x with o the run's own
//!    goal (the recorded frames' goal: the map's, or the drawn one of a varied
//!    demonstration, [`crate::demonstrator::variation`]), so the constraint of
//!    docs/method.md §5, eq. 9 holds exactly in the data.
//! 5. **Resample** to T points uniformly over the run's own (trimmed)
//!    duration. The time column of row i is t_i = i/(T−1) · D̄ with D̄ the mean
//!    trimmed duration of the runs: every run is stretched to the mean
//!    duration, so t is in seconds and the policy can index it with the clock
//!    (the alternative, a phase in [0, 1], is the same column divided by D̄).
//! 6. **Stack**: N = n·T rows, a group label (the run's index) per row for
//!    the cross-validation folds.
//!
//! Variables (all from odometry, the robot's own measurements): x = (x, y),
//! θ, d_ro ∈ R² (closest seen point − x, world frame), d_rg = o − x.
//!
//! All runs must be of one base map: their own map, or for a varied
//! demonstration the map it was drawn around (the recording's
//! [`BASE_MAP_KEY`] metadata). The set's map and goal are the base map's.

use std::path::{Path, PathBuf};

use gmm_core::trajectory::{
    moving_average_columns, resample_uniform, savitzky_golay_columns, trim_still, unwrap_angles,
};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use sim2d::Map;
use sim2d::read::{RecordedRun, read_run};

use crate::demonstrator::variation::BASE_MAP_KEY;
use crate::error::{ControlError, Result};
use crate::learn::demo_index::DemoIndex;

/// The noise filter of step 4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Filter {
    /// No filtering.
    None,
    /// Centred moving average over `window` frames (odd).
    MovingAverage {
        /// Window length in frames (odd, ≥ 1).
        window: usize,
    },
    /// Savitzky–Golay (scipy's `savgol_filter`, `mode="interp"`).
    SavitzkyGolay {
        /// Window length in frames (odd).
        window: usize,
        /// Polynomial order (< window).
        polyorder: usize,
    },
}

/// Parameters of the preprocessing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PreprocessConfig {
    /// Points per resampled run, T (default 200).
    pub t_points: usize,
    /// Wheel speed below which the head and tail count as still (m/s; default 0.01).
    pub speed_threshold: f64,
    /// Half the wheel separation b (m) that turns a heading rate into a wheel
    /// speed for the trimming (default 0.115, TurtleBot 2).
    pub half_track: f64,
    /// The noise filter (default Savitzky–Golay, window 9, order 3).
    pub filter: Filter,
}

impl Default for PreprocessConfig {
    fn default() -> Self {
        Self {
            t_points: 200,
            speed_threshold: 0.01,
            half_track: 0.115,
            filter: Filter::SavitzkyGolay {
                window: 9,
                polyorder: 3,
            },
        }
    }
}

impl PreprocessConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(ControlError::InvalidArgument { name, reason });
        if self.t_points < 2 {
            return bad(
                "PreprocessConfig.t_points",
                format!(
                    "is {}; resampling needs at least 2 points (default 200)",
                    self.t_points
                ),
            );
        }
        if !(self.speed_threshold.is_finite() && self.speed_threshold >= 0.0) {
            return bad(
                "PreprocessConfig.speed_threshold",
                format!(
                    "is {}; must be finite and >= 0 (e.g. 0.01 m/s)",
                    self.speed_threshold
                ),
            );
        }
        if !(self.half_track.is_finite() && self.half_track >= 0.0) {
            return bad(
                "PreprocessConfig.half_track",
                format!(
                    "is {}; must be finite and >= 0 (e.g. 0.115 m)",
                    self.half_track
                ),
            );
        }
        match self.filter {
            Filter::None => {}
            Filter::MovingAverage { window } if window % 2 == 1 => {}
            Filter::SavitzkyGolay { window, polyorder }
                if window % 2 == 1 && polyorder < window => {}
            f => {
                return bad(
                    "PreprocessConfig.filter",
                    format!("{f:?}: the window must be odd and the polynomial order below it"),
                );
            }
        }
        Ok(())
    }
}

/// One preprocessed demonstration: T rows each.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// The file it came from.
    pub source: String,
    /// Its own trimmed duration (s).
    pub duration: f64,
    /// Position x = (x, y), T×2.
    pub x: DMatrix<f64>,
    /// Unwrapped heading θ (T).
    pub theta: Vec<f64>,
    /// d_ro, T×2 (world frame; see the module docs for the rows without a sighting).
    pub d_ro: DMatrix<f64>,
    /// Whether the sensor saw something at the frame nearest to each row.
    pub seen: Vec<bool>,
    /// d_rg = o − x, T×2, with o = [`Demo::goal`].
    pub d_rg: DMatrix<f64>,
    /// The run's own goal o (the base map's unless the demonstration was varied).
    pub goal: [f64; 2],
}

/// The stacked training set: N = n·T rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The base map of the runs (see the module docs; all must agree).
    pub map: Map,
    /// The base map's goal (each run's own is [`Demo::goal`]).
    pub goal: [f64; 2],
    /// The preprocessing that made it.
    pub config: PreprocessConfig,
    /// Mean trimmed duration D̄ (s): the time column runs over [0, D̄].
    pub mean_duration: f64,
    /// The control (recording) period of the runs (s), the median frame spacing.
    pub dt: f64,
    /// The time grid t_i = i/(T−1)·D̄ (T).
    pub t: Vec<f64>,
    /// The runs.
    pub demos: Vec<Demo>,
}

/// Which variable of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variable {
    /// Position x = (x, y).
    X,
    /// Heading θ.
    Theta,
    /// Robot → closest obstacle point.
    DRo,
    /// Robot → goal.
    DRg,
}

impl Variable {
    /// All four, in the paper's order.
    pub const ALL: [Variable; 4] = [Variable::X, Variable::Theta, Variable::DRo, Variable::DRg];

    /// Its name in files and tables ("x", "theta", "d_ro", "d_rg").
    pub fn name(self) -> &'static str {
        match self {
            Variable::X => "x",
            Variable::Theta => "theta",
            Variable::DRo => "d_ro",
            Variable::DRg => "d_rg",
        }
    }

    /// Its dimension (2, or 1 for θ).
    pub fn dim(self) -> usize {
        if self == Variable::Theta { 1 } else { 2 }
    }
}

impl Dataset {
    /// Number of demonstrations n.
    pub fn n_demos(&self) -> usize {
        self.demos.len()
    }

    /// The data [t, v] of one variable: N×(1+dim) with rows run by run.
    pub fn data(&self, var: Variable) -> DMatrix<f64> {
        let tp = self.t.len();
        let d = var.dim();
        let mut m = DMatrix::zeros(tp * self.demos.len(), 1 + d);
        for (g, demo) in self.demos.iter().enumerate() {
            for i in 0..tp {
                let r = g * tp + i;
                m[(r, 0)] = self.t[i];
                for j in 0..d {
                    m[(r, 1 + j)] = match var {
                        Variable::X => demo.x[(i, j)],
                        Variable::Theta => demo.theta[i],
                        Variable::DRo => demo.d_ro[(i, j)],
                        Variable::DRg => demo.d_rg[(i, j)],
                    };
                }
            }
        }
        m
    }

    /// The group label (demonstration index) of every row of [`Dataset::data`].
    pub fn groups(&self) -> Vec<usize> {
        let tp = self.t.len();
        (0..self.demos.len())
            .flat_map(|g| std::iter::repeat_n(g, tp))
            .collect()
    }
}

fn data_err(path: &Path, reason: impl Into<String>) -> ControlError {
    ControlError::Dataset {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// The MCAP files of `runs_dir/demos`: those listed in `index.json` (a
/// [`DemoIndex`], its header checked) when it exists, so runs the demo job
/// did not save are never picked up; else every `*.mcap` in name order.
pub fn demo_files(runs_dir: &Path) -> Result<Vec<PathBuf>> {
    if !runs_dir.is_dir() {
        return Err(data_err(
            runs_dir,
            "no such folder; record demonstrations first (`demo --out <folder>`) or pass --runs",
        ));
    }
    let dir = runs_dir.join("demos");
    if !dir.is_dir() {
        return Err(data_err(
            &dir,
            "no demos/ folder in the runs folder; record demonstrations with `demo --out <runs folder>`",
        ));
    }
    let index = dir.join("index.json");
    let files: Vec<PathBuf> = if index.exists() {
        DemoIndex::load(&index)?
            .demos
            .iter()
            .map(|d| dir.join(&d.file))
            .collect()
    } else {
        let entries =
            std::fs::read_dir(&dir).map_err(|e| data_err(&dir, format!("cannot list: {e}")))?;
        let mut files: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        files.sort();
        files
    };
    if files.is_empty() {
        return Err(data_err(
            &dir,
            "zero demonstrations (no .mcap files); record some with `demo --n 10`",
        ));
    }
    Ok(files)
}

/// Reads every demonstration of `runs_dir` (see [`demo_files`]); a file that
/// cannot be read is an error naming it.
pub fn read_runs(runs_dir: &Path) -> Result<Vec<(String, RecordedRun)>> {
    use rayon::prelude::*;
    // Decoding is most of the read; the files are independent, and the
    // result keeps the sorted order of `demo_files` (the first error in
    // that order is the one reported).
    demo_files(runs_dir)?
        .into_par_iter()
        .map(|p| {
            let run = read_run(&p).map_err(|e| {
                data_err(&p, format!("cannot be read (corrupt or truncated?): {e}"))
            })?;
            Ok((p.display().to_string(), run))
        })
        .collect()
}

/// The frames of `run` left after step 1 (the still head and tail trimmed
/// by `cfg`'s wheel-speed threshold); `source` names the run in errors.
pub fn moving_frames(
    source: &str,
    run: &RecordedRun,
    cfg: &PreprocessConfig,
) -> Result<std::ops::Range<usize>> {
    let b = cfg.half_track;
    let motion = DMatrix::from_fn(run.len(), 3, |i, j| {
        let p = &run.odom[i].pose;
        [p.x, p.y, b * p.theta][j]
    });
    trim_still(&run.t, &motion, cfg.speed_threshold).map_err(|e| {
        data_err(
            Path::new(source),
            format!("trimming the still head and tail: {e}"),
        )
    })
}

/// A run after steps 1–4 (trimmed, unwrapped, filled, filtered) at its own frames.
struct Cleaned {
    t: Vec<f64>,
    /// Columns x, y, θ, d_ro_x, d_ro_y, d_rg_x, d_rg_y.
    values: DMatrix<f64>,
    seen: Vec<bool>,
    goal: [f64; 2],
}

fn clean_run(source: &str, run: &RecordedRun, cfg: &PreprocessConfig) -> Result<Cleaned> {
    let path = Path::new(source);
    let n = run.len();
    if n < 2 {
        return Err(data_err(
            path,
            format!("has {n} frames; a demonstration needs at least 2"),
        ));
    }
    for (what, len) in [
        ("odometry", run.odom.len()),
        ("closest points", run.closest_point.len()),
        ("paper variables", run.paper.len()),
    ] {
        if len != n {
            return Err(data_err(
                path,
                format!(
                    "has {n} frames but {len} {what}; the recording is inconsistent, re-record it"
                ),
            ));
        }
    }
    let keep = moving_frames(source, run, cfg)?;
    let t: Vec<f64> = run.t[keep.clone()]
        .iter()
        .map(|v| v - run.t[keep.start])
        .collect();
    let m = t.len();
    let theta_raw: Vec<f64> = keep.clone().map(|i| run.odom[i].pose.theta).collect();
    let theta = unwrap_angles(&theta_raw).map_err(|e| data_err(path, e.to_string()))?;
    let seen: Vec<bool> = keep
        .clone()
        .map(|i| run.closest_point[i].is_some())
        .collect();
    // Hold the last seen point; before the first sighting use the first one.
    let first_seen = keep.clone().find_map(|i| run.closest_point[i]);
    let mut held = first_seen;
    let mut values = DMatrix::zeros(m, 7);
    for (r, i) in keep.clone().enumerate() {
        let p = run.odom[i].pose;
        if let Some(c) = run.closest_point[i] {
            held = Some(c);
        }
        values[(r, 0)] = p.x;
        values[(r, 1)] = p.y;
        values[(r, 2)] = theta[r];
        // A measured row is the recorder's d_ro (the body-frame measurement
        // put in the world with the odometry heading); an unmeasured one holds
        // the last seen point.
        let d_ro = match held {
            Some(c) if run.closest_point[i].is_none() => [c[0] - p.x, c[1] - p.y],
            _ => run.paper[i].d_ro,
        };
        values[(r, 3)] = d_ro[0];
        values[(r, 4)] = d_ro[1];
    }
    let cols = values.columns(0, 5).into_owned();
    let filtered = match cfg.filter {
        Filter::None => Ok(cols),
        Filter::MovingAverage { window } => moving_average_columns(&cols, window),
        Filter::SavitzkyGolay { window, polyorder } => {
            savitzky_golay_columns(&cols, window, polyorder)
        }
    }
    .map_err(|e| {
        data_err(
            path,
            format!("filtering ({m} frames after trimming): {e}; lower the filter window"),
        )
    })?;
    values.columns_mut(0, 5).copy_from(&filtered);
    for r in 0..m {
        values[(r, 5)] = run.goal[0] - values[(r, 0)];
        values[(r, 6)] = run.goal[1] - values[(r, 1)];
    }
    Ok(Cleaned {
        t,
        values,
        seen,
        goal: run.goal,
    })
}

/// The base map of a run: the one its varied map was drawn around
/// ([`BASE_MAP_KEY`]), else its own, with the goal its frames were recorded with.
fn base_map(source: &str, run: &RecordedRun) -> Result<Map> {
    match run.metadata.get(BASE_MAP_KEY) {
        Some(json) => Map::from_json(json, source).map_err(|e| {
            data_err(
                Path::new(source),
                format!("metadata {BASE_MAP_KEY} is not a valid map ({e}); re-record it"),
            )
        }),
        None => {
            let mut map = run.map.clone();
            map.goal = run.goal;
            Ok(map)
        }
    }
}

/// Preprocesses recorded runs into the training set (module docs). Errors:
/// zero runs, runs of different base maps (or, unvaried, different goals), a
/// run too short for the filter or the trimming (each naming the file).
pub fn build_dataset(runs: &[(String, RecordedRun)], cfg: &PreprocessConfig) -> Result<Dataset> {
    cfg.validate()?;
    let (first_src, first) = runs.first().ok_or_else(|| ControlError::Dataset {
        path: "<runs>".into(),
        reason: "zero demonstrations; record some with `demo --n 10`".into(),
    })?;
    let first_base = base_map(first_src, first)?;
    let mut cleaned = Vec::with_capacity(runs.len());
    let mut spacings = Vec::new();
    for (src, run) in runs {
        let base = base_map(src, run)?;
        if base != first_base {
            return Err(data_err(
                Path::new(src),
                format!(
                    "recorded on map `{}` with goal {:?}, but {first_src} is of map `{}` with goal {:?}; train one map at a time",
                    base.name, base.goal, first_base.name, first_base.goal
                ),
            ));
        }
        spacings.extend(run.t.windows(2).map(|w| w[1] - w[0]));
        cleaned.push((src.clone(), clean_run(src, run, cfg)?));
    }
    spacings.sort_by(f64::total_cmp);
    let dt = spacings[spacings.len() / 2];
    let mean_duration =
        cleaned.iter().map(|(_, c)| c.t[c.t.len() - 1]).sum::<f64>() / cleaned.len() as f64;
    let tp = cfg.t_points;
    let t: Vec<f64> = (0..tp)
        .map(|i| i as f64 / (tp - 1) as f64 * mean_duration)
        .collect();
    let mut demos = Vec::with_capacity(cleaned.len());
    for (src, c) in cleaned {
        let duration = c.t[c.t.len() - 1];
        let (times, rs) = resample_uniform(&c.t, &c.values, tp)
            .map_err(|e| data_err(Path::new(&src), format!("resampling: {e}")))?;
        // The flag of the frame nearest to each resampled time.
        let mut seen = Vec::with_capacity(tp);
        let mut j = 0;
        for &tq in &times {
            while j + 1 < c.t.len() && (c.t[j + 1] - tq).abs() <= (c.t[j] - tq).abs() {
                j += 1;
            }
            seen.push(c.seen[j]);
        }
        demos.push(Demo {
            source: src,
            duration,
            x: rs.columns(0, 2).into_owned(),
            theta: rs.column(2).iter().copied().collect(),
            d_ro: rs.columns(3, 2).into_owned(),
            seen,
            d_rg: rs.columns(5, 2).into_owned(),
            goal: c.goal,
        });
    }
    Ok(Dataset {
        goal: first_base.goal,
        map: first_base,
        config: *cfg,
        mean_duration,
        dt,
        t,
        demos,
    })
}

/// [`read_runs`] then [`build_dataset`].
pub fn load_dataset(runs_dir: &Path, cfg: &PreprocessConfig) -> Result<Dataset> {
    let runs = read_runs(runs_dir)?;
    build_dataset(&runs, cfg)
}
