//! Collisions are real: walls stop the robot at any speed, contacts are
//! counted, moving obstacles hit it.

use sim2d::map::{MovingObstacle, Shape};
use sim2d::robot::RobotConfig;
use sim2d::world::{World, WorldConfig};
use sim2d::{Observation, Twist};

use crate::{open_map, pose, world_at};

/// One step driving straight at `v` (m/s), without turning.
fn straight(world: &mut World, v: f64) -> Observation {
    world.step(Twist { v, omega: 0.0 }).unwrap()
}

#[test]
fn driving_into_a_wall_at_max_speed_for_10_s_is_stopped_and_counted() {
    let map = open_map(7.5, 5.0, vec![]);
    let cfg = WorldConfig::default();
    let r = cfg.robot.radius;
    // Head-on into the right wall, and at 30° into the top wall (sliding).
    for (p, wall_dist) in [
        (
            pose(5.0, 2.5, 0.0),
            Box::new(|x: f64, _y: f64| 7.5 - x) as Box<dyn Fn(f64, f64) -> f64>,
        ),
        (pose(3.0, 2.5, 0.5), Box::new(|_x: f64, y: f64| 5.0 - y)),
    ] {
        let mut world = world_at(&map, cfg, p);
        let mut min_gap = f64::INFINITY;
        let mut any_collided = false;
        for _ in 0..200 {
            // Far above max_v: the command is saturated, the wall still holds.
            let obs = straight(&mut world, 10.0);
            min_gap = min_gap.min(wall_dist(obs.pose.x, obs.pose.y));
            any_collided |= obs.collided;
        }
        assert!(
            min_gap >= r - 0.01,
            "centre came within {min_gap} m of the wall"
        );
        assert!(
            min_gap < r + 0.01,
            "robot never reached the wall: {min_gap}"
        );
        assert!(any_collided && world.observation().collided);
        assert!(world.contact_count() >= 1);
        assert!(world.clearance() > -0.01);
    }
}

#[test]
fn a_fast_robot_does_not_tunnel_through_a_thin_obstacle() {
    // A 2 cm plate, and a robot allowed 50 m/s (0.5 m per physics step).
    let map = open_map(20.0, 5.0, vec![Shape::Box([10.0, 0.0, 10.02, 5.0])]);
    let cfg = WorldConfig {
        robot: RobotConfig {
            max_v: 50.0,
            max_accel: 1e5,
            ..RobotConfig::default()
        },
        ..WorldConfig::default()
    };
    let mut world = world_at(&map, cfg, pose(2.0, 2.5, 0.0));
    let mut max_x = f64::NEG_INFINITY;
    for _ in 0..40 {
        let obs = straight(&mut world, 50.0);
        max_x = max_x.max(obs.pose.x);
    }
    // CCD stops it at the plate; at 0.5 m per step it may sink a few cm
    // into it before the solver pushes it back, but never through.
    assert!(
        max_x <= 10.0 - cfg.robot.radius + 0.05,
        "robot reached x = {max_x}"
    );
    assert!(
        world.pose().x < 10.0 - cfg.robot.radius + 0.05,
        "{:?}",
        world.pose()
    );
    assert!(world.contact_count() >= 1);
}

#[test]
fn contacts_count_each_new_touch() {
    let map = open_map(7.5, 5.0, vec![]);
    let mut world = world_at(&map, WorldConfig::default(), pose(6.5, 2.5, 0.0));
    for _ in 0..3 {
        for _ in 0..30 {
            straight(&mut world, 0.7);
        }
        for _ in 0..30 {
            straight(&mut world, -0.7);
        }
    }
    assert_eq!(world.contact_count(), 3);
    assert_eq!(world.observation().contact_count, 3);
    assert!(!world.observation().collided);
}

#[test]
fn a_moving_obstacle_is_seen_and_hits_the_robot() {
    // Wide enough that the far wall stays out of the Kinect's 4 m range.
    let mut map = open_map(10.0, 5.0, vec![]);
    // A 0.3 m-radius disc sweeping up and down across y = 2.5 at x = 4.
    map.moving.push(MovingObstacle {
        shape: Shape::Circle([0.0, 0.0, 0.3]),
        path: vec![[4.0, 0.5], [4.0, 4.5]],
        speed: 0.8,
    });
    map.validate().unwrap();
    let mut world = World::new(&map, WorldConfig::default()).unwrap();
    world.reset(pose(1.0, 2.5, 0.0), 0).unwrap();
    let mut seen = false;
    let mut hit_at = None;
    for _ in 0..600 {
        // Drive into the disc's lane and wait there for it.
        let v = if world.pose().x < 4.0 - 0.3 - 0.177 - 0.05 {
            0.3
        } else {
            0.0
        };
        let obs = straight(&mut world, v);
        let [mx, my] = world.moving_positions()[0];
        if let Some(cp) = obs.closest_point {
            // Nothing else is in range: the walls are more than 4 m away
            // ahead and outside the fan sideways.
            let d = (cp[0] - mx).hypot(cp[1] - my);
            assert!(
                (d - 0.3).abs() < 0.05,
                "closest point {cp:?} not on the disc at ({mx}, {my})"
            );
            seen = true;
        }
        if obs.contact_count > 0 {
            hit_at = Some(obs.pose);
            break;
        }
    }
    assert!(seen, "the sensor never saw the moving disc");
    let p = hit_at.expect("no contact with the moving disc");
    // Far from every wall, so the contact was with the disc.
    assert!(map.distance_to_obstacles([p.x, p.y]) > 1.0, "{p:?}");
}
