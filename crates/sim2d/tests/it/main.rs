//! sim2d integration tests: one binary, shared helpers in this file.

mod bad_input;
mod caster;
mod collision;
mod determinism;
mod faults;
mod fuzz;
mod kinematics;
mod maps;
mod sensor;
mod smoke;

use sim2d::Pose2;
use sim2d::map::{Map, MovingObstacle, Obstacle, Shape, StartRegion};
use sim2d::world::{World, WorldConfig};

/// A `w × h` map with the given static obstacles, goal near the top-right
/// corner and a start region at the lower-left.
pub fn open_map(w: f64, h: f64, obstacles: Vec<Shape>) -> Map {
    Map {
        name: "test".into(),
        size: [w, h],
        obstacles: obstacles
            .into_iter()
            .map(|shape| Obstacle { shape })
            .collect(),
        goal: [w - 0.5, h - 0.5],
        start: StartRegion {
            x: [0.5, 1.0],
            y: [0.5, 1.0],
            theta: [0.0, 0.0],
        },
        moving: Vec::<MovingObstacle>::new(),
    }
}

/// A world on `map` reset to `pose` with seed 0.
pub fn world_at(map: &Map, config: WorldConfig, pose: Pose2) -> World {
    let mut w = World::new(map, config).expect("valid world");
    w.reset(pose, 0).expect("valid pose");
    w
}

/// A pose.
pub fn pose(x: f64, y: f64, theta: f64) -> Pose2 {
    Pose2 { x, y, theta }
}
