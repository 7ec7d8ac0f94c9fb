//! `demo`: records demonstrations of the built-in navigation (the
//! demonstrator) from seeded random starts in a map's start region.
//!
//! Each successful run is an MCAP file `OUT/demos/demo_000.mcap`, … with
//! metadata (map, seed, run seed, start), listed with its outcome in
//! `OUT/demos/index.json`. Everything is written to a temporary folder next to
//! `OUT/demos` (`OUT/.demos.tmp-<pid>`) and swapped in at the end, so an
//! interrupted or failed run leaves the previous demonstrations intact; the
//! next run removes such leftovers. A run that does not reach the goal cleanly
//! is not saved: it is reported, and the next run seed is tried.
//!
//! Exit codes: 0 success, 2 bad input (unknown or invalid map, bad `--n`,
//! unwritable output), 1 anything else.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Parser;
use control::ControlError;
use control::demonstrator::grid::OccupancyGrid;
use control::demonstrator::planner::check_endpoint;
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use control::jobs::cli::{BadInput, exit_code, load_map};
use control::jobs::staging::{fresh_tmp, swap_in};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim2d::Map;
use sim2d::record::{RecordOptions, Recorder};
use sim2d::world::{World, WorldConfig};

/// Record demonstrations of the built-in navigation stack (A* on an inflated
/// costmap + pure pursuit) from seeded random starts.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// A builtin map name (task1, task2) or the path of a JSON map file.
    #[arg(long, default_value = "task1")]
    map: String,
    /// Number of demonstrations to record (≥ 1).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=100_000))]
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
}

#[derive(Debug, Serialize)]
struct DemoEntry {
    file: String,
    attempt: u32,
    run_seed: u64,
    start: [f64; 3],
    outcome: Outcome,
    time_s: f64,
    path_length_m: f64,
    min_clearance_m: f64,
    final_goal_distance_m: f64,
    frames: usize,
}

#[derive(Debug, Serialize)]
struct FailedRun {
    attempt: u32,
    run_seed: u64,
    start: [f64; 3],
    outcome: String,
    detail: String,
}

#[derive(Debug, Serialize)]
struct Index {
    format: &'static str,
    version: u32,
    map: String,
    goal: [f64; 2],
    seed: u64,
    n: u32,
    controller: String,
    demos: Vec<DemoEntry>,
    failed: Vec<FailedRun>,
}

/// The seed of run `k` of base seed `seed` (SplitMix64 of both), so the runs of
/// different base seeds do not overlap.
fn run_seed(seed: u64, k: u32) -> u64 {
    use base::seed::splitmix64;
    splitmix64(seed ^ splitmix64(u64::from(k)))
}

/// Prints a message above the progress bar, or to stderr when the bar is hidden
/// (stderr not a terminal), where indicatif would drop it.
fn note(bar: &ProgressBar, msg: &str) {
    if bar.is_hidden() {
        eprintln!("{msg}");
    } else {
        bar.println(msg);
    }
}

fn run(args: &Args) -> Result<()> {
    if !(args.max_time.is_finite() && args.max_time > 0.0) {
        bail!(BadInput(format!(
            "--max-time {}: must be a number of seconds > 0",
            args.max_time
        )));
    }
    let map = load_map(&args.map)?;
    let mut world_config = WorldConfig::default();
    world_config.sensor.noise = args.sensor_noise;
    world_config.odom_slip = args.odom_slip;
    world_config
        .validate()
        .map_err(|e| BadInput(format!("--odom-slip {}: {e}", args.odom_slip)))?;
    let mut world =
        World::new(&map, world_config).map_err(|e| BadInput(format!("--map {}: {e}", args.map)))?;
    let dconf = DemonstratorConfig::for_world(&world_config);
    let mut demonstrator = Demonstrator::new(dconf)?;
    // A goal the planner can never reach is the map's fault, not a run's.
    let grid = OccupancyGrid::from_map(&map, &dconf.grid)?;
    check_endpoint(&grid, map.goal, "goal")
        .map_err(|e| BadInput(format!("--map {}: {e}", args.map)))?;
    let limits = EpisodeLimits {
        max_time_s: args.max_time,
        ..EpisodeLimits::default()
    };
    // Everything is written to a fresh folder that replaces OUT/demos at the end.
    let tmp = fresh_tmp(&args.out.join("demos")).map_err(|e| BadInput(format!("--out: {e}")))?;
    let result = record_all(
        args,
        &map,
        &world_config,
        &mut world,
        &mut demonstrator,
        limits,
        &tmp,
    );
    if result.is_err() {
        // The previous demonstrations were never touched; drop the partial set.
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}

/// Records the demonstrations into `tmp`, then swaps it in as `OUT/demos`.
fn record_all(
    args: &Args,
    map: &Map,
    world_config: &WorldConfig,
    world: &mut World,
    demonstrator: &mut Demonstrator,
    limits: EpisodeLimits,
    tmp: &Path,
) -> Result<()> {
    let bar = ProgressBar::new(u64::from(args.n));
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} demos {msg} ({elapsed}, eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("demo {}", map.name));

    let mut demos = Vec::new();
    let mut failed = Vec::new();
    let mut attempt = 0u32;
    while demos.len() < args.n as usize {
        if failed.len() as u32 >= args.max_failures {
            bar.abandon();
            bail!(
                "{} runs failed (limit --max-failures {}); {} of {} demonstrations recorded; see the messages above",
                failed.len(),
                args.max_failures,
                demos.len(),
                args.n
            );
        }
        let rs = run_seed(args.seed, attempt);
        let mut rng = ChaCha8Rng::seed_from_u64(rs);
        let start = map.sample_start(&mut rng);
        let file = format!("demo_{:03}.mcap", demos.len());
        let path = tmp.join(&file);
        let mut metadata = BTreeMap::new();
        metadata.insert("map".to_string(), map.name.clone());
        metadata.insert("seed".to_string(), args.seed.to_string());
        metadata.insert("attempt".to_string(), attempt.to_string());
        metadata.insert("run_seed".to_string(), rs.to_string());
        metadata.insert(
            "start".to_string(),
            format!("[{}, {}, {}]", start.x, start.y, start.theta),
        );
        metadata.insert("controller".to_string(), "demonstrator".to_string());
        metadata.insert("sensor_noise".to_string(), args.sensor_noise.to_string());
        metadata.insert("odom_slip".to_string(), args.odom_slip.to_string());
        let options = RecordOptions {
            metadata,
            sensor_offset: world_config.sensor.mount_offset,
        };
        let mut recorder = Recorder::create_with(&path, map, options)?;
        let start_arr = [start.x, start.y, start.theta];
        match run_episode(world, demonstrator, start, rs, limits, Some(&mut recorder)) {
            Ok(ep) if ep.outcome == Outcome::Reached => {
                recorder.finish()?;
                demos.push(DemoEntry {
                    file,
                    attempt,
                    run_seed: rs,
                    start: start_arr,
                    outcome: ep.outcome,
                    time_s: ep.time_s,
                    path_length_m: ep.path_length_m,
                    min_clearance_m: ep.min_clearance_m,
                    final_goal_distance_m: ep.final_goal_distance_m,
                    frames: ep.t.len(),
                });
                bar.inc(1);
            }
            Ok(ep) => {
                let partial = recorder.partial_path().to_path_buf();
                drop(recorder);
                let _ = std::fs::remove_file(partial);
                let detail = format!(
                    "{:?} after {:.1} s, {} contacts, {:.3} m from the goal",
                    ep.outcome, ep.time_s, ep.collisions, ep.final_goal_distance_m
                );
                note(
                    &bar,
                    &format!(
                        "run {attempt} (seed {rs}, start {start_arr:.3?}) not saved: {detail}"
                    ),
                );
                failed.push(FailedRun {
                    attempt,
                    run_seed: rs,
                    start: start_arr,
                    outcome: format!("{:?}", ep.outcome),
                    detail,
                });
            }
            Err(e @ (ControlError::Blocked { .. } | ControlError::NoPath { .. })) => {
                let partial = recorder.partial_path().to_path_buf();
                drop(recorder);
                let _ = std::fs::remove_file(partial);
                note(
                    &bar,
                    &format!("run {attempt} (seed {rs}, start {start_arr:.3?}) not saved: {e}"),
                );
                failed.push(FailedRun {
                    attempt,
                    run_seed: rs,
                    start: start_arr,
                    outcome: "PlanningFailed".into(),
                    detail: e.to_string(),
                });
            }
            Err(e) => return Err(e.into()),
        }
        attempt += 1;
    }
    bar.finish();
    let index = Index {
        format: "gmrnav-demos",
        version: 1,
        map: map.name.clone(),
        goal: map.goal,
        seed: args.seed,
        n: args.n,
        controller: "demonstrator".into(),
        demos,
        failed,
    };
    std::fs::write(
        tmp.join("index.json"),
        serde_json::to_string_pretty(&index)? + "\n",
    )
    .with_context(|| format!("writing {}", tmp.join("index.json").display()))?;
    let dest = args.out.join("demos");
    swap_in(tmp, &dest)?;
    let mean_t = index.demos.iter().map(|d| d.time_s).sum::<f64>() / index.demos.len() as f64;
    println!(
        "{} demonstrations of {} in {} (mean duration {:.1} s); {} runs not saved",
        index.demos.len(),
        map.name,
        dest.display(),
        mean_t,
        index.failed.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    exit_code("demo", run(&Args::parse()))
}
