//! `train`: recorded demonstrations → the policy model `model.json` (see
//! `control::jobs::train`); prints the selection tables.
//!
//! Exit codes: 0 success, 2 bad input (missing or corrupt runs folder, zero
//! demonstrations, bad arguments), 1 anything else.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::jobs::cli::{exit_code, with_bar};
use control::jobs::train::{Options, parse_ks, run};

/// One `--ks` value: a list of K (an alias, so that clap takes it as one
/// value read by `parse_ks` rather than as a repeated option).
type Ks = Vec<usize>;

/// Fit the GMR policy model from recorded demonstrations.
///
/// Reads RUNS/demos (the runs listed in its index.json), chooses K per
/// variable by cross-validation over whole demonstrations, fits the
/// time-free state model (unless --no-state) and the TP-GMMs of the
/// tpgmm and tpgmm-map policies (unless --no-tpgmm), prints the selection tables
/// and writes RUNS/model.json (the previous model is
/// replaced only by a complete one).
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// The runs folder (with demos/ from the `demo` binary).
    #[arg(long, default_value = "runs/task1")]
    runs: PathBuf,
    /// Force K for every variable (skips the cross-validation sweep).
    #[arg(long)]
    k: Option<usize>,
    /// Candidate K for the sweep: a range `1..=12` / `1-12` or a list `2,4,6`.
    #[arg(long, default_value = "1..=12", value_parser = parse_ks)]
    ks: Ks,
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
    /// Skip the time-free state model (the bundle's optional `state` section).
    #[arg(long)]
    no_state: bool,
    /// Scan sectors of the state model's features (1 to 16).
    #[arg(long, default_value_t = 3)]
    state_sectors: usize,
    /// Add two inputs to the state model: the nearest remembered return right
    /// and left of the Kinect's fan (the short-term obstacle memory), so a
    /// wall the robot is passing stays in its inputs (docs/method.md §21).
    #[arg(long)]
    state_side_memory: bool,
    /// Skip the TP-GMMs of the tpgmm and tpgmm-map policies (the bundle's
    /// optional `tpgmm` and `tpgmm_map` sections).
    #[arg(long)]
    no_tpgmm: bool,
    /// Fit the time-indexed models on every demonstration even when they
    /// went different ways round the obstacles (default: on the largest
    /// group that went one way, since the mean of two routes crosses the
    /// obstacle between them).
    #[arg(long)]
    all_routes: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let opts = Options {
        runs: args.runs,
        k: args.k,
        ks: args.ks,
        folds: args.folds,
        t_points: args.t_points,
        filter_window: args.filter_window,
        seed: args.seed,
        out: args.out,
        state: !args.no_state,
        state_sectors: args.state_sectors,
        state_side_memory: args.state_side_memory,
        tpgmm: !args.no_tpgmm,
        all_routes: args.all_routes,
    };
    let result = with_bar(|progress| run(&opts, progress));
    if let Ok(out) = &result {
        println!("{}", out.dataset_summary);
        for t in &out.tables {
            print!("{t}");
        }
        println!("wrote {}", out.model_path.display());
    }
    exit_code("train", &result)
}
