//! Geometric validation of a [`Map`]: every error names its JSON path.

use super::geometry::{is_convex, polygon_area, self_intersection, triangulate};
use super::{Map, Shape};
use crate::error::{Result, SimError};

/// Slack for "inside the map" comparisons, so an obstacle written flush with
/// a wall (`ymax = 5.0` on a 5 m map) is accepted despite rounding.
const EPS: f64 = 1e-9;

/// Largest map side (m): keeps the physics in a sane numeric range.
const MAX_SIZE: f64 = 1e5;

struct V<'a> {
    source: &'a str,
}

impl V<'_> {
    fn err(&self, field: &str, reason: impl Into<String>) -> SimError {
        SimError::Map {
            source_name: self.source.to_string(),
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    fn finite(&self, field: &str, xs: &[f64]) -> Result<()> {
        match xs.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(self.err(
                &format!("{field}[{i}]"),
                format!("must be a finite number, found {}", xs[i]),
            )),
            None => Ok(()),
        }
    }

    /// The shape on its own (no placement check).
    fn shape(&self, s: &Shape, field: &str) -> Result<()> {
        let field = format!("{field}.{}", s.kind());
        match s {
            Shape::Box(b) => {
                self.finite(&field, b)?;
                if b[0] >= b[2] || b[1] >= b[3] {
                    return Err(self.err(
                        &field,
                        format!(
                            "box [xmin, ymin, xmax, ymax] needs xmin < xmax and ymin < ymax, found {b:?}"
                        ),
                    ));
                }
            }
            Shape::Circle(c) => {
                self.finite(&field, c)?;
                if c[2] <= 0.0 {
                    return Err(self.err(
                        &field,
                        format!("circle radius (third value) must be > 0, found {}", c[2]),
                    ));
                }
            }
            Shape::Polygon(pts) => {
                if pts.len() < 3 {
                    return Err(self.err(
                        &field,
                        format!("a polygon needs at least 3 vertices, found {}", pts.len()),
                    ));
                }
                for (i, p) in pts.iter().enumerate() {
                    self.finite(&format!("{field}[{i}]"), p)?;
                }
                let n = pts.len();
                if let Some(i) = (0..n).find(|&i| pts[i] == pts[(i + 1) % n]) {
                    return Err(self.err(
                        &format!("{field}[{}]", (i + 1) % n),
                        format!("repeats the previous vertex {:?}", pts[i]),
                    ));
                }
                if let Some((i, j)) = self_intersection(pts) {
                    return Err(self.err(
                        &field,
                        format!(
                            "polygon is not simple: edge {i} (vertex {i} to {}) meets edge {j}; list the vertices in order around the boundary",
                            (i + 1) % n
                        ),
                    ));
                }
                let area = polygon_area(pts).abs();
                if area <= 1e-9 {
                    return Err(self.err(
                        &field,
                        format!(
                            "degenerate polygon (area {area:e} m²): its vertices are collinear"
                        ),
                    ));
                }
                // The world builds non-convex polygons from these triangles:
                // refuse here rather than lose the obstacle there.
                if !is_convex(pts) && triangulate(pts).is_none() {
                    return Err(self.err(
                        &field,
                        "polygon could not be triangulated (nearly touching edges?); simplify it or split it into several polygons",
                    ));
                }
            }
        }
        Ok(())
    }

    fn inside_map(&self, s: &Shape, field: &str, size: [f64; 2]) -> Result<()> {
        let b = s.bounds();
        if b[0] < -EPS || b[1] < -EPS || b[2] > size[0] + EPS || b[3] > size[1] + EPS {
            return Err(self.err(
                &format!("{field}.{}", s.kind()),
                format!(
                    "obstacle extends outside the map [0, {}] × [0, {}] (its bounds are x ∈ [{}, {}], y ∈ [{}, {}])",
                    size[0], size[1], b[0], b[2], b[1], b[3]
                ),
            ));
        }
        Ok(())
    }
}

pub(super) fn validate(map: &Map, source: &str, robot_radius: f64) -> Result<()> {
    let v = V { source };
    v.finite("size", &map.size)?;
    if map.size[0] <= 0.0 || map.size[1] <= 0.0 || map.size[0] > MAX_SIZE || map.size[1] > MAX_SIZE
    {
        return Err(v.err(
            "size",
            format!(
                "width and height must be > 0 m and at most {MAX_SIZE} m, found {:?}",
                map.size
            ),
        ));
    }
    let [w, h] = map.size;

    for (i, o) in map.obstacles.iter().enumerate() {
        let field = format!("obstacles[{i}]");
        v.shape(&o.shape, &field)?;
        v.inside_map(&o.shape, &field, map.size)?;
    }

    v.finite("goal", &map.goal)?;
    let g = map.goal;
    if g[0] < 0.0 || g[0] > w || g[1] < 0.0 || g[1] > h {
        return Err(v.err(
            "goal",
            format!("goal {g:?} is outside the map [0, {w}] × [0, {h}]"),
        ));
    }
    if let Some((i, o)) = map
        .obstacles
        .iter()
        .enumerate()
        .find(|(_, o)| o.shape.distance(g) < robot_radius)
    {
        let d = o.shape.distance(g);
        let reason = if d == 0.0 {
            format!("goal {g:?} is inside obstacles[{i}]")
        } else {
            format!(
                "goal {g:?} is {d:.3} m from obstacles[{i}], closer than the robot radius {robot_radius} m: the robot could not reach it"
            )
        };
        return Err(v.err("goal", reason));
    }
    let wall = g[0].min(w - g[0]).min(g[1]).min(h - g[1]);
    if wall < robot_radius {
        return Err(v.err(
            "goal",
            format!(
                "goal {g:?} is {wall:.3} m from a border wall, closer than the robot radius {robot_radius} m"
            ),
        ));
    }

    for (key, r, hi) in [
        ("x", map.start.x, Some(w)),
        ("y", map.start.y, Some(h)),
        ("theta", map.start.theta, None),
    ] {
        let field = format!("start.{key}");
        v.finite(&field, &r)?;
        if r[0] > r[1] {
            return Err(v.err(
                &field,
                format!("range [lo, hi] needs lo <= hi, found {r:?}"),
            ));
        }
        if let Some(hi) = hi
            && (r[0] < robot_radius || r[1] > hi - robot_radius)
        {
            return Err(v.err(
                &field,
                format!(
                    "start range {r:?} leaves the map: it must lie within [{robot_radius}, {}] so the robot (radius {robot_radius} m) starts clear of the walls",
                    hi - robot_radius
                ),
            ));
        }
    }

    for (i, m) in map.moving.iter().enumerate() {
        let field = format!("moving[{i}]");
        v.shape(&m.shape, &format!("{field}.shape"))?;
        if m.path.len() < 2 {
            return Err(v.err(
                &format!("{field}.path"),
                format!("a path needs at least 2 waypoints, found {}", m.path.len()),
            ));
        }
        for (j, p) in m.path.iter().enumerate() {
            v.finite(&format!("{field}.path[{j}]"), p)?;
            // The carried shape is convex-hull-bounded by its positions at the
            // waypoints, so checking them covers the whole path.
            let placed = m.shape.translated(p[0], p[1]);
            v.inside_map(&placed, &format!("{field}.path[{j}]"), map.size)
                .map_err(|_| {
                    v.err(
                        &format!("{field}.path[{j}]"),
                        format!(
                            "the shape carried to waypoint {p:?} extends outside the map [0, {w}] × [0, {h}]"
                        ),
                    )
                })?;
        }
        let n = m.path.len();
        let perimeter: f64 = (0..n)
            .map(|j| {
                let (a, b) = (m.path[j], m.path[(j + 1) % n]);
                (b[0] - a[0]).hypot(b[1] - a[1])
            })
            .sum();
        if perimeter <= 1e-9 {
            return Err(v.err(
                &format!("{field}.path"),
                "all waypoints coincide: the path has zero length",
            ));
        }
        if !m.speed.is_finite() || m.speed <= 0.0 {
            return Err(v.err(
                &format!("{field}.speed"),
                format!("speed must be a finite number > 0 m/s, found {}", m.speed),
            ));
        }
    }
    Ok(())
}
