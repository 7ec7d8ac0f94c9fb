//! Moving obstacles: where a [`MovingObstacle`] is at time t.
//!
//! An obstacle travels its closed path `path[0] → … → path[n-1] → path[0]`
//! at constant speed, starting at `path[0]` at t = 0 (reset), and carries
//! its shape (given relative to the carried point) without rotating. In the
//! world it is a kinematic position-based Rapier body, so it pushes the
//! robot rather than being pushed, and the sensor sees it.

use crate::map::MovingObstacle;

/// Arc-length parametrisation of a moving obstacle's closed path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathFollower {
    points: Vec<[f64; 2]>,
    /// `cumulative[i]` = arc length from `points[0]` to `points[i]`; one
    /// more entry than points, the last being the perimeter.
    cumulative: Vec<f64>,
    speed: f64,
}

impl PathFollower {
    /// Prepares the path of a validated obstacle.
    pub fn new(m: &MovingObstacle) -> Self {
        let n = m.path.len();
        let mut cumulative = Vec::with_capacity(n + 1);
        let mut s = 0.0;
        cumulative.push(0.0);
        for i in 0..n {
            let (a, b) = (m.path[i], m.path[(i + 1) % n]);
            s += (b[0] - a[0]).hypot(b[1] - a[1]);
            cumulative.push(s);
        }
        PathFollower {
            points: m.path.clone(),
            cumulative,
            speed: m.speed,
        }
    }

    /// Length of the closed path (m).
    pub fn perimeter(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// The carried point at time `t` (s since reset).
    pub fn position(&self, t: f64) -> [f64; 2] {
        let per = self.perimeter();
        if per <= 0.0 {
            return self.points[0];
        }
        let s = (self.speed * t).rem_euclid(per);
        // First segment whose end lies beyond s.
        let i = self.cumulative[1..]
            .partition_point(|&c| c <= s)
            .min(self.points.len() - 1);
        let seg = self.cumulative[i + 1] - self.cumulative[i];
        let u = if seg > 0.0 {
            (s - self.cumulative[i]) / seg
        } else {
            0.0
        };
        let a = self.points[i];
        let b = self.points[(i + 1) % self.points.len()];
        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Shape;

    #[test]
    fn square_path() {
        let m = MovingObstacle {
            shape: Shape::Circle([0.0, 0.0, 0.1]),
            path: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            speed: 0.5,
        };
        let f = PathFollower::new(&m);
        assert_eq!(f.perimeter(), 4.0);
        assert_eq!(f.position(0.0), [0.0, 0.0]);
        assert_eq!(f.position(1.0), [0.5, 0.0]);
        assert_eq!(f.position(3.0), [1.0, 0.5]);
        assert_eq!(f.position(7.0), [0.0, 0.5]);
        assert_eq!(f.position(8.0), [0.0, 0.0]);
    }
}
