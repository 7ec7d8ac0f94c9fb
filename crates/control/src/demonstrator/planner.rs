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

use super::grid::OccupancyGrid;
use super::path::Path;
use crate::error::{ControlError, Result, non_negative, positive};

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
    /// Accept a start or goal inside the inflation band (not inside an obstacle):
    /// the path then first walks out of the band by the shortest way that never
    /// gets closer to the obstacles than the endpoint itself (and ends by walking
    /// in to the goal). Default false: such an endpoint is an error.
    pub escape_band: bool,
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
            escape_band: false,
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

/// Checks that `p` is a usable start or goal (`which`) on the grid: finite,
/// inside the map, not in an obstacle, not in the inflation band. Returns its cell.
pub fn check_endpoint(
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

/// The 8-connected moves: the axis-aligned ones, then the diagonals (the
/// order decides which of equally cheap paths a search returns).
const MOVES: [(isize, isize); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// The neighbours inside an `nx` × `ny` grid of the cell with index
/// `y·nx + x`, in [`MOVES`] order: `(x, y, diagonal)`.
fn neighbours(cell: usize, nx: usize, ny: usize) -> impl Iterator<Item = (usize, usize, bool)> {
    let (cx, cy) = ((cell % nx) as isize, (cell / nx) as isize);
    MOVES.into_iter().filter_map(move |(dx, dy)| {
        let (x, y) = (cx + dx, cy + dy);
        (x >= 0 && y >= 0 && x < nx as isize && y < ny as isize).then_some((
            x as usize,
            y as usize,
            dx != 0 && dy != 0,
        ))
    })
}

/// The cells from index `s` to index `t` of a search tree, by following
/// `parent` back from `t`.
fn trace_back(parent: &[usize], s: usize, t: usize, nx: usize) -> Vec<Cell> {
    let mut cells = vec![(t % nx, t / nx)];
    let mut c = t;
    while c != s {
        c = parent[c];
        cells.push((c % nx, c / nx));
    }
    cells.reverse();
    cells
}

/// The shortest 8-connected walk from `from` to the nearest traversable cell
/// over cells at least as clear as `from` (and not occupied): the cells from
/// `from` to that cell, both included.
fn escape_walk(grid: &OccupancyGrid, from: (usize, usize)) -> Option<Vec<(usize, usize)>> {
    let (nx, ny) = (grid.width(), grid.height());
    let floor = grid.clearance(from.0, from.1);
    let mut dist = vec![f64::INFINITY; nx * ny];
    let mut parent = vec![usize::MAX; nx * ny];
    let mut open = BinaryHeap::new();
    let s = from.1 * nx + from.0;
    dist[s] = 0.0;
    let mut order = 0u64;
    open.push(Open {
        f: 0.0,
        order,
        cell: s,
    });
    while let Some(Open { f, cell, .. }) = open.pop() {
        if f > dist[cell] {
            continue;
        }
        if grid.is_traversable(cell % nx, cell / nx) {
            return Some(trace_back(&parent, s, cell, nx));
        }
        for (x, y, diagonal) in neighbours(cell, nx, ny) {
            if grid.is_occupied(x, y) || grid.clearance(x, y) < floor {
                continue;
            }
            let n = y * nx + x;
            let step = if diagonal {
                std::f64::consts::SQRT_2
            } else {
                1.0
            };
            if dist[cell] + step < dist[n] {
                dist[n] = dist[cell] + step;
                parent[n] = cell;
                order += 1;
                open.push(Open {
                    f: dist[n],
                    order,
                    cell: n,
                });
            }
        }
    }
    None
}

/// A grid cell `(ix, iy)`.
type Cell = (usize, usize);

/// The A* cell of an endpoint, and the walk out of the inflation band to it
/// (empty when the endpoint's own cell is traversable).
fn endpoint(
    grid: &OccupancyGrid,
    p: [f64; 2],
    which: &'static str,
    escape: bool,
) -> Result<(Cell, Vec<Cell>)> {
    let err = match check_endpoint(grid, p, which) {
        Ok(cell) => return Ok((cell, Vec::new())),
        Err(e) => e,
    };
    // Only a point in the band (in the map, not in an obstacle) can walk out.
    let Some(cell) = grid
        .cell_of(p)
        .filter(|&(x, y)| escape && !grid.is_occupied(x, y))
    else {
        return Err(err);
    };
    let walk = escape_walk(grid, cell).ok_or(ControlError::Blocked {
        which,
        x: p[0],
        y: p[1],
        reason: "in the inflation band with no way out of it",
        needed: grid.config().inflation_radius(),
    })?;
    Ok((walk[walk.len() - 1], walk))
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
            return Some(trace_back(&parent, s, t, nx));
        }
        closed[cell] = true;
        let (cx, cy) = (cell % nx, cell / nx);
        for (x, y, diagonal) in neighbours(cell, nx, ny) {
            if !grid.is_traversable(x, y) {
                continue;
            }
            if diagonal && !(grid.is_traversable(x, cy) && grid.is_traversable(cx, y)) {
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
    // The ends exactly: `length · n / n` may round below the length.
    let mut pts: Vec<[f64; 2]> = (0..n)
        .map(|k| path.point_at(path.length() * k as f64 / n as f64))
        .collect();
    pts.push(path.end());
    pts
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
    let (s, s_walk) = endpoint(grid, start, "start", config.escape_band)?;
    let (g, g_walk) = endpoint(grid, goal, "goal", config.escape_band)?;
    let cells = astar(grid, s, g, config.cost_weight).ok_or(ControlError::NoPath {
        sx: start[0],
        sy: start[1],
        gx: goal[0],
        gy: goal[1],
    })?;
    // Exact endpoints instead of their cell centres (when they are traversable).
    let mut pts: Vec<[f64; 2]> = cells.iter().map(|&(x, y)| grid.centre(x, y)).collect();
    if s_walk.is_empty() {
        pts[0] = start;
    }
    if g_walk.is_empty() {
        let last = pts.len() - 1;
        pts[last] = goal;
    }
    if pts.len() == 1 {
        pts.push(pts[0]);
    }
    if config.shortcut {
        pts = shortcut(grid, &pts, config.cost_weight);
    }
    if config.smoothing_iterations > 0 && pts.len() > 1 {
        pts = resample(&Path::new(pts)?, config.spacing);
        smooth(grid, &mut pts, config);
    }
    if s_walk.is_empty() && g_walk.is_empty() {
        return Path::new(pts);
    }
    // Walk out of the band to the A* start, and from the A* goal in to the goal.
    let centre = |&(x, y): &(usize, usize)| grid.centre(x, y);
    let mut full = Vec::with_capacity(pts.len() + s_walk.len() + g_walk.len() + 2);
    if !s_walk.is_empty() {
        full.push(start);
        full.extend(s_walk[1..s_walk.len() - 1].iter().map(centre));
    }
    full.extend(pts);
    if !g_walk.is_empty() {
        full.extend(g_walk[1..g_walk.len() - 1].iter().rev().map(centre));
        full.push(goal);
    }
    Path::new(full)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demonstrator::grid::GridConfig;
    use sim2d::map::{Map, Obstacle, Shape, StartRegion};

    /// The paper's task 1 geometry (docs/method.md §3), built here so the test does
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
            .map(|&p| map.distance_to_obstacles(p))
            .fold(f64::INFINITY, f64::min);
        // The cell sampling may put a point up to half a cell diagonal inside the band.
        assert!(min >= gc.inflation_radius() - 0.036, "min clearance {min}");
        // Smooth: no turn sharper than 20° between consecutive 5 cm legs.
        let pts = path.points();
        for w in pts.windows(3) {
            let a = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
            let b = (w[2][1] - w[1][1]).atan2(w[2][0] - w[1][0]);
            let turn = base::angle::wrap_angle(b - a);
            assert!(turn.abs() < 20f64.to_radians(), "turn {turn} at {:?}", w[1]);
        }
        // Not much longer than the shortest route through the gap's inflated corner.
        assert!(path.length() < 8.0, "length {}", path.length());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// Whatever the obstacles and endpoints: either a clear error, or a path
        /// from start to goal whose every point keeps the inflation radius
        /// (up to the half-cell sampling slack) — never a panic.
        #[test]
        fn plans_keep_clearance_or_fail_cleanly(
            boxes in proptest::collection::vec((0.3f64..6.0, 0.3f64..4.0, 0.1f64..1.2, 0.1f64..1.5), 0..4),
            circle in (1.0f64..6.5, 1.0f64..4.0, 0.1f64..0.6),
            tri in (1.0f64..6.0, 1.0f64..3.5),
            s in (0.2f64..7.3, 0.2f64..4.8),
            g in (0.2f64..7.3, 0.2f64..4.8),
            escape_band in proptest::bool::ANY,
        ) {
            let mut map = task1();
            map.obstacles = boxes
                .iter()
                .map(|&(x, y, w, h)| Obstacle { shape: Shape::Box([x, y, (x + w).min(7.5), (y + h).min(5.0)]) })
                .collect();
            map.obstacles.push(Obstacle { shape: Shape::Circle([circle.0, circle.1, circle.2]) });
            map.obstacles.push(Obstacle {
                shape: Shape::Polygon(vec![[tri.0, tri.1], [tri.0 + 0.8, tri.1], [tri.0 + 0.2, tri.1 + 0.9]]),
            });
            let gc = GridConfig::default();
            let grid = OccupancyGrid::from_map(&map, &gc).unwrap();
            let cfg = PlannerConfig { escape_band, ..Default::default() };
            match plan(&grid, [s.0, s.1], [g.0, g.1], &cfg) {
                Ok(path) => {
                    proptest::prop_assert_eq!(path.start(), [s.0, s.1]);
                    proptest::prop_assert_eq!(path.end(), [g.0, g.1]);
                    let floor = gc
                        .inflation_radius()
                        .min(map.distance_to_obstacles([s.0, s.1]))
                        .min(map.distance_to_obstacles([g.0, g.1]));
                    // Cell sampling slack: half a cell diagonal on the A* part, and
                    // up to three on a walk out of the band (the cell clearance is a
                    // lower bound that may sit two half-diagonals below the truth).
                    let slack = if floor < gc.inflation_radius() { 0.107 } else { 0.036 };
                    for &p in path.points() {
                        let d = map.distance_to_obstacles(p);
                        proptest::prop_assert!(d >= floor - slack, "{:?} at {}", p, d);
                    }
                }
                Err(ControlError::Blocked { .. } | ControlError::NoPath { .. }) => {}
                Err(e) => proptest::prop_assert!(false, "unexpected error {}", e),
            }
        }
    }

    #[test]
    fn escape_mode_walks_out_of_the_band_and_into_a_goal_in_it() {
        let map = task1();
        let gc = GridConfig::default();
        let grid = OccupancyGrid::from_map(&map, &gc).unwrap();
        let cfg = PlannerConfig {
            escape_band: true,
            ..Default::default()
        };
        // 0.22 m from the left wall and from the obstacle's left face.
        let (start, goal) = ([0.22, 3.0], [3.28, 3.0]);
        let path = plan(&grid, start, goal, &cfg).unwrap();
        assert_eq!(path.start(), start);
        assert_eq!(path.end(), goal);
        // Never closer to anything than the endpoints themselves (up to the cell slack).
        let floor = map
            .distance_to_obstacles(start)
            .min(map.distance_to_obstacles(goal));
        for &p in path.points() {
            assert!(map.distance_to_obstacles(p) >= floor - 0.036, "{p:?}");
        }
        // Still an error inside an obstacle, or without the option.
        let e = plan(&grid, [3.8, 3.0], map.goal, &cfg)
            .unwrap_err()
            .to_string();
        assert!(e.contains("inside an obstacle"), "{e}");
        assert!(plan(&grid, start, map.goal, &PlannerConfig::default()).is_err());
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
