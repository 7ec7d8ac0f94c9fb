//! A planar path as a polyline parametrised by arc length.

use crate::error::{ControlError, Result};

/// A polyline with its cumulative arc length; consecutive points are distinct.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    points: Vec<[f64; 2]>,
    s: Vec<f64>,
}

impl Path {
    /// Builds a path; repeated consecutive points are dropped.
    /// Errors on an empty list or a non-finite coordinate.
    pub fn new(points: Vec<[f64; 2]>) -> Result<Self> {
        if points.is_empty() {
            return Err(ControlError::InvalidArgument {
                name: "path points",
                reason: "a path needs at least one point".into(),
            });
        }
        if let Some(i) = points
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(ControlError::InvalidArgument {
                name: "path points",
                reason: format!("point {i} = {:?} is not finite", points[i]),
            });
        }
        let mut kept: Vec<[f64; 2]> = Vec::with_capacity(points.len());
        let mut s = Vec::with_capacity(points.len());
        for p in points {
            match kept.last() {
                None => {
                    kept.push(p);
                    s.push(0.0);
                }
                Some(q) => {
                    let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                    if d > 1e-9 {
                        s.push(s[s.len() - 1] + d);
                        kept.push(p);
                    }
                }
            }
        }
        Ok(Self { points: kept, s })
    }

    /// The vertices.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Total length (m).
    pub fn length(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// The first point.
    pub fn start(&self) -> [f64; 2] {
        self.points[0]
    }

    /// The last point.
    pub fn end(&self) -> [f64; 2] {
        self.points[self.points.len() - 1]
    }

    /// The point at arc length `s`, clamped to the path.
    pub fn point_at(&self, s: f64) -> [f64; 2] {
        if self.points.len() == 1 || s <= 0.0 {
            return self.points[0];
        }
        if s >= self.length() {
            return self.end();
        }
        // First vertex with arc length > s.
        let j = self.s.partition_point(|&x| x <= s);
        let i = j - 1;
        let t = (s - self.s[i]) / (self.s[j] - self.s[i]);
        let (a, b) = (self.points[i], self.points[j]);
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }

    /// The arc length of the point of the path closest to `p`, searched among
    /// the segments that overlap `[s_lo, s_hi]`, and its distance to `p`.
    pub fn project(&self, p: [f64; 2], s_lo: f64, s_hi: f64) -> (f64, f64) {
        if self.points.len() == 1 {
            let q = self.points[0];
            return (0.0, (p[0] - q[0]).hypot(p[1] - q[1]));
        }
        let first = self.s.partition_point(|&x| x <= s_lo).saturating_sub(1);
        let mut best = (f64::INFINITY, 0.0);
        for i in first..self.points.len() - 1 {
            if self.s[i] > s_hi {
                break;
            }
            let (a, b) = (self.points[i], self.points[i + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
            let d = (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy);
            if d < best.0 {
                best = (d, self.s[i] + t * (self.s[i + 1] - self.s[i]));
            }
        }
        (best.1, best.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_length_interpolation_and_projection() {
        let p = Path::new(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 2.0]]).unwrap();
        assert_eq!(p.points().len(), 3);
        assert_eq!(p.length(), 3.0);
        assert_eq!(p.point_at(0.5), [0.5, 0.0]);
        assert_eq!(p.point_at(2.0), [1.0, 1.0]);
        assert_eq!(p.point_at(9.0), [1.0, 2.0]);
        let (s, d) = p.project([1.5, 1.0], 0.0, 10.0);
        assert!((s - 2.0).abs() < 1e-12 && (d - 0.5).abs() < 1e-12);
        // Restricting the window keeps the projection on the first leg.
        let (s, _) = p.project([1.5, 1.0], 0.0, 0.5);
        assert!((s - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_points_are_refused() {
        assert!(Path::new(vec![]).is_err());
        let e = Path::new(vec![[0.0, 0.0], [f64::NAN, 1.0]])
            .unwrap_err()
            .to_string();
        assert!(e.contains("point 1"), "{e}");
    }
}
