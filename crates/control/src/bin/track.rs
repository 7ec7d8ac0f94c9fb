//! `track`: runs the learned policies or the classical baselines (`--policy`)
//! in closed loop from seeded unseen starts, side by side with the demonstrator, and writes an MCAP per policy
//! run, `report.json`, the figures and a console summary
//! (see `control::jobs::track`).
//!
//! Exit codes: 0 success, 2 bad input (missing or corrupt model, a model
//! trained for another map, unknown or invalid map, bad options), 1 anything else.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::eval::Case;
use control::jobs::cli::{exit_code, with_bar};
use control::jobs::track::{Options, run};
use control::policy::PolicySelection;
use control::safety::SafetyMode;

/// Run the GMR tracking policy (and the demonstrator) from seeded unseen
/// starts; with --eval, the whole generalisation suite.
///
/// Writes an MCAP per policy run and report.json to the track folder, the
/// figures to the figure folder, and prints the success, collisions,
/// clearance and time per case and controller.
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// The model bundle written by `train`.
    #[arg(long, default_value = "runs/task1/model.json")]
    model: PathBuf,
    /// A builtin map name (task1, task2, corridor) or the path of a JSON map file.
    #[arg(long, default_value = "task1")]
    map: String,
    /// Runs per case and controller (default: 200 with --eval, 50 without).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    n: Option<u32>,
    /// Base seed of the runs (starts, moved goals/obstacles, world noise).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Run the whole generalisation suite (in_region, beyond_region,
    /// goal_moved_0.5, goal_moved_1.0, obstacle_moved_0.2, obstacle_moved_0.4,
    /// moving_obstacle, moving_crossing, moving_head_on, moving_two,
    /// moving_from_behind, and the fault cases fault_scan_dropout,
    /// fault_corrupt_beams, fault_noise_3x, fault_odom_slip, fault_odom_jump,
    /// fault_latency, fault_weak_wheel), not only the in-region case.
    #[arg(long)]
    eval: bool,
    /// The cases to run, comma-separated: case names and the groups all,
    /// nominal (the cases without a fault) and faults (the fault_* cases).
    /// Default: all with --eval, in_region without.
    #[arg(long, value_parser = parse_cases)]
    cases: Option<Cases>,
    /// Output folder (default: the model's folder + /track).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Figure folder (default: the model's folder + /figures).
    #[arg(long)]
    figures: Option<PathBuf>,
    /// Do not draw figures.
    #[arg(long)]
    no_figures: bool,
    /// Time limit of one run (simulated seconds).
    #[arg(long, default_value_t = 60.0)]
    max_time: f64,
    /// Also record the demonstrator's runs to MCAP.
    #[arg(long)]
    record_demonstrator: bool,
    /// Record no run to MCAP (a large suite writes tens of GB otherwise).
    #[arg(long, conflicts_with = "record_demonstrator")]
    no_record: bool,
    /// What to run beside the demonstrator: a learned policy (paper, state),
    /// a classical map-aware baseline (dwa, apf), or all of them.
    #[arg(long, default_value = "paper")]
    policy: PolicySelection,
    /// Turn off the Kinect range noise (σ = 1.5e-3·r²) and the odometry wheel
    /// slip (σ = 0.05) that every case has by default: the exact noise-free runs.
    #[arg(long)]
    no_noise: bool,
    /// The safety layer for every controller (the learned policies and the
    /// demonstrator): off, on (only `<name>+safety`) or both (each
    /// controller, then `<name>+safety`). Default: both with --eval, off
    /// without.
    #[arg(long)]
    safety: Option<SafetyMode>,
    /// Scan-matched odometry for the controllers that navigate on their
    /// odometry (paper, state, tpgmm, dwa, apf): off, on (only
    /// `<name>+slam`) or both (each on wheel odometry, then `<name>+slam`).
    /// Default: both with --eval, off without.
    #[arg(long, value_parser = parse_slam)]
    slam: Option<SafetyMode>,
}

/// A parsed `--cases` list.
#[derive(Debug, Clone)]
struct Cases(Vec<Case>);

fn parse_cases(s: &str) -> Result<Cases, String> {
    Case::parse_list(s).map(Cases).map_err(|e| e.to_string())
}

fn parse_slam(s: &str) -> Result<SafetyMode, String> {
    SafetyMode::parse(s).map_err(|_| format!("unknown mode `{s}`: use off, on or both"))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let opts = Options {
        model: args.model,
        map: args.map,
        n: args.n.map(|n| n as usize),
        seed: args.seed,
        eval: args.eval,
        out: args.out,
        figures_dir: args.figures,
        figures: !args.no_figures,
        max_time: args.max_time,
        record_demonstrator: args.record_demonstrator,
        no_record: args.no_record,
        policy: args.policy,
        noise: !args.no_noise,
        safety: args.safety,
        cases: args.cases.map(|c| c.0),
        slam: args.slam,
    };
    let result = with_bar(|progress| run(&opts, progress));
    if let Ok(out) = &result {
        print!("{}", out.report.table());
        for n in &out.notes {
            println!("note: {n}");
        }
        println!("wrote {}", out.report_path.display());
        if let Some(f) = out.figures.first().and_then(|p| p.parent()) {
            println!("wrote {} figures to {}", out.figures.len(), f.display());
        }
    }
    exit_code("track", &result)
}
