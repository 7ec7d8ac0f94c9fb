//! Which noise source makes a learned policy fail, and how far its odometry
//! is from the truth when it stops (docs/method.md §17).
//!
//! ```text
//! cargo run --release -p control --example noise_sources -- \
//!     runs/task1/model.json task1 40 [case …]
//! ```
//!
//! For each noise setting (none, range noise only, slip only, both: the
//! suite's defaults; or, with `SLIP=0.01,0.02,…`, range noise with each of
//! these slip σ) and each controller (the learned policies, the
//! demonstrator with its ground-truth localisation, and the demonstrator
//! driven on the odometry pose instead: what a planner that knows the map but
//! only dead-reckons could do) it runs the suite's seeded cases and prints:
//! the outcomes (reached, collided, stopped short: standing still away from
//! the goal, timed out while moving), and the distribution of the final
//! odometry error ‖x_true − x_odom‖ beside the suite's goal tolerance.

use std::sync::Mutex;

use control::controller::{
    Access, Controller, Localisation, MapAwareController, SensorController, SensorView,
};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{Outcome, run_episode};
use control::eval::{Case, SuiteConfig, setup_run};
use control::jobs::cli::load_map;
use control::learn::policy_model::PolicyModel;
use control::policy::kind::PolicyKind;
use rayon::prelude::*;
use sim2d::map::Map;
use sim2d::world::{World, WorldConfig};
use sim2d::{Pose2, Twist};

/// Wraps a controller to remember the last odometry pose it was shown; a
/// map-aware one is given the odometry pose as its localisation when
/// `on_odometry`, the ground truth otherwise.
struct Probe {
    inner: Box<dyn Controller>,
    map: Option<Map>,
    on_odometry: bool,
    last_odom: Pose2,
    last_cmd: Twist,
}

impl Probe {
    fn remember(&mut self, view: &SensorView<'_>, cmd: &Twist) {
        self.last_odom = view.odom.pose;
        self.last_cmd = *cmd;
    }
}

impl SensorController for Probe {
    fn reset(&mut self, view: &SensorView<'_>) -> control::Result<()> {
        let map = self.map.clone();
        match self.inner.access() {
            Access::Sensors(c) => c.reset(view),
            Access::MapAware(c) => c.reset(
                map.as_ref().expect("map given"),
                view,
                &Localisation {
                    pose: view.odom.pose,
                },
            ),
        }
    }
    fn command(&mut self, view: &SensorView<'_>) -> control::Result<Twist> {
        let cmd = match self.inner.access() {
            Access::Sensors(c) => c.command(view)?,
            Access::MapAware(c) => c.command(
                view,
                &Localisation {
                    pose: view.odom.pose,
                },
            )?,
        };
        self.remember(view, &cmd);
        Ok(cmd)
    }
}

impl MapAwareController for Probe {
    fn reset(
        &mut self,
        map: &Map,
        view: &SensorView<'_>,
        loc: &Localisation,
    ) -> control::Result<()> {
        match self.inner.access() {
            Access::MapAware(c) => c.reset(map, view, loc),
            Access::Sensors(c) => c.reset(view),
        }
    }
    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> control::Result<Twist> {
        let cmd = match self.inner.access() {
            Access::MapAware(c) => c.command(view, loc)?,
            Access::Sensors(c) => c.command(view)?,
        };
        self.remember(view, &cmd);
        Ok(cmd)
    }
}

impl Controller for Probe {
    fn name(&self) -> &str {
        "probe"
    }
    fn access(&mut self) -> Access<'_> {
        let map_aware = matches!(self.inner.access(), Access::MapAware(_));
        if map_aware && !self.on_odometry {
            Access::MapAware(self)
        } else {
            Access::Sensors(self)
        }
    }
}

#[derive(Default, Clone)]
struct Tally {
    n: usize,
    reached: usize,
    collided: usize,
    stopped_short: usize,
    moving: usize,
    errors: usize,
    odom_err: Vec<f64>,
    goal_dist_fail: Vec<f64>,
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let model_path = args.first().expect("usage: MODEL MAP RUNS [CASE …]");
    let map = load_map(args.get(1).map_or("task1", String::as_str)).expect("map");
    let runs: usize = args.get(2).map_or(40, |s| s.parse().expect("runs"));
    let cases: Vec<Case> = if args.len() > 3 {
        args[3..]
            .iter()
            .map(|s| Case::from_name(s).expect("case"))
            .collect()
    } else {
        vec![Case::InRegion]
    };
    let model = PolicyModel::load(std::path::Path::new(model_path)).expect("model");
    model.check_map(&map).expect("model of this map");
    let base = WorldConfig::default();
    if std::env::var("DUMP").is_ok() {
        for &case in &cases {
            dump_state(&model, &map, case, runs, &base);
        }
        return;
    }
    // SLIP=0.01,0.02 sweeps the slip σ instead (with the range noise on):
    // how the bound moves with the odometry's quality.
    let settings: Vec<(String, bool, f64)> = match std::env::var("SLIP") {
        Ok(list) => list
            .split(',')
            .map(|x| {
                let sigma: f64 = x.parse().expect("SLIP: comma-separated numbers");
                (format!("s{x}"), true, sigma)
            })
            .collect(),
        Err(_) => [
            ("none", false, 0.0),
            ("range", true, 0.0),
            ("slip", false, -1.0),
            ("both", true, -1.0),
        ]
        .map(|(l, r, s)| (l.to_string(), r, s))
        .to_vec(),
    };
    let suite0 = SuiteConfig {
        runs,
        ..SuiteConfig::default()
    };
    let tol = suite0.limits.goal_tolerance_m;
    println!(
        "goal tolerance {tol} m, {runs} runs per case, map {}",
        map.name
    );
    println!(
        "{:<6} {:<20} {:<18} {:>5} {:>5} {:>5} {:>5} {:>5} | odom err: {:>6} {:>6} {:>6} {:>6} >0.10",
        "noise",
        "case",
        "controller",
        "ok",
        "coll",
        "short",
        "move",
        "err",
        "mean",
        "p50",
        "p90",
        "max"
    );
    // NOISE=none,both and CONTROLLERS=paper,state pick a subset.
    let pick = |var: &str, name: &str| {
        std::env::var(var).map_or(true, |v| v.split(',').any(|x| x == name))
    };
    for (label, range, slip) in settings {
        if !pick("NOISE", &label) {
            continue;
        }
        let mut w = base;
        w.sensor.noise = range;
        w.odom_slip = if slip < 0.0 {
            suite0.odom_slip_sigma
        } else {
            slip
        };
        for &case in &cases {
            let ctrls = ["paper", "state", "demonstrator", "demo-on-odom"];
            for ctrl in ctrls.into_iter().filter(|c| pick("CONTROLLERS", c)) {
                let tally = Mutex::new(Tally::default());
                (0..runs).into_par_iter().for_each(|k| {
                    let setup = setup_run(&map, case, k, &suite0).expect("setup");
                    let inner: Box<dyn Controller> = match ctrl {
                        "paper" => PolicyKind::Paper.make(&model, &w).unwrap(),
                        "state" => {
                            // GATE overrides the support gate, to measure it.
                            let mut cfg = control::policy::state::StateConfig::for_world(&w);
                            if let Some(g) = std::env::var("GATE").ok().and_then(|s| s.parse().ok())
                            {
                                cfg.support_gate = g;
                            }
                            Box::new(
                                control::policy::state::StatePolicy::new(
                                    model.state.clone().unwrap(),
                                    cfg,
                                )
                                .unwrap(),
                            )
                        }
                        _ => {
                            Box::new(Demonstrator::new(DemonstratorConfig::for_world(&w)).unwrap())
                        }
                    };
                    let mut probe = Probe {
                        inner,
                        map: Some(setup.map.clone()),
                        on_odometry: ctrl == "demo-on-odom",
                        last_odom: setup.start,
                        last_cmd: Twist::default(),
                    };
                    let mut world = World::new(&setup.map, w).unwrap();
                    let ep = run_episode(
                        &mut world,
                        &mut probe,
                        setup.start,
                        setup.seed,
                        suite0.limits,
                        None,
                    );
                    let mut t = tally.lock().unwrap();
                    t.n += 1;
                    match ep {
                        Err(_) => t.errors += 1,
                        Ok(ep) => {
                            let p = ep.poses[ep.poses.len() - 1];
                            let o = probe.last_odom;
                            t.odom_err.push((p.x - o.x).hypot(p.y - o.y));
                            match ep.outcome {
                                Outcome::Reached => t.reached += 1,
                                Outcome::Collided => t.collided += 1,
                                Outcome::TimedOut => {
                                    t.goal_dist_fail.push(ep.final_goal_distance_m);
                                    if probe.last_cmd.v == 0.0 && probe.last_cmd.omega == 0.0 {
                                        t.stopped_short += 1
                                    } else {
                                        t.moving += 1
                                    }
                                }
                            }
                        }
                    }
                });
                let mut t = tally.into_inner().unwrap();
                let over = t.odom_err.iter().filter(|&&e| e > 0.10).count();
                let mean = t.odom_err.iter().sum::<f64>() / t.odom_err.len().max(1) as f64;
                let mut gd = t.goal_dist_fail.clone();
                println!(
                    "{:<6} {:<20} {:<18} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>15.3} {:>6.3} {:>6.3} {:>6.3} {:>4}  fail-goal-dist p50 {:.3}",
                    label,
                    case.name(),
                    ctrl,
                    t.reached,
                    t.collided,
                    t.stopped_short,
                    t.moving,
                    t.errors,
                    mean,
                    pct(&mut t.odom_err, 0.5),
                    pct(&mut t.odom_err, 0.9),
                    pct(&mut t.odom_err, 1.0),
                    over,
                    pct(&mut gd, 0.5),
                );
            }
        }
    }
}

/// `DUMP=1`: the state policy's last step of each failed run (features,
/// support distance, GMR mean, fallback), to see where it stalls.
#[allow(dead_code)]
fn dump_state(model: &PolicyModel, map: &Map, case: Case, runs: usize, w: &WorldConfig) {
    use control::policy::state::{StateConfig, StatePolicy};
    let suite = SuiteConfig {
        runs,
        ..SuiteConfig::default()
    };
    for k in 0..runs {
        let setup = setup_run(map, case, k, &suite).expect("setup");
        let mut p =
            StatePolicy::new(model.state.clone().unwrap(), StateConfig::for_world(w)).unwrap();
        let mut world = World::new(&setup.map, *w).unwrap();
        let ep = run_episode(
            &mut world,
            &mut p,
            setup.start,
            setup.seed,
            suite.limits,
            None,
        )
        .unwrap();
        if ep.outcome != Outcome::Reached {
            let l = p.last_step().unwrap();
            if ep.outcome == Outcome::Collided {
                let (i, c) = ep
                    .poses
                    .iter()
                    .map(|q| setup.map.distance_to_obstacles([q.x, q.y]) - w.robot.radius)
                    .enumerate()
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                let q = ep.poses[i];
                println!(
                    "  closest {c:.3} m at t {:.2} ({:.2},{:.2},{:.2}) cmd {:?}",
                    ep.t[i], q.x, q.y, q.theta, ep.cmds[i]
                );
            }
            let q = ep.poses[ep.poses.len() - 1];
            println!(
                "run {k}: {:?} at ({:.2},{:.2},{:.2}) start ({:.2},{:.2}) fallback steps {} | feat {:.2?} d2 {:.1} gmr {:.3?} fb {:?} cmd ({:.3},{:.3})",
                ep.outcome,
                q.x,
                q.y,
                q.theta,
                setup.start.x,
                setup.start.y,
                p.fallback_steps(),
                l.features,
                l.support_d2,
                l.gmr_mean,
                l.fallback,
                l.cmd.v,
                l.cmd.omega
            );
        }
    }
}
