//! The current scan's returns split into obstacles.
//!
//! Consecutive beams belong to one cluster while both are returns and their
//! points are closer than `jump_abs + jump_rel · r` (r the farther range):
//! 10 cm plus 3 cm per metre by default. The relative part absorbs the
//! spacing of points on a surface seen at a slant (it grows with range) and
//! the range noise (σ = 1.5e-3 · r², 2.4 cm at 4 m); the absolute part is
//! well below the 0.35 m diameter of the robot, so two obstacles the robot
//! cannot pass between may merge but a gap it can pass through splits them.
//! A `+∞` or `−∞` beam ends a cluster; up to [`ClusterConfig::max_invalid_gap`]
//! invalid (NaN) beams in a row are skipped over.
//!
//! A cluster is **clipped** when its true outline may be larger than what is
//! seen: it touches an edge of a cone-shaped scan, its neighbouring beam is
//! `−∞`, invalid, or a closer return that occludes it, or it reaches into
//! the last [`ClusterConfig::far_band`] before `range_max` (where noise
//! pushes part of a surface beyond the range). Its centroid then slides as
//! the view changes, so the tracker trusts it less. A cluster wider than
//! [`ClusterConfig::max_object_extent`] is **structure** (a wall, a long
//! box side): the memory keeps it, the tracker ignores it, because the
//! centroid of the visible part of a wall moves with the robot.

use super::{Beam, ScanFrame};
use crate::error::{ControlError, Result, non_negative, positive};

/// Parameters of the clustering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterConfig {
    /// Absolute part of the break distance between consecutive points (m), > 0.
    pub jump_abs: f64,
    /// Part of the break distance per metre of range, ≥ 0.
    pub jump_rel: f64,
    /// Fewest returns in a cluster, ≥ 1; smaller ones are dropped as noise.
    pub min_points: usize,
    /// Most invalid beams in a row inside one cluster.
    pub max_invalid_gap: usize,
    /// Radius (m) beyond which a cluster is structure, not an object; > 0.
    pub max_object_extent: f64,
    /// Band before `range_max` (m) in which a cluster counts as clipped, ≥ 0.
    pub far_band: f64,
}

impl Default for ClusterConfig {
    fn default() -> Self {
        Self {
            jump_abs: 0.10,
            jump_rel: 0.03,
            min_points: 3,
            max_invalid_gap: 3,
            max_object_extent: 0.5,
            far_band: 0.25,
        }
    }
}

impl ClusterConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        positive("ClusterConfig.jump_abs", self.jump_abs)?;
        non_negative("ClusterConfig.jump_rel", self.jump_rel)?;
        positive("ClusterConfig.max_object_extent", self.max_object_extent)?;
        non_negative("ClusterConfig.far_band", self.far_band)?;
        if self.min_points == 0 {
            return Err(ControlError::InvalidArgument {
                name: "ClusterConfig.min_points",
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// One obstacle of the current scan, in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cluster {
    /// Mean of its returns (m): the centroid of the visible surface, so
    /// biased towards the sensor by up to the object's radius.
    pub centroid: [f64; 2],
    /// Largest distance from the centroid to one of its returns (m).
    pub extent: f64,
    /// Bounding box `[xmin, ymin, xmax, ymax]` of its returns (m).
    pub bbox: [f64; 4],
    /// Number of returns.
    pub n_points: usize,
    /// First beam (counter-clockwise order).
    pub first_beam: usize,
    /// Last beam (may be below `first_beam` for a cluster across the seam
    /// of a full ring).
    pub last_beam: usize,
    /// Smallest range of its returns (m).
    pub min_range: f64,
    /// Whether more of it may be hidden (see the module docs).
    pub clipped: bool,
    /// Whether it is too wide to be an object (see the module docs).
    pub structure: bool,
}

/// The distance between two points of a scan. Plain sqrt, not `hypot`:
/// hypot's overflow care is a libm call per beam pair (a fifth of the
/// safety layer's step, measured), and a scan's points are metres apart.
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    (dx * dx + dy * dy).sqrt()
}

/// A run of beams being grown.
#[derive(Debug, Clone, Copy)]
struct Run {
    first: usize,
    last: usize,
    last_point: [f64; 2],
    last_range: f64,
}

/// Splits the scan (`beams`, with `points[i]` the odometry-frame point of a
/// return) into `out`, replacing its content.
pub(crate) fn cluster_scan(
    cfg: &ClusterConfig,
    frame: &ScanFrame,
    beams: &[Beam],
    points: &[[f64; 2]],
    out: &mut Vec<Cluster>,
) {
    out.clear();
    let n = beams.len().min(points.len());
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut cur: Option<Run> = None;
    let mut gap = 0;
    for i in 0..n {
        match beams[i] {
            Beam::Return(r) => {
                let p = points[i];
                let joins = cur.is_some_and(|c| {
                    let d = dist(p, c.last_point);
                    d <= cfg.jump_abs + cfg.jump_rel * r.max(c.last_range)
                });
                if joins {
                    if let Some(c) = cur.as_mut() {
                        c.last = i;
                        c.last_point = p;
                        c.last_range = r;
                    }
                } else {
                    if let Some(c) = cur {
                        runs.push((c.first, c.last));
                    }
                    cur = Some(Run {
                        first: i,
                        last: i,
                        last_point: p,
                        last_range: r,
                    });
                }
                gap = 0;
            }
            Beam::Invalid if gap < cfg.max_invalid_gap => gap += 1,
            _ => {
                if let Some(c) = cur.take() {
                    runs.push((c.first, c.last));
                }
                gap = 0;
            }
        }
    }
    if let Some(c) = cur {
        runs.push((c.first, c.last));
    }
    // A full ring has no edge: a run ending at the last beam and one starting
    // at beam 0 are one obstacle when their ends are close.
    if frame.full_ring && runs.len() >= 2 {
        let (f0, l0) = runs[0];
        let (fl, ll) = runs[runs.len() - 1];
        if f0 == 0
            && ll == n - 1
            && let (Beam::Return(ra), Beam::Return(rb)) = (beams[ll], beams[f0])
        {
            let (a, b) = (points[ll], points[f0]);
            if dist(a, b) <= cfg.jump_abs + cfg.jump_rel * ra.max(rb) {
                runs.pop();
                runs[0] = (fl, l0);
            }
        }
    }
    for (first, last) in runs {
        if let Some(c) = summarise(cfg, frame, beams, points, first, last) {
            out.push(c);
        }
    }
}

/// Indices `first..=last`, wrapping round `n` when `last < first`.
fn members(first: usize, last: usize, n: usize) -> impl Iterator<Item = usize> {
    let len = if last >= first {
        last - first + 1
    } else {
        n - first + last + 1
    };
    (0..len).map(move |k| (first + k) % n)
}

fn summarise(
    cfg: &ClusterConfig,
    frame: &ScanFrame,
    beams: &[Beam],
    points: &[[f64; 2]],
    first: usize,
    last: usize,
) -> Option<Cluster> {
    let n = beams.len();
    let mut sum = [0.0; 2];
    let mut count = 0usize;
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut min_range = f64::INFINITY;
    let mut max_range: f64 = 0.0;
    for i in members(first, last, n) {
        if let Beam::Return(r) = beams[i] {
            let p = points[i];
            sum[0] += p[0];
            sum[1] += p[1];
            count += 1;
            bbox = [
                bbox[0].min(p[0]),
                bbox[1].min(p[1]),
                bbox[2].max(p[0]),
                bbox[3].max(p[1]),
            ];
            min_range = min_range.min(r);
            max_range = max_range.max(r);
        }
    }
    if count < cfg.min_points {
        return None;
    }
    let centroid = [sum[0] / count as f64, sum[1] / count as f64];
    let extent = members(first, last, n)
        .filter(|&i| matches!(beams[i], Beam::Return(_)))
        .map(|i| dist(points[i], centroid))
        .fold(0.0, f64::max);
    let edge_range = |i: usize| match beams[i] {
        Beam::Return(r) => r,
        _ => f64::INFINITY,
    };
    // Is the neighbour `j` of the end beam `end` hiding part of the cluster?
    let hides = |j: Option<usize>, end: usize| match j {
        None => true,
        Some(j) => match beams[j] {
            Beam::NoReturn => false,
            Beam::TooClose | Beam::Invalid => true,
            Beam::Return(r) => r < edge_range(end),
        },
    };
    let before = if first > 0 {
        Some(first - 1)
    } else {
        frame.full_ring.then_some(n - 1)
    };
    let after = if last + 1 < n {
        Some(last + 1)
    } else {
        frame.full_ring.then_some(0)
    };
    let clipped =
        hides(before, first) || hides(after, last) || max_range > frame.range_max - cfg.far_band;
    Some(Cluster {
        centroid,
        extent,
        bbox,
        n_points: count,
        first_beam: first,
        last_beam: last,
        min_range,
        clipped,
        structure: extent > cfg.max_object_extent,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Beams at 0.01 rad steps from -0.5 rad, sensor at the origin facing +x.
    fn scan(ranges: &[f64]) -> (ScanFrame, Vec<Beam>, Vec<[f64; 2]>) {
        let frame = ScanFrame::new([0.0; 2], 0.0, -0.5, 0.01, ranges.len(), 4.0);
        let beams: Vec<Beam> = ranges
            .iter()
            .map(|&r| Beam::classify(r, 0.45, 4.0))
            .collect();
        let points = beams
            .iter()
            .enumerate()
            .map(|(i, b)| match b {
                Beam::Return(r) => {
                    let a = -0.5 + 0.01 * i as f64;
                    [r * a.cos(), r * a.sin()]
                }
                _ => [f64::NAN; 2],
            })
            .collect();
        (frame, beams, points)
    }

    #[test]
    fn splits_at_range_jumps_and_marks_occlusion() {
        // Wall at 3 m, a post at 1.5 m in front of beams 40..=49, a gap of
        // no return, then the wall again.
        let mut r = vec![3.0; 101];
        for x in &mut r[40..50] {
            *x = 1.5;
        }
        for x in &mut r[70..75] {
            *x = f64::INFINITY;
        }
        r[20] = f64::NAN;
        let (frame, beams, points) = scan(&r);
        let mut out = Vec::new();
        cluster_scan(&ClusterConfig::default(), &frame, &beams, &points, &mut out);
        let ranges: Vec<(usize, usize)> = out.iter().map(|c| (c.first_beam, c.last_beam)).collect();
        assert_eq!(ranges, vec![(0, 39), (40, 49), (50, 69), (75, 100)]);
        let post = out[1];
        assert!(!post.clipped && !post.structure && post.n_points == 10);
        assert!((post.centroid[0] - 1.5 * (0.045f64).cos()).abs() < 0.01);
        // The wall pieces next to the post are occluded by it; the first
        // and last touch the cone's edges.
        assert!(out[0].clipped && out[2].clipped && out[3].clipped);
        // The wall to the left of the post is 1.2 rad · 3 m ≈ 1.2 m wide.
        assert!(out[0].structure);
    }

    #[test]
    fn tiny_runs_are_noise() {
        let mut r = vec![f64::INFINITY; 50];
        r[10] = 2.0;
        r[11] = 2.0;
        let (frame, beams, points) = scan(&r);
        let mut out = Vec::new();
        cluster_scan(&ClusterConfig::default(), &frame, &beams, &points, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn full_ring_merges_across_the_seam() {
        let n = 360;
        let inc = std::f64::consts::TAU / n as f64;
        let frame = ScanFrame::new([0.0; 2], 0.0, -std::f64::consts::PI, inc, n, 3.5);
        let mut beams = vec![Beam::NoReturn; n];
        let mut points = vec![[f64::NAN; 2]; n];
        for i in (0..5).chain(355..360) {
            beams[i] = Beam::Return(2.0);
            let a = -std::f64::consts::PI + inc * i as f64;
            points[i] = [2.0 * a.cos(), 2.0 * a.sin()];
        }
        let mut out = Vec::new();
        cluster_scan(&ClusterConfig::default(), &frame, &beams, &points, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(
            (out[0].first_beam, out[0].last_beam, out[0].n_points),
            (355, 4, 10)
        );
        assert!((out[0].centroid[0] + 2.0).abs() < 0.02 && out[0].centroid[1].abs() < 0.02);
    }
}
