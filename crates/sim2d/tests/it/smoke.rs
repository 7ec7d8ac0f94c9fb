//! The public API end to end: builtin maps load, a world steps, worlds are Send.

use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Pose2, Twist};

#[test]
fn builtin_maps_load_and_step() {
    for name in Map::BUILTIN {
        let map = Map::builtin(name).expect("builtin map is valid");
        assert_eq!(map.name, name);
        let mut world = World::new(&map, WorldConfig::default()).expect("world");
        let obs = world
            .reset(
                Pose2 {
                    x: 1.0,
                    y: 2.5,
                    theta: 0.0,
                },
                7,
            )
            .expect("reset");
        assert_eq!(obs.t, 0.0);
        assert_eq!(obs.scan.ranges.len(), 640);
        for _ in 0..20 {
            world.step(Twist { v: 0.3, omega: 0.0 }).expect("step");
        }
        assert!((world.time() - 1.0).abs() < 1e-12);
        assert!(world.pose().x > 1.1);
    }
}

#[test]
fn world_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<World>();
}

#[test]
fn ground_truth_clearance_and_nearest_point() {
    let map = crate::open_map(7.5, 5.0, vec![sim2d::map::Shape::Circle([3.0, 2.5, 0.5])]);
    let world = crate::world_at(&map, WorldConfig::default(), crate::pose(1.0, 2.0, 0.0));
    let (p, inside) = world.nearest_obstacle_point().expect("walls exist");
    assert!(!inside);
    assert!(
        (p[0] - 0.0).abs() < 1e-9 && (p[1] - 2.0).abs() < 1e-9,
        "{p:?}"
    );
    assert!((world.clearance() - (1.0 - 0.177)).abs() < 1e-9);
    assert_eq!(map.distance_to_obstacles([1.0, 2.0]), 1.0);
}

#[test]
fn world_is_sync_for_python_bindings() {
    fn assert_sync<T: Sync>() {}
    assert_sync::<World>();
}
