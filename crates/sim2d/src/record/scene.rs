//! The map drawn as a `foxglove.SceneUpdate`: border walls and boxes as
//! cubes, circles as cylinders, polygons and moving obstacles' paths as line
//! loops, the goal as a cylinder, the start region as a line loop. All in
//! frame `world`, written once at the start of a recording.

use foxglove::schemas::{
    Color, CubePrimitive, CylinderPrimitive, KeyValuePair, LinePrimitive, Point3, Pose, Quaternion,
    SceneEntity, SceneUpdate, Timestamp, Vector3, line_primitive,
};

use crate::map::{Map, Shape};

/// Height (m) obstacles are extruded to: only for the 3D view.
const HEIGHT: f64 = 0.4;
/// Thickness (m) of the drawn border walls, outside the map.
const WALL: f64 = 0.05;
/// Line width (m) of line loops.
const LINE: f64 = 0.03;

/// A colour from its red, green, blue and alpha (0–1), for the constants
/// below.
const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

const WALL_COLOR: Color = rgba(0.45, 0.45, 0.45, 1.0);
const OBSTACLE_COLOR: Color = rgba(0.6, 0.2, 0.2, 0.9);
const MOVING_COLOR: Color = rgba(0.95, 0.55, 0.1, 0.9);
const GOAL_COLOR: Color = rgba(0.1, 0.75, 0.2, 0.9);
const START_COLOR: Color = rgba(0.2, 0.4, 0.9, 0.9);

fn pose_at(x: f64, y: f64, z: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    })
}

fn cube(xmin: f64, ymin: f64, xmax: f64, ymax: f64, color: Color) -> CubePrimitive {
    CubePrimitive {
        pose: pose_at(0.5 * (xmin + xmax), 0.5 * (ymin + ymax), 0.5 * HEIGHT),
        size: Some(Vector3 {
            x: xmax - xmin,
            y: ymax - ymin,
            z: HEIGHT,
        }),
        color: Some(color),
    }
}

fn cylinder(cx: f64, cy: f64, r: f64, height: f64, color: Color) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: pose_at(cx, cy, 0.5 * height),
        size: Some(Vector3 {
            x: 2.0 * r,
            y: 2.0 * r,
            z: height,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color),
    }
}

fn line_loop(points: &[[f64; 2]], color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: pose_at(0.0, 0.0, 0.01),
        thickness: LINE,
        scale_invariant: false,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z: 0.0,
            })
            .collect(),
        color: Some(color),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// A shape, offset by `at`, added to `entity`.
fn add_shape(entity: &mut SceneEntity, shape: &Shape, at: [f64; 2], color: Color) {
    match shape {
        Shape::Box([x0, y0, x1, y1]) => {
            entity
                .cubes
                .push(cube(x0 + at[0], y0 + at[1], x1 + at[0], y1 + at[1], color));
        }
        Shape::Circle([cx, cy, r]) => {
            entity
                .cylinders
                .push(cylinder(cx + at[0], cy + at[1], *r, HEIGHT, color));
        }
        Shape::Polygon(points) => {
            let moved: Vec<[f64; 2]> = points
                .iter()
                .map(|p| [p[0] + at[0], p[1] + at[1]])
                .collect();
            entity.lines.push(line_loop(&moved, color));
        }
    }
}

fn entity(id: &str, map_name: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(Timestamp::new(0, 0)),
        frame_id: "world".to_string(),
        id: id.to_string(),
        metadata: vec![KeyValuePair {
            key: "map".to_string(),
            value: map_name.to_string(),
        }],
        ..Default::default()
    }
}

/// The scene of `map`.
pub(crate) fn map_scene(map: &Map) -> SceneUpdate {
    let [w, h] = map.size;
    let mut walls = entity("walls", &map.name);
    walls.cubes = vec![
        cube(-WALL, -WALL, w + WALL, 0.0, WALL_COLOR),
        cube(-WALL, h, w + WALL, h + WALL, WALL_COLOR),
        cube(-WALL, 0.0, 0.0, h, WALL_COLOR),
        cube(w, 0.0, w + WALL, h, WALL_COLOR),
    ];
    let mut entities = vec![walls];
    for (i, obstacle) in map.obstacles.iter().enumerate() {
        let mut e = entity(&format!("obstacle_{i}"), &map.name);
        add_shape(&mut e, &obstacle.shape, [0.0, 0.0], OBSTACLE_COLOR);
        entities.push(e);
    }
    for (i, moving) in map.moving.iter().enumerate() {
        // The shape is drawn where it starts (the first waypoint); its path
        // shows where it goes. Its motion is not replayed in the scene.
        let mut e = entity(&format!("moving_{i}"), &map.name);
        let start = moving.path.first().copied().unwrap_or([0.0, 0.0]);
        add_shape(&mut e, &moving.shape, start, MOVING_COLOR);
        e.lines.push(line_loop(&moving.path, MOVING_COLOR));
        entities.push(e);
    }
    let mut goal = entity("goal", &map.name);
    goal.cylinders
        .push(cylinder(map.goal[0], map.goal[1], 0.1, 0.05, GOAL_COLOR));
    entities.push(goal);
    let s = &map.start;
    let mut start = entity("start_region", &map.name);
    start.lines.push(line_loop(
        &[
            [s.x[0], s.y[0]],
            [s.x[1], s.y[0]],
            [s.x[1], s.y[1]],
            [s.x[0], s.y[1]],
        ],
        START_COLOR,
    ));
    entities.push(start);
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}
