//! How far the scan-matched odometry ([`control::localise`]) and the wheel
//! odometry are from the truth when the robot reaches the goal, along the
//! demonstrator's seeded runs of a suite case (in-region unless `CASE` names
//! another; ground-truth localisation, so that every run takes the same path
//! whatever the estimators say), noise on.
//!
//! ```text
//! cargo run --release -p control --example localise_drift -- [MAP] [RUNS] [CASE]
//! ```
//!
//! Prints one line per run and the quantiles of both errors.

use control::controller::{Access, Controller, Localisation, RobotSpec};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::eval::{Case, SuiteConfig, setup_run};
use control::localise::{ScanOdometry, ScanOdometryConfig};
use control::sanitise::{ScanCheckConfig, ScanSanitiser};
use sim2d::map::Map;
use sim2d::world::{World, WorldConfig};

/// Final (scan-matched, wheel) position errors of run `k` of `case`, if it
/// reached the goal.
fn one_run(
    map: &Map,
    case: Case,
    k: usize,
) -> Result<Option<(f64, f64)>, Box<dyn std::error::Error>> {
    let cfg = SuiteConfig::default();
    let wc = cfg.world_config(&WorldConfig::default());
    let setup = setup_run(map, case, k, &cfg)?;
    let mut world = World::new(&setup.map, wc)?;
    let mut obs = world.reset(setup.start, setup.seed)?;
    let spec = RobotSpec::from_world(&wc);
    let mut sanitiser = ScanSanitiser::new(ScanCheckConfig::default())?;
    let mut demonstrator = Demonstrator::new(DemonstratorConfig::for_world(&wc))?;
    let mut estimator = ScanOdometry::new(ScanOdometryConfig::default())?;
    let goal = setup.map.goal;
    {
        let view = sanitiser.view(&obs, goal, &spec);
        if let Access::MapAware(c) = demonstrator.access() {
            c.reset(&setup.map, &view, &Localisation::ground_truth(&obs))?;
        }
        estimator.reset(&view)?;
    }
    while obs.t < 60.0 {
        let view = sanitiser.view(&obs, goal, &spec);
        let est = estimator.update(&view)?;
        let cmd = match demonstrator.access() {
            Access::MapAware(c) => c.command(&view, &Localisation::ground_truth(&obs))?,
            Access::Sensors(c) => c.command(&view)?,
        };
        let t = obs.pose;
        if (goal[0] - t.x).hypot(goal[1] - t.y) < 0.1 && obs.odom.twist.v.abs() < 0.02 {
            let o = obs.odom.pose;
            return Ok(Some((
                (est.x - t.x).hypot(est.y - t.y),
                (o.x - t.x).hypot(o.y - t.y),
            )));
        }
        obs = world.step(cmd)?;
    }
    Ok(None)
}

fn quantiles(mut v: Vec<f64>) -> String {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    format!(
        "median {:.3}  p90 {:.3}  max {:.3} m",
        q(0.5),
        q(0.9),
        q(1.0)
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let map = Map::builtin(args.get(1).map_or("task1", String::as_str))?;
    let runs: usize = args.get(2).map_or(Ok(20), |s| s.parse())?;
    let case = match args.get(3) {
        None => Case::InRegion,
        Some(name) => Case::from_name(name).ok_or_else(|| {
            format!("unknown case {name:?}: use a suite case name, e.g. beyond_region")
        })?,
    };
    let (mut scan, mut wheel) = (Vec::new(), Vec::new());
    for k in 0..runs {
        // A beyond-region start can lie inside the demonstrator's inflation
        // band: it refuses to plan, and the run is skipped, not the rest.
        let result = match one_run(&map, case, k) {
            Ok(r) => r,
            Err(e) => {
                println!("run {k:3}: not run: {e}");
                continue;
            }
        };
        match result {
            Some((e, o)) => {
                println!("run {k:3}: scan-matched {e:.3} m, wheel odometry {o:.3} m");
                scan.push(e);
                wheel.push(o);
            }
            None => println!("run {k:3}: the demonstrator did not reach the goal"),
        }
    }
    if !scan.is_empty() {
        println!("scan-matched odometry: {}", quantiles(scan));
        println!("wheel odometry:        {}", quantiles(wheel));
    }
    Ok(())
}
