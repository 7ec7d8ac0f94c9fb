//! Perception for a local planner, from the scan and the odometry only (no
//! ground truth, no map): a short-term obstacle memory, clusters of the
//! current scan, and a constant-velocity tracker of those clusters.
//!
//! - [`memory`]: returns kept in the odometry frame for 2.5 s on a 3 cm
//!   grid, cleared where a later scan sees through them, so that what left
//!   the 57° cone is still known and what moved away is forgotten;
//! - [`cluster`]: the current scan's returns split into obstacles at range
//!   jumps, with centroid and extent;
//! - [`tracker`]: one Kalman filter per cluster, state `[x, y, vx, vy]` in
//!   the odometry frame, gated nearest-neighbour association, and a `moving`
//!   flag only when the speed is confidently above a threshold.
//!
//! [`Perception`] runs the three on each new scan of a [`SensorView`].
//!
//! # Where a return is
//! A scan is taken between two control steps (at 30 Hz against a 20 Hz
//! control loop), so its stamp is older than the view's odometry. The
//! sensor pose of a scan is the odometry pose **at the scan's stamp**,
//! interpolated between the two latest views' poses (linear in x, y and
//! heading: exact for the constant twist of one control step up to the arc's
//! sagitta, a millimetre at 0.7 m/s), moved `mount_offset` ahead along the
//! heading. Beam `i` points at `angle_min + i · angle_increment` in the sensor
//! frame, as the scan says.
//!
//! # Beams (ROS `sensor_msgs/LaserScan`, REP 117)
//! | range | meaning | memory | clusters |
//! |---|---|---|---|
//! | finite in `[range_min, range_max]` | a return | stored; clears what it sees through | a point |
//! | `+∞` | nothing within `range_max` | clears what lies closer than `range_max` less the margin | ends a cluster |
//! | `−∞` | blocked closer than `range_min` | nothing stored (where is unknown), clears nothing | ends a cluster, which is marked clipped |
//! | NaN, or finite outside the limits | invalid | ignored | skipped (up to 3 in a row) |
//!
//! No beam value can put a NaN into the memory, the clusters or the tracks.
//!
//! # Use
//! Call [`Perception::update`] at every control step with the view; it
//! processes a scan once (by its stamp) and returns whether it did.

pub mod cluster;
pub mod memory;
pub mod tracker;

use sim2d::{LaserScan, Pose2};

use crate::controller::SensorView;
use crate::error::{ControlError, Result};
use cluster::{Cluster, ClusterConfig};
use memory::{MemoryConfig, ObstacleMemory};
use tracker::{Track, Tracker, TrackerConfig};

/// One beam of a scan, classified by the ROS conventions (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Beam {
    /// A return at this range (m).
    Return(f64),
    /// `+∞`: nothing within `range_max`.
    NoReturn,
    /// `−∞`: something closer than `range_min`.
    TooClose,
    /// NaN, or a finite range outside `[range_min, range_max]`.
    Invalid,
}

impl Beam {
    /// Classifies `r` for a sensor with these limits.
    pub fn classify(r: f64, range_min: f64, range_max: f64) -> Beam {
        if r.is_nan() {
            Beam::Invalid
        } else if r == f64::INFINITY {
            Beam::NoReturn
        } else if r == f64::NEG_INFINITY {
            Beam::TooClose
        } else if r >= range_min && r <= range_max {
            Beam::Return(r)
        } else {
            Beam::Invalid
        }
    }
}

/// Where a scan was taken from, in the odometry frame, and its beam layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanFrame {
    /// Sensor origin (m).
    pub origin: [f64; 2],
    /// Sensor heading (rad).
    pub heading: f64,
    /// Angle of beam 0 in the sensor frame (rad).
    pub angle_min: f64,
    /// Angle between beams (rad).
    pub angle_increment: f64,
    /// Number of beams.
    pub n_beams: usize,
    /// Maximum range (m).
    pub range_max: f64,
    /// Whether the beams go all the way round (the first and last are neighbours).
    pub full_ring: bool,
    /// For a cone inside the front half-plane, the unit directions one beam
    /// increment outside its first and last beams (lower bearing, then
    /// upper): a point beyond them is outside the cone, told by two cross
    /// products before `atan2` ([`ScanFrame::beam_of`]).
    front_cone: Option<[[f64; 2]; 2]>,
}

impl ScanFrame {
    /// A frame from its parts.
    pub fn new(
        origin: [f64; 2],
        heading: f64,
        angle_min: f64,
        angle_increment: f64,
        n_beams: usize,
        range_max: f64,
    ) -> Self {
        use std::f64::consts::FRAC_PI_2;
        let full_ring = angle_increment.abs() * n_beams as f64 >= std::f64::consts::TAU - 1e-9;
        let last = angle_min + angle_increment * (n_beams as f64 - 1.0);
        let (lo, hi) = (
            angle_min.min(last) - angle_increment.abs(),
            angle_min.max(last) + angle_increment.abs(),
        );
        // NaN bounds fail the comparisons: no shortcut then.
        let front_cone =
            (!full_ring && n_beams > 1 && lo > -FRAC_PI_2 && hi < FRAC_PI_2).then(|| {
                let (sl, cl) = lo.sin_cos();
                let (sh, ch) = hi.sin_cos();
                [[cl, sl], [ch, sh]]
            });
        Self {
            origin,
            heading,
            angle_min,
            angle_increment,
            n_beams,
            range_max,
            full_ring,
            front_cone,
        }
    }

    /// The beam nearest to the point `(x, y)` of the sensor frame, if the
    /// point is inside the scan's cone.
    pub fn beam_of(&self, x: f64, y: f64) -> Option<usize> {
        use crate::exact_math::{rem_euclid_tau, round};
        use std::f64::consts::{FRAC_PI_2, PI};
        let n = self.n_beams;
        if n == 0 || (x == 0.0 && y == 0.0) {
            return None;
        }
        let inc = self.angle_increment;
        let (a0, a1) = (self.angle_min, self.angle_min + inc * (n as f64 - 1.0));
        // Cheap rejection of the points behind a cone narrower than 180°
        // (most of the memory, once the robot has turned), before atan2.
        if !self.full_ring && a0.min(a1) > -FRAC_PI_2 && a0.max(a1) < FRAC_PI_2 && x <= 0.0 {
            return None;
        }
        // Beside the cone (x > 0 here, as the cone lies in the front half):
        // past a bound that is a whole increment outside the last beam, so
        // past the half increment within which a point still rounds to it;
        // the cross products' rounding is some 1e-16 of that margin.
        if let Some([l, h]) = self.front_cone
            && (h[0] * y - h[1] * x > 0.0 || l[0] * y - l[1] * x < 0.0)
        {
            return None;
        }
        let bearing = y.atan2(x);
        if inc.is_nan() || inc == 0.0 {
            // One beam: the point must be on it (within half a degree).
            return (rem_euclid_tau(bearing - self.angle_min + PI) - PI)
                .abs()
                .lt(&0.5f64.to_radians())
                .then_some(0);
        }
        // A negative increment (a clockwise scan) is the mirror image.
        let diff = (bearing - self.angle_min) * inc.signum();
        let rel = if self.full_ring {
            rem_euclid_tau(diff)
        } else {
            // Into [−π, π) from beam 0, so a cone that straddles ±π is
            // handled.
            rem_euclid_tau(diff + PI) - PI
        };
        let k = round(rel / inc.abs());
        if self.full_ring {
            Some((k as usize) % n)
        } else if k < 0.0 || k > n as f64 - 1.0 {
            None
        } else {
            Some(k as usize)
        }
    }
}

/// Counts of the beams of the last processed scan by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanSummary {
    /// Valid returns.
    pub returns: usize,
    /// `+∞` beams.
    pub no_return: usize,
    /// `−∞` beams: something is closer than `range_min`, direction known,
    /// range not. A planner should treat it as an obstacle right in front.
    pub too_close: usize,
    /// NaN or out-of-limits beams.
    pub invalid: usize,
}

/// Parameters of the whole [`Perception`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PerceptionConfig {
    /// The memory's.
    pub memory: MemoryConfig,
    /// The clustering's.
    pub cluster: ClusterConfig,
    /// The tracker's.
    pub tracker: TrackerConfig,
}

/// The odometry of the two latest views, for the pose at a scan's stamp:
/// a scan is taken within the control period before the view that
/// delivers it. Shared by the perception and the scan-matched odometry
/// (`crate::localise`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct OdometryHistory {
    /// `(t, odometry pose)`, oldest first.
    views: [Option<(f64, Pose2)>; 2],
}

impl OdometryHistory {
    /// Records the view at `t` unless it is not newer than the latest one;
    /// returns the latest one before it, if any, when recorded.
    pub(crate) fn record(&mut self, t: f64, pose: Pose2) -> Option<Option<(f64, Pose2)>> {
        if self.views[1].is_none_or(|(t1, _)| t > t1) {
            let before = self.views[1];
            self.views = [before, Some((t, pose))];
            Some(before)
        } else {
            None
        }
    }

    /// The odometry pose at `stamp`, interpolated between the two latest
    /// views (the latest one's after it, the earlier one's before both).
    pub(crate) fn pose_at(&self, stamp: f64) -> Pose2 {
        match self.views {
            [Some((t0, p0)), Some((t1, p1))] if stamp < t1 => {
                if stamp <= t0 {
                    return p0;
                }
                let a = (stamp - t0) / (t1 - t0);
                let dth = base::angle::wrap_angle(p1.theta - p0.theta);
                Pose2 {
                    x: p0.x + a * (p1.x - p0.x),
                    y: p0.y + a * (p1.y - p0.y),
                    theta: p0.theta + a * dth,
                }
            }
            [_, Some((_, p1))] => p1,
            // The current pose is recorded before this is asked.
            [_, None] => Pose2::default(),
        }
    }
}

/// Memory, clusters and tracks, updated from each new scan (see the module docs).
///
/// ```
/// use control::controller::{RobotSpec, SensorView};
/// use control::perception::{Perception, PerceptionConfig};
/// use sim2d::world::{World, WorldConfig};
/// use sim2d::{Map, Pose2, Twist};
///
/// let map = Map::builtin("task1")?;
/// let config = WorldConfig::default();
/// let spec = RobotSpec::from_world(&config);
/// let mut world = World::new(&map, config)?;
/// world.reset(Pose2 { x: 1.0, y: 3.0, theta: 0.0 }, 1)?;
/// let mut perception = Perception::new(PerceptionConfig::default())?;
/// for _ in 0..20 {
///     let obs = world.step(Twist { v: 0.3, omega: 0.0 })?;
///     let view = SensorView::from_observation(&obs, map.goal, &spec);
///     perception.update(&view)?;
/// }
/// // The box at x = 3.5 is remembered, and it does not move.
/// assert!(perception.memory().points().iter().any(|p| (p.p[0] - 3.5).abs() < 0.05));
/// assert!(perception.tracks().iter().all(|t| !t.moving()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Perception {
    memory: ObstacleMemory,
    cluster_config: ClusterConfig,
    tracker: Tracker,
    clusters: Vec<Cluster>,
    /// The two latest views' odometry.
    odom: OdometryHistory,
    last_stamp: Option<f64>,
    summary: ScanSummary,
    frame: Option<ScanFrame>,
    beams: Vec<Beam>,
    points: Vec<[f64; 2]>,
    /// Unit beam directions in the sensor frame, for `dirs_key`'s layout.
    dirs: Vec<[f64; 2]>,
    dirs_key: (u64, u64, usize),
}

impl Perception {
    /// Empty perception; fails on an invalid `config`, naming the field.
    pub fn new(config: PerceptionConfig) -> Result<Self> {
        config.cluster.validate()?;
        Ok(Self {
            memory: ObstacleMemory::new(config.memory)?,
            cluster_config: config.cluster,
            tracker: Tracker::new(config.tracker)?,
            clusters: Vec::new(),
            odom: OdometryHistory::default(),
            last_stamp: None,
            summary: ScanSummary::default(),
            frame: None,
            beams: Vec::new(),
            points: Vec::new(),
            dirs: Vec::new(),
            dirs_key: (0, 0, usize::MAX),
        })
    }

    /// Forgets everything (a new episode).
    pub fn reset(&mut self) {
        self.memory.clear();
        self.tracker.clear();
        self.clusters.clear();
        self.odom = OdometryHistory::default();
        self.last_stamp = None;
        self.summary = ScanSummary::default();
        self.frame = None;
    }

    /// Takes one control step's view: records its odometry and, if its scan
    /// is newer than the last one processed, runs memory, clustering and
    /// tracking on it. Returns whether a scan was processed.
    ///
    /// # Errors
    /// [`ControlError::InvalidArgument`] for a non-finite time, odometry
    /// pose, scan stamp or beam layout (a broken driver, not a bad beam:
    /// beams may hold any value).
    pub fn update(&mut self, view: &SensorView<'_>) -> Result<bool> {
        self.update_parts(
            view.t,
            view.odom.pose,
            view.scan,
            view.spec.sensor.mount_offset,
        )
    }

    /// [`Perception::update`] from the parts of a view: the time `t`, the
    /// odometry pose at `t`, the latest scan and the sensor's mount offset
    /// ahead of the robot centre (m).
    ///
    /// # Errors
    /// As [`Perception::update`].
    pub fn update_parts(
        &mut self,
        t: f64,
        odom_pose: Pose2,
        scan: &LaserScan,
        mount_offset: f64,
    ) -> Result<bool> {
        let bad = |name: &'static str, v: f64| ControlError::InvalidArgument {
            name,
            reason: format!("must be finite, found {v}: check the odometry and scan driver"),
        };
        for (name, v) in [
            ("view.t", t),
            ("view.odom.pose.x", odom_pose.x),
            ("view.odom.pose.y", odom_pose.y),
            ("view.odom.pose.theta", odom_pose.theta),
            ("mount_offset", mount_offset),
            ("scan.stamp", scan.stamp),
            ("scan.angle_min", scan.angle_min),
            ("scan.angle_increment", scan.angle_increment),
            ("scan.range_min", scan.range_min),
            ("scan.range_max", scan.range_max),
        ] {
            if !v.is_finite() {
                return Err(bad(name, v));
            }
        }
        self.odom.record(t, odom_pose);
        if self.last_stamp.is_some_and(|s| scan.stamp <= s) {
            return Ok(false);
        }
        self.last_stamp = Some(scan.stamp);
        let pose = self.odom.pose_at(scan.stamp);
        let (s, c) = pose.theta.sin_cos();
        let frame = ScanFrame::new(
            [pose.x + mount_offset * c, pose.y + mount_offset * s],
            pose.theta,
            scan.angle_min,
            scan.angle_increment,
            scan.ranges.len(),
            scan.range_max,
        );
        self.process(&frame, scan);
        Ok(true)
    }

    fn process(&mut self, frame: &ScanFrame, scan: &LaserScan) {
        let n = scan.ranges.len();
        let key = (scan.angle_min.to_bits(), scan.angle_increment.to_bits(), n);
        if key != self.dirs_key {
            self.dirs = (0..n)
                .map(|i| {
                    let (s, c) = (scan.angle_min + scan.angle_increment * i as f64).sin_cos();
                    [c, s]
                })
                .collect();
            self.dirs_key = key;
        }
        let (hs, hc) = frame.heading.sin_cos();
        self.beams.clear();
        self.points.clear();
        let mut summary = ScanSummary::default();
        for (&r, &[bc, bs]) in scan.ranges.iter().zip(&self.dirs) {
            let beam = Beam::classify(r, scan.range_min, scan.range_max);
            let p = match beam {
                Beam::Return(r) => {
                    summary.returns += 1;
                    let (c, s) = (hc * bc - hs * bs, hs * bc + hc * bs);
                    [frame.origin[0] + r * c, frame.origin[1] + r * s]
                }
                Beam::NoReturn => {
                    summary.no_return += 1;
                    [f64::NAN; 2]
                }
                Beam::TooClose => {
                    summary.too_close += 1;
                    [f64::NAN; 2]
                }
                Beam::Invalid => {
                    summary.invalid += 1;
                    [f64::NAN; 2]
                }
            };
            self.beams.push(beam);
            self.points.push(p);
        }
        let now = scan.stamp;
        if self.memory.config().hold_too_close {
            self.memory
                .hold_too_close(frame, &self.beams, scan.range_min, now);
        }
        self.memory.hold_unseen(frame, now);
        self.memory.expire(now);
        self.memory.clear_seen_through(frame, &self.beams);
        for (b, p) in self.beams.iter().zip(&self.points) {
            if matches!(b, Beam::Return(_)) {
                self.memory.insert(*p, now);
            }
        }
        self.memory.enforce_capacity();
        cluster::cluster_scan(
            &self.cluster_config,
            frame,
            &self.beams,
            &self.points,
            &mut self.clusters,
        );
        self.tracker.update(now, &self.clusters);
        self.summary = summary;
        self.frame = Some(*frame);
    }

    /// The unit directions `(cos, sin)` of `scan`'s beams in the sensor
    /// frame, if the last processed scan had its layout (the perception
    /// keeps them from scan to scan); `None` otherwise.
    pub fn beam_directions(&self, scan: &LaserScan) -> Option<&[[f64; 2]]> {
        let key = (
            scan.angle_min.to_bits(),
            scan.angle_increment.to_bits(),
            scan.ranges.len(),
        );
        (key == self.dirs_key).then_some(&self.dirs[..])
    }

    /// The obstacle memory.
    pub fn memory(&self) -> &ObstacleMemory {
        &self.memory
    }

    /// The clusters of the last processed scan.
    pub fn clusters(&self) -> &[Cluster] {
        &self.clusters
    }

    /// The live tracks (tentative and confirmed), predicted to the last
    /// processed scan's stamp.
    pub fn tracks(&self) -> &[Track] {
        self.tracker.tracks()
    }

    /// The tracker.
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// Beam counts of the last processed scan.
    pub fn summary(&self) -> ScanSummary {
        self.summary
    }

    /// Where the last processed scan was taken from, if any was.
    pub fn last_frame(&self) -> Option<&ScanFrame> {
        self.frame.as_ref()
    }

    /// The stamp of the last processed scan, if any was.
    pub fn last_stamp(&self) -> Option<f64> {
        self.last_stamp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classify_follows_ros() {
        assert_eq!(Beam::classify(1.0, 0.45, 4.0), Beam::Return(1.0));
        assert_eq!(Beam::classify(f64::INFINITY, 0.45, 4.0), Beam::NoReturn);
        assert_eq!(Beam::classify(f64::NEG_INFINITY, 0.45, 4.0), Beam::TooClose);
        assert_eq!(Beam::classify(f64::NAN, 0.45, 4.0), Beam::Invalid);
        assert_eq!(Beam::classify(0.2, 0.45, 4.0), Beam::Invalid);
        assert_eq!(Beam::classify(5.0, 0.45, 4.0), Beam::Invalid);
    }

    #[test]
    fn beam_of_cone_and_ring() {
        let cone = ScanFrame::new([0.0; 2], 0.0, -0.5, 0.01, 101, 4.0);
        assert!(!cone.full_ring);
        assert_eq!(cone.beam_of(1.0, 0.0), Some(50));
        assert_eq!(cone.beam_of(1.0, (-0.5f64).tan()), Some(0));
        assert_eq!(cone.beam_of(1.0, 1.0), None);
        assert_eq!(cone.beam_of(-1.0, 0.0), None);
        let n = 360;
        let inc = std::f64::consts::TAU / n as f64;
        let ring = ScanFrame::new([0.0; 2], 0.0, -std::f64::consts::PI, inc, n, 3.5);
        assert!(ring.full_ring);
        assert_eq!(ring.beam_of(-1.0, -1e-9), Some(0));
        assert_eq!(ring.beam_of(1.0, 0.0), Some(180));
        // A clockwise scan: beam 0 on the left.
        let cw = ScanFrame::new([0.0; 2], 0.0, 0.5, -0.01, 101, 4.0);
        assert_eq!(cw.beam_of(1.0, (0.5f64).tan()), Some(0));
        assert_eq!(cw.beam_of(1.0, (-0.5f64).tan()), Some(100));
        assert_eq!(cw.beam_of(1.0, 1.0), None);
    }

    /// Every kind of beam, including a scan of only NaN / ±∞, leaves no NaN
    /// anywhere.
    #[test]
    fn no_nan_from_special_beams() {
        let mut p = Perception::new(PerceptionConfig::default()).unwrap();
        let mut scan = LaserScan {
            stamp: 0.0,
            angle_min: -0.5,
            angle_max: 0.5,
            angle_increment: 0.01,
            range_min: 0.45,
            range_max: 4.0,
            ranges: vec![2.0; 101],
        };
        let specials = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 0.1, 9.0];
        for k in 0..60 {
            scan.stamp = k as f64 / 30.0;
            for (i, r) in scan.ranges.iter_mut().enumerate() {
                *r = if (i + k) % 7 < 2 {
                    specials[(i + k) % specials.len()]
                } else {
                    2.0 + 0.01 * (k as f64)
                };
            }
            let pose = Pose2 {
                x: 0.01 * k as f64,
                y: 0.0,
                theta: 0.0,
            };
            assert!(p.update_parts(scan.stamp, pose, &scan, 0.1).unwrap());
            for m in p.memory().points() {
                assert!(m.p[0].is_finite() && m.p[1].is_finite());
            }
            for c in p.clusters() {
                assert!(c.centroid.iter().all(|v| v.is_finite()) && c.extent.is_finite());
            }
            for t in p.tracks() {
                assert!(
                    t.position()
                        .iter()
                        .chain(&t.velocity())
                        .all(|v| v.is_finite())
                );
            }
        }
        assert!(p.summary().too_close > 0 && p.summary().invalid > 0);
        // A scan of nothing but special values.
        scan.stamp = 10.0;
        for (i, r) in scan.ranges.iter_mut().enumerate() {
            *r = specials[i % 3];
        }
        assert!(p.update_parts(10.0, Pose2::default(), &scan, 0.0).unwrap());
        assert!(p.clusters().is_empty());
        // Same stamp again: not processed twice.
        assert!(!p.update_parts(10.05, Pose2::default(), &scan, 0.0).unwrap());
        // A broken driver is an error naming the field, not a panic.
        scan.stamp = f64::NAN;
        let e = p
            .update_parts(11.0, Pose2::default(), &scan, 0.0)
            .unwrap_err();
        assert!(e.to_string().contains("scan.stamp"), "{e}");
    }

    /// A point beside the robot that the cone no longer covers is kept
    /// past the retention within `hold_unseen_m`, and forgotten without it
    /// or once the robot is farther away than that.
    #[test]
    fn unseen_points_beside_the_robot_are_held() {
        let scan = |stamp: f64, r: f64| LaserScan {
            stamp,
            angle_min: -0.5,
            angle_max: 0.5,
            angle_increment: 0.01,
            range_min: 0.1,
            range_max: 4.0,
            ranges: vec![r; 101],
        };
        // (hold radius, distance moved away, scans that saw it, kept): a
        // surface seen for one scan only (a mover's trail) is not held.
        for (hold, x_then, seen, kept) in [
            (0.6, 0.0, 45, true),
            (0.0, 0.0, 45, false),
            (0.6, 1.0, 45, false),
            (0.6, 0.0, 1, false),
        ] {
            let mut config = PerceptionConfig::default();
            config.memory.hold_unseen_m = hold;
            let mut p = Perception::new(config).unwrap();
            // A wall 0.4 m ahead for 1.5 s, then the robot turns to face away
            // from it.
            for k in 0..seen {
                let t = k as f64 / 30.0;
                p.update_parts(t, Pose2::default(), &scan(t, 0.4), 0.0)
                    .unwrap();
            }
            assert!(!p.memory().is_empty());
            let away = Pose2 {
                x: -x_then,
                y: 0.0,
                theta: std::f64::consts::PI,
            };
            for k in seen..seen + 120 {
                let t = k as f64 / 30.0;
                p.update_parts(t, away, &scan(t, f64::INFINITY), 0.0)
                    .unwrap();
            }
            assert_eq!(
                !p.memory().is_empty(),
                kept,
                "hold {hold}, at {x_then} m, seen {seen}"
            );
        }
    }

    #[test]
    fn pose_is_interpolated_to_the_stamp() {
        let mut p = Perception::new(PerceptionConfig::default()).unwrap();
        let scan = LaserScan {
            stamp: 0.0,
            angle_min: 0.0,
            angle_max: 0.0,
            angle_increment: 0.0,
            range_min: 0.1,
            range_max: 4.0,
            ranges: vec![1.0],
        };
        p.update_parts(0.0, Pose2::default(), &scan, 0.0).unwrap();
        let later = LaserScan {
            stamp: 0.08,
            ..scan
        };
        let pose = Pose2 {
            x: 0.1,
            y: 0.0,
            theta: 0.2,
        };
        p.update_parts(0.1, pose, &later, 0.5).unwrap();
        let f = p.last_frame().unwrap();
        let th = 0.8 * 0.2;
        assert!((f.heading - th).abs() < 1e-12);
        assert!((f.origin[0] - (0.08 + 0.5 * th.cos())).abs() < 1e-12);
        assert!((f.origin[1] - 0.5 * th.sin()).abs() < 1e-12);
    }
}
