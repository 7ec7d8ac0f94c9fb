//! The evaluation suite: every case draws what docs/method.md §11 says, seeded and
//! reproducible; runs come back in run order; the report aggregates them.

use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{Controller, Outcome};
use control::eval::report::ControllerStats;
use control::eval::{Case, RunResult, SuiteConfig, run_case, run_seed, setup_run};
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
    for name in ["task1", "task2"] {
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

            let s = setup_run(&map, Case::GoalMoved, k, &c).unwrap();
            let d = (s.map.goal[0] - map.goal[0]).hypot(s.map.goal[1] - map.goal[1]);
            assert!(d <= 0.5 + 1e-12 && d > 0.0, "{name}: goal moved by {d}");
            assert_eq!(s.map.obstacles, map.obstacles);

            let s = setup_run(&map, Case::ObstacleMoved, k, &c).unwrap();
            let changed: Vec<usize> = (0..map.obstacles.len())
                .filter(|&i| s.map.obstacles[i] != map.obstacles[i])
                .collect();
            assert!(changed.len() <= 1, "{name}: more than one obstacle moved");
            for i in changed {
                let (Shape::Box(a), Shape::Box(b)) =
                    (&map.obstacles[i].shape, &s.map.obstacles[i].shape)
                else {
                    panic!("paper maps have boxes")
                };
                // Edges away from the walls move by the same vector, of length <= 0.2.
                for j in 0..4 {
                    assert!((a[j] - b[j]).abs() <= 0.2 + 1e-12);
                }
                for b in b {
                    assert!(*b >= 0.0 && *b <= map.size[0].max(map.size[1]));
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
    let err = run_case(
        &map,
        Case::InRegion,
        &cfg(0),
        &make,
        &WorldConfig::default(),
        None,
        &|| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("SuiteConfig.runs"), "{err}");
    let bad = SuiteConfig {
        goal_shift_m: f64::NAN,
        ..cfg(1)
    };
    let err = run_case(
        &map,
        Case::GoalMoved,
        &bad,
        &make,
        &WorldConfig::default(),
        None,
        &|| {},
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("goal_shift_m"), "{err}");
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
        assert!(r.success && r.collisions == 0 && r.final_goal_distance_m <= 0.15);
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
    let mean_len = runs.iter().map(|r| r.path_length_m).sum::<f64>() / 3.0;
    assert!((stats.path_length_m.unwrap() - mean_len).abs() < 1e-12);
    let worst = runs
        .iter()
        .map(|r| r.min_clearance_m)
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
        success,
        collisions,
        min_clearance_m: len / 10.0,
        path_length_m: len,
        time_s: 2.0 * len,
        final_goal_distance_m: 0.1,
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
    for name in ["task1", "task2"] {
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
