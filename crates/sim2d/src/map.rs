//! Maps as data files: size (border walls implied), obstacles, goal, start
//! region and optional moving obstacles.
//!
//! (Contract types; loading and validation to be written.)

use serde::{Deserialize, Serialize};

/// An obstacle shape, in world coordinates (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// Axis-aligned box `[xmin, ymin, xmax, ymax]`.
    Box([f64; 4]),
    /// Circle `[cx, cy, r]`.
    Circle([f64; 3]),
    /// Convex or simple polygon, vertices counter-clockwise.
    Polygon(Vec<[f64; 2]>),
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
/// Its `shape` is given relative to the path point it is carried by.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingObstacle {
    /// Shape relative to the carried point.
    pub shape: Shape,
    /// Closed path of waypoints (m), at least two.
    pub path: Vec<[f64; 2]>,
    /// Speed along the path (m/s).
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
