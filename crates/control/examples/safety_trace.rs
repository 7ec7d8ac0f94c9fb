//! What the safety layer does in the runs it collides in: a measurement,
//! not a product (docs/method.md §16).
//!
//! ```text
//! cargo run --release -p control --example safety_trace -- \
//!     runs/task1/model.json task1 40 goal_moved_1.0,moving_crossing state,demonstrator
//! ```
//!
//! Each of the suite's seeded runs (the suite's world: range noise and wheel
//! slip on) is driven by the controller alone and wrapped in the layer. For
//! every run where either collides it prints one line per variant: the
//! outcome and, at the first contact, what was hit (a wall or box, or a
//! moving obstacle, from the ground truth), from which side of the robot
//! (bearing of the contact, 0° ahead, +90° left), the robot's speed and
//! the obstacle's, and for the wrapped run what the layer knew: the
//! distance from the contact point to the nearest point or mover disc of
//! the scene it last decided in (`scene`: small when the layer saw it),
//! whether that decision intervened and found an admissible command, and
//! how many of the last 20 steps (1 s) it intervened in.

use std::sync::{Arc, Mutex};

use control::controller::{Access, Controller, Localisation, RobotSpec, SensorView};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::eval::{Case, SuiteConfig, setup_run};
use control::jobs::cli::load_map;
use control::learn::policy_model::PolicyModel;
use control::policy::kind::PolicyKind;
use control::safety::{SafetyConfig, SafetyLayer};
use rayon::prelude::*;
use sim2d::Twist;
use sim2d::world::{World, WorldConfig};

/// What the first contact of a run looked like.
#[derive(Debug, Clone, Default)]
struct Contact {
    t: f64,
    moving: bool,
    bearing_deg: f64,
    robot_v: f64,
    robot_omega: f64,
    obstacle_speed: f64,
    /// Closing speed of the obstacle towards the robot's centre (m/s).
    obstacle_closing: f64,
    scene_dist: f64,
    intervened: bool,
    admissible: bool,
    recent_interventions: usize,
    wrapped: Twist,
    issued: Twist,
}

#[derive(Debug, Clone, Default)]
struct Run {
    outcome: &'static str,
    contacts: u64,
    first: Option<Contact>,
    interventions: u64,
    infeasible: u64,
}

/// Remembers the wrapped controller's last command for the trace.
struct Tap {
    inner: Box<dyn Controller>,
    last: Arc<Mutex<Twist>>,
}

impl control::controller::SensorController for Tap {
    fn reset(&mut self, view: &SensorView<'_>) -> control::Result<()> {
        match self.inner.access() {
            Access::Sensors(c) => c.reset(view),
            Access::MapAware(_) => unreachable!("the tap keeps the inner access"),
        }
    }
    fn command(&mut self, view: &SensorView<'_>) -> control::Result<Twist> {
        let c = match self.inner.access() {
            Access::Sensors(c) => c.command(view)?,
            Access::MapAware(_) => unreachable!("the tap keeps the inner access"),
        };
        *self.last.lock().unwrap() = c;
        Ok(c)
    }
}

impl control::controller::MapAwareController for Tap {
    fn reset(
        &mut self,
        map: &sim2d::Map,
        view: &SensorView<'_>,
        loc: &Localisation,
    ) -> control::Result<()> {
        match self.inner.access() {
            Access::MapAware(c) => c.reset(map, view, loc),
            Access::Sensors(_) => unreachable!("the tap keeps the inner access"),
        }
    }
    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> control::Result<Twist> {
        let c = match self.inner.access() {
            Access::MapAware(c) => c.command(view, loc)?,
            Access::Sensors(_) => unreachable!("the tap keeps the inner access"),
        };
        *self.last.lock().unwrap() = c;
        Ok(c)
    }
}

impl Controller for Tap {
    fn name(&self) -> &str {
        "tap"
    }
    fn access(&mut self) -> Access<'_> {
        if matches!(self.inner.access(), Access::MapAware(_)) {
            Access::MapAware(self)
        } else {
            Access::Sensors(self)
        }
    }
}

/// Runs one episode (the rules of `control::episode::run_episode`),
/// tracing the first contact; `layer` when the controller is the wrapped one.
fn run<C: Controller + ?Sized>(
    setup: &control::eval::RunSetup,
    w: &WorldConfig,
    suite: &SuiteConfig,
    ctrl: &mut C,
    tap: Option<&Arc<Mutex<Twist>>>,
    layer_of: fn(&C) -> Option<&SafetyLayer>,
) -> Run {
    let w = setup.case.world_config(w);
    let mut world = World::new(&setup.map, w).unwrap();
    let spec = RobotSpec::from_world(&w);
    let goal = setup.map.goal;
    let mut obs = world.reset(setup.start, setup.seed).unwrap();
    let map = setup.map.clone();
    {
        let view = SensorView::from_observation(&obs, goal, &spec);
        match ctrl.access() {
            Access::Sensors(c) => c.reset(&view),
            Access::MapAware(c) => c.reset(&map, &view, &Localisation::ground_truth(&obs)),
        }
        .unwrap();
    }
    let c0 = obs.contact_count;
    let mut out = Run::default();
    let mut recent: Vec<bool> = Vec::new();
    let mut reached = false;
    let mut prev_movers = world.moving_positions();
    let trace = std::env::var("TRACE").is_ok();
    loop {
        let view = SensorView::from_observation(&obs, goal, &spec);
        let cmd = match ctrl.access() {
            Access::Sensors(c) => c.command(&view),
            Access::MapAware(c) => c.command(&view, &Localisation::ground_truth(&obs)),
        };
        let Ok(cmd) = cmd else {
            out.outcome = "error";
            return out;
        };
        let (scene_info, decision) = match layer_of(ctrl) {
            Some(l) => (Some((l.scene().clone(), view.odom.pose)), l.last_decision()),
            None => (None, None),
        };
        if let Some(d) = decision {
            recent.push(d.intervened);
        }
        let p = obs.pose;
        if (goal[0] - p.x).hypot(goal[1] - p.y) <= suite.limits.goal_tolerance_m
            && obs.odom.twist.v.abs() <= suite.limits.stop_speed_mps
        {
            reached = true;
            break;
        }
        if obs.t >= suite.limits.max_time_s - 1e-9 {
            break;
        }
        if trace && let Some(l) = layer_of(ctrl) {
            let o = view.odom.pose;
            let (sn, co) = o.theta.sin_cos();
            let to_r = |q: [f64; 2]| {
                let (dx, dy) = (q[0] - o.x, q[1] - o.y);
                [co * dx + sn * dy, -sn * dx + co * dy]
            };
            let truth: Vec<String> = world
                .moving_positions()
                .iter()
                .map(|&q| {
                    let r = to_r(q);
                    format!("({:.2},{:.2})", r[0], r[1])
                })
                .collect();
            let sm: Vec<String> = l
                .scene()
                .movers
                .iter()
                .map(|m| {
                    format!(
                        "({:.2},{:.2} v {:.2},{:.2} r{:.2})",
                        m.p[0], m.p[1], m.v[0], m.v[1], m.radius
                    )
                })
                .collect();
            let tracks: Vec<String> = l
                .perception()
                .tracks()
                .iter()
                .filter(|t| t.confirmed())
                .map(|t| {
                    let r = to_r(t.predicted_position(view.t));
                    format!(
                        "#{} ({:.2},{:.2}) s{:.2}±{:.2} e{:.2} {}{} age{:.1}",
                        t.id(),
                        r[0],
                        r[1],
                        t.speed(),
                        t.speed_sigma(),
                        t.extent(),
                        if t.moving() { "M" } else { "-" },
                        if view.t - t.last_update() > 0.06 {
                            "c"
                        } else {
                            ""
                        },
                        view.t - t.last_update()
                    )
                })
                .collect();
            let d = l.last_decision().unwrap();
            // Scene points within 0.6 m: on the map's static geometry
            // (within 5 cm of it, through the odometry pose) or not (a
            // moving obstacle's trail, or noise).
            let (mut real, mut ghost, mut ghost_min) = (0, 0, f64::INFINITY);
            for q in &l.scene().points {
                let r = q[0].hypot(q[1]);
                if r > 0.6 {
                    continue;
                }
                let wq = [o.x + co * q[0] - sn * q[1], o.y + sn * q[0] + co * q[1]];
                if setup.map.distance_to_obstacles(wq) <= 0.05 {
                    real += 1;
                } else {
                    ghost += 1;
                    ghost_min = ghost_min.min(r);
                }
            }
            println!("  near0.6: real {real} ghost {ghost} (nearest {ghost_min:.2})");
            println!(
                "  t{:5.2} v{:5.2} w{:5.2} wrapped ({:.2},{:.2}) issued ({:.2},{:.2}) int {} adm {} pts {} | true movers {} | scene movers {} | tracks {}",
                obs.t,
                obs.odom.twist.v,
                obs.odom.twist.omega,
                tap.map_or(cmd, |t| *t.lock().unwrap()).v,
                tap.map_or(cmd, |t| *t.lock().unwrap()).omega,
                cmd.v,
                cmd.omega,
                u8::from(d.intervened),
                u8::from(d.admissible),
                l.scene().points.len(),
                truth.join(" "),
                sm.join(" "),
                tracks.join(" ")
            );
        }
        obs = world.step(cmd).unwrap();
        let movers = world.moving_positions();
        if obs.contact_count > c0 && out.first.is_none() {
            let p = obs.pose;
            let (q, _) = world.nearest_obstacle_point().unwrap();
            let static_gap = map.distance_to_obstacles([p.x, p.y]) - w.robot.radius;
            let moving = static_gap > world.clearance() + 1e-3;
            let a = (q[1] - p.y).atan2(q[0] - p.x) - p.theta;
            let bearing = base::angle::wrap_angle(a).to_degrees();
            // The nearest mover's velocity over the last step.
            let (mut speed, mut closing) = (0.0, 0.0);
            if moving {
                let dt = spec.control_dt;
                let i = (0..movers.len())
                    .min_by(|&i, &j| {
                        let di = (movers[i][0] - p.x).hypot(movers[i][1] - p.y);
                        let dj = (movers[j][0] - p.x).hypot(movers[j][1] - p.y);
                        di.total_cmp(&dj)
                    })
                    .unwrap();
                let v = [
                    (movers[i][0] - prev_movers[i][0]) / dt,
                    (movers[i][1] - prev_movers[i][1]) / dt,
                ];
                speed = v[0].hypot(v[1]);
                let r = [p.x - movers[i][0], p.y - movers[i][1]];
                closing = (v[0] * r[0] + v[1] * r[1]) / r[0].hypot(r[1]).max(1e-9);
            }
            let mut c = Contact {
                t: obs.t,
                moving,
                bearing_deg: bearing,
                robot_v: obs.odom.twist.v,
                robot_omega: obs.odom.twist.omega,
                obstacle_speed: speed,
                obstacle_closing: closing,
                scene_dist: f64::NAN,
                issued: cmd,
                wrapped: tap.map_or(cmd, |t| *t.lock().unwrap()),
                ..Contact::default()
            };
            if let (Some((scene, o)), Some(d)) = (scene_info, decision) {
                // The contact point in the frame the layer decided in.
                let (s, co) = o.theta.sin_cos();
                let (dx, dy) = (q[0] - o.x, q[1] - o.y);
                let r = [co * dx + s * dy, -s * dx + co * dy];
                let mut best = f64::INFINITY;
                for pt in &scene.points {
                    best = best.min((pt[0] - r[0]).hypot(pt[1] - r[1]));
                }
                for m in &scene.movers {
                    best = best.min(((m.p[0] - r[0]).hypot(m.p[1] - r[1]) - m.radius).max(0.0));
                }
                c.scene_dist = best;
                c.intervened = d.intervened;
                c.admissible = d.admissible;
                c.recent_interventions = recent.iter().rev().take(20).filter(|&&x| x).count();
            }
            out.first = Some(c);
        }
        prev_movers = movers;
    }
    out.contacts = obs.contact_count - c0;
    out.outcome = if out.contacts > 0 {
        "collided"
    } else if reached {
        "reached"
    } else {
        "timed_out"
    };
    if let Some(l) = layer_of(ctrl) {
        out.interventions = l.stats().interventions;
        out.infeasible = l.stats().infeasible;
    }
    out
}

fn fmt(r: &Run) -> String {
    let mut s = format!("{:<9} n{}", r.outcome, r.contacts);
    if let Some(c) = &r.first {
        s += &format!(
            " t{:5.2} {} bearing {:5.0}° robot v {:5.2} ω {:5.2} obst {:.2} closing {:5.2}",
            c.t,
            if c.moving { "MOVER" } else { "static" },
            c.bearing_deg,
            c.robot_v,
            c.robot_omega,
            c.obstacle_speed,
            c.obstacle_closing
        );
        if c.scene_dist.is_finite() || c.scene_dist.is_infinite() {
            s += &format!(
                " | scene {:.3} int {} adm {} recent {:2} wrapped ({:.2},{:.2}) issued ({:.2},{:.2})",
                c.scene_dist,
                c.intervened,
                c.admissible,
                c.recent_interventions,
                c.wrapped.v,
                c.wrapped.omega,
                c.issued.v,
                c.issued.omega
            );
        }
    }
    if r.interventions > 0 {
        s += &format!(" | steps int {} inf {}", r.interventions, r.infeasible);
    }
    s
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: MODEL MAP RUNS CASES CONTROLLERS";
    let model = PolicyModel::load(std::path::Path::new(args.first().expect(usage))).unwrap();
    let map = load_map(args.get(1).expect(usage)).unwrap();
    let runs: usize = args.get(2).expect(usage).parse().unwrap();
    let cases = Case::parse_list(args.get(3).expect(usage)).unwrap();
    let ctrls: Vec<String> = args
        .get(4)
        .expect(usage)
        .split(',')
        .map(str::to_string)
        .collect();
    let suite = SuiteConfig {
        runs,
        ..SuiteConfig::default()
    };
    let w = suite.world_config(&WorldConfig::default());
    let only = std::env::var("RUN")
        .ok()
        .and_then(|s| s.parse::<usize>().ok());
    for &case in &cases {
        for name in &ctrls {
            let make = || -> Box<dyn Controller> {
                match name.as_str() {
                    "demonstrator" => {
                        Box::new(Demonstrator::new(DemonstratorConfig::for_world(&w)).unwrap())
                    }
                    other => PolicyKind::from_name(other)
                        .unwrap()
                        .make(&model, &w)
                        .unwrap(),
                }
            };
            let rows: Vec<(usize, Run, Run)> = (0..runs)
                .into_par_iter()
                .filter(|k| only.is_none_or(|o| o == *k))
                .map(|k| {
                    let setup = setup_run(&map, case, k, &suite).unwrap();
                    let mut plain = make();
                    let a = run(&setup, &w, &suite, plain.as_mut(), None, |_| None);
                    let last = Arc::new(Mutex::new(Twist::default()));
                    let tap = Tap {
                        inner: make(),
                        last: last.clone(),
                    };
                    let mut layer = SafetyLayer::new(Box::new(tap), config()).unwrap();
                    let b = run(&setup, &w, &suite, &mut layer, Some(&last), |l| Some(l));
                    (k, a, b)
                })
                .collect();
            let (mut ca, mut cb, mut added, mut removed) = (0, 0, 0, 0);
            for (k, a, b) in &rows {
                let (x, y) = (a.outcome == "collided", b.outcome == "collided");
                ca += usize::from(x);
                cb += usize::from(y);
                added += usize::from(!x && y);
                removed += usize::from(x && !y);
                if x || y {
                    println!("{} {name} run {k:3} plain  {}", case.name(), fmt(a));
                    println!("{} {name} run {k:3} safety {}", case.name(), fmt(b));
                }
            }
            println!(
                "== {} {name}: collided plain {ca}, +safety {cb} (added {added}, removed {removed}) of {}",
                case.name(),
                rows.len()
            );
        }
    }
}

/// The layer's defaults, with `TRAIL_MARGIN=m` overriding `trail_margin` and
/// `HOLD_UNSEEN_M=m` the memory's `hold_unseen_m` (0 turns the hold off)
/// and `HOLD_MIN_SCANS=n` its `hold_min_scans`, to measure them.
fn config() -> SafetyConfig {
    let mut c = SafetyConfig::default();
    if let Some(x) = std::env::var("TRAIL_MARGIN")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
    {
        c.trail_margin = x;
    }
    if let Some(x) = std::env::var("HOLD_UNSEEN_M")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
    {
        c.perception.memory.hold_unseen_m = x;
    }
    if let Some(x) = std::env::var("HOLD_MIN_SCANS")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
    {
        c.perception.memory.hold_min_scans = x;
    }
    c
}
