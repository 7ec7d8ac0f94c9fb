//! `demo`: records demonstrations of the built-in navigation (the
//! demonstrator) from seeded random starts in a map's start region (see
//! `control::jobs::demo`).
//!
//! Exit codes: 0 success, 2 bad input (unknown or invalid map, bad `--n`,
//! unwritable output), 1 anything else.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use control::jobs::cli::{exit_code, with_bar};
use control::jobs::demo::{Options, run};

/// Record demonstrations of the built-in navigation stack (A* on an inflated
/// costmap + pure pursuit) from seeded random starts.
///
/// Each saved run is OUT/demos/demo_NNN.mcap, listed in OUT/demos/index.json
/// with the runs that were not saved (those that did not reach the goal
/// cleanly). The previous OUT/demos is replaced only when all are recorded.
/// Each run has its own goal and obstacle layout, drawn around the map's
/// (--vary-goal 1.0 --vary-obstacle 0.4 by default; --n 10 --vary-goal 0
/// --vary-obstacle 0 is the paper's setup, recorded bit for bit).
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// A builtin map name (task1, task2) or the path of a JSON map file.
    #[arg(long, default_value = "task1")]
    map: String,
    /// Number of demonstrations to record (≥ 1).
    #[arg(long, default_value_t = control::jobs::demo::DEFAULT_N, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    n: u32,
    /// Base seed: run k uses the start and world noise drawn from a seed derived from (seed, k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder; demonstrations go to OUT/demos.
    #[arg(long, default_value = "runs/task1")]
    out: PathBuf,
    /// Time limit of one run (simulated seconds).
    #[arg(long, default_value_t = 60.0)]
    max_time: f64,
    /// Give up after this many failed runs in total.
    #[arg(long, default_value_t = 20)]
    max_failures: u32,
    /// Add the Kinect's range noise (σ = 1.5e-3·r², seeded per run) to the scans.
    #[arg(long)]
    sensor_noise: bool,
    /// Relative wheel-slip noise σ of the odometry (0 = exact odometry).
    #[arg(long, default_value_t = 0.0)]
    odom_slip: f64,
    /// Draw each demonstration's goal uniformly from the disc of this radius
    /// (m) round the map's goal, kept free of the geometry (0 = the map's
    /// goal). The default, 1.0, is the suite's largest goal shift; the
    /// paper's setup is --n 10 --vary-goal 0 --vary-obstacle 0.
    #[arg(long, default_value_t = control::jobs::demo::DEFAULT_VARY_GOAL_M)]
    vary_goal: f64,
    /// Translate each static obstacle of each demonstration by a vector drawn
    /// uniformly from the disc of this radius (m) (0 = the map's obstacles;
    /// the default, 0.4, is the suite's largest obstacle shift).
    #[arg(long, default_value_t = control::jobs::demo::DEFAULT_VARY_OBSTACLE_M)]
    vary_obstacle: f64,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let opts = Options {
        map: args.map,
        n: args.n,
        seed: args.seed,
        out: args.out,
        max_time: args.max_time,
        max_failures: args.max_failures,
        sensor_noise: args.sensor_noise,
        odom_slip: args.odom_slip,
        vary_goal: args.vary_goal,
        vary_obstacle: args.vary_obstacle,
    };
    let result = with_bar(|progress| run(&opts, progress));
    if let Ok(out) = &result {
        println!("{}", out.summary());
    }
    exit_code("demo", &result)
}
