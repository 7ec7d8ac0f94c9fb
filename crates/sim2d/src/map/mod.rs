//! Maps as data files: size (border walls implied), obstacles, goal, start
//! region and optional moving obstacles.
//!
//! The file format is documented in the crate README. [`Map::from_json`]
//! parses and validates; every error names the offending field as a JSON
//! path (`obstacles[1].circle`) and says what would be valid.

mod geometry;
mod parse;
mod validate;

use std::path::Path;

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use crate::types::Pose2;

pub use geometry::{
    is_convex, point_in_polygon, point_polygon_distance, point_segment_distance, polygon_area,
    self_intersection, triangulate,
};

/// The robot radius maps are validated against when no robot is given
/// (TurtleBot 2, see [`crate::robot::RobotConfig`]).
pub const DEFAULT_ROBOT_RADIUS: f64 = 0.177;

/// An obstacle shape, in world coordinates (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// Axis-aligned box `[xmin, ymin, xmax, ymax]`.
    Box([f64; 4]),
    /// Circle `[cx, cy, r]`.
    Circle([f64; 3]),
    /// Simple polygon (convex or not, no self-intersection), vertices in
    /// either order.
    Polygon(Vec<[f64; 2]>),
}

impl Shape {
    /// The shape's key in the map file (`box`, `circle`, `polygon`).
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Box(_) => "box",
            Shape::Circle(_) => "circle",
            Shape::Polygon(_) => "polygon",
        }
    }

    /// Axis-aligned bounding box `[xmin, ymin, xmax, ymax]`.
    pub fn bounds(&self) -> [f64; 4] {
        match self {
            Shape::Box(b) => *b,
            Shape::Circle([cx, cy, r]) => [cx - r, cy - r, cx + r, cy + r],
            Shape::Polygon(pts) => pts.iter().fold(
                [
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                ],
                |b, p| {
                    [
                        b[0].min(p[0]),
                        b[1].min(p[1]),
                        b[2].max(p[0]),
                        b[3].max(p[1]),
                    ]
                },
            ),
        }
    }

    /// The same shape moved by `(dx, dy)`.
    pub fn translated(&self, dx: f64, dy: f64) -> Shape {
        match self {
            Shape::Box([a, b, c, d]) => Shape::Box([a + dx, b + dy, c + dx, d + dy]),
            Shape::Circle([cx, cy, r]) => Shape::Circle([cx + dx, cy + dy, *r]),
            Shape::Polygon(pts) => {
                Shape::Polygon(pts.iter().map(|p| [p[0] + dx, p[1] + dy]).collect())
            }
        }
    }

    /// Euclidean distance from `p` to the shape (0 inside or on it).
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        match self {
            Shape::Box([x0, y0, x1, y1]) => {
                let dx = (x0 - p[0]).max(p[0] - x1).max(0.0);
                let dy = (y0 - p[1]).max(p[1] - y1).max(0.0);
                dx.hypot(dy)
            }
            Shape::Circle([cx, cy, r]) => ((p[0] - cx).hypot(p[1] - cy) - r).max(0.0),
            Shape::Polygon(pts) => point_polygon_distance(p, pts),
        }
    }
}

/// A static obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Obstacle {
    /// Its shape.
    pub shape: Shape,
}

/// The region random starts are drawn from: uniform in each range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRegion {
    /// x range `[lo, hi]` (m).
    pub x: [f64; 2],
    /// y range `[lo, hi]` (m).
    pub y: [f64; 2],
    /// Heading range `[lo, hi]` (rad).
    pub theta: [f64; 2],
}

/// An obstacle that follows a closed path of waypoints at constant speed.
/// Its `shape` is given relative to the path point it is carried by: at
/// time 0 the shape's origin is at `path[0]`; it then moves along
/// `path[0] → path[1] → … → path[n-1] → path[0]` and repeats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingObstacle {
    /// Shape relative to the carried point.
    pub shape: Shape,
    /// Closed path of waypoints (m), at least two.
    pub path: Vec<[f64; 2]>,
    /// Speed along the path (m/s), positive.
    pub speed: f64,
}

/// A map as written in its JSON file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Map {
    /// A name (e.g. "task1").
    #[serde(default)]
    pub name: String,
    /// `[width, height]` (m); origin at the lower-left corner.
    pub size: [f64; 2],
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Goal position `[x, y]`.
    pub goal: [f64; 2],
    /// Start region.
    pub start: StartRegion,
    /// Moving obstacles.
    #[serde(default)]
    pub moving: Vec<MovingObstacle>,
}

const TASK1_JSON: &str = include_str!("../../../../maps/task1.json");
const TASK2_JSON: &str = include_str!("../../../../maps/task2.json");
const CORRIDOR_JSON: &str = include_str!("../../../../maps/corridor.json");

impl Map {
    /// Names accepted by [`Map::builtin`].
    pub const BUILTIN: [&'static str; 3] = ["task1", "task2", "corridor"];

    /// Parses and validates a map from JSON text; `source_name` (a path or
    /// a name) is quoted in error messages.
    pub fn from_json(s: &str, source_name: &str) -> Result<Map> {
        let value: serde_json::Value = serde_json::from_str(s).map_err(|e| SimError::Map {
            source_name: source_name.to_string(),
            field: "(file)".to_string(),
            reason: format!("not valid JSON: {e}"),
        })?;
        let map = parse::map_from_value(&value, source_name)?;
        map.validate_named(source_name, DEFAULT_ROBOT_RADIUS)?;
        Ok(map)
    }

    /// Reads, parses and validates a map file. A file without a `name` is
    /// named after its file stem (`maps/corridor.json` → `corridor`), here
    /// rather than where the name is printed, so that every reader (the
    /// jobs, the Python bindings) gives the same map the same name, and so
    /// the same map digest.
    pub fn load(path: &Path) -> Result<Map> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut map = Map::from_json(&text, &path.display().to_string())?;
        if map.name.is_empty() {
            map.name = path.file_stem().map_or_else(
                || path.display().to_string(),
                |s| s.to_string_lossy().into_owned(),
            );
        }
        Ok(map)
    }

    /// One of the maps shipped with the crate (`"task1"`, `"task2"`, the
    /// paper's two maps; `"corridor"`, an S-bend between two offset boxes and
    /// a circle, start on the right and goal on the left, that no parameter
    /// was tuned on).
    pub fn builtin(name: &str) -> Result<Map> {
        let text = match name {
            "task1" => TASK1_JSON,
            "task2" => TASK2_JSON,
            "corridor" => CORRIDOR_JSON,
            _ => {
                return Err(SimError::InvalidArgument {
                    name: "name",
                    reason: format!("no built-in map `{name}`; choose one of {:?}", Map::BUILTIN),
                });
            }
        };
        Map::from_json(text, &format!("builtin:{name}"))
    }

    /// Serialises the map in the file format [`Map::from_json`] reads.
    pub fn to_json(&self) -> String {
        // Serialising plain numbers, strings and vectors cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks the map against the TurtleBot 2 radius (see
    /// [`Map::validate_for_radius`]).
    pub fn validate(&self) -> Result<()> {
        self.validate_named(&self.name, DEFAULT_ROBOT_RADIUS)
    }

    /// Checks every field: finite numbers, positive sizes and radii,
    /// non-degenerate simple polygons, obstacles inside the map, the goal
    /// at least `robot_radius` away from every obstacle and wall, and the
    /// start region inside the map with `lo <= hi`.
    pub fn validate_for_radius(&self, robot_radius: f64) -> Result<()> {
        self.validate_named(&self.name, robot_radius)
    }

    fn validate_named(&self, source_name: &str, robot_radius: f64) -> Result<()> {
        validate::validate(self, source_name, robot_radius)
    }

    /// Draws a start pose uniformly from the start region.
    pub fn sample_start(&self, rng: &mut impl Rng) -> Pose2 {
        let mut draw = |[lo, hi]: [f64; 2]| lo + (hi - lo) * rng.random::<f64>();
        let x = draw(self.start.x);
        let y = draw(self.start.y);
        let theta = draw(self.start.theta);
        Pose2 { x, y, theta }
    }

    /// The centre of the start region (its mean pose).
    pub fn start_centre(&self) -> Pose2 {
        let mid = |[lo, hi]: [f64; 2]| 0.5 * (lo + hi);
        Pose2 {
            x: mid(self.start.x),
            y: mid(self.start.y),
            theta: mid(self.start.theta),
        }
    }

    /// Exact Euclidean distance from `p` to the nearest static obstacle or
    /// border wall (0 inside an obstacle or outside the map). Moving
    /// obstacles are not included.
    pub fn distance_to_obstacles(&self, p: [f64; 2]) -> f64 {
        self.obstacles
            .iter()
            .map(|o| o.shape.distance(p))
            .fold(self.distance_to_walls(p), f64::min)
    }

    /// Distance from `p` to the nearest border wall, the outside of
    /// `[0, w] × [0, h]` (0 outside the map).
    pub fn distance_to_walls(&self, p: [f64; 2]) -> f64 {
        let [w, h] = self.size;
        let inside = p[0] >= 0.0 && p[0] <= w && p[1] >= 0.0 && p[1] <= h;
        if inside {
            p[0].min(w - p[0]).min(p[1]).min(h - p[1])
        } else {
            0.0
        }
    }
}
