//! Seeded draws of starts, goals and obstacle moves, shared by the
//! generalisation suite ([`crate::eval::cases`]) and the varied
//! demonstrations ([`crate::demonstrator::variation`]), so that a demonstration's
//! moved goal or obstacle is drawn exactly as a suite case draws one.

use rand::{Rng, RngExt};
use sim2d::map::{Map, Shape};

use crate::error::ControlError;

/// At most this many draws per start, goal or obstacle move before giving up.
pub const MAX_DRAWS: usize = 10_000;

/// The error of a rejection sampler that found no valid `what` in
/// [`MAX_DRAWS`] tries; `fix` says what to lower (e.g. "SuiteConfig.min_clearance_m").
pub fn too_many(what: &'static str, fix: &str) -> ControlError {
    ControlError::InvalidArgument {
        name: what,
        reason: format!(
            "no valid draw in {MAX_DRAWS} tries: the map leaves no free space for it; lower {fix} or check the map"
        ),
    }
}

/// A number drawn uniformly from `[lo, hi]`.
pub fn draw_range(rng: &mut impl Rng, [lo, hi]: [f64; 2]) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A point drawn uniformly from the disc of radius `r` round the origin
/// (radius √u·r, so the density is uniform in area, not in radius).
pub fn draw_disc(rng: &mut impl Rng, r: f64) -> [f64; 2] {
    let rho = r * rng.random::<f64>().sqrt();
    let a = std::f64::consts::TAU * rng.random::<f64>();
    [rho * a.cos(), rho * a.sin()]
}

/// Whether `p` keeps at least `clearance` from the map's static geometry
/// (obstacles and border walls).
pub fn is_free(map: &Map, p: [f64; 2], clearance: f64) -> bool {
    map.distance_to_obstacles(p) >= clearance
}

/// `shape` translated by `d`; a box is then clipped to the map of size
/// `size`, so a box that hangs from a wall still hangs from it.
pub fn moved_shape(shape: &Shape, d: [f64; 2], size: [f64; 2]) -> Shape {
    match shape.translated(d[0], d[1]) {
        Shape::Box([x0, y0, x1, y1]) => {
            Shape::Box([x0.max(0.0), y0.max(0.0), x1.min(size[0]), y1.min(size[1])])
        }
        other => other,
    }
}

/// Whether `shape` lies inside a map of size `size` with a positive extent
/// (a box clipped to nothing does not).
pub fn shape_inside(shape: &Shape, size: [f64; 2]) -> bool {
    let [x0, y0, x1, y1] = shape.bounds();
    x0 >= 0.0 && y0 >= 0.0 && x1 <= size[0] && y1 <= size[1] && x1 > x0 && y1 > y0
}
