//! Shape-versus-cell overlap, used to rasterise the occupancy grid. The
//! point distances (to a segment, a shape, the walls, the nearest static
//! geometry) and the point-in-polygon test are sim2d's
//! ([`Shape::distance`], [`sim2d::Map::distance_to_obstacles`],
//! [`point_in_polygon`]).

use sim2d::map::{Shape, point_in_polygon};

/// Whether segment `a`–`b` meets the open rectangle `r = [xmin, ymin, xmax, ymax]`
/// (Liang–Barsky clipping).
fn segment_meets_rect(a: [f64; 2], b: [f64; 2], r: [f64; 4]) -> bool {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for axis in 0..2 {
        let (lo, hi) = (r[axis], r[axis + 2]);
        if d[axis] == 0.0 {
            if a[axis] <= lo || a[axis] >= hi {
                return false;
            }
        } else {
            let mut ta = (lo - a[axis]) / d[axis];
            let mut tb = (hi - a[axis]) / d[axis];
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 >= t1 {
                return false;
            }
        }
    }
    true
}

/// Whether a shape's interior overlaps the open rectangle
/// `r = [xmin, ymin, xmax, ymax]` with positive area (touching edges do not count).
pub fn shape_overlaps_rect(shape: &Shape, r: [f64; 4]) -> bool {
    match shape {
        Shape::Box([x0, y0, x1, y1]) => *x0 < r[2] && *x1 > r[0] && *y0 < r[3] && *y1 > r[1],
        Shape::Circle([cx, cy, rad]) => {
            let dx = (r[0] - cx).max(cx - r[2]).max(0.0);
            let dy = (r[1] - cy).max(cy - r[3]).max(0.0);
            dx.hypot(dy) < *rad
        }
        Shape::Polygon(poly) => {
            if poly.len() < 3 {
                return false;
            }
            // Either an edge crosses the cell (this also covers a polygon
            // wholly inside the cell) or the cell lies wholly inside the polygon.
            let n = poly.len();
            (0..n).any(|i| segment_meets_rect(poly[i], poly[(i + 1) % n], r))
                || point_in_polygon([(r[0] + r[2]) / 2.0, (r[1] + r[3]) / 2.0], poly)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_distance_outside_inside_and_corner() {
        let s = Shape::Box([1.0, 1.0, 2.0, 3.0]);
        assert_eq!(s.distance([1.5, 2.0]), 0.0);
        assert!((s.distance([0.5, 2.0]) - 0.5).abs() < 1e-12);
        assert!((s.distance([3.0, 4.0]) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn circle_and_polygon_distance() {
        let c = Shape::Circle([0.0, 0.0, 1.0]);
        assert!((c.distance([3.0, 0.0]) - 2.0).abs() < 1e-12);
        assert_eq!(c.distance([0.2, 0.2]), 0.0);
        let tri = Shape::Polygon(vec![[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]);
        assert_eq!(tri.distance([0.5, 0.5]), 0.0);
        assert!((tri.distance([2.0, 2.0]) - 2f64.sqrt()).abs() < 1e-12);
        assert!((tri.distance([1.0, -1.0]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn overlap_of_each_shape_with_cells() {
        let b = Shape::Box([1.0, 1.0, 2.0, 2.0]);
        assert!(shape_overlaps_rect(&b, [1.9, 1.9, 2.1, 2.1]));
        // Touching along an edge has zero area: not occupied.
        assert!(!shape_overlaps_rect(&b, [2.0, 1.0, 2.1, 1.1]));
        let c = Shape::Circle([0.0, 0.0, 1.0]);
        assert!(shape_overlaps_rect(&c, [0.69, 0.69, 0.8, 0.8]));
        assert!(!shape_overlaps_rect(&c, [0.72, 0.72, 0.8, 0.8]));
        let tri = Shape::Polygon(vec![[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]);
        assert!(shape_overlaps_rect(&tri, [0.9, 0.9, 1.1, 1.1]));
        assert!(!shape_overlaps_rect(&tri, [1.1, 1.1, 1.2, 1.2]));
        // Cell wholly inside, polygon wholly inside the cell.
        assert!(shape_overlaps_rect(&tri, [0.1, 0.1, 0.2, 0.2]));
        assert!(shape_overlaps_rect(&tri, [-1.0, -1.0, 3.0, 3.0]));
    }

    #[test]
    fn wall_distance_is_to_the_nearest_wall() {
        let map = sim2d::Map {
            name: "walls".into(),
            size: [7.5, 5.0],
            obstacles: Vec::new(),
            start: sim2d::map::StartRegion {
                x: [1.0, 2.0],
                y: [1.0, 2.0],
                theta: [0.0, 0.0],
            },
            goal: [6.0, 4.0],
            moving: Vec::new(),
        };
        assert!((map.distance_to_walls([1.0, 4.5]) - 0.5).abs() < 1e-12);
        assert_eq!(map.distance_to_walls([-1.0, 2.0]), 0.0);
        assert_eq!(
            map.distance_to_obstacles([1.0, 4.5]),
            map.distance_to_walls([1.0, 4.5])
        );
    }
}
