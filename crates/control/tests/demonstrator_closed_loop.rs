//! The demonstrator in closed loop in sim2d: the paper maps from many random
//! starts, determinism, a moving obstacle, and bad input.

use control::ControlError;
use control::controller::{Localisation, MapAwareController, RobotSpec, SensorView};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{Episode, EpisodeLimits, Outcome, run_episode};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim2d::map::{MovingObstacle, Shape};
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Pose2};

fn run_from(map: &Map, start: Pose2, seed: u64) -> Episode {
    let cfg = WorldConfig::default();
    let mut world = World::new(map, cfg).unwrap();
    let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
    run_episode(
        &mut world,
        &mut d,
        start,
        seed,
        EpisodeLimits::default(),
        None,
    )
    .unwrap()
}

/// Runs `n` seeded random starts of `map`; returns the episodes.
fn random_starts(map: &Map, n: u64) -> Vec<Episode> {
    (0..n)
        .into_par_iter()
        .map(|k| {
            let cfg = WorldConfig::default();
            let mut world = World::new(map, cfg).unwrap();
            let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + k);
            let start = map.sample_start(&mut rng);
            run_episode(&mut world, &mut d, start, k, EpisodeLimits::default(), None).unwrap()
        })
        .collect()
}

fn check_all_reached(map: &Map, eps: &[Episode]) {
    for (k, ep) in eps.iter().enumerate() {
        assert_eq!(
            ep.outcome,
            Outcome::Reached,
            "{} start {k} {:?}: {:?} after {:.1} s, {} contacts, {:.3} m from the goal, min clearance {:.3}",
            map.name,
            ep.start,
            ep.outcome,
            ep.time_s,
            ep.collisions,
            ep.final_goal_distance_m,
            ep.min_clearance_m
        );
        assert_eq!(ep.collisions, 0);
        assert!(ep.final_goal_distance_m <= 0.10);
        assert!(ep.min_clearance_m > 0.0);
    }
}

/// The demonstrator's contract: 100 random starts in the map's start region, every one
/// within 0.10 m of the goal and without a single contact.
fn hundred_random_starts(name: &str) {
    let map = Map::builtin(name).unwrap();
    let eps = random_starts(&map, 100);
    check_all_reached(&map, &eps);
    let worst = eps
        .iter()
        .map(|e| e.min_clearance_m)
        .fold(f64::INFINITY, f64::min);
    let longest = eps.iter().map(|e| e.time_s).fold(0.0, f64::max);
    let farthest = eps
        .iter()
        .map(|e| e.final_goal_distance_m)
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: 100/100 reached, 0 contacts, worst clearance {worst:.3} m, farthest stop {farthest:.3} m from the goal, longest {longest:.1} s"
    );
}

#[test]
fn task1_hundred_random_starts_reach_the_goal_without_contact() {
    hundred_random_starts("task1");
}

#[test]
fn task2_hundred_random_starts_reach_the_goal_without_contact() {
    hundred_random_starts("task2");
}

#[test]
fn demonstrations_are_smooth_and_within_the_robot_limits() {
    let map = Map::builtin("task1").unwrap();
    let ep = run_from(
        &map,
        Pose2 {
            x: 1.0,
            y: 3.8,
            theta: 0.0,
        },
        3,
    );
    assert_eq!(ep.outcome, Outcome::Reached);
    let cfg = WorldConfig::default();
    let dt = 1.0 / cfg.control_hz;
    for w in ep.cmds.windows(2) {
        assert!(w[1].v >= 0.0 && w[1].v <= cfg.robot.max_v + 1e-12);
        assert!(w[1].omega.abs() <= cfg.robot.max_omega + 1e-12);
        assert!((w[1].v - w[0].v).abs() <= cfg.robot.max_accel * dt + 1e-9);
        assert!((w[1].omega - w[0].omega).abs() <= cfg.robot.max_alpha * dt + 1e-9);
    }
    // It goes round the obstacle's free end (below y = 1.1) and keeps more than
    // half its margin from everything.
    assert!(ep.poses.iter().any(|p| p.x > 3.5 && p.x < 4.1 && p.y < 1.1));
    assert!(
        ep.min_clearance_m > 0.05,
        "min clearance {}",
        ep.min_clearance_m
    );
    // Not far from the path's length: no wandering.
    let straight = (map.goal[0] - 1.0_f64).hypot(map.goal[1] - 3.8);
    assert!(
        ep.path_length_m < 2.0 * straight,
        "path {} m",
        ep.path_length_m
    );
}

#[test]
fn same_seed_same_episode() {
    let map = Map::builtin("task2").unwrap();
    let start = Pose2 {
        x: 1.2,
        y: 2.7,
        theta: 0.0,
    };
    let a = run_from(&map, start, 7);
    let b = run_from(&map, start, 7);
    assert_eq!(a, b);
}

#[test]
fn waits_for_a_moving_obstacle_crossing_its_way_and_then_goes_on() {
    let mut map = Map::builtin("task1").unwrap();
    // A 0.3 m box shuttling at 0.1 m/s across the stretch from the gap to the
    // goal, perpendicular to it, timed so that it blocks the robot.
    map.moving.push(MovingObstacle {
        shape: Shape::Box([-0.15, -0.15, 0.15, 0.15]),
        path: vec![[4.37, 2.16], [6.03, 1.04]],
        speed: 0.1,
    });
    let start = Pose2 {
        x: 1.5,
        y: 3.0,
        theta: 0.0,
    };
    let cfg = WorldConfig::default();
    let mut world = World::new(&map, cfg).unwrap();
    let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
    let limits = EpisodeLimits {
        max_time_s: 90.0,
        ..Default::default()
    };
    let ep = run_episode(&mut world, &mut d, start, 0, limits, None).unwrap();
    assert_eq!(
        ep.outcome,
        Outcome::Reached,
        "{:.3} m from the goal",
        ep.final_goal_distance_m
    );
    assert_eq!(ep.collisions, 0);
    // It waited: a stretch of standstill after the start's turn and before the goal.
    let n = ep.cmds.len();
    let waiting = ep.cmds[40..n - 10]
        .iter()
        .filter(|c| c.v.abs() < 0.01)
        .count();
    assert!(waiting >= 10, "waited {waiting} steps");
    // And the clearance counts the moving box: less than the static-only runs' 0.27 m.
    assert!(
        ep.min_clearance_m > 0.0 && ep.min_clearance_m < 0.25,
        "{}",
        ep.min_clearance_m
    );
}

#[test]
fn a_start_inside_an_obstacle_or_its_margin_is_a_clear_error() {
    let map = Map::builtin("task1").unwrap();
    let cfg = WorldConfig::default();
    let mut world = World::new(&map, cfg).unwrap();
    let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
    // 0.22 m from the obstacle's left face: the body fits, the margin does not.
    let start = Pose2 {
        x: 3.28,
        y: 3.0,
        theta: 0.0,
    };
    let e = run_episode(&mut world, &mut d, start, 0, EpisodeLimits::default(), None).unwrap_err();
    assert!(
        matches!(e, ControlError::Blocked { which: "start", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("inflation band"), "{e}");
    let bad = EpisodeLimits {
        goal_tolerance_m: f64::NAN,
        ..Default::default()
    };
    let e = run_episode(
        &mut world,
        &mut d,
        Pose2 {
            x: 1.0,
            y: 3.0,
            theta: 0.0,
        },
        0,
        bad,
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("goal_tolerance_m"), "{e}");
    // Not reset: a command is an error, not a panic.
    let mut fresh = Demonstrator::new(DemonstratorConfig::default()).unwrap();
    let obs = world.observation().clone();
    let spec = RobotSpec::from_world(&cfg);
    let view = SensorView::from_observation(&obs, map.goal, &spec);
    assert!(matches!(
        fresh.command(&view, &Localisation::ground_truth(&obs)),
        Err(ControlError::NotReset(_))
    ));
}

#[test]
fn with_escape_band_it_starts_inside_the_margin_and_still_reaches_cleanly() {
    let map = Map::builtin("task2").unwrap();
    let cfg = WorldConfig::default();
    let mut dc = DemonstratorConfig::for_world(&cfg);
    dc.planner.escape_band = true;
    let mut world = World::new(&map, cfg).unwrap();
    let mut d = Demonstrator::new(dc).unwrap();
    // 0.23 m from the first box's left face; 0.22 m from the left wall.
    for start in [
        Pose2 {
            x: 2.47,
            y: 3.0,
            theta: 0.0,
        },
        Pose2 {
            x: 0.22,
            y: 2.0,
            theta: 0.0,
        },
    ] {
        let ep = run_episode(&mut world, &mut d, start, 0, EpisodeLimits::default(), None).unwrap();
        assert_eq!(
            ep.outcome,
            Outcome::Reached,
            "{start:?}: {:.3} m",
            ep.final_goal_distance_m
        );
        assert_eq!(ep.collisions, 0);
    }
}
