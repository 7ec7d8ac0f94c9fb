//! `train`: recorded demonstrations → the policy model `model.json`.
//!
//! Reads `RUNS/demos/*.mcap` (those listed in `index.json` when present),
//! preprocesses them (trim, filter, unwrap, resample to T points), chooses K
//! per variable by cross-validation over whole demonstrations, prints the
//! selection tables, fits, and writes the bundle atomically (an interrupted
//! run leaves the previous model intact).
//!
//! Exit codes: 0 success, 2 bad input (missing or corrupt runs folder, zero
//! demonstrations, bad arguments), 1 anything else.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;
use control::ControlError;
use control::jobs::cli::{BadInput, exit_code};
use control::learn::dataset::{Filter, PreprocessConfig, load_dataset};
use control::learn::policy_model::PolicyModel;
use control::learn::training::{Progress, TrainConfig, format_table, train};
use indicatif::{ProgressBar, ProgressStyle};

/// Fit the GMR policy model from recorded demonstrations.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The runs folder (with demos/ from the `demo` binary).
    #[arg(long, default_value = "runs/task1")]
    runs: PathBuf,
    /// Force K for every variable (skips the cross-validation sweep).
    #[arg(long)]
    k: Option<usize>,
    /// Candidate K for the sweep: a range `1..=12` / `1-12` or a list `2,4,6`.
    #[arg(long, default_value = "1..=12")]
    ks: String,
    /// Cross-validation folds of whole demonstrations (capped at the number of runs).
    #[arg(long, default_value_t = 5)]
    folds: usize,
    /// Points per resampled demonstration, T.
    #[arg(long, default_value_t = 200)]
    t_points: usize,
    /// Savitzky–Golay window in frames (odd; 1 = no filtering).
    #[arg(long, default_value_t = 9)]
    filter_window: usize,
    /// Seed of the folds and of EM.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output file (default RUNS/model.json).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn parse_ks(s: &str) -> std::result::Result<Vec<usize>, BadInput> {
    let bad = || {
        BadInput(format!(
            "--ks {s}: expected a range like 1..=12 or 1-12, or a list like 2,4,6 of K >= 1"
        ))
    };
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
            .collect::<std::result::Result<_, _>>()?
    };
    if ks.is_empty() || ks.contains(&0) {
        return Err(bad());
    }
    Ok(ks)
}

fn run(args: &Args) -> Result<()> {
    let ks = parse_ks(&args.ks)?;
    let filter = if args.filter_window <= 1 {
        Filter::None
    } else {
        Filter::SavitzkyGolay {
            window: args.filter_window,
            polyorder: 3.min(args.filter_window - 1),
        }
    };
    let pre = PreprocessConfig {
        t_points: args.t_points,
        filter,
        ..PreprocessConfig::default()
    };
    let cfg = TrainConfig {
        ks,
        forced_k: args.k,
        n_folds: args.folds,
        seed: args.seed,
        ..TrainConfig::default()
    };
    let bad = |e: ControlError| -> anyhow::Error {
        match e {
            ControlError::InvalidArgument { .. } | ControlError::Dataset { .. } => {
                BadInput(e.to_string()).into()
            }
            e => e.into(),
        }
    };
    pre.validate().map_err(bad)?;
    cfg.validate().map_err(bad)?;
    let dataset = load_dataset(&args.runs, &pre).map_err(bad)?;
    println!(
        "{} demonstrations of map `{}`, mean duration {:.2} s, T = {}, N = {} rows per variable",
        dataset.n_demos(),
        dataset.map.name,
        dataset.mean_duration,
        dataset.t.len(),
        dataset.n_demos() * dataset.t.len()
    );
    let per_var = if cfg.forced_k.is_some() {
        1
    } else {
        cfg.ks.len() as u64 + 1
    };
    let bar = ProgressBar::new(4 * per_var);
    bar.set_style(
        ProgressStyle::with_template("train [{bar:40}] {pos}/{len} fits {msg} ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let fits = train(&dataset, &cfg, &mut |p| {
        match p {
            Progress::Candidate { variable, k } => {
                bar.set_message(format!("{} K={k} (cross-validation)", variable.name()))
            }
            Progress::Final { variable, k } => {
                bar.set_message(format!("{} K={k} (final fit)", variable.name()))
            }
        }
        bar.inc(1);
    })
    .map_err(bad)?;
    bar.finish_and_clear();
    for f in &fits {
        print!("{}", format_table(f));
        if !f.converged {
            println!(
                "  note: EM stopped at max_iter ({} iterations) without converging",
                f.n_iter
            );
        }
    }
    let model = PolicyModel::from_training(&dataset, &cfg, fits);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.runs.join("model.json"));
    model
        .save(&out)
        .map_err(|e| BadInput(format!("--out {}: {e}", out.display())))?;
    println!("wrote {}", out.display());
    Ok(())
}

fn main() -> ExitCode {
    exit_code("train", run(&Args::parse()))
}
