//! Which way round the obstacles each demonstration went, and the largest
//! group of demonstrations that went the same way (docs/method.md §21).
//!
//! # Why
//! The time-indexed fits (the paper's x, θ, d_ro, d_rg, and the TP-GMMs)
//! model each variable given t alone, so GMR returns the *mean* over the
//! demonstrations at each t. When the demonstrations pass an obstacle on
//! different sides (on `corridor`, the varied layouts make the demonstrator
//! go above the circle in 9 of 20 runs and below it in 11), that mean runs
//! between the two routes, through the obstacle: the policy then follows a
//! path nothing drove and collides in every run. A mean is only a path when
//! the runs it averages went the same way round everything, so the
//! time-indexed fits keep the largest such group ([`largest_route`]).
//!
//! # How two runs are compared
//! Two paths A and B go the same way round a point c when the closed loop
//! A, then the segment from A's end to B's end, then B backwards, then the
//! segment from B's start to A's start, winds round c zero times. The
//! winding number is the loop's swept angle about c over 2π, an integer,
//! computed from each path's own swept angle (the sum of the wrapped angle
//! steps) and the two short segments'. The points are the centres of the
//! base map's obstacles' bounding boxes: a varied layout moves an obstacle
//! by less than its own half-size plus the robot's radius, so no path
//! passes between an obstacle and its base centre. Start and goal regions
//! hold no obstacle centre, so the segments joining the starts and the
//! goals never sweep round one, and "same way" is an equivalence.

use sim2d::map::Map;
use sim2d::read::RecordedRun;

use base::angle::wrap_angle;

/// The swept angle of the polyline `path` about `c` (rad): the sum of the
/// wrapped angle steps. Points at `c` itself are skipped.
fn swept_angle(path: &[[f64; 2]], c: [f64; 2]) -> f64 {
    let mut total = 0.0;
    let mut prev: Option<f64> = None;
    for p in path {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        if dx == 0.0 && dy == 0.0 {
            continue;
        }
        let a = dy.atan2(dx);
        if let Some(q) = prev {
            total += wrap_angle(a - q);
        }
        prev = Some(a);
    }
    total
}

/// The routes of a set of paths round a set of points.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Routes {
    /// The route of each path: paths with the same number went the same way
    /// round every point (numbered in order of first appearance, from 0).
    pub route: Vec<usize>,
    /// How many paths took each route.
    pub counts: Vec<usize>,
}

impl Routes {
    /// The paths of the largest route, in their order (a tie goes to the
    /// route that appears first).
    pub fn largest(&self) -> Vec<usize> {
        let best = (0..self.counts.len())
            .max_by(|&a, &b| self.counts[a].cmp(&self.counts[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        (0..self.route.len())
            .filter(|&i| self.route[i] == best)
            .collect()
    }
}

/// The routes of `paths` round `points` (module docs). A path with fewer
/// than two points is its own start and end.
pub fn routes(paths: &[Vec<[f64; 2]>], points: &[[f64; 2]]) -> Routes {
    let n = paths.len();
    // Per path and point: its own swept angle, and its start and end.
    let swept: Vec<Vec<f64>> = paths
        .iter()
        .map(|p| points.iter().map(|&c| swept_angle(p, c)).collect())
        .collect();
    let ends: Vec<([f64; 2], [f64; 2])> = paths
        .iter()
        .map(|p| match (p.first(), p.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => ([0.0; 2], [0.0; 2]),
        })
        .collect();
    let same = |a: usize, b: usize| {
        points.iter().enumerate().all(|(j, &c)| {
            let seg = |p: [f64; 2], q: [f64; 2]| swept_angle(&[p, q], c);
            let total =
                swept[a][j] + seg(ends[a].1, ends[b].1) - swept[b][j] + seg(ends[b].0, ends[a].0);
            (total / std::f64::consts::TAU).round() == 0.0
        })
    };
    let mut route = Vec::with_capacity(n);
    let mut reps: Vec<usize> = Vec::new();
    let mut counts = Vec::new();
    for i in 0..n {
        // Each run joins the first route whose first run went its way.
        match reps.iter().position(|&r| same(r, i)) {
            Some(k) => {
                route.push(k);
                counts[k] += 1;
            }
            None => {
                route.push(reps.len());
                reps.push(i);
                counts.push(1);
            }
        }
    }
    Routes { route, counts }
}

/// The centre of each obstacle's bounding box on `map`.
pub fn obstacle_centres(map: &Map) -> Vec<[f64; 2]> {
    map.obstacles
        .iter()
        .map(|o| {
            let [x0, y0, x1, y1] = o.shape.bounds();
            [0.5 * (x0 + x1), 0.5 * (y0 + y1)]
        })
        .collect()
}

/// The routes of recorded `runs` (their odometry paths) round the obstacle
/// centres of `base`, the map they were varied from.
pub fn run_routes(runs: &[(String, RecordedRun)], base: &Map) -> Routes {
    let paths: Vec<Vec<[f64; 2]>> = runs
        .iter()
        .map(|(_, r)| r.odom.iter().map(|o| [o.pose.x, o.pose.y]).collect())
        .collect();
    routes(&paths, &obstacle_centres(base))
}

/// The runs the time-indexed fits use (module docs): the largest route's,
/// or all of them when they took one route, or when no route has two runs
/// (a fit needs two demonstrations to cross-validate).
pub fn largest_route(r: &Routes) -> Vec<usize> {
    let keep = r.largest();
    if r.counts.len() <= 1 || keep.len() < 2 {
        (0..r.route.len()).collect()
    } else {
        keep
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path from (0, y0) to (4, y1) through (2, ymid).
    fn path(y0: f64, ymid: f64, y1: f64) -> Vec<[f64; 2]> {
        let mut p = Vec::new();
        for i in 0..=40 {
            let s = i as f64 / 40.0;
            let y = if s < 0.5 {
                y0 + (ymid - y0) * 2.0 * s
            } else {
                ymid + (y1 - ymid) * (2.0 * s - 1.0)
            };
            p.push([4.0 * s, y]);
        }
        p
    }

    #[test]
    fn paths_above_and_below_a_point_are_two_routes() {
        let c = [[2.0, 0.0]];
        let paths = vec![
            path(0.1, 1.0, -0.1),  // above
            path(-0.2, -1.0, 0.2), // below
            path(0.3, 0.8, 0.0),   // above
            path(0.0, 1.5, 0.3),   // above
            path(0.1, -0.7, 0.1),  // below
        ];
        let r = routes(&paths, &c);
        assert_eq!(r.route, vec![0, 1, 0, 0, 1]);
        assert_eq!(r.counts, vec![3, 2]);
        assert_eq!(largest_route(&r), vec![0, 2, 3]);
    }

    /// The mean of the paths at each of their (common) samples.
    fn mean_path(paths: &[&Vec<[f64; 2]>]) -> Vec<[f64; 2]> {
        (0..paths[0].len())
            .map(|i| {
                let n = paths.len() as f64;
                [
                    paths.iter().map(|p| p[i][0]).sum::<f64>() / n,
                    paths.iter().map(|p| p[i][1]).sum::<f64>() / n,
                ]
            })
            .collect()
    }

    #[test]
    fn the_mean_of_two_routes_crosses_the_obstacle_and_the_largest_routes_does_not() {
        // The corridor failure (docs/method.md §21) in miniature: an
        // obstacle of radius 0.3 at (2, 0), passed 1 m above or below it.
        let c = [2.0, 0.0];
        let paths = vec![
            path(0.0, 1.0, 0.0),
            path(0.1, -1.0, 0.0),
            path(-0.1, 0.9, 0.1),
            path(0.0, -1.1, -0.1),
            path(0.1, 1.1, 0.0),
        ];
        let clearance = |m: &[[f64; 2]]| {
            m.iter()
                .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]) - 0.3)
                .fold(f64::INFINITY, f64::min)
        };
        let all: Vec<&Vec<[f64; 2]>> = paths.iter().collect();
        assert!(clearance(&mean_path(&all)) < 0.0, "through the obstacle");
        let keep = largest_route(&routes(&paths, &[c]));
        assert_eq!(keep, vec![0, 2, 4]);
        let kept: Vec<&Vec<[f64; 2]>> = keep.iter().map(|&i| &paths[i]).collect();
        assert!(clearance(&mean_path(&kept)) > 0.4);
    }

    #[test]
    fn one_route_keeps_every_run() {
        let c = [[2.0, 0.0], [2.0, 5.0]];
        // All pass between the two points, from differing starts and ends.
        let paths = vec![
            path(2.0, 1.0, 2.5),
            path(2.6, 2.0, 1.9),
            path(2.2, 3.9, 2.4),
        ];
        let r = routes(&paths, &c);
        assert_eq!(r.counts, vec![3]);
        assert_eq!(largest_route(&r), vec![0, 1, 2]);
    }

    #[test]
    fn a_tie_goes_to_the_first_route_and_singletons_keep_all() {
        let c = [[2.0, 0.0]];
        let r = routes(&[path(0.0, 1.0, 0.0), path(0.0, -1.0, 0.0)], &c);
        assert_eq!(r.counts, vec![1, 1]);
        // No route has two runs: nothing to choose, every run is kept.
        assert_eq!(largest_route(&r), vec![0, 1]);
        let r = routes(
            &[
                path(0.0, -1.0, 0.0),
                path(0.0, 1.0, 0.0),
                path(0.1, 1.0, 0.0),
                path(0.1, -1.0, 0.0),
            ],
            &c,
        );
        assert_eq!(r.counts, vec![2, 2]);
        assert_eq!(largest_route(&r), vec![0, 3]);
    }

    #[test]
    fn a_full_loop_round_a_point_is_its_own_route() {
        let c = [[2.0, 0.0]];
        let straight = path(1.0, 1.0, 1.0);
        let mut looped = straight[..20].to_vec();
        // Round the point once, then on.
        for i in 0..=32 {
            let a = std::f64::consts::FRAC_PI_2 + i as f64 / 32.0 * std::f64::consts::TAU;
            looped.push([2.0 + a.cos(), a.sin()]);
        }
        looped.extend_from_slice(&straight[21..]);
        let r = routes(&[straight, looped], &c);
        assert_eq!(r.counts, vec![1, 1]);
    }
}
