//! The `train` job: recorded demonstrations → the policy model `model.json`.
//!
//! Reads `RUNS/demos/*.mcap` (those listed in `index.json` when present),
//! preprocesses them (trim, filter, unwrap, resample to T points), chooses
//! K per variable by cross-validation over whole demonstrations, fits, fits
//! the time-free state model on the same runs' frames (unless
//! [`Options::state`] is off; [`crate::learn::state_data`]), fits the
//! TP-GMMs of the `tpgmm` and map-aware `tpgmm-map` policies on the same
//! position rows (unless [`Options::tpgmm`] is off; the map-aware one only
//! when the map has static obstacles; [`crate::learn::tpgmm_data`]), and
//! writes the bundle atomically (an interrupted run leaves the previous
//! model intact, and the next run removes the temporary file it left). The selection tables are in the [`Output`].

use std::path::PathBuf;
use std::sync::Mutex;

use crate::ControlError;
use crate::jobs::{Event, JobError, Progress};
use crate::learn::dataset::{Dataset, Filter, PreprocessConfig, build_dataset, read_runs};
use crate::learn::policy_model::PolicyModel;
use crate::learn::routes;
use crate::learn::state_data::{StateDataConfig, build_state_dataset, fit_state};
use crate::learn::tpgmm_data::{TpGmmModel, build_tp_dataset, fit_tpgmm};
use crate::learn::training::{self, TrainConfig, VariableFit, format_table};

/// Options of [`run`] (the `train` binary's arguments).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The runs folder (with `demos/` from the demo job).
    pub runs: PathBuf,
    /// Force K for every variable (skips the cross-validation sweep).
    pub k: Option<usize>,
    /// Candidate K for the sweep ([`parse_ks`] reads the binary's `--ks`).
    pub ks: Vec<usize>,
    /// Cross-validation folds of whole demonstrations (capped at the number of runs).
    pub folds: usize,
    /// Points per resampled demonstration, T.
    pub t_points: usize,
    /// Savitzky–Golay window in frames (odd; 1 = no filtering).
    pub filter_window: usize,
    /// Seed of the folds and of EM.
    pub seed: u64,
    /// Output file (default `runs/model.json`).
    pub out: Option<PathBuf>,
    /// Also fit the time-free state model (the bundle's `state` section;
    /// default on).
    pub state: bool,
    /// Scan sectors of the state model's features (default 3).
    pub state_sectors: usize,
    /// Add the side features from the obstacle memory to the state model's
    /// inputs (`train --state-side-memory`; default off, docs/method.md §21).
    pub state_side_memory: bool,
    /// Also fit the TP-GMMs (the bundle's `tpgmm` and `tpgmm_map`
    /// sections; default on).
    pub tpgmm: bool,
    /// Fit the time-indexed models (x, θ, d_ro, d_rg and the TP-GMMs) on
    /// every demonstration even when they went different ways round the
    /// obstacles (`train --all-routes`); default off: on the largest group
    /// that went one way ([`crate::learn::routes`], docs/method.md §21).
    pub all_routes: bool,
}

impl Options {
    /// The binary's defaults for `runs`: K in 1..=12 by 5-fold
    /// cross-validation, T = 200, window 9, seed 0.
    pub fn new(runs: impl Into<PathBuf>) -> Self {
        Self {
            runs: runs.into(),
            k: None,
            ks: (1..=12).collect(),
            folds: 5,
            t_points: 200,
            filter_window: 9,
            seed: 0,
            out: None,
            state: true,
            state_sectors: 3,
            state_side_memory: false,
            tpgmm: true,
            all_routes: false,
        }
    }
}

/// What [`run`] produced.
#[derive(Debug, Clone)]
pub struct Output {
    /// The training set's summary line (demonstrations, map, duration, T, N),
    /// and, when the demonstrations took more than one route round the
    /// obstacles, a second line saying which the time-indexed fits use.
    pub dataset_summary: String,
    /// Per variable, its selection table (from [`format_table`]), followed
    /// by a note when EM stopped without converging; then the state model's
    /// table and the TP-GMMs' summaries, when they were fitted.
    pub tables: Vec<String>,
    /// The model (also in `model_path`).
    pub model: PolicyModel,
    /// Where the model was written.
    pub model_path: PathBuf,
}

/// Reads the binary's `--ks`: a range `1..=12` / `1-12` or a list `2,4,6`.
///
/// # Errors
/// The text is neither, or holds a K of 0; the message says what is
/// expected (it is clap's `invalid value` reason).
pub fn parse_ks(s: &str) -> Result<Vec<usize>, String> {
    // clap names the option and the value before this message.
    let bad = || "expected a range like 1..=12 or 1-12, or a list like 2,4,6 of K >= 1".to_string();
    let s = s.trim();
    let ks: Vec<usize> = if let Some((a, b)) = s.split_once("..=").or_else(|| s.split_once('-')) {
        let (a, b): (usize, usize) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        (a..=b).collect()
    } else {
        s.split(',')
            .map(|x| x.trim().parse::<usize>().map_err(|_| bad()))
            .collect::<Result<_, _>>()?
    };
    if ks.is_empty() || ks.contains(&0) {
        return Err(bad());
    }
    Ok(ks)
}

/// A bad configuration or unusable demonstrations are the user's to fix.
fn classify(e: ControlError) -> JobError {
    match e {
        ControlError::InvalidArgument { .. } | ControlError::Dataset { .. } => {
            JobError::bad(e.to_string())
        }
        e => e.into(),
    }
}

fn summary(dataset: &Dataset) -> String {
    format!(
        "{} demonstrations of map `{}`, mean duration {:.2} s, T = {}, N = {} rows per variable",
        dataset.n_demos(),
        dataset.map.name,
        dataset.mean_duration,
        dataset.t.len(),
        dataset.n_demos() * dataset.t.len()
    )
}

/// A variable's selection table, and a note when EM did not converge.
fn table(fit: &VariableFit) -> String {
    let mut text = format_table(fit);
    if !fit.fit.converged {
        text += &format!(
            "  note: EM stopped at max_iter ({} iterations) without converging\n",
            fit.fit.n_iter
        );
    }
    text
}

/// Runs the `train` job (module docs). `progress` gets one step per fit.
///
/// # Errors
/// [`JobError::BadInput`]: bad options, a missing or corrupt runs folder,
/// zero or unusable demonstrations, an unwritable `out`.
/// [`JobError::Failed`]: the fitting itself failed.
pub fn run(opts: &Options, progress: &mut dyn Progress) -> Result<Output, JobError> {
    let filter = if opts.filter_window <= 1 {
        Filter::None
    } else {
        Filter::SavitzkyGolay {
            window: opts.filter_window,
            polyorder: 3.min(opts.filter_window - 1),
        }
    };
    let pre = PreprocessConfig {
        t_points: opts.t_points,
        filter,
        ..PreprocessConfig::default()
    };
    let cfg = TrainConfig {
        ks: opts.ks.clone(),
        forced_k: opts.k,
        n_folds: opts.folds,
        seed: opts.seed,
        ..TrainConfig::default()
    };
    pre.validate().map_err(classify)?;
    cfg.validate().map_err(classify)?;
    let state_cfg = StateDataConfig {
        n_sectors: opts.state_sectors,
        side_memory: opts.state_side_memory,
        ..StateDataConfig::default()
    };
    if opts.state {
        state_cfg.validate().map_err(classify)?;
    }
    // Read once: both the time-indexed dataset and the state rows come from
    // the same runs.
    let runs = read_runs(&opts.runs).map_err(classify)?;
    // The state model is time-free and takes every run; the time-indexed
    // fits average the runs at each t, which is a path only over runs that
    // went the same way round every obstacle (docs/method.md §21).
    let full = build_dataset(&runs, &pre).map_err(classify)?;
    let found = routes::run_routes(&runs, &full.map);
    let keep = routes::largest_route(&found);
    let kept: Option<Vec<(String, sim2d::read::RecordedRun)>> = (!opts.all_routes
        && keep.len() < runs.len())
    .then(|| keep.iter().map(|&i| runs[i].clone()).collect());
    let (dataset, time_runs) = match &kept {
        Some(k) => (build_dataset(k, &pre).map_err(classify)?, k.as_slice()),
        None => (full, runs.as_slice()),
    };
    let mut dataset_summary = summary(&dataset);
    if found.counts.len() > 1 {
        dataset_summary += &format!(
            "\nthe {} demonstrations went {} ways round the obstacles ({} runs each); {}",
            runs.len(),
            found.counts.len(),
            found
                .counts
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", "),
            if time_runs.len() == runs.len() {
                "the time-indexed fits use them all (their mean may cross an obstacle)".to_string()
            } else {
                format!(
                    "the time-indexed fits (x, theta, d_ro, d_rg, TP-GMM) use the largest group, {} runs; \
                     the state model uses all (--all-routes: all for every fit)",
                    time_runs.len()
                )
            }
        );
    }
    let per_var = if cfg.forced_k.is_some() {
        1
    } else {
        cfg.ks.len() as u64 + 1
    };
    progress.event(Event::Begin {
        label: "train".into(),
        total: (4 + u64::from(opts.state)) * per_var + 2 * u64::from(opts.tpgmm),
        unit: "fits",
    });
    // Two independent halves, run side by side on rayon's pool (each is
    // parallel inside, and work-stealing fills the cores from both): the
    // time-indexed variables and then the TP-GMMs (they take the x
    // variable's K), and the state model's own sweep. Every fit is the one
    // it would be alone, so the bundle is the same bits as a sequential run.
    let progress = Mutex::new(progress);
    let emit = |events: &[Event]| {
        let mut p = progress.lock().unwrap_or_else(|e| e.into_inner());
        for e in events {
            p.event(e.clone());
        }
    };
    let (time_indexed, state) = rayon::join(
        || fit_time_indexed(&dataset, time_runs, &cfg, opts.tpgmm, &emit),
        || {
            opts.state
                .then(|| {
                    let rows = build_state_dataset(&runs, &pre, &state_cfg).map_err(classify)?;
                    fit_state(&rows, &cfg, &mut |k, is_final| {
                        emit(&[
                            Event::Doing(if is_final {
                                format!("state K={k} (chosen)")
                            } else {
                                format!("state K={k} (cross-validation)")
                            }),
                            Event::Step,
                        ])
                    })
                    .map_err(classify)
                })
                .transpose()
        },
    );
    let (mut model, mut tables) = time_indexed?;
    if let Some(state) = state? {
        tables.push(state.format_table());
        model = model.with_state(state);
    }
    let model_path = opts
        .out
        .clone()
        .unwrap_or_else(|| opts.runs.join("model.json"));
    // A run killed while writing left its temporary file next to the model.
    base::file::remove_atomic_leftovers(&model_path);
    model
        .save(&model_path)
        .map_err(|e| JobError::bad(format!("--out {}: {e}", model_path.display())))?;
    Ok(Output {
        dataset_summary,
        tables,
        model,
        model_path,
    })
}

/// The time-indexed half of the job: the four variables' GMMs (one
/// parallel batch), then the TP-GMMs (side by side), with their tables.
fn fit_time_indexed(
    dataset: &Dataset,
    time_runs: &[(String, sim2d::read::RecordedRun)],
    cfg: &TrainConfig,
    tpgmm: bool,
    emit: &(dyn Fn(&[Event]) + Sync),
) -> Result<(PolicyModel, Vec<String>), JobError> {
    let fits = training::train(dataset, cfg, &mut |p| {
        emit(&[
            Event::Doing(match p {
                training::Progress::Candidate { variable, k } => {
                    format!("{} K={k} (cross-validation)", variable.name())
                }
                training::Progress::Final { variable, k } => {
                    format!("{} K={k} (chosen)", variable.name())
                }
            }),
            Event::Step,
        ])
    })
    .map_err(classify)?;
    let mut tables: Vec<String> = fits.iter().map(table).collect();
    // The TP-GMMs model the x variable's rows: K is the one its sweep chose.
    let x_k = fits[0].fit.chosen_k;
    let mut model = PolicyModel::from_training(dataset, cfg, fits);
    if !tpgmm {
        return Ok((model, tables));
    }
    let (plain, with_map) = rayon::join(
        || fit_one_tpgmm(dataset, time_runs, cfg, x_k, "tpgmm", false, emit),
        || fit_one_tpgmm(dataset, time_runs, cfg, x_k, "tpgmm-map", true, emit),
    );
    let (plain, with_map) = (plain?, with_map?);
    let mut fitted = Vec::with_capacity(2);
    for (table, m) in [plain, with_map] {
        tables.push(table);
        fitted.extend(m);
    }
    let mut fitted = fitted.into_iter();
    if let Some(plain) = fitted.next() {
        model = model.with_tpgmm(plain, fitted.next());
    }
    Ok((model, tables))
}

/// One TP-GMM (`with_obstacles`: the obstacles' frames too) with its
/// table, or only a line saying why the map has none.
fn fit_one_tpgmm(
    dataset: &Dataset,
    time_runs: &[(String, sim2d::read::RecordedRun)],
    cfg: &TrainConfig,
    k: usize,
    name: &str,
    with_obstacles: bool,
    emit: &(dyn Fn(&[Event]) + Sync),
) -> Result<(String, Option<TpGmmModel>), JobError> {
    emit(&[Event::Doing(format!("{name} K={k} (TP-GMM fit)"))]);
    let out = match build_tp_dataset(dataset, time_runs, with_obstacles).map_err(classify)? {
        Some(ds) => {
            let m = fit_tpgmm(&ds, k, cfg).map_err(classify)?;
            (m.summary(name), Some(m))
        }
        None => (
            format!(
                "{name}: skipped, map `{}` has no static obstacle to make a frame of\n",
                dataset.map.name
            ),
            None,
        ),
    };
    emit(&[Event::Step]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ks_are_ranges_or_lists_of_positive_k() {
        assert_eq!(parse_ks("1..=3").unwrap(), [1, 2, 3]);
        assert_eq!(parse_ks(" 2-4 ").unwrap(), [2, 3, 4]);
        assert_eq!(parse_ks("2, 4,6").unwrap(), [2, 4, 6]);
        for bad in ["0..=3", "abc", "", "3..=1", "1,0"] {
            let e = parse_ks(bad).unwrap_err();
            assert!(e.starts_with("expected a range like 1..=12"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_missing_runs_folder_is_bad_input() {
        let e = run(&Options::new("/no/such/runs"), &mut ()).unwrap_err();
        assert_eq!(e.code(), 2);
        assert!(e.to_string().contains("no such folder"), "{e}");
    }
}
