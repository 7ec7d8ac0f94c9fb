//! Where and why a learned policy touches something: each run of a suite
//! case traced step by step (docs/method.md §21).
//!
//! ```text
//! cargo run --release -p control --example policy_trace -- \
//!     MODEL MAP CASE RUNS state|paper [TRACE_DIR]
//! ```
//!
//! It runs the suite's seeded runs of `CASE` (noise on, as `track --eval`)
//! with the policy and, for every run, prints its outcome and, at its first
//! contact: the time, the ground-truth and odometry poses, which obstacle
//! (or border wall) is nearest and the bearing of its nearest point in the
//! body frame (outside the Kinect's ±28.5° fan or not), what the policy saw
//! then (the state policy's features, support distance and whether it fell
//! back; the paper policy's query time, x̂, x* and whether the obstacle term
//! was used) and where the step-by-step trace was `ahead` of the mean of the
//! learned path. With `TRACE_DIR` it also writes one CSV per run, every step.

use std::io::Write;

use control::controller::{RobotSpec, SensorController, SensorView};
use control::eval::{Case, SuiteConfig, setup_run};
use control::jobs::cli::load_map;
use control::learn::policy_model::PolicyModel;
use control::policy::state::{StateConfig, StatePolicy};
use control::policy::tracking::{PolicyConfig, TrackingPolicy};
use sim2d::map::Map;
use sim2d::world::{World, WorldConfig};
use sim2d::{Pose2, Twist};

/// The nearest static geometry to `p`: its name and the nearest point on it.
fn nearest(map: &Map, p: [f64; 2]) -> (String, f64, [f64; 2]) {
    let [w, h] = map.size;
    let mut best = (String::from("border"), f64::INFINITY, p);
    for (name, d, q) in [
        ("border_left", p[0], [0.0, p[1]]),
        ("border_right", w - p[0], [w, p[1]]),
        ("border_bottom", p[1], [p[0], 0.0]),
        ("border_top", h - p[1], [p[0], h]),
    ] {
        if d < best.1 {
            best = (name.into(), d, q);
        }
    }
    for (i, o) in map.obstacles.iter().enumerate() {
        let d = o.shape.distance(p);
        if d < best.1 {
            let q = match &o.shape {
                sim2d::map::Shape::Box([x0, y0, x1, y1]) => {
                    [p[0].clamp(*x0, *x1), p[1].clamp(*y0, *y1)]
                }
                sim2d::map::Shape::Circle([cx, cy, r]) => {
                    let (dx, dy) = (p[0] - cx, p[1] - cy);
                    let n = dx.hypot(dy).max(1e-12);
                    [cx + r * dx / n, cy + r * dy / n]
                }
                sim2d::map::Shape::Polygon(_) => p,
            };
            best = (format!("obstacle_{i}"), d, q);
        }
    }
    best
}

enum Policy {
    State(Box<StatePolicy>),
    Paper(Box<TrackingPolicy>),
}

impl Policy {
    fn reset(&mut self, v: &SensorView<'_>) -> control::Result<()> {
        match self {
            Policy::State(p) => p.reset(v),
            Policy::Paper(p) => p.reset(v),
        }
    }
    fn command(&mut self, v: &SensorView<'_>) -> control::Result<Twist> {
        match self {
            Policy::State(p) => p.command(v),
            Policy::Paper(p) => p.command(v),
        }
    }
    /// The policy's internals of the last step, as CSV fields and as text.
    fn internals(&mut self) -> (String, String) {
        match self {
            Policy::State(p) => match p.last_step() {
                Some(s) => (
                    format!(
                        "{},{:.3},{},{:?}",
                        s.features
                            .iter()
                            .map(|f| format!("{f:.4}"))
                            .collect::<Vec<_>>()
                            .join(","),
                        s.support_d2,
                        s.gmr_mean
                            .map_or("nan,nan".into(), |m| format!("{:.4},{:.4}", m[0], m[1])),
                        s.fallback
                    ),
                    format!(
                        "feat {:.3?} d2 {:.1} gmr {:.3?} fb {:?}",
                        s.features, s.support_d2, s.gmr_mean, s.fallback
                    ),
                ),
                None => (String::new(), "stopped".into()),
            },
            Policy::Paper(p) => {
                let tau = p.tau();
                match p.last_step() {
                    Some(s) => (
                        format!(
                            "{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{}",
                            s.t_query,
                            s.x_hat[0],
                            s.x_hat[1],
                            s.x_star[0],
                            s.x_star[1],
                            s.heading_target,
                            s.obstacle_used
                        ),
                        format!(
                            "tau {tau:.2} tq {:.2} x̂ ({:.2},{:.2}) θ̂ {:.2} x* ({:.2},{:.2}) hd* {:.2} obst {}",
                            s.t_query,
                            s.x_hat[0],
                            s.x_hat[1],
                            s.theta_hat,
                            s.x_star[0],
                            s.x_star[1],
                            s.heading_target,
                            s.obstacle_used
                        ),
                    ),
                    None => (String::new(), "stopped".into()),
                }
            }
        }
    }
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 5 {
        eprintln!("usage: policy_trace MODEL MAP CASE RUNS state|paper [TRACE_DIR]");
        std::process::exit(2);
    }
    let model = PolicyModel::load(std::path::Path::new(&a[0])).expect("model");
    let map = load_map(&a[1]).expect("map");
    model.check_map(&map).expect("model of this map");
    let case = Case::from_name(&a[2]).expect("case");
    let runs: usize = a[3].parse().expect("runs");
    let which = a[4].as_str();
    let dir = a.get(5).map(std::path::PathBuf::from);
    if let Some(d) = &dir {
        std::fs::create_dir_all(d).expect("trace dir");
    }
    let suite = SuiteConfig {
        runs,
        ..SuiteConfig::default()
    };
    let first = std::env::var("FIRST")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0usize);
    let w = case.world_config(&suite.world_config(&WorldConfig::default()));
    if std::env::var("MEAN").is_ok() {
        // The paper policy's GMR mean path x̂(t) against the base map.
        let mut p = TrackingPolicy::new(model.clone(), PolicyConfig::for_world(&w)).unwrap();
        let d = p.end_time();
        let mut t = 0.0;
        while t <= d + 1e-9 {
            let x = p.expected_position(t).unwrap();
            let (what, dist, _) = nearest(&map, x);
            println!(
                "mean t {t:5.2} x̂ ({:.3},{:.3}) nearest {what} clear {:.3}",
                x[0],
                x[1],
                dist - w.robot.radius
            );
            t += 0.5;
        }
        return;
    }
    let spec = RobotSpec::from_world(&w);
    let fov_half = 0.5 * w.sensor.fov;
    for k in first..runs {
        let setup = setup_run(&map, case, k, &suite).expect("setup");
        let mut pol = match which {
            "state" => Policy::State(Box::new(
                StatePolicy::new(
                    model.state.clone().expect("state model"),
                    StateConfig::for_world(&w),
                )
                .unwrap(),
            )),
            "paper" => Policy::Paper(Box::new(
                TrackingPolicy::new(model.clone(), PolicyConfig::for_world(&w)).unwrap(),
            )),
            other => panic!("unknown policy {other}"),
        };
        let mut world = World::new(&setup.map, w).unwrap();
        let mut obs = world.reset(setup.start, setup.seed).unwrap();
        let goal = setup.map.goal;
        pol.reset(&SensorView::from_observation(&obs, goal, &spec))
            .unwrap();
        let mut csv = dir.as_ref().map(|d| {
            let f = std::fs::File::create(d.join(format!("{}_{which}_{k:03}.csv", case.name())))
                .unwrap();
            std::io::BufWriter::new(f)
        });
        let contacts0 = obs.contact_count;
        let mut first_contact: Option<String> = None;
        let mut contact_steps = 0usize;
        let mut min_clear = f64::INFINITY;
        let mut reached = false;
        let mut last_pose: Pose2;
        let mut last_text;
        loop {
            let view = SensorView::from_observation(&obs, goal, &spec);
            let cmd = pol.command(&view).unwrap();
            let (fields, text) = pol.internals();
            let p = obs.pose;
            let (what, d, q) = nearest(&setup.map, [p.x, p.y]);
            let clear = d - w.robot.radius;
            min_clear = min_clear.min(clear);
            let bearing = base::angle::wrap_angle((q[1] - p.y).atan2(q[0] - p.x) - p.theta);
            if let Some(f) = csv.as_mut() {
                writeln!(
                    f,
                    "{:.2},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{:.4},{:.3},{}",
                    obs.t,
                    p.x,
                    p.y,
                    p.theta,
                    obs.odom.pose.x,
                    obs.odom.pose.y,
                    obs.odom.pose.theta,
                    cmd.v,
                    cmd.omega,
                    obs.collided as u8,
                    what,
                    clear,
                    bearing,
                    fields
                )
                .unwrap();
            }
            if obs.collided {
                contact_steps += 1;
            }
            if obs.collided && first_contact.is_none() {
                let o = obs.odom.pose;
                first_contact = Some(format!(
                    "contact t {:.2} gt ({:.2},{:.2},{:.2}) odom ({:.2},{:.2},{:.2}) with {what} clear {clear:.3} bearing {:.0}° {} cmd ({:.3},{:.3}) | {text}",
                    obs.t,
                    p.x,
                    p.y,
                    p.theta,
                    o.x,
                    o.y,
                    o.theta,
                    bearing.to_degrees(),
                    if bearing.abs() <= fov_half {
                        "in-fov"
                    } else {
                        "OUT-of-fov"
                    },
                    cmd.v,
                    cmd.omega,
                ));
            }
            last_pose = p;
            last_text = text.clone();
            let dg = (goal[0] - p.x).hypot(goal[1] - p.y);
            if dg <= suite.limits.goal_tolerance_m
                && obs.odom.twist.v.abs() <= suite.limits.stop_speed_mps
            {
                reached = true;
                break;
            }
            if obs.t >= suite.limits.max_time_s - 1e-9 {
                break;
            }
            obs = world.step(cmd).unwrap();
        }
        let contacts = obs.contact_count - contacts0;
        let outcome = if contacts > 0 {
            "collided"
        } else if reached {
            "reached"
        } else {
            "timed_out"
        };
        println!(
            "run {k:3} start ({:.2},{:.2}) {outcome:<9} contacts {contacts} contact-steps {contact_steps} t {:.1} end ({:.2},{:.2}) minclear {min_clear:.3}",
            setup.start.x, setup.start.y, obs.t, last_pose.x, last_pose.y
        );
        if let Some(s) = first_contact {
            println!("        {s}");
        }
        if outcome == "timed_out" {
            println!("        last step: {last_text}");
        }
    }
}
