//! Bad commands and configurations get errors naming the argument; the
//! world is left unchanged.

use sim2d::robot::RobotConfig;
use sim2d::sensor::SensorConfig;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, SimError, Twist};

use crate::pose;

fn name_of(err: SimError) -> &'static str {
    match err {
        SimError::InvalidArgument { name, reason } => {
            assert!(!reason.is_empty());
            name
        }
        other => panic!("expected InvalidArgument, got {other:?}"),
    }
}

#[test]
fn non_finite_commands_are_errors_and_change_nothing() {
    let map = Map::builtin("task1").unwrap();
    let mut world = World::new(&map, WorldConfig::default()).unwrap();
    world.step(Twist { v: 0.3, omega: 0.1 }).unwrap();
    let before = world.observation().clone();
    for (cmd, name) in [
        (
            Twist {
                v: f64::NAN,
                omega: 0.0,
            },
            "cmd.v",
        ),
        (
            Twist {
                v: 0.0,
                omega: f64::INFINITY,
            },
            "cmd.omega",
        ),
        (
            Twist {
                v: f64::NEG_INFINITY,
                omega: f64::NAN,
            },
            "cmd.v",
        ),
    ] {
        assert_eq!(name_of(world.step(cmd).unwrap_err()), name);
        assert_eq!(world.observation(), &before);
        assert_eq!(world.time(), before.t);
    }
}

#[test]
fn bad_rates_are_errors() {
    let map = Map::builtin("task1").unwrap();
    let cases: Vec<(WorldConfig, &str)> = vec![
        (
            WorldConfig {
                physics_hz: -100.0,
                ..Default::default()
            },
            "physics_hz",
        ),
        (
            WorldConfig {
                physics_hz: 0.0,
                ..Default::default()
            },
            "physics_hz",
        ),
        (
            WorldConfig {
                physics_hz: f64::NAN,
                ..Default::default()
            },
            "physics_hz",
        ),
        (
            WorldConfig {
                control_hz: -20.0,
                ..Default::default()
            },
            "control_hz",
        ),
        (
            WorldConfig {
                control_hz: 30.0,
                ..Default::default()
            },
            "control_hz",
        ),
        (
            WorldConfig {
                control_hz: 200.0,
                ..Default::default()
            },
            "control_hz",
        ),
        (
            WorldConfig {
                odom_slip: -0.1,
                ..Default::default()
            },
            "odom_slip",
        ),
    ];
    for (cfg, name) in cases {
        assert_eq!(name_of(World::new(&map, cfg).unwrap_err()), name, "{cfg:?}");
    }
}

#[test]
fn bad_robot_parameters_are_errors() {
    let map = Map::builtin("task1").unwrap();
    let d = RobotConfig::default();
    for (robot, name) in [
        (RobotConfig { radius: -0.1, ..d }, "robot.radius"),
        (
            RobotConfig {
                wheel_separation: 0.0,
                ..d
            },
            "robot.wheel_separation",
        ),
        (
            RobotConfig {
                wheel_radius: f64::NAN,
                ..d
            },
            "robot.wheel_radius",
        ),
        (RobotConfig { max_v: -1.0, ..d }, "robot.max_v"),
        (
            RobotConfig {
                max_omega: 0.0,
                ..d
            },
            "robot.max_omega",
        ),
        (
            RobotConfig {
                max_accel: -1.0,
                ..d
            },
            "robot.max_accel",
        ),
        (
            RobotConfig {
                max_alpha: f64::INFINITY,
                ..d
            },
            "robot.max_alpha",
        ),
    ] {
        let cfg = WorldConfig {
            robot,
            ..Default::default()
        };
        assert_eq!(name_of(World::new(&map, cfg).unwrap_err()), name);
    }
    // A robot too big for the map's goal clearance is a map error on `goal`.
    let cfg = WorldConfig {
        robot: RobotConfig { radius: 1.2, ..d },
        ..Default::default()
    };
    match World::new(&map, cfg).unwrap_err() {
        SimError::Map { field, .. } => {
            assert!(field == "goal" || field.starts_with("start"), "{field}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_sensor_parameters_are_errors() {
    let map = Map::builtin("task1").unwrap();
    let k = SensorConfig::kinect();
    for (sensor, name) in [
        (SensorConfig { fov: 0.0, ..k }, "sensor.fov"),
        (SensorConfig { n_beams: 0, ..k }, "sensor.n_beams"),
        (
            SensorConfig {
                range_min: -0.1,
                ..k
            },
            "sensor.range_min",
        ),
        (
            SensorConfig {
                range_max: 0.3,
                ..k
            },
            "sensor.range_max",
        ),
        (
            SensorConfig {
                mount_offset: f64::NAN,
                ..k
            },
            "sensor.mount_offset",
        ),
        (
            SensorConfig {
                rate_hz: -30.0,
                ..k
            },
            "sensor.rate_hz",
        ),
    ] {
        let cfg = WorldConfig {
            sensor,
            ..Default::default()
        };
        assert_eq!(name_of(World::new(&map, cfg).unwrap_err()), name);
    }
}

#[test]
fn bad_reset_poses_are_errors() {
    let map = Map::builtin("task1").unwrap();
    let mut world = World::new(&map, WorldConfig::default()).unwrap();
    assert_eq!(
        name_of(world.reset(pose(f64::NAN, 2.0, 0.0), 0).unwrap_err()),
        "pose.x"
    );
    assert_eq!(
        name_of(world.reset(pose(1.0, 2.0, f64::INFINITY), 0).unwrap_err()),
        "pose.theta"
    );
    // Inside the box, overlapping it, and in the wall.
    for p in [
        pose(3.8, 3.0, 0.0),
        pose(3.4, 3.0, 0.0),
        pose(0.1, 2.0, 0.0),
        pose(-1.0, 2.0, 0.0),
    ] {
        assert_eq!(name_of(world.reset(p, 0).unwrap_err()), "pose", "{p:?}");
    }
    // The world still works after the refused resets.
    world.reset(pose(1.0, 2.0, 0.0), 0).unwrap();
    world.step(Twist { v: 0.2, omega: 0.0 }).unwrap();
}

#[test]
fn reset_onto_a_moving_obstacle_is_an_error() {
    let mut map = Map::builtin("task1").unwrap();
    map.moving.push(sim2d::map::MovingObstacle {
        shape: sim2d::map::Shape::Circle([0.0, 0.0, 0.3]),
        path: vec![[2.0, 1.0], [2.0, 4.0]],
        speed: 0.5,
    });
    let mut world = World::new(&map, WorldConfig::default()).unwrap();
    assert_eq!(
        name_of(world.reset(pose(2.2, 1.1, 0.0), 0).unwrap_err()),
        "pose"
    );
    world.reset(pose(1.0, 1.0, 0.0), 0).unwrap();
}

#[test]
fn a_map_whose_start_centre_is_covered_still_builds() {
    let mut map = Map::builtin("task1").unwrap();
    // Covers the start region's centre (1.5, 3.0) but not all of it.
    map.obstacles.push(sim2d::map::Obstacle {
        shape: sim2d::map::Shape::Circle([1.5, 3.0, 0.3]),
    });
    map.validate().unwrap();
    let mut world = World::new(&map, WorldConfig::default()).unwrap();
    assert_eq!(
        name_of(world.reset(pose(1.5, 3.0, 0.0), 0).unwrap_err()),
        "pose"
    );
    world.reset(pose(0.7, 2.2, 0.0), 0).unwrap();
    world.step(Twist { v: 0.2, omega: 0.0 }).unwrap();
}
