//! Plane geometry on polygons: signed area, point distance, simplicity and
//! convexity tests, ear-clipping triangulation.

/// Signed area (m²): positive when the vertices run counter-clockwise.
pub fn polygon_area(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len();
    let mut twice = 0.0;
    for i in 0..n {
        let a = pts[i];
        let b = pts[(i + 1) % n];
        twice += a[0] * b[1] - b[0] * a[1];
    }
    0.5 * twice
}

/// Euclidean distance from `p` to the segment `a`–`b` (to `a` when the
/// segment is a point).
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - (a[0] + t * abx)).hypot(p[1] - (a[1] + t * aby))
}

/// Whether `p` is inside the simple polygon `pts` (even-odd rule). Points
/// on the boundary may land either way: callers that care also measure the
/// distance to the edges, which is 0 there.
pub fn point_in_polygon(p: [f64; 2], pts: &[[f64; 2]]) -> bool {
    let n = pts.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (pts[i], pts[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Euclidean distance from `p` to a simple polygon (0 inside or on it).
pub fn point_polygon_distance(p: [f64; 2], pts: &[[f64; 2]]) -> f64 {
    if pts.len() < 3 {
        return f64::INFINITY;
    }
    if point_in_polygon(p, pts) {
        return 0.0;
    }
    let n = pts.len();
    (0..n)
        .map(|i| point_segment_distance(p, pts[i], pts[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn segments_intersect(p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]) -> bool {
    let d1 = cross(q1, q2, p1);
    let d2 = cross(q1, q2, p2);
    let d3 = cross(p1, p2, q1);
    let d4 = cross(p1, p2, q2);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: f64| {
        d == 0.0
            && c[0] >= a[0].min(b[0])
            && c[0] <= a[0].max(b[0])
            && c[1] >= a[1].min(b[1])
            && c[1] <= a[1].max(b[1])
    };
    on(q1, q2, p1, d1) || on(q1, q2, p2, d2) || on(p1, p2, q1, d3) || on(p1, p2, q2, d4)
}

/// The first pair of non-adjacent edges `(i, j)` that touch or cross, if any
/// (edge `i` runs from vertex `i` to vertex `i+1`).
pub fn self_intersection(pts: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = pts.len();
    for i in 0..n {
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through the closing edge
            }
            if segments_intersect(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Whether a simple polygon is convex (collinear vertices allowed).
pub fn is_convex(pts: &[[f64; 2]]) -> bool {
    let n = pts.len();
    let mut sign = 0.0f64;
    for i in 0..n {
        let c = cross(pts[i], pts[(i + 1) % n], pts[(i + 2) % n]);
        if c != 0.0 {
            if sign != 0.0 && c.signum() != sign {
                return false;
            }
            sign = c.signum();
        }
    }
    true
}

/// Ear-clipping triangulation of a simple polygon; triangles come out
/// counter-clockwise. Returns `None` if the polygon is not simple enough to
/// clip (which validation rules out beforehand).
pub fn triangulate(pts: &[[f64; 2]]) -> Option<Vec<[[f64; 2]; 3]>> {
    let mut idx: Vec<usize> = (0..pts.len()).collect();
    if polygon_area(pts) < 0.0 {
        idx.reverse();
    }
    let mut tris = Vec::with_capacity(pts.len().saturating_sub(2));
    while idx.len() > 3 {
        let m = idx.len();
        let mut clipped = false;
        for k in 0..m {
            let (a, b, c) = (
                pts[idx[(k + m - 1) % m]],
                pts[idx[k]],
                pts[idx[(k + 1) % m]],
            );
            if cross(a, b, c) <= 0.0 {
                continue; // reflex or flat corner: not an ear
            }
            let blocked = idx.iter().any(|&q| {
                let p = pts[q];
                p != a
                    && p != b
                    && p != c
                    && cross(a, b, p) >= 0.0
                    && cross(b, c, p) >= 0.0
                    && cross(c, a, p) >= 0.0
            });
            if !blocked {
                tris.push([a, b, c]);
                idx.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            return None;
        }
    }
    let (a, b, c) = (pts[idx[0]], pts[idx[1]], pts[idx[2]]);
    if cross(a, b, c) > 0.0 {
        tris.push([a, b, c]);
    }
    Some(tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l_shape_triangulates_to_its_area() {
        let l = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let tris = triangulate(&l).expect("simple polygon");
        let area: f64 = tris.iter().map(|t| polygon_area(t)).sum();
        assert!((area - 3.0).abs() < 1e-12);
        assert!(!is_convex(&l));
        assert_eq!(self_intersection(&l), None);
    }

    #[test]
    fn bow_tie_is_not_simple() {
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(self_intersection(&bow).is_some());
    }

    #[test]
    fn distance_outside_and_inside() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(point_polygon_distance([0.5, 0.5], &sq), 0.0);
        assert!((point_polygon_distance([2.0, 0.5], &sq) - 1.0).abs() < 1e-15);
        assert!((point_polygon_distance([2.0, 2.0], &sq) - 2f64.sqrt()).abs() < 1e-15);
    }
}
