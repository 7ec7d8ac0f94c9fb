//! `run_episode`'s rules with simple controllers: collisions are counted and
//! do not stop the run, time-outs, clearance, bad commands, and recording.

use control::ControlError;
use control::controller::ConstantCommand;
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use sim2d::map::Map;
use sim2d::record::Recorder;
use sim2d::world::{World, WorldConfig};
use sim2d::{Pose2, Twist};

fn world(map: &Map) -> World {
    World::new(map, WorldConfig::default()).unwrap()
}

#[test]
fn a_collision_is_counted_and_the_run_goes_on_to_the_time_limit() {
    let map = Map::builtin("task1").unwrap();
    let mut w = world(&map);
    let mut c = ConstantCommand(Twist { v: 0.5, omega: 0.0 });
    let limits = EpisodeLimits {
        max_time_s: 10.0,
        ..Default::default()
    };
    let start = Pose2 {
        x: 1.0,
        y: 3.0,
        theta: 0.0,
    };
    let ep = run_episode(&mut w, &mut c, start, 0, limits, None).unwrap();
    assert_eq!(ep.outcome, Outcome::Collided);
    assert!(!ep.reached);
    assert!(ep.collisions > 0);
    assert!(
        (ep.time_s - 10.0).abs() < 1e-9,
        "ran to the limit: {}",
        ep.time_s
    );
    assert_eq!(ep.t.len(), 201);
    // It pressed against the obstacle's face at x = 3.5.
    assert!(ep.min_clearance_m < 0.01, "{}", ep.min_clearance_m);
    assert_eq!(ep.controller, "constant");
}

#[test]
fn standing_still_times_out_with_exact_clearance() {
    let map = Map::builtin("task1").unwrap();
    let mut w = world(&map);
    let mut c = ConstantCommand(Twist::default());
    let limits = EpisodeLimits {
        max_time_s: 2.0,
        ..Default::default()
    };
    let start = Pose2 {
        x: 1.0,
        y: 4.0,
        theta: 0.0,
    };
    let ep = run_episode(&mut w, &mut c, start, 0, limits, None).unwrap();
    assert_eq!(ep.outcome, Outcome::TimedOut);
    assert_eq!(ep.collisions, 0);
    assert_eq!(ep.t.len(), 41);
    assert!(ep.path_length_m < 1e-9);
    // 1 m below the top wall, minus the radius.
    assert!(
        (ep.min_clearance_m - (1.0 - sim2d::robot::RobotConfig::default().radius)).abs() < 1e-9,
        "{}",
        ep.min_clearance_m
    );
    let d = (6.0_f64 - 1.0).hypot(3.0 - 4.0);
    assert!((ep.final_goal_distance_m - d).abs() < 1e-9);
}

#[test]
fn a_non_finite_command_is_an_error_naming_the_controller() {
    let map = Map::builtin("task1").unwrap();
    let mut w = world(&map);
    let mut c = ConstantCommand(Twist {
        v: f64::NAN,
        omega: 0.0,
    });
    let start = Pose2 {
        x: 1.0,
        y: 3.0,
        theta: 0.0,
    };
    let e = run_episode(&mut w, &mut c, start, 0, EpisodeLimits::default(), None).unwrap_err();
    assert!(
        matches!(
            &e,
            ControlError::NonFiniteCommand { controller, .. } if controller == "constant"
        ),
        "{e}"
    );
    assert!(e.to_string().contains("constant"), "{e}");
}

#[test]
fn every_step_is_recorded_and_reads_back() {
    let map = Map::builtin("task1").unwrap();
    let cfg = WorldConfig::default();
    let mut w = world(&map);
    let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = Recorder::create(&path, &map).unwrap();
    let start = Pose2 {
        x: 2.0,
        y: 2.5,
        theta: 0.0,
    };
    let ep = run_episode(
        &mut w,
        &mut d,
        start,
        4,
        EpisodeLimits::default(),
        Some(&mut rec),
    )
    .unwrap();
    assert_eq!(ep.outcome, Outcome::Reached);
    let written = rec.finish().unwrap();
    let run = sim2d::read::read_run(&written).unwrap();
    assert_eq!(run.t, ep.t);
    assert_eq!(run.pose, ep.poses);
    assert_eq!(run.cmd, ep.cmds);
    assert_eq!(run.contact_count, 0);
    // The paper's d_rg falls to (almost) zero at the end.
    let last = run.pose[run.pose.len() - 1];
    assert!((map.goal[0] - last.x).hypot(map.goal[1] - last.y) <= 0.10);
}

#[test]
fn reaches_the_goal_with_sensor_noise_and_odometry_slip() {
    let mut cfg = WorldConfig::default();
    cfg.sensor.noise = true;
    cfg.odom_slip = 0.05;
    for name in ["task1", "task2"] {
        let map = Map::builtin(name).unwrap();
        let mut w = World::new(&map, cfg).unwrap();
        let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
        for (k, start) in [
            map.start_centre(),
            Pose2 {
                x: map.start.x[1],
                y: map.start.y[0],
                theta: 0.0,
            },
        ]
        .into_iter()
        .enumerate()
        {
            let ep = run_episode(
                &mut w,
                &mut d,
                start,
                k as u64,
                EpisodeLimits::default(),
                None,
            )
            .unwrap();
            assert_eq!(
                ep.outcome,
                Outcome::Reached,
                "{name} {start:?}: {:?}",
                ep.final_goal_distance_m
            );
        }
    }
}
