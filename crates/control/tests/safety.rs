//! The safety layer in closed loop: it leaves free space alone bit for bit,
//! stops a controller that drives into a box or into a crossing obstacle,
//! keeps a map-aware controller map-aware, and never returns NaN whatever
//! the scan holds.

use control::controller::{
    Access, ConstantCommand, Controller, RobotSpec, SensorController, SensorView,
};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use control::safety::{SafetyConfig, SafetyLayer};
use sim2d::map::{MovingObstacle, Shape};
use sim2d::world::{World, WorldConfig};
use sim2d::{LaserScan, Map, Odometry, Pose2, Twist};

fn fixed(v: f64, omega: f64) -> Box<dyn Controller> {
    Box::new(ConstantCommand(Twist { v, omega }))
}

fn noisy() -> WorldConfig {
    let mut c = WorldConfig::default();
    c.sensor.noise = true;
    c.odom_slip = 0.05;
    c
}

fn limits(t: f64) -> EpisodeLimits {
    EpisodeLimits {
        max_time_s: t,
        ..EpisodeLimits::default()
    }
}

#[test]
fn free_space_commands_pass_bit_for_bit() {
    let map = Map::from_json(
        r#"{"name": "open", "size": [12.0, 12.0], "goal": [11.0, 11.0],
            "start": {"x": [1.0, 2.0], "y": [5.0, 7.0], "theta": [0.0, 0.0]}}"#,
        "open",
    )
    .unwrap();
    let mut world = World::new(&map, noisy()).unwrap();
    let cmd = Twist {
        v: 0.4321,
        omega: 0.0123,
    };
    let mut layer = SafetyLayer::new(fixed(cmd.v, cmd.omega), SafetyConfig::default()).unwrap();
    assert_eq!(layer.name(), "constant+safety");
    let start = Pose2 {
        x: 1.5,
        y: 6.0,
        theta: 0.0,
    };
    let ep = run_episode(&mut world, &mut layer, start, 3, limits(4.0), None).unwrap();
    assert!(ep.cmds.len() > 70);
    for c in &ep.cmds {
        assert_eq!(
            (c.v.to_bits(), c.omega.to_bits()),
            (cmd.v.to_bits(), cmd.omega.to_bits())
        );
    }
    let s = layer.stats();
    assert_eq!(s.interventions, 0);
    assert_eq!(s.steps as usize, ep.cmds.len());
}

#[test]
fn it_stops_a_controller_driving_into_the_box() {
    let map = Map::builtin("task1").unwrap();
    let start = Pose2 {
        x: 2.3,
        y: 3.0,
        theta: 0.0,
    };
    let mut world = World::new(&map, noisy()).unwrap();
    let mut plain = fixed(0.6, 0.0);
    let ep = run_episode(&mut world, plain.as_mut(), start, 1, limits(5.0), None).unwrap();
    assert_eq!(
        ep.outcome,
        Outcome::Collided,
        "the test needs a collision to prevent"
    );
    let mut layer = SafetyLayer::new(fixed(0.6, 0.0), SafetyConfig::default()).unwrap();
    let ep = run_episode(&mut world, &mut layer, start, 1, limits(5.0), None).unwrap();
    assert_eq!(ep.collisions, 0, "min clearance {}", ep.min_clearance_m);
    // It stopped short of the margin's worth of the box face, not far from it.
    let last = ep.poses.last().unwrap();
    let gap = 3.5 - last.x - 0.176;
    assert!(gap > 0.0 && gap < 0.15, "stopped {gap} m short of the box");
    assert!(layer.stats().interventions > 0);
}

#[test]
fn it_waits_for_a_crossing_obstacle() {
    let mut map = Map::builtin("task1").unwrap();
    map.moving.push(MovingObstacle {
        shape: Shape::Circle([0.0, 0.0, 0.15]),
        path: vec![[2.6, 2.18], [2.6, 4.6]],
        speed: 0.2,
    });
    let start = Pose2 {
        x: 0.8,
        y: 3.0,
        theta: 0.0,
    };
    let mut world = World::new(&map, noisy()).unwrap();
    // On a collision course the obstacle keeps one bearing, atan(0.2/0.5)
    // = 22°: inside the Kinect's ±28.5°, so the robot sees it coming (at
    // 0.3 m/s against 0.2 m/s it would stay at 34°, unseen).
    let mut plain = fixed(0.5, 0.0);
    let ep = run_episode(&mut world, plain.as_mut(), start, 2, limits(7.0), None).unwrap();
    assert_eq!(
        ep.outcome,
        Outcome::Collided,
        "the test needs a collision to prevent"
    );
    let mut layer = SafetyLayer::new(fixed(0.5, 0.0), SafetyConfig::default()).unwrap();
    let ep = run_episode(&mut world, &mut layer, start, 2, limits(7.0), None).unwrap();
    assert_eq!(ep.collisions, 0, "min clearance {}", ep.min_clearance_m);
    assert!(layer.stats().interventions > 0);
}

#[test]
fn a_wrapped_map_aware_controller_stays_map_aware_and_reaches_the_goal() {
    let map = Map::builtin("task1").unwrap();
    let config = noisy();
    let mut world = World::new(&map, config).unwrap();
    let demo = Demonstrator::new(DemonstratorConfig::for_world(&config)).unwrap();
    let mut layer = SafetyLayer::new(Box::new(demo), SafetyConfig::default()).unwrap();
    assert_eq!(layer.name(), "demonstrator+safety");
    assert!(matches!(layer.access(), Access::MapAware(_)));
    let start = Pose2 {
        x: 1.5,
        y: 3.0,
        theta: 0.0,
    };
    let ep = run_episode(&mut world, &mut layer, start, 0, limits(60.0), None).unwrap();
    assert_eq!(ep.outcome, Outcome::Reached, "{:?}", layer.stats());
    let mut sensors = SafetyLayer::new(fixed(0.1, 0.0), SafetyConfig::default()).unwrap();
    assert!(matches!(sensors.access(), Access::Sensors(_)));
}

#[test]
fn bad_or_empty_scans_never_give_nan() {
    let spec = RobotSpec::from_world(&WorldConfig::default());
    let mut layer = SafetyLayer::new(fixed(0.7, 0.0), SafetyConfig::default()).unwrap();
    let n = spec.sensor.n_beams;
    let fov = spec.sensor.fov;
    let scan = |stamp: f64, ranges: Vec<f64>| LaserScan {
        stamp,
        angle_min: -0.5 * fov,
        angle_max: 0.5 * fov,
        angle_increment: fov / (n as f64 - 1.0),
        range_min: spec.sensor.range_min,
        range_max: spec.sensor.range_max,
        ranges,
    };
    let kinds: Vec<Vec<f64>> = vec![
        vec![f64::NAN; n],
        vec![f64::NEG_INFINITY; n],
        vec![f64::INFINITY; n],
        Vec::new(),
        (0..n)
            .map(|i| [f64::NAN, 0.0, -1.0, 1e300, 0.5, f64::NEG_INFINITY][i % 6])
            .collect(),
        vec![0.46; n],
        vec![0.46; n],
        vec![0.46; n],
    ];
    let mut t = 0.0;
    for (k, ranges) in kinds.into_iter().enumerate() {
        let s = scan(t, ranges);
        let view = SensorView {
            t,
            odom: Odometry {
                pose: Pose2 {
                    x: 0.01 * k as f64,
                    y: 0.0,
                    theta: 0.0,
                },
                twist: Twist::default(),
            },
            scan: &s,
            goal: [5.0, 0.0],
            spec: &spec,
        };
        if k == 0 {
            SensorController::reset(&mut layer, &view).unwrap();
        }
        for _ in 0..3 {
            let c = SensorController::command(&mut layer, &view).unwrap();
            assert!(c.v.is_finite() && c.omega.is_finite(), "scan {k}: {c:?}");
        }
        t += 0.05;
    }
    // Up to speed, a wall just past range_min ahead: it brakes.
    assert!(layer.stats().interventions > 0);
    // A broken driver (NaN stamp) is an error naming the field, not a panic.
    let s = scan(f64::NAN, vec![1.0; n]);
    let view = SensorView {
        t,
        odom: Odometry::default(),
        scan: &s,
        goal: [5.0, 0.0],
        spec: &spec,
    };
    let e = SensorController::command(&mut layer, &view).unwrap_err();
    assert!(e.to_string().contains("scan.stamp"), "{e}");
}

/// Runs of the suite's `moving_from_behind` (task1, noise on) where the
/// plain demonstrator gets through and the layer used to add a collision:
/// it braked for the crossing obstacle, the obstacle went on out of the
/// cone, and the returns it left held the robot beside its track until it
/// came back (docs/method.md §16: all three collided with the layer before,
/// and run 5 still does with the trail rule but no margin). With each
/// mover's trail taken from where it was at each return's stamp, the robot
/// goes on as the demonstrator does.
#[test]
fn a_crossing_obstacles_trail_does_not_hold_the_robot_in_its_way() {
    use control::eval::{Case, SuiteConfig, setup_run};
    let map = Map::builtin("task1").unwrap();
    // The draws of a case depend on its run count: 40, as traced.
    let suite = SuiteConfig {
        runs: 40,
        ..SuiteConfig::default()
    };
    let world_config = suite.world_config(&WorldConfig::default());
    for k in [5, 9, 11] {
        let setup = setup_run(&map, Case::MovingFromBehind, k, &suite).unwrap();
        let demonstrator = || Demonstrator::new(DemonstratorConfig::for_world(&world_config));
        let mut world = World::new(&setup.map, world_config).unwrap();
        let mut plain = demonstrator().unwrap();
        let ep = run_episode(
            &mut world,
            &mut plain,
            setup.start,
            setup.seed,
            suite.limits,
            None,
        )
        .unwrap();
        assert_eq!(ep.outcome, Outcome::Reached, "run {k}: the plain run");
        let mut layer =
            SafetyLayer::new(Box::new(demonstrator().unwrap()), SafetyConfig::default()).unwrap();
        let ep = run_episode(
            &mut world,
            &mut layer,
            setup.start,
            setup.seed,
            suite.limits,
            None,
        )
        .unwrap();
        assert_eq!(ep.collisions, 0, "run {k}: {:?}", ep.outcome);
    }
}
