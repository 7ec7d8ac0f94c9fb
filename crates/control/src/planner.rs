//! The global planner: A* on the inflated occupancy grid, then a shortcut and
//! a constrained smoothing pass so the robot drives smooth curves round the
//! obstacles (the paper's demonstrations).
//!
//! # Choices
//! - 8-connected moves; a diagonal move needs both orthogonal neighbours
//!   traversable (no cutting corners of the inflation band).
//! - Move cost = length × (1 + `cost_weight` · cost of the cell entered); the
//!   heuristic is the octile distance (admissible because cost ≥ 0), ties broken
//!   by insertion order, so a plan is deterministic.
//! - Shortcut: from each kept vertex, jump to the farthest later vertex whose
//!   straight segment stays on traversable cells and costs no more than the grid
//!   path it replaces; the cost term keeps the path away from obstacles.
//! - Smoothing: the path is resampled every `spacing` metres and relaxed
//!   (`smoothing_iterations` Gauss–Seidel passes of a discrete Laplacian with a
//!   pull back to the shortcut path); a move that would leave the traversable
//!   cells is refused, so the result keeps the inflation radius.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::error::{ControlError, Result, non_negative, positive};
use crate::grid::OccupancyGrid;
use crate::path::Path;

/// Parameters of the global planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// Weight of the obstacle cost in a move's cost; default 3.
    pub cost_weight: f64,
    /// Apply the line-of-sight shortcut; default true.
    pub shortcut: bool,
    /// Spacing of the smoothed path's points (m); default 0.05.
    pub spacing: f64,
    /// Smoothing passes (0 keeps the shortcut polyline); default 150.
    pub smoothing_iterations: usize,
    /// Smoothing strength of one pass, in (0, 0.5]; default 0.4.
    pub smoothing: f64,
    /// Pull back toward the unsmoothed path per pass, in [0, 1); default 0.02.
    pub fidelity: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            cost_weight: 3.0,
            shortcut: true,
            spacing: 0.05,
            smoothing_iterations: 150,
            smoothing: 0.4,
            fidelity: 0.02,
        }
    }
}

impl PlannerConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        non_negative("PlannerConfig.cost_weight", self.cost_weight)?;
        positive("PlannerConfig.spacing", self.spacing)?;
        if !(self.smoothing > 0.0 && self.smoothing <= 0.5) {
            return Err(ControlError::InvalidArgument {
                name: "PlannerConfig.smoothing",
                reason: format!("{} must be in (0, 0.5]", self.smoothing),
            });
        }
        if !(self.fidelity >= 0.0 && self.fidelity < 1.0) {
            return Err(ControlError::InvalidArgument {
                name: "PlannerConfig.fidelity",
                reason: format!("{} must be in [0, 1)", self.fidelity),
            });
        }
        Ok(())
    }
}

/// An A* open-list entry, ordered so the heap pops the lowest f, then the oldest.
#[derive(Debug, PartialEq)]
struct Open {
    f: f64,
    order: u64,
    cell: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.order.cmp(&self.order))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Checks that `p` is a usable start or goal on the grid.
fn check_endpoint(
    grid: &OccupancyGrid,
    p: [f64; 2],
    which: &'static str,
) -> Result<(usize, usize)> {
    let needed = grid.config().inflation_radius();
    let blocked = |reason| ControlError::Blocked {
        which,
        x: p[0],
        y: p[1],
        reason,
        needed,
    };
    if !(p[0].is_finite() && p[1].is_finite()) {
        return Err(ControlError::InvalidArgument {
            name: which,
            reason: format!("({}, {}) is not finite", p[0], p[1]),
        });
    }
    let (ix, iy) = grid.cell_of(p).ok_or_else(|| blocked("outside the map"))?;
    if grid.is_occupied(ix, iy) {
        return Err(blocked("inside an obstacle or wall"));
    }
    if !grid.is_traversable(ix, iy) {
        return Err(blocked(
            "inside the inflation band (too close to an obstacle or wall)",
        ));
    }
    Ok((ix, iy))
}

/// A* from `start` to `goal` (grid cells) with move cost
/// `length × (1 + cost_weight · cost)`; returns the cells from start to goal.
pub fn astar(
    grid: &OccupancyGrid,
    start: (usize, usize),
    goal: (usize, usize),
    cost_weight: f64,
) -> Option<Vec<(usize, usize)>> {
    let (nx, ny) = (grid.width(), grid.height());
    let r = grid.resolution();
    let idx = |(x, y): (usize, usize)| y * nx + x;
    let octile = |c: usize| {
        let (dx, dy) = (
            (c % nx).abs_diff(goal.0) as f64,
            (c / nx).abs_diff(goal.1) as f64,
        );
        r * (dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy))
    };
    let mut g = vec![f64::INFINITY; nx * ny];
    let mut parent = vec![usize::MAX; nx * ny];
    let mut closed = vec![false; nx * ny];
    let mut open = BinaryHeap::new();
    let (s, t) = (idx(start), idx(goal));
    g[s] = 0.0;
    let mut order = 0u64;
    open.push(Open {
        f: octile(s),
        order,
        cell: s,
    });
    while let Some(Open { cell, .. }) = open.pop() {
        if closed[cell] {
            continue;
        }
        if cell == t {
            let mut cells = vec![goal];
            let mut c = t;
            while c != s {
                c = parent[c];
                cells.push((c % nx, c / nx));
            }
            cells.reverse();
            return Some(cells);
        }
        closed[cell] = true;
        let (cx, cy) = ((cell % nx) as isize, (cell / nx) as isize);
        for (dx, dy) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let (x, y) = (cx + dx, cy + dy);
            if x < 0 || y < 0 || x >= nx as isize || y >= ny as isize {
                continue;
            }
            let (x, y) = (x as usize, y as usize);
            if !grid.is_traversable(x, y) {
                continue;
            }
            let diagonal = dx != 0 && dy != 0;
            if diagonal
                && !(grid.is_traversable(x, cy as usize) && grid.is_traversable(cx as usize, y))
            {
                continue;
            }
            let n = y * nx + x;
            if closed[n] {
                continue;
            }
            let len = if diagonal {
                r * std::f64::consts::SQRT_2
            } else {
                r
            };
            let cand = g[cell] + len * (1.0 + cost_weight * grid.cost(x, y));
            if cand < g[n] {
                g[n] = cand;
                parent[n] = cell;
                order += 1;
                open.push(Open {
                    f: cand + octile(n),
                    order,
                    cell: n,
                });
            }
        }
    }
    None
}

/// Samples the segment `a`–`b` every quarter cell: `None` if a sample leaves
/// the traversable cells, else the segment's weighted cost.
fn segment_cost(grid: &OccupancyGrid, a: [f64; 2], b: [f64; 2], cost_weight: f64) -> Option<f64> {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let n = ((len / (grid.resolution() / 4.0)).ceil() as usize).max(1);
    let ds = len / n as f64;
    let mut cost = 0.0;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let (ix, iy) = grid.cell_of(p)?;
        if !grid.is_traversable(ix, iy) {
            return None;
        }
        if k > 0 {
            cost += ds * (1.0 + cost_weight * grid.cost(ix, iy));
        }
    }
    Some(cost)
}

/// Greedy line-of-sight shortcut that never increases the weighted cost.
fn shortcut(grid: &OccupancyGrid, pts: &[[f64; 2]], cost_weight: f64) -> Vec<[f64; 2]> {
    // Weighted cost of each original leg, prefix-summed.
    let mut prefix = vec![0.0; pts.len()];
    for i in 1..pts.len() {
        let leg = segment_cost(grid, pts[i - 1], pts[i], cost_weight).unwrap_or(f64::INFINITY);
        prefix[i] = prefix[i - 1] + leg;
    }
    let mut out = vec![pts[0]];
    let mut i = 0;
    while i < pts.len() - 1 {
        let mut best = i + 1;
        for j in i + 2..pts.len() {
            match segment_cost(grid, pts[i], pts[j], cost_weight) {
                None => break,
                Some(c) if c <= (prefix[j] - prefix[i]) * (1.0 + 1e-9) => best = j,
                Some(_) => {}
            }
        }
        out.push(pts[best]);
        i = best;
    }
    out
}

/// Resamples a polyline every `spacing` metres (keeping both ends).
fn resample(path: &Path, spacing: f64) -> Vec<[f64; 2]> {
    let n = ((path.length() / spacing).ceil() as usize).max(1);
    (0..=n)
        .map(|k| path.point_at(path.length() * k as f64 / n as f64))
        .collect()
}

/// Constrained Laplacian smoothing with fixed ends.
fn smooth(grid: &OccupancyGrid, pts: &mut [[f64; 2]], config: &PlannerConfig) {
    let anchor = pts.to_vec();
    let n = pts.len();
    if n < 3 {
        return;
    }
    for _ in 0..config.smoothing_iterations {
        for i in 1..n - 1 {
            let mut q = pts[i];
            for a in 0..2 {
                q[a] += config.smoothing * (pts[i - 1][a] + pts[i + 1][a] - 2.0 * pts[i][a])
                    + config.fidelity * (anchor[i][a] - pts[i][a]);
            }
            if let Some((ix, iy)) = grid.cell_of(q)
                && grid.is_traversable(ix, iy)
            {
                pts[i] = q;
            }
        }
    }
}

/// Plans a smooth path from `start` to `goal` (m) on `grid`.
///
/// Errors: a start or goal that is not finite, outside the map, in an obstacle
/// or in the inflation band ([`ControlError::Blocked`]); no path ([`ControlError::NoPath`]).
pub fn plan(
    grid: &OccupancyGrid,
    start: [f64; 2],
    goal: [f64; 2],
    config: &PlannerConfig,
) -> Result<Path> {
    config.validate()?;
    let s = check_endpoint(grid, start, "start")?;
    let g = check_endpoint(grid, goal, "goal")?;
    let cells = astar(grid, s, g, config.cost_weight).ok_or(ControlError::NoPath {
        sx: start[0],
        sy: start[1],
        gx: goal[0],
        gy: goal[1],
    })?;
    // Exact endpoints instead of their cell centres; both lie in traversable cells.
    let mut pts: Vec<[f64; 2]> = cells.iter().map(|&(x, y)| grid.centre(x, y)).collect();
    pts[0] = start;
    let last = pts.len() - 1;
    pts[last] = goal;
    if pts.len() == 1 {
        pts.push(goal);
    }
    if config.shortcut {
        pts = shortcut(grid, &pts, config.cost_weight);
    }
    if config.smoothing_iterations > 0 {
        pts = resample(&Path::new(pts)?, config.spacing);
        smooth(grid, &mut pts, config);
    }
    Path::new(pts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::static_distance;
    use crate::grid::GridConfig;
    use sim2d::map::{Map, Obstacle, Shape, StartRegion};

    /// The paper's task 1 geometry (METHOD §3), built here so the test does
    /// not depend on the map files.
    fn task1() -> Map {
        Map {
            name: "task1".into(),
            size: [7.5, 5.0],
            obstacles: vec![Obstacle {
                shape: Shape::Box([3.5, 1.1, 4.1, 5.0]),
            }],
            goal: [6.0, 3.0],
            start: StartRegion {
                x: [0.5, 2.5],
                y: [2.0, 4.0],
                theta: [0.0, 0.0],
            },
            moving: vec![],
        }
    }

    #[test]
    fn plan_goes_through_the_gap_and_keeps_clearance() {
        let map = task1();
        let gc = GridConfig::default();
        let grid = OccupancyGrid::from_map(&map, &gc).unwrap();
        let path = plan(&grid, [1.0, 3.5], map.goal, &PlannerConfig::default()).unwrap();
        assert_eq!(path.start(), [1.0, 3.5]);
        assert_eq!(path.end(), map.goal);
        // It passes below the obstacle.
        let below = path
            .points()
            .iter()
            .filter(|p| p[0] > 3.5 && p[0] < 4.1)
            .all(|p| p[1] < 1.1 - gc.inflation_radius() + 1e-9);
        assert!(below);
        let min = path
            .points()
            .iter()
            .map(|&p| static_distance(&map, p))
            .fold(f64::INFINITY, f64::min);
        // The cell sampling may put a point up to half a cell diagonal inside the band.
        assert!(min >= gc.inflation_radius() - 0.036, "min clearance {min}");
        // Smooth: no turn sharper than 20° between consecutive 5 cm legs.
        let pts = path.points();
        for w in pts.windows(3) {
            let a = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
            let b = (w[2][1] - w[1][1]).atan2(w[2][0] - w[1][0]);
            let turn = (b - a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                - std::f64::consts::PI;
            assert!(turn.abs() < 20f64.to_radians(), "turn {turn} at {:?}", w[1]);
        }
        // Not much longer than the shortest route through the gap's inflated corner.
        assert!(path.length() < 8.0, "length {}", path.length());
    }

    #[test]
    fn astar_is_optimal_on_an_open_grid() {
        let mut map = task1();
        map.obstacles.clear();
        let grid = OccupancyGrid::from_map(&map, &GridConfig::default()).unwrap();
        let cells = astar(&grid, (20, 50), (60, 50), 0.0).unwrap();
        assert_eq!(cells.len(), 41);
        assert!(cells.iter().all(|c| c.1 == 50));
    }

    #[test]
    fn same_input_same_plan() {
        let map = task1();
        let grid = OccupancyGrid::from_map(&map, &GridConfig::default()).unwrap();
        let a = plan(&grid, [2.0, 2.5], map.goal, &PlannerConfig::default()).unwrap();
        let b = plan(&grid, [2.0, 2.5], map.goal, &PlannerConfig::default()).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn blocked_endpoints_and_no_path_are_clear_errors() {
        let map = task1();
        let grid = OccupancyGrid::from_map(&map, &GridConfig::default()).unwrap();
        let cfg = PlannerConfig::default();
        let e = plan(&grid, [3.8, 3.0], map.goal, &cfg)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("start") && e.contains("inside an obstacle"),
            "{e}"
        );
        let e = plan(&grid, [1.0, 3.0], [3.3, 3.0], &cfg)
            .unwrap_err()
            .to_string();
        assert!(e.contains("goal") && e.contains("inflation band"), "{e}");
        let e = plan(&grid, [9.0, 3.0], map.goal, &cfg)
            .unwrap_err()
            .to_string();
        assert!(e.contains("outside the map"), "{e}");
        let e = plan(&grid, [f64::NAN, 3.0], map.goal, &cfg)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not finite"), "{e}");
        // Close the gap: the obstacle reaches the floor.
        let mut closed = task1();
        closed.obstacles[0].shape = Shape::Box([3.5, 0.0, 4.1, 5.0]);
        let grid = OccupancyGrid::from_map(&closed, &GridConfig::default()).unwrap();
        let e = plan(&grid, [1.0, 3.0], closed.goal, &cfg).unwrap_err();
        assert!(matches!(e, ControlError::NoPath { .. }), "{e}");
        let bad = PlannerConfig {
            smoothing: 0.9,
            ..cfg
        };
        let e = plan(&grid, [1.0, 3.0], closed.goal, &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("PlannerConfig.smoothing"), "{e}");
    }
}
