//! Exact planar geometry of the map's static shapes: point distances and
//! shape-versus-cell overlap, used to rasterise the occupancy grid and to
//! check it.

use sim2d::map::{Map, Shape};

/// Distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a[0] + t * dx, a[1] + t * dy);
    (p[0] - qx).hypot(p[1] - qy)
}

/// Whether `p` is strictly inside the simple polygon `poly` (even-odd rule).
pub fn point_in_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from `p` to a shape: 0 inside it, the Euclidean distance to its
/// boundary outside.
pub fn shape_distance(shape: &Shape, p: [f64; 2]) -> f64 {
    match shape {
        Shape::Box([x0, y0, x1, y1]) => {
            let dx = (x0 - p[0]).max(p[0] - x1).max(0.0);
            let dy = (y0 - p[1]).max(p[1] - y1).max(0.0);
            dx.hypot(dy)
        }
        Shape::Circle([cx, cy, r]) => ((p[0] - cx).hypot(p[1] - cy) - r).max(0.0),
        Shape::Polygon(poly) => {
            if poly.is_empty() {
                return f64::INFINITY;
            }
            if point_in_polygon(p, poly) {
                return 0.0;
            }
            let n = poly.len();
            (0..n)
                .map(|i| segment_distance(p, poly[i], poly[(i + 1) % n]))
                .fold(f64::INFINITY, f64::min)
        }
    }
}

/// Distance from `p` (inside the map) to the border walls, which are the
/// outside of the rectangle `[0, w] × [0, h]`; 0 outside the map.
pub fn border_distance(size: [f64; 2], p: [f64; 2]) -> f64 {
    p[0].min(size[0] - p[0])
        .min(p[1])
        .min(size[1] - p[1])
        .max(0.0)
}

/// Distance from `p` to the nearest static geometry: obstacles and border walls.
pub fn static_distance(map: &Map, p: [f64; 2]) -> f64 {
    map.obstacles
        .iter()
        .map(|o| shape_distance(&o.shape, p))
        .fold(border_distance(map.size, p), f64::min)
}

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
        assert_eq!(shape_distance(&s, [1.5, 2.0]), 0.0);
        assert!((shape_distance(&s, [0.5, 2.0]) - 0.5).abs() < 1e-12);
        assert!((shape_distance(&s, [3.0, 4.0]) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn circle_and_polygon_distance() {
        let c = Shape::Circle([0.0, 0.0, 1.0]);
        assert!((shape_distance(&c, [3.0, 0.0]) - 2.0).abs() < 1e-12);
        assert_eq!(shape_distance(&c, [0.2, 0.2]), 0.0);
        let tri = Shape::Polygon(vec![[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]);
        assert_eq!(shape_distance(&tri, [0.5, 0.5]), 0.0);
        assert!((shape_distance(&tri, [2.0, 2.0]) - 2f64.sqrt()).abs() < 1e-12);
        assert!((shape_distance(&tri, [1.0, -1.0]) - 1.0).abs() < 1e-12);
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
    fn border_distance_is_to_the_nearest_wall() {
        assert!((border_distance([7.5, 5.0], [1.0, 4.5]) - 0.5).abs() < 1e-12);
        assert_eq!(border_distance([7.5, 5.0], [-1.0, 2.0]), 0.0);
    }
}
