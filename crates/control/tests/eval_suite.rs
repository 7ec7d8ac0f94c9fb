//! The evaluation suite: every case draws what docs/method.md §11 says, seeded and
//! reproducible; runs come back in run order; the report aggregates them.

use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{Controller, Outcome};
use control::eval::report::ControllerStats;
use control::eval::{Case, RunMetrics, RunResult, SuiteConfig, run_case, run_seed, setup_run};
use sim2d::Map;
use sim2d::map::Shape;
use sim2d::world::WorldConfig;

fn cfg(runs: usize) -> SuiteConfig {
    SuiteConfig {
        runs,
        ..SuiteConfig::default()
    }
}

#[test]
fn setups_are_reproducible_and_seeds_distinct() {
    let map = Map::builtin("task1").unwrap();
    let c = cfg(20);
    let mut seeds = std::collections::HashSet::new();
    for case in Case::ALL {
        for k in 0..20 {
            let a = setup_run(&map, case, k, &c).unwrap();
            let b = setup_run(&map, case, k, &c).unwrap();
            assert_eq!(a, b, "{case:?} run {k} is not reproducible");
            assert!(seeds.insert(a.seed), "seed of {case:?} run {k} repeats");
        }
    }
    assert_ne!(
        run_seed(0, Case::InRegion, 0),
        run_seed(1, Case::InRegion, 0)
    );
}

#[test]
fn each_case_changes_what_it_says() {
    for name in Map::BUILTIN {
        let map = Map::builtin(name).unwrap();
        let c = cfg(40);
        let r = map.start;
        for k in 0..40 {
            let s = setup_run(&map, Case::InRegion, k, &c).unwrap();
            assert_eq!(s.map, map);
            assert!(s.start.x >= r.x[0] && s.start.x <= r.x[1]);
            assert!(s.start.y >= r.y[0] && s.start.y <= r.y[1]);
            assert!(map.distance_to_obstacles([s.start.x, s.start.y]) >= c.min_clearance_m);

            let s = setup_run(&map, Case::BeyondRegion, k, &c).unwrap();
            let inside = s.start.x >= r.x[0]
                && s.start.x <= r.x[1]
                && s.start.y >= r.y[0]
                && s.start.y <= r.y[1];
            assert!(
                !inside,
                "{name}: beyond-region start {:?} is inside the region",
                s.start
            );
            assert!(s.start.x >= r.x[0] - 0.5 && s.start.x <= r.x[1] + 0.5);
            assert!(s.start.y >= r.y[0] - 0.5 && s.start.y <= r.y[1] + 0.5);
            assert!(map.distance_to_obstacles([s.start.x, s.start.y]) >= c.min_clearance_m);

            for (case, r) in [(Case::GoalMoved05, 0.5), (Case::GoalMoved10, 1.0)] {
                let s = setup_run(&map, case, k, &c).unwrap();
                let d = (s.map.goal[0] - map.goal[0]).hypot(s.map.goal[1] - map.goal[1]);
                assert!(d <= r + 1e-12 && d > 0.0, "{name}: goal moved by {d}");
                assert_eq!(s.map.obstacles, map.obstacles);
            }

            for (case, r) in [(Case::ObstacleMoved02, 0.2), (Case::ObstacleMoved04, 0.4)] {
                let s = setup_run(&map, case, k, &c).unwrap();
                let changed: Vec<usize> = (0..map.obstacles.len())
                    .filter(|&i| s.map.obstacles[i] != map.obstacles[i])
                    .collect();
                assert!(changed.len() <= 1, "{name}: more than one obstacle moved");
                for i in changed {
                    match (&map.obstacles[i].shape, &s.map.obstacles[i].shape) {
                        (Shape::Box(a), Shape::Box(b)) => {
                            // Edges away from the walls move by the same vector, of length <= r.
                            for j in 0..4 {
                                assert!((a[j] - b[j]).abs() <= r + 1e-12);
                            }
                            for b in b {
                                assert!(*b >= 0.0 && *b <= map.size[0].max(map.size[1]));
                            }
                        }
                        (Shape::Circle(a), Shape::Circle(b)) => {
                            let d = (a[0] - b[0]).hypot(a[1] - b[1]);
                            assert!(d <= r + 1e-12 && a[2] == b[2], "{name}: {a:?} → {b:?}");
                        }
                        other => panic!("{name}: unexpected shapes {other:?}"),
                    }
                }
            }

            let s = setup_run(&map, Case::MovingObstacle, k, &c).unwrap();
            assert_eq!(s.map.moving.len(), 1);
            s.map.validate().unwrap();
        }
    }
}

#[test]
fn bad_suite_config_is_refused() {
    let map = Map::builtin("task1").unwrap();
    let make = || -> control::Result<Box<dyn Controller>> {
        Ok(Box::new(Demonstrator::new(DemonstratorConfig::default())?))
    };
    let refusal = |case: Case, c: &SuiteConfig| {
        run_case(&map, case, c, &make, &WorldConfig::default(), None, &|| {})
            .unwrap_err()
            .to_string()
    };
    let err = refusal(Case::InRegion, &cfg(0));
    assert!(err.contains("SuiteConfig.runs"), "{err}");
    let bad = SuiteConfig {
        odom_slip_sigma: f64::NAN,
        ..cfg(1)
    };
    let err = refusal(Case::GoalMoved05, &bad);
    assert!(err.contains("odom_slip_sigma"), "{err}");
}

/// The case names are the issues' spellings, and `from_name` inverts `name`.
#[test]
fn case_names_carry_the_radius() {
    let names: Vec<&str> = Case::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(
        names,
        [
            "in_region",
            "beyond_region",
            "goal_moved_0.5",
            "goal_moved_1.0",
            "obstacle_moved_0.2",
            "obstacle_moved_0.4",
            "moving_obstacle",
            "moving_crossing",
            "moving_head_on",
            "moving_two",
            "moving_from_behind",
            "fault_scan_dropout",
            "fault_corrupt_beams",
            "fault_noise_3x",
            "fault_odom_slip",
            "fault_odom_jump",
            "fault_latency",
            "fault_weak_wheel"
        ]
    );
    for c in Case::ALL {
        assert_eq!(Case::from_name(c.name()), Some(c));
        assert_eq!(serde_json::to_value(c).unwrap(), c.name());
        // The radius in the name is the radius drawn from.
        if let Some(r) = c.goal_shift_m().or(c.obstacle_shift_m()) {
            assert!(c.name().ends_with(&format!("_{r:.1}")), "{}", c.name());
        }
    }
}

/// The five cases the suite had before the far radii keep their run seeds
/// (pinned: SplitMix64 of (seed, case index 0–4, k) as before), so with the
/// noise off their runs are the earlier ones.
#[test]
fn the_earlier_cases_keep_their_run_seeds() {
    let pinned = [
        (
            Case::InRegion,
            16_178_484_376_802_897_029_u64,
            9_970_556_543_843_833_644_u64,
        ),
        (
            Case::BeyondRegion,
            11_234_454_164_906_749_704,
            14_104_689_926_950_118_620,
        ),
        (
            Case::GoalMoved05,
            2_011_027_284_797_746_806,
            1_878_395_130_706_920_939,
        ),
        (
            Case::ObstacleMoved02,
            3_430_495_354_295_402_984,
            14_416_019_924_602_531_548,
        ),
        (
            Case::MovingObstacle,
            3_765_821_938_774_549_236,
            7_109_806_894_300_360_742,
        ),
    ];
    for (case, s00, s73) in pinned {
        assert_eq!(run_seed(0, case, 0), s00, "{case:?}");
        assert_eq!(run_seed(7, case, 3), s73, "{case:?}");
    }
}

/// Noise and slip are on by default and recorded; `noise_free` gives exactly
/// the default (noise-free) world, so its runs equal the runs made with
/// `WorldConfig::default()`. The noisy world's scans and odometry differ
/// from the exact ones (the map-aware demonstrator, which localises by the
/// ground truth, still succeeds: its path does not change with the noise).
#[test]
fn noise_is_on_by_default_and_noise_free_reproduces_the_exact_runs() {
    let c = cfg(2);
    assert!(c.sensor_noise.is_on() && c.odom_slip_sigma > 0.0);
    let base = WorldConfig::default();
    let noisy = c.world_config(&base);
    assert!(noisy.sensor.noise && noisy.odom_slip == c.odom_slip_sigma);
    let quiet = c.noise_free();
    assert_eq!(quiet.world_config(&base), base);
    let v = serde_json::to_value(c).unwrap();
    assert_eq!(v["sensor_noise"]["model"], "kinect_quadratic");
    assert_eq!(v["sensor_noise"]["coeff"], 1.5e-3);
    assert_eq!(v["odom_slip_sigma"], c.odom_slip_sigma);

    let map = Map::builtin("task1").unwrap();
    let make = || -> control::Result<Box<dyn Controller>> {
        Ok(Box::new(Demonstrator::new(DemonstratorConfig::default())?))
    };
    let run = |suite: &SuiteConfig, world: &WorldConfig| {
        run_case(&map, Case::GoalMoved05, suite, &make, world, None, &|| {}).unwrap()
    };
    let exact = run(&quiet, &base);
    let reproduced = run(&quiet, &quiet.world_config(&base));
    let with_noise = run(&c, &noisy);
    for k in 0..2 {
        assert_eq!(exact[k].path, reproduced[k].path, "run {k}");
        assert_eq!(exact[k].cmds, reproduced[k].cmds, "run {k}");
        assert_eq!(exact[k].setup, with_noise[k].setup, "run {k}");
        assert!(
            with_noise[k].metrics.success,
            "run {k}: {:?}",
            with_noise[k].outcome
        );
    }
}

#[test]
fn demonstrator_runs_come_back_in_order_and_succeed() {
    let map = Map::builtin("task1").unwrap();
    let c = cfg(3);
    let make = || -> control::Result<Box<dyn Controller>> {
        Ok(Box::new(Demonstrator::new(DemonstratorConfig::default())?))
    };
    let count = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let dir = tempfile::tempdir().unwrap();
    let rec = control::eval::RecordTo {
        dir: dir.path().to_path_buf(),
    };
    let runs = run_case(
        &map,
        Case::InRegion,
        &c,
        &make,
        &WorldConfig::default(),
        Some(&rec),
        &tick,
    )
    .unwrap();
    assert_eq!(count.into_inner(), 3);
    for (k, r) in runs.iter().enumerate() {
        assert_eq!(r.setup.index, k);
        assert_eq!(r.outcome, Some(Outcome::Reached), "run {k}: {r:?}");
        assert!(
            r.metrics.success
                && r.metrics.collisions == 0
                && r.metrics.final_goal_distance_m <= 0.15
        );
        let file = dir.path().join(r.file.as_ref().unwrap());
        assert!(
            std::fs::metadata(&file).unwrap().len() > 1000,
            "{}",
            file.display()
        );
    }
    let stats = ControllerStats::from_runs("demonstrator", &runs);
    assert_eq!((stats.runs, stats.successes, stats.collisions), (3, 3, 0));
    assert_eq!(stats.success_rate, 1.0);
    let mean_len = runs.iter().map(|r| r.metrics.path_length_m).sum::<f64>() / 3.0;
    assert!((stats.path_length_m.unwrap() - mean_len).abs() < 1e-12);
    let worst = runs
        .iter()
        .map(|r| r.metrics.min_clearance_m)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(stats.worst_clearance_m, Some(worst));
    // The same run again, alone, gives the same result bit for bit.
    let again = run_case(
        &map,
        Case::InRegion,
        &cfg(1),
        &make,
        &WorldConfig::default(),
        None,
        &|| {},
    )
    .unwrap();
    assert_eq!(again[0].path, runs[0].path);
}

fn fake(outcome: Option<Outcome>, success: bool, collisions: u64, len: f64) -> RunResult {
    let map = Map::builtin("task1").unwrap();
    let setup = setup_run(&map, Case::InRegion, 0, &cfg(1)).unwrap();
    RunResult {
        setup,
        controller: "x".into(),
        outcome,
        error: outcome.is_none().then(|| "no path".to_string()),
        metrics: RunMetrics {
            success,
            collisions,
            min_clearance_m: len / 10.0,
            path_length_m: len,
            time_s: 2.0 * len,
            final_goal_distance_m: 0.1,
        },
        path: vec![],
        cmds: vec![],
        file: None,
    }
}

#[test]
fn stats_count_outcomes_and_average_successes_only() {
    let runs = vec![
        fake(Some(Outcome::Reached), true, 0, 6.0),
        fake(Some(Outcome::Reached), true, 0, 8.0),
        fake(Some(Outcome::Collided), false, 3, 5.0),
        fake(Some(Outcome::TimedOut), false, 0, 1.0),
        fake(None, false, 0, 0.0),
    ];
    let s = ControllerStats::from_runs("x", &runs);
    assert_eq!(
        (
            s.runs,
            s.successes,
            s.collisions,
            s.contacts,
            s.timeouts,
            s.refused
        ),
        (5, 2, 1, 3, 1, 1)
    );
    assert!((s.success_rate - 0.4).abs() < 1e-15);
    assert_eq!(s.path_length_m, Some(7.0));
    assert_eq!(s.time_s, Some(14.0));
    // Clearance over the runs that ran: (0.6 + 0.8 + 0.5 + 0.1) / 4.
    assert!((s.min_clearance_m.unwrap() - 0.5).abs() < 1e-12);
    let none = ControllerStats::from_runs("x", &[fake(Some(Outcome::TimedOut), false, 0, 1.0)]);
    assert_eq!(none.path_length_m, None);
    assert_eq!(none.time_s, None);
}

#[test]
fn the_moving_obstacle_crosses_the_nominal_path() {
    use control::demonstrator::grid::OccupancyGrid;
    use control::demonstrator::planner::plan;
    for name in Map::BUILTIN {
        let map = Map::builtin(name).unwrap();
        let c = cfg(1);
        let m = control::eval::cases::crossing_obstacle(&map, &c, 0.25).unwrap();
        assert_eq!(m.path.len(), 3);
        assert_eq!(m.speed, c.moving_speed_mps);
        // The track's two ends lie on opposite sides of the nominal path.
        let d = DemonstratorConfig::default();
        let grid = OccupancyGrid::from_map(&map, &d.grid).unwrap();
        let s = map.start_centre();
        let path = plan(&grid, [s.x, s.y], map.goal, &d.planner).unwrap();
        let (e0, e1) = (m.path[2], m.path[1]);
        let t = [e1[0] - e0[0], e1[1] - e0[1]];
        let len = t[0].hypot(t[1]);
        assert!(len > 1.0, "{name}: track only {len} m long");
        // The plan passes through the track.
        let closest = path
            .points()
            .iter()
            .map(|p| control::eval::tracking_experiment::distance_to_polyline(*p, &[e0, e1]))
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest < 0.03,
            "{name}: the plan passes {closest} m from the track"
        );
        // Phase 0.25 starts half-way along e0 → e1.
        assert!((m.path[0][0] - 0.5 * (e0[0] + e1[0])).abs() < 1e-12);
    }
}

/// The seeded dynamic cases: each run draws its own tracks, phases and
/// speeds (within the configured range), the worlds accept the start, the
/// obstacles stay off the static geometry, and each case puts its
/// obstacles where it says (across the path, along it, two of them, or
/// out of the shadow of a static obstacle).
#[test]
fn the_seeded_dynamic_cases_draw_what_they_say() {
    use control::demonstrator::grid::OccupancyGrid;
    use control::demonstrator::planner::plan;
    use control::eval::tracking_experiment::distance_to_polyline;
    let dyn_cases = [
        Case::MovingCrossing,
        Case::MovingHeadOn,
        Case::MovingTwo,
        Case::MovingFromBehind,
    ];
    for name in Map::BUILTIN {
        let map = Map::builtin(name).unwrap();
        let c = cfg(12);
        let d = DemonstratorConfig::default();
        let grid = OccupancyGrid::from_map(&map, &d.grid).unwrap();
        let sc = map.start_centre();
        let path = plan(&grid, [sc.x, sc.y], map.goal, &d.planner).unwrap();
        for case in dyn_cases {
            assert!(case.is_dynamic());
            let mut speeds = std::collections::BTreeSet::new();
            for k in 0..12 {
                let s = setup_run(&map, case, k, &c)
                    .unwrap_or_else(|e| panic!("{name} {case:?} {k}: {e}"));
                let want = if case == Case::MovingTwo { 2 } else { 1 };
                assert_eq!(s.map.moving.len(), want, "{name} {case:?} {k}");
                // The world takes the start with the obstacles where they begin.
                let mut w = sim2d::world::World::new(&s.map, WorldConfig::default()).unwrap();
                w.reset(s.start, s.seed).unwrap();
                for m in &s.map.moving {
                    assert!(m.speed >= c.dynamic_speed_mps[0] && m.speed <= c.dynamic_speed_mps[1]);
                    speeds.insert(m.speed.to_bits());
                    for p in &m.path {
                        assert!(
                            map.distance_to_obstacles(*p) >= c.moving_radius_m + 0.049,
                            "{name} {case:?} {k}: waypoint {p:?} grazes the geometry"
                        );
                    }
                    // The track meets the nominal path.
                    let mut closed = m.path.clone();
                    closed.push(m.path[0]);
                    let closest = path
                        .points()
                        .iter()
                        .map(|p| distance_to_polyline(*p, &closed))
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        closest < 0.06,
                        "{name} {case:?} {k}: {closest} m off the path"
                    );
                }
                if case == Case::MovingHeadOn {
                    // Along the path: every waypoint is on it.
                    for p in &s.map.moving[0].path {
                        let off = distance_to_polyline(*p, path.points());
                        assert!(off < 0.02, "{name} head-on waypoint {off} m off the path");
                    }
                }
                if case == Case::MovingFromBehind {
                    // One end of the track is beside a static obstacle.
                    let m = &s.map.moving[0];
                    let near = |p: [f64; 2]| {
                        map.obstacles
                            .iter()
                            .map(|o| o.shape.distance(p))
                            .fold(f64::INFINITY, f64::min)
                    };
                    let ends = m
                        .path
                        .iter()
                        .map(|p| near(*p))
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        ends < c.moving_radius_m + 0.07,
                        "{name}: nearest end {ends} m off the obstacle"
                    );
                }
            }
            assert!(
                speeds.len() > 5,
                "{name} {case:?}: speeds not drawn per run"
            );
        }
    }
}
