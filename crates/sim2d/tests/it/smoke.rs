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
