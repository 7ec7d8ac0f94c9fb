//! The world the perception, safety and baseline benches drive in.

use control::controller::RobotSpec;
use sim2d::map::{MovingObstacle, Shape};
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Observation, Pose2};

/// task1 with a 0.15 m circle shuttling at 0.3 m/s along x = `crossing_x`
/// from y = `from_y` to 4.5 m, the Kinect's range noise and the suite's
/// wheel slip on, and the robot reset at `start` (seed 3): the map, the
/// robot as controllers see it, the world and its first observation.
pub fn task1_with_crossing(
    crossing_x: f64,
    from_y: f64,
    start: Pose2,
) -> (Map, RobotSpec, World, Observation) {
    let mut map = Map::builtin("task1").expect("task1 is built in");
    map.moving.push(MovingObstacle {
        shape: Shape::Circle([0.0, 0.0, 0.15]),
        path: vec![[crossing_x, from_y], [crossing_x, 4.5]],
        speed: 0.3,
    });
    let mut config = WorldConfig::default();
    config.sensor.noise = true;
    config.odom_slip = 0.05;
    let spec = RobotSpec::from_world(&config);
    assert_eq!(spec.sensor.n_beams, 640);
    let mut world = World::new(&map, config).expect("a valid world");
    let obs = world.reset(start, 3).expect("a free start");
    (map, spec, world, obs)
}
