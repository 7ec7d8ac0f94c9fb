//! Perception against the simulator's ground truth.
//!
//! The perception only ever sees what a controller sees (the
//! [`SensorView`]: clock, odometry, scan); the tests compare what it
//! reports with the world's true obstacle positions. The odometry frame is
//! the world frame at reset, so the two are directly comparable (up to the
//! odometry's drift, which the slip tests leave in).

use control::controller::{RobotSpec, SensorView};
use control::perception::{Perception, PerceptionConfig};
use sim2d::moving::PathFollower;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Observation, Pose2, Twist};

/// An empty 7.5 m × 5 m room with `obstacles` (JSON) and `moving` (JSON).
fn room(obstacles: &str, moving: &str) -> Map {
    let json = format!(
        r#"{{ "name": "perception", "size": [7.5, 5.0], "obstacles": [{obstacles}],
             "goal": [6.5, 2.5],
             "start": {{ "x": [0.5, 1.0], "y": [2.0, 3.0], "theta": [0.0, 0.0] }},
             "moving": [{moving}] }}"#
    );
    Map::from_json(&json, "perception test").unwrap()
}

fn world_config(noise: bool, slip: f64) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.sensor.noise = noise;
    cfg.odom_slip = slip;
    cfg
}

/// Runs `steps` control steps of `cmd(t)`, feeding every view to a fresh
/// [`Perception`]; calls `on_scan(world, observation, perception)` after
/// each newly processed scan.
fn drive(
    map: &Map,
    cfg: WorldConfig,
    start: Pose2,
    seed: u64,
    steps: usize,
    cmd: impl Fn(f64) -> Twist,
    mut on_scan: impl FnMut(&World, &Observation, &Perception),
) {
    let spec = RobotSpec::from_world(&cfg);
    let mut world = World::new(map, cfg).unwrap();
    let obs = world.reset(start, seed).unwrap();
    let mut perception = Perception::new(PerceptionConfig::default()).unwrap();
    let view = SensorView::from_observation(&obs, map.goal, &spec);
    if perception.update(&view).unwrap() {
        on_scan(&world, &obs, &perception);
    }
    for _ in 0..steps {
        let obs = world.step(cmd(world.time())).unwrap();
        let view = SensorView::from_observation(&obs, map.goal, &spec);
        if perception.update(&view).unwrap() {
            on_scan(&world, &obs, &perception);
        }
    }
}

const MOVER_RADIUS: f64 = 0.15;

/// A 0.15 m circle crossing 2 m ahead of the robot's start, bottom to top,
/// at 0.3 m/s.
fn crossing_room() -> Map {
    room(
        "",
        r#"{ "shape": { "circle": [0.0, 0.0, 0.15] },
             "path": [[3.0, 0.6], [3.0, 4.4]], "speed": 0.3 }"#,
    )
}

/// Worst velocity error over every scan from 1 s after the tracking
/// started until the obstacle leaves the cone, for a robot doing `cmd`.
fn crossing_velocity_error(seed: u64, slip: f64, cmd: impl Fn(f64) -> Twist) -> (f64, usize) {
    let map = crossing_room();
    let start = Pose2 {
        x: 1.0,
        y: 2.5,
        theta: 0.0,
    };
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    let mut first_seen: Option<f64> = None;
    let path = PathFollower::new(&map.moving[0]);
    // The obstacle reaches the far end of its path (y = 4.4) at 12.7 s and
    // turns; it leaves the cone (y ≈ 3.6 + r at 2 m) at about 10.5 s.
    drive(
        &map,
        world_config(true, slip),
        start,
        seed,
        200,
        cmd,
        |world, obs, p| {
            // The truth at the scan's stamp (the observation's time is later).
            let t = obs.scan.stamp;
            let truth = path.position(t);
            let (a, b) = (path.position(t - 1e-3), path.position(t + 1e-3));
            let true_v = Some([(b[0] - a[0]) / 2e-3, (b[1] - a[1]) / 2e-3]);
            // The track nearest the true centre (the centroid of the visible
            // arc sits up to a radius nearer the sensor).
            let near = p
                .tracks()
                .iter()
                .filter(|tr| {
                    let q = tr.position();
                    (q[0] - truth[0]).hypot(q[1] - truth[1]) < 2.0 * MOVER_RADIUS
                })
                .min_by(|a, b| a.born().total_cmp(&b.born()));
            if near.is_some() && first_seen.is_none() {
                first_seen = Some(t);
            }
            // Wholly inside the cone, 2° from its edges, and 0.3 m short of
            // the range: a check where the sensor sees all of its near side.
            let robot = world.pose();
            let (dx, dy) = (truth[0] - robot.x, truth[1] - robot.y);
            let d = dx.hypot(dy);
            let bearing = base::angle::wrap_angle(dy.atan2(dx) - robot.theta);
            let half_fov = 0.5 * world.config().sensor.fov;
            let in_cone = bearing.abs() + (MOVER_RADIUS / d).asin() < half_fov - 2f64.to_radians()
                && d < world.config().sensor.range_max - 0.3
                && truth[1] < 4.0;
            if let (Some(tr), Some(v)) = (near, true_v) {
                if std::env::var("PDEBUG").is_ok() {
                    eprintln!(
                        "t {t:.2} truth {truth:?} v {v:?} track {} born {:.2} full {:?} pos {:?} vel {:?} sig {:.3} mov {} n {}",
                        tr.id(),
                        tr.born(),
                        tr.full_view_since(),
                        tr.position(),
                        tr.velocity(),
                        tr.speed_sigma(),
                        tr.moving(),
                        p.clusters().len()
                    );
                }
                let full = tr.full_view_since().is_some_and(|s| t - s >= 1.0);
                if full && in_cone {
                    let e = (tr.velocity()[0] - v[0]).hypot(tr.velocity()[1] - v[1]);
                    worst = worst.max(e);
                    checked += 1;
                    assert!(
                        tr.moving(),
                        "t = {t:.2}: a 0.3 m/s obstacle tracked for 1 s is moving"
                    );
                }
            } else if let Some(s) = first_seen {
                assert!(
                    !(in_cone && t - s > 1.0),
                    "t = {t:.2}: the obstacle is in view but no track is near it (truth {truth:?})"
                );
            }
        },
    );
    (worst, checked)
}

#[test]
fn crossing_velocity_within_5_cm_s_robot_still() {
    for seed in [1, 2] {
        let (worst, checked) = crossing_velocity_error(seed, 0.0, |_| Twist::default());
        // From 1 s after the first sight to y = 3.4: about 4 s of scans.
        assert!(checked >= 80, "seed {seed}: only {checked} scans checked");
        eprintln!(
            "robot still, seed {seed}: worst velocity error {worst:.6} m/s over {checked} scans"
        );
        assert!(worst < 0.05, "seed {seed}: velocity error {worst:.3} m/s");
    }
}

#[test]
fn crossing_velocity_within_5_cm_s_robot_driving_slowly() {
    // 0.1 m/s ahead with wheel slip: the odometry frame drifts a little.
    let (worst, checked) = crossing_velocity_error(3, 0.05, |_| Twist { v: 0.1, omega: 0.0 });
    assert!(checked >= 40, "only {checked} scans checked");
    eprintln!("robot driving: worst velocity error {worst:.6} m/s over {checked} scans");
    assert!(worst < 0.05, "velocity error {worst:.3} m/s");
}

/// When the moving obstacle has passed, the memory holds nothing where it
/// was: every remembered point lies on the obstacle's current outline or on
/// a wall.
#[test]
fn memory_forgets_where_the_moving_obstacle_was() {
    let map = crossing_room();
    let start = Pose2 {
        x: 1.0,
        y: 2.5,
        theta: 0.0,
    };
    let path = PathFollower::new(&map.moving[0]);
    let mut max_stale: f64 = 0.0;
    let mut remembered = 0;
    drive(
        &map,
        world_config(true, 0.0),
        start,
        5,
        240,
        |_| Twist::default(),
        |_, obs, p| {
            let c = path.position(obs.scan.stamp);
            let frame = p.last_frame().unwrap();
            let (hs, hc) = frame.heading.sin_cos();
            for m in p.memory().points() {
                // Only what the current scan covers can be checked: outside
                // the cone the memory keeps what the obstacle left behind,
                // by design, until the retention time.
                let (dx, dy) = (m.p[0] - frame.origin[0], m.p[1] - frame.origin[1]);
                let k = frame.beam_of(hc * dx + hs * dy, -hs * dx + hc * dy);
                let Some(k) = k.filter(|&k| k > 1 && k + 2 < frame.n_beams) else {
                    continue;
                };
                // Nor can a point in the shadow of a nearer return (the
                // obstacle hides where it was a moment ago).
                let r = dx.hypot(dy);
                if obs.scan.ranges[k - 1..=k + 1].iter().any(|&b| b < r - 0.1) {
                    continue;
                }
                let to_mover = ((m.p[0] - c[0]).hypot(m.p[1] - c[1]) - MOVER_RADIUS).max(0.0);
                let to_static = map.distance_to_obstacles(m.p);
                max_stale = max_stale.max(to_mover.min(to_static));
                remembered += 1;
            }
        },
    );
    assert!(
        remembered > 1000,
        "the mover was seen ({remembered} point-scans)"
    );
    // A point on the back of the receding circle stays until the surface
    // behind it is the clearing margin farther: 4 cm + 4.5e-3 · r², 5.8 cm
    // at the 2 m range here, plus the 1.5 cm the obstacle moves between
    // two scans.
    eprintln!("moving obstacle: worst stale point {max_stale:.4} m");
    assert!(
        max_stale < 0.075,
        "a remembered point {max_stale:.3} m from anything"
    );
}

/// A static box passed by a robot with wheel slip and range noise is never
/// called moving, nor is anything else in a static room.
#[test]
fn static_box_never_moving() {
    let map = room(r#"{ "box": [3.0, 3.0, 3.5, 3.5] }"#, "");
    let mut box_tracked = 0;
    let mut fastest: f64 = 0.0;
    let mut closest_call = f64::NEG_INFINITY;
    for (seed, omega) in [(11, 0.0), (12, 0.0), (13, 0.08), (14, -0.04)] {
        let start = Pose2 {
            x: 0.5,
            y: 2.2,
            theta: 0.0,
        };
        let cmd = move |_| Twist { v: 0.3, omega };
        drive(
            &map,
            world_config(true, 0.05),
            start,
            seed,
            200,
            cmd,
            |_, obs, p| {
                for tr in p.tracks() {
                    assert!(
                        !tr.moving(),
                        "seed {seed}, t = {:.2}: track {} at {:?} called moving at {:.3} m/s (σ {:.3})",
                        obs.t,
                        tr.id(),
                        tr.position(),
                        tr.speed(),
                        tr.speed_sigma()
                    );
                    let q = tr.position();
                    if tr.confirmed() && (q[0] - 3.25).hypot(q[1] - 3.25) < 0.5 {
                        box_tracked += 1;
                        fastest = fastest.max(tr.speed());
                        if tr.full_view_since().is_some() {
                            closest_call = closest_call.max(tr.speed() - 2.0 * tr.speed_sigma());
                        }
                    }
                }
            },
        );
    }
    eprintln!(
        "static box: {box_tracked} track-scans, fastest estimate {fastest:.3} m/s, largest speed − 2σ {closest_call:.3} m/s (moving above 0.1)"
    );
    assert!(
        box_tracked > 100,
        "the box was tracked ({box_tracked} track-scans)"
    );
}

/// Turning in place 90° away from a wall: the wall stays in the memory, on
/// the true wall, for the retention time, and is gone after it.
#[test]
fn memory_after_turning_away_from_a_wall() {
    // A 3 m wall 1.5 m ahead.
    let map = room(r#"{ "box": [2.5, 1.0, 2.7, 4.0] }"#, "");
    let wall = sim2d::map::Shape::Box([2.5, 1.0, 2.7, 4.0]);
    let start = Pose2 {
        x: 1.0,
        y: 2.5,
        theta: 0.0,
    };
    let retention = PerceptionConfig::default().memory.retention;
    // Still for 1 s, a quarter turn at 1 rad/s, then still.
    let turn_end = 1.0 + std::f64::consts::FRAC_PI_2;
    let cmd = move |t: f64| Twist {
        v: 0.0,
        omega: if (1.0..turn_end).contains(&t) {
            1.0
        } else {
            0.0
        },
    };
    let mut on_wall_before = 0;
    let mut after_turn: Vec<(f64, usize)> = Vec::new();
    let mut last_seen = 0.0;
    let mut worst: f64 = 0.0;
    drive(
        &map,
        world_config(true, 0.05),
        start,
        21,
        140,
        cmd,
        |_, obs, p| {
            let t = obs.scan.stamp;
            let near_wall: Vec<_> = p
                .memory()
                .points()
                .iter()
                .filter(|m| wall.distance(m.p) < 0.3)
                .collect();
            for m in &near_wall {
                worst = worst.max(wall.distance(m.p));
            }
            // Seen by this very scan.
            if near_wall.iter().any(|m| m.t == t) {
                last_seen = t;
            }
            if t < 1.0 {
                on_wall_before = near_wall.len();
            } else if t > turn_end + 0.1 {
                after_turn.push((t, near_wall.len()));
            }
        },
    );
    assert!(
        on_wall_before > 40,
        "the wall was seen: {on_wall_before} points"
    );
    assert!(
        last_seen < turn_end,
        "the wall left the cone during the turn ({last_seen:.2} s)"
    );
    eprintln!(
        "wall: {on_wall_before} points before the turn, {} right after, worst {worst:.4} m off, last seen {last_seen:.2} s",
        after_turn[0].1
    );
    assert!(worst < 0.04, "a wall point {worst:.3} m off the wall");
    // Right after the turn nearly all of it is still there; after the
    // retention time none of it.
    let (_, just_after) = after_turn[0];
    assert!(
        just_after * 10 >= on_wall_before * 8,
        "{just_after} of {on_wall_before} wall points left after the turn"
    );
    for &(t, n) in &after_turn {
        if t < last_seen + retention - 0.05 {
            assert!(n > 0, "t = {t:.2}: the wall was forgotten early");
        } else if t > last_seen + retention + 0.05 {
            assert_eq!(
                n, 0,
                "t = {t:.2}: the wall is remembered past the retention time"
            );
        }
    }
    assert!(after_turn.last().unwrap().0 > last_seen + retention + 0.1);
}

/// Same inputs, same perception: two runs agree bit for bit.
#[test]
fn deterministic() {
    let map = crossing_room();
    let start = Pose2 {
        x: 1.0,
        y: 2.5,
        theta: 0.0,
    };
    let run = || {
        let mut log: Vec<u64> = Vec::new();
        drive(
            &map,
            world_config(true, 0.05),
            start,
            7,
            120,
            |_| Twist { v: 0.1, omega: 0.1 },
            |_, _, p| {
                for m in p.memory().points() {
                    log.extend([m.p[0].to_bits(), m.p[1].to_bits()]);
                }
                for tr in p.tracks() {
                    log.extend([
                        tr.id(),
                        tr.velocity()[0].to_bits(),
                        tr.velocity()[1].to_bits(),
                    ]);
                }
            },
        );
        log
    };
    let a = run();
    assert!(!a.is_empty());
    assert_eq!(a, run());
}
