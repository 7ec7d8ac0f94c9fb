//! Scan-matched odometry: a pose estimate that does not drift away as wheel
//! odometry does, from the scan and the odometry alone (no map file, no
//! ground truth), and a wrapper that gives it to any sensor-only controller.
//!
//! # Why
//! Every controller without a map drives on wheel odometry, and the goal is
//! given in the world frame. With the suite's wheel slip (σ = 0.05 per wheel
//! and physics step) the heading error's random walk puts the odometry a
//! median 0.14 m from the truth at the goal (docs/method.md §17): a policy
//! that stops where its odometry says the goal is stops short in about half
//! of the runs, whatever it learned. A robot has a second source of where it
//! is: what its depth sensor sees of the room does not drift.
//!
//! # How (a small 2D SLAM front end, no loop closure)
//! - **A map of its own**: a normal-distributions transform in the frame
//!   the robot was reset in (the odometry frame: the world frame at reset),
//!   built from the scans' returns at the poses this estimator gave them
//!   ([`ndt`]). The first scan is entered at the reset pose, where the
//!   odometry is exact.
//! - **Each new scan** (its stamp later than the last one's):
//!   1. the odometry pose at the scan's stamp (interpolated between the two
//!      latest views, as the perception does) is moved by the current
//!      correction `C` (a rigid transform, world ← odometry): the
//!      prediction;
//!   2. a subsample of the scan's returns is matched to the map from the
//!      prediction by robust Gauss–Newton ([`matcher`]);
//!   3. the match is accepted if enough of the returns fit the map there
//!      (`min_inlier_fraction`) and it moved the prediction by no more than
//!      `max_jump_m` / `max_jump_rad` (a wrong basin, or a scan of mostly
//!      new space, keeps the odometry's prediction);
//!   4. `C` becomes `matched ∘ odom(stamp)⁻¹`, and the scan's returns are
//!      entered into the map at the matched pose.
//! - **Between scans** the estimate is `C ∘ odom(now)`: the odometry's
//!   short-term motion, which is accurate, with the long-term drift taken
//!   out at each scan.
//!
//! # Limits (say them)
//! - No loop closure and no global search: an error the matcher accepts
//!   stays in the map. In rooms of a few metres, seen whole from anywhere,
//!   the first scans' walls stay in view and anchor the frame.
//! - A moving obstacle is entered into the map like a wall, where it was.
//!   Its returns are a minority of a scan, a return far from every Gaussian
//!   pulls little (the Cauchy loss), and a cell's moments weigh at most
//!   `max_cell_count` returns, so what a cell saw recently counts most.
//! - Only the estimate's pose changes: the measured twist is passed on as
//!   the wheels measured it.

pub mod matcher;
pub mod ndt;

use base::angle::wrap_angle;
use nalgebra::{Matrix3, Vector3};
use sim2d::{LaserScan, Odometry, Pose2};

use sim2d::map::Map;

use crate::controller::{
    Access, Controller, Localisation, MapAwareController, SensorController, SensorView,
};
use crate::error::{ControlError, Result, positive};
use crate::perception::{Beam, OdometryHistory};
use matcher::{MatchConfig, match_scan};
use ndt::NdtMap;

/// The report-name suffix of a controller driven on scan-matched odometry.
pub const SUFFIX: &str = "+slam";

/// Parameters of [`ScanOdometry`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanOdometryConfig {
    /// Side of the square the map covers, centred on the reset pose (m);
    /// returns beyond it are not mapped; default 40.
    pub map_extent: f64,
    /// Cell side of the map (m); default 0.1.
    pub cell: f64,
    /// Standard deviation added to each cell's covariance (m); default 0.01.
    pub floor_sigma: f64,
    /// Fewest returns a cell needs to be matched against; default 3.
    pub min_cell_count: usize,
    /// Returns after which a cell is settled ([`ndt`]); default 15.
    pub max_cell_count: usize,
    /// Every how many beams one is used (matching and mapping); default 4.
    pub beam_stride: usize,
    /// Fewest returns a scan needs to be matched; default 20.
    pub min_points: usize,
    /// Gauss–Newton iterations; default 6.
    pub iterations: usize,
    /// Prior weight of the prediction's position (per m²); default 100.
    pub prior_xy: f64,
    /// Prior weight of the prediction's heading (per rad²); default 1 000.
    pub prior_theta: f64,
    /// Scale c² of the matcher's Cauchy loss (squared Mahalanobis units);
    /// default 9.
    pub cauchy: f64,
    /// Squared Mahalanobis distance within which a return fits the map;
    /// default 9.
    pub inlier_d2: f64,
    /// Least share of a scan's returns that must fit the map at the match to
    /// accept it; default 0.5.
    pub min_inlier_fraction: f64,
    /// How many times the match's nominal covariance (the inverse of its
    /// information) the filter takes it to be: the returns' errors are not
    /// independent (the map's own errors, the cells' shapes); default 20.
    pub match_inflation: f64,
    /// The odometry's position noise per metre travelled (σ, m/m); default 0.02.
    pub odom_xy_per_m: f64,
    /// The odometry's heading noise per metre travelled (σ, rad/m); default 0.05.
    pub odom_theta_per_m: f64,
    /// The odometry's heading noise per radian turned (σ, rad/rad); default 0.05.
    pub odom_theta_per_rad: f64,
    /// An odometry increment longer than this many times the robot's speed
    /// limits allow over its period (plus 1 cm / 0.02 rad) is a jump, not
    /// motion; default 1.5.
    pub jump_factor: f64,
    /// Largest position change a match may make to its prediction (m);
    /// default 0.05.
    pub max_jump_m: f64,
    /// Largest heading change a match may make (rad); default 0.05.
    pub max_jump_rad: f64,
}

impl Default for ScanOdometryConfig {
    fn default() -> Self {
        Self {
            map_extent: 40.0,
            cell: 0.1,
            floor_sigma: 0.01,
            min_cell_count: 3,
            max_cell_count: 15,
            beam_stride: 4,
            min_points: 20,
            iterations: 6,
            prior_xy: 100.0,
            prior_theta: 1000.0,
            cauchy: 9.0,
            inlier_d2: 9.0,
            min_inlier_fraction: 0.5,
            match_inflation: 20.0,
            odom_xy_per_m: 0.02,
            odom_theta_per_m: 0.05,
            odom_theta_per_rad: 0.05,
            jump_factor: 1.5,
            max_jump_m: 0.05,
            max_jump_rad: 0.05,
        }
    }
}

impl ScanOdometryConfig {
    /// The matcher's part of these parameters.
    pub fn match_config(&self) -> MatchConfig {
        MatchConfig {
            iterations: self.iterations,
            prior_xy: self.prior_xy,
            prior_theta: self.prior_theta,
            cauchy: self.cauchy,
            inlier_d2: self.inlier_d2,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("ScanOdometryConfig.map_extent", self.map_extent)?;
        positive("ScanOdometryConfig.cell", self.cell)?;
        if self.map_extent / self.cell > 4000.0 {
            return Err(ControlError::InvalidArgument {
                name: "ScanOdometryConfig.cell",
                reason: format!(
                    "{} m cells over a {} m map are more than 4 000 a side: use larger cells or a smaller map_extent",
                    self.cell, self.map_extent
                ),
            });
        }
        positive("ScanOdometryConfig.floor_sigma", self.floor_sigma)?;
        positive("ScanOdometryConfig.cauchy", self.cauchy)?;
        positive("ScanOdometryConfig.inlier_d2", self.inlier_d2)?;
        positive("ScanOdometryConfig.match_inflation", self.match_inflation)?;
        positive("ScanOdometryConfig.jump_factor", self.jump_factor)?;
        positive("ScanOdometryConfig.max_jump_m", self.max_jump_m)?;
        positive("ScanOdometryConfig.max_jump_rad", self.max_jump_rad)?;
        for (name, v) in [
            ("ScanOdometryConfig.prior_xy", self.prior_xy),
            ("ScanOdometryConfig.prior_theta", self.prior_theta),
            ("ScanOdometryConfig.odom_xy_per_m", self.odom_xy_per_m),
            ("ScanOdometryConfig.odom_theta_per_m", self.odom_theta_per_m),
            (
                "ScanOdometryConfig.odom_theta_per_rad",
                self.odom_theta_per_rad,
            ),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ControlError::InvalidArgument {
                    name,
                    reason: format!("{v} must be finite and >= 0"),
                });
            }
        }
        if !(0.0..=1.0).contains(&self.min_inlier_fraction) {
            return Err(ControlError::InvalidArgument {
                name: "ScanOdometryConfig.min_inlier_fraction",
                reason: format!("{} must be in [0, 1]", self.min_inlier_fraction),
            });
        }
        for (name, v) in [
            ("ScanOdometryConfig.beam_stride", self.beam_stride),
            ("ScanOdometryConfig.iterations", self.iterations),
            ("ScanOdometryConfig.min_cell_count", self.min_cell_count),
        ] {
            if v == 0 {
                return Err(ControlError::InvalidArgument {
                    name,
                    reason: "must be >= 1".into(),
                });
            }
        }
        Ok(())
    }
}

/// What the estimator did since its reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanOdometryStats {
    /// Scans matched and fused.
    pub accepted: u64,
    /// Scans matched and refused (the odometry's prediction kept).
    pub refused: u64,
    /// Scans with too few returns to match.
    pub sparse: u64,
    /// Odometry increments refused as jumps ([`ScanOdometry::update`]).
    pub odometry_jumps: u64,
}

/// The scan-matched pose estimate (module docs).
#[derive(Debug, Clone)]
pub struct ScanOdometry {
    config: ScanOdometryConfig,
    map: NdtMap,
    /// The estimate at the latest view (world frame) and its covariance.
    pose: Pose2,
    cov: Matrix3<f64>,
    /// The two latest views' odometry.
    odom: OdometryHistory,
    last_stamp: Option<f64>,
    /// `(sin, cos)` of every `beam_stride`-th beam of the layout `dirs_key`
    /// (angle_min's and the increment's bits, the beam count).
    dirs: Vec<(f64, f64)>,
    dirs_key: (u64, u64, usize),
    points: Vec<[f64; 2]>,
    stats: ScanOdometryStats,
}

/// `a ∘ b`: `b` expressed in `a`'s frame moved to the world.
fn compose(a: Pose2, b: Pose2) -> Pose2 {
    let (s, c) = a.theta.sin_cos();
    Pose2 {
        x: a.x + c * b.x - s * b.y,
        y: a.y + s * b.x + c * b.y,
        theta: wrap_angle(a.theta + b.theta),
    }
}

/// The inverse of `a` as a rigid transform.
fn inverse(a: Pose2) -> Pose2 {
    let (s, c) = a.theta.sin_cos();
    Pose2 {
        x: -(c * a.x + s * a.y),
        y: s * a.x - c * a.y,
        theta: -a.theta,
    }
}

impl ScanOdometry {
    /// An estimator with `config`; fails on an invalid one, naming the field.
    pub fn new(config: ScanOdometryConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            map: NdtMap::new([0.0, 0.0], 0.0, 1.0, config.floor_sigma, 1, 1),
            pose: Pose2::default(),
            cov: Matrix3::zeros(),
            odom: OdometryHistory::default(),
            last_stamp: None,
            dirs: Vec::new(),
            dirs_key: (0, 0, 0),
            points: Vec::new(),
            stats: ScanOdometryStats::default(),
        })
    }

    /// An empty map round `centre`.
    fn empty_map(c: &ScanOdometryConfig, centre: Pose2) -> NdtMap {
        NdtMap::new(
            [centre.x, centre.y],
            c.map_extent,
            c.cell,
            c.floor_sigma,
            c.min_cell_count,
            c.max_cell_count,
        )
    }

    /// What the estimator did since its reset.
    pub fn stats(&self) -> ScanOdometryStats {
        self.stats
    }

    /// The estimate at the latest view and its covariance (x, y, θ).
    pub fn estimate(&self) -> (Pose2, Matrix3<f64>) {
        (self.pose, self.cov)
    }

    /// Starts over at the first view: the map empty, the estimate the
    /// odometry's pose (exact at reset), and the view's scan entered there.
    ///
    /// # Errors
    /// A non-finite time, odometry pose, scan stamp or beam layout.
    pub fn reset(&mut self, view: &SensorView<'_>) -> Result<Pose2> {
        self.map = Self::empty_map(&self.config, view.odom.pose);
        self.pose = view.odom.pose;
        self.cov = Matrix3::zeros();
        self.odom = OdometryHistory::default();
        self.last_stamp = None;
        self.stats = ScanOdometryStats::default();
        self.update(view)
    }

    /// Feeds one view; returns the estimate at the view's time.
    ///
    /// # Errors
    /// A non-finite time, odometry pose, scan stamp or beam layout.
    pub fn update(&mut self, view: &SensorView<'_>) -> Result<Pose2> {
        let scan = view.scan;
        let pose = view.odom.pose;
        for (name, v) in [
            ("view.t", view.t),
            ("view.odom.pose.x", pose.x),
            ("view.odom.pose.y", pose.y),
            ("view.odom.pose.theta", pose.theta),
            ("scan.stamp", scan.stamp),
            ("scan.angle_min", scan.angle_min),
            ("scan.angle_increment", scan.angle_increment),
        ] {
            if !v.is_finite() {
                return Err(ControlError::InvalidArgument {
                    name,
                    reason: format!(
                        "must be finite, found {v}: check the odometry and scan driver"
                    ),
                });
            }
        }
        if let Some(Some((t1, prev))) = self.odom.record(view.t, pose) {
            let d = compose(inverse(prev), pose);
            let d = self.plausible(d, view.t - t1, view);
            self.predict(d);
        }
        if self.last_stamp.is_none_or(|s| scan.stamp > s) {
            let first = self.last_stamp.is_none();
            self.last_stamp = Some(scan.stamp);
            // The scan was taken `back` (in the body frame) before now.
            let back = compose(inverse(self.odom.pose_at(scan.stamp)), pose);
            self.take_scan(scan, back, view.spec.sensor.mount_offset, first);
        }
        Ok(self.pose)
    }

    /// The odometry's increment `d` over `dt`, or, if it moved further than
    /// the robot can in that time (`jump_factor` × its speed limits, plus
    /// 1 cm / 0.02 rad), the measured twist integrated over `dt` instead:
    /// an odometry pose that jumps without the wheels turning (a fault,
    /// `fault_odom_jump`) is not taken for motion, and the scans keep
    /// matching from where the robot really is.
    fn plausible(&mut self, d: Pose2, dt: f64, view: &SensorView<'_>) -> Pose2 {
        let body = &view.spec.body;
        let k = self.config.jump_factor;
        let reach = k * body.max_v * dt + 0.01;
        let turn = k * body.max_omega * dt + 0.02;
        if d.x.hypot(d.y) <= reach && d.theta.abs() <= turn {
            return d;
        }
        self.stats.odometry_jumps += 1;
        let tw = view.odom.twist;
        let (v, w) = if tw.v.is_finite() && tw.omega.is_finite() {
            (tw.v, tw.omega)
        } else {
            (0.0, 0.0)
        };
        Pose2 {
            x: v * dt,
            y: 0.0,
            theta: w * dt,
        }
    }

    /// Moves the estimate by the odometry's body-frame increment `d` and
    /// grows its covariance by the odometry's noise over it.
    fn predict(&mut self, d: Pose2) {
        let c = &self.config;
        let (s, co) = self.pose.theta.sin_cos();
        // ∂(pose ∘ d)/∂pose.
        let f = Matrix3::new(
            1.0,
            0.0,
            -s * d.x - co * d.y,
            0.0,
            1.0,
            co * d.x - s * d.y,
            0.0,
            0.0,
            1.0,
        );
        let dist = d.x.hypot(d.y);
        let sxy = c.odom_xy_per_m * dist;
        let sth = c.odom_theta_per_m * dist + c.odom_theta_per_rad * d.theta.abs();
        let q = Matrix3::from_diagonal(&Vector3::new(sxy * sxy, sxy * sxy, sth * sth));
        self.pose = compose(self.pose, d);
        self.cov = f * self.cov * f.transpose() + q;
    }

    /// Matches `scan`, taken `back` (body frame) before the latest view,
    /// fuses the match into the estimate, and enters the scan into the map
    /// at the fused pose (module docs); the first scan is entered unmatched.
    fn take_scan(&mut self, scan: &LaserScan, back: Pose2, mount_offset: f64, first: bool) {
        let c = self.config;
        self.points.clear();
        // The used beams' directions, kept while the layout stays.
        let key = (
            scan.angle_min.to_bits(),
            scan.angle_increment.to_bits(),
            scan.ranges.len(),
        );
        if key != self.dirs_key {
            self.dirs = (0..scan.ranges.len())
                .step_by(c.beam_stride)
                .map(|i| (scan.angle_min + scan.angle_increment * i as f64).sin_cos())
                .collect();
            self.dirs_key = key;
        }
        let used = scan.ranges.iter().step_by(c.beam_stride);
        for (&r, &(s, co)) in used.zip(&self.dirs) {
            if let Beam::Return(r) = Beam::classify(r, scan.range_min, scan.range_max) {
                self.points.push([mount_offset + r * co, r * s]);
            }
        }
        if !first {
            if self.points.len() < c.min_points {
                self.stats.sparse += 1;
                return;
            }
            let predicted = compose(self.pose, inverse(back));
            let m = match_scan(&self.map, &self.points, predicted, &c.match_config());
            let fits = m.inliers as f64 >= c.min_inlier_fraction * self.points.len() as f64;
            let jump = (m.pose.x - predicted.x).hypot(m.pose.y - predicted.y);
            let turn = wrap_angle(m.pose.theta - predicted.theta).abs();
            if !(fits && jump <= c.max_jump_m && turn <= c.max_jump_rad) {
                self.stats.refused += 1;
                return;
            }
            // The match as a measurement of the current pose, its covariance
            // the inflated inverse of the returns' information (a direction
            // no wall constrains gets a huge variance and keeps the
            // prediction).
            let z = compose(m.pose, back);
            let info =
                m.information * (1.0 / c.match_inflation) + Matrix3::from_diagonal_element(1e-6);
            let Some(r) = info.try_inverse() else {
                self.stats.refused += 1;
                return;
            };
            let Some(s_inv) = (self.cov + r).try_inverse() else {
                self.stats.refused += 1;
                return;
            };
            let k = self.cov * s_inv;
            let innov = Vector3::new(
                z.x - self.pose.x,
                z.y - self.pose.y,
                wrap_angle(z.theta - self.pose.theta),
            );
            let dx = k * innov;
            self.pose = Pose2 {
                x: self.pose.x + dx[0],
                y: self.pose.y + dx[1],
                theta: wrap_angle(self.pose.theta + dx[2]),
            };
            self.cov = (Matrix3::identity() - k) * self.cov;
            self.stats.accepted += 1;
        }
        let at = compose(self.pose, inverse(back));
        let (s, co) = at.theta.sin_cos();
        for q in &mut self.points {
            *q = [at.x + co * q[0] - s * q[1], at.y + s * q[0] + co * q[1]];
        }
        self.map.insert(&self.points);
    }
}

/// A controller driven on [`ScanOdometry`]'s pose instead of the wheel
/// odometry's (`<name>+slam` in reports): the view it is given is the
/// robot's, with the odometry pose replaced by the estimate. It keeps the
/// wrapped controller's access: a sensor-only controller stays sensor-only
/// (it reads no map file and no ground truth), a map-aware one that
/// navigates on its odometry (the baselines, `crate::baselines`) is given
/// the map and the episode's [`Localisation`] unchanged, as before.
pub struct ScanMatched {
    inner: Box<dyn Controller>,
    name: String,
    estimator: ScanOdometry,
}

impl std::fmt::Debug for ScanMatched {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScanMatched")
            .field("name", &self.name)
            .field("stats", &self.estimator.stats)
            .finish_non_exhaustive()
    }
}

impl ScanMatched {
    /// Wraps `inner`; fails on an invalid `config`, naming the field.
    pub fn new(inner: Box<dyn Controller>, config: ScanOdometryConfig) -> Result<Self> {
        let name = format!("{}{SUFFIX}", inner.name());
        Ok(Self {
            inner,
            name,
            estimator: ScanOdometry::new(config)?,
        })
    }

    /// The estimator.
    pub fn estimator(&self) -> &ScanOdometry {
        &self.estimator
    }

    fn with_pose<'a>(view: &SensorView<'a>, pose: Pose2) -> SensorView<'a> {
        SensorView {
            odom: Odometry {
                pose,
                twist: view.odom.twist,
            },
            ..*view
        }
    }

    fn mismatch(&self) -> ControlError {
        crate::controller::access_changed("ScanMatched", self.inner.name())
    }
}

impl SensorController for ScanMatched {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        let pose = self.estimator.reset(view)?;
        let v = Self::with_pose(view, pose);
        match self.inner.access() {
            Access::Sensors(c) => c.reset(&v),
            Access::MapAware(_) => Err(self.mismatch()),
        }
    }

    fn command(&mut self, view: &SensorView<'_>) -> Result<sim2d::Twist> {
        let pose = self.estimator.update(view)?;
        let v = Self::with_pose(view, pose);
        match self.inner.access() {
            Access::Sensors(c) => c.command(&v),
            Access::MapAware(_) => Err(self.mismatch()),
        }
    }
}

impl MapAwareController for ScanMatched {
    fn reset(&mut self, map: &Map, view: &SensorView<'_>, loc: &Localisation) -> Result<()> {
        let pose = self.estimator.reset(view)?;
        let v = Self::with_pose(view, pose);
        match self.inner.access() {
            Access::MapAware(c) => c.reset(map, &v, loc),
            Access::Sensors(_) => Err(self.mismatch()),
        }
    }

    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> Result<sim2d::Twist> {
        let pose = self.estimator.update(view)?;
        let v = Self::with_pose(view, pose);
        match self.inner.access() {
            Access::MapAware(c) => c.command(&v, loc),
            Access::Sensors(_) => Err(self.mismatch()),
        }
    }
}

impl Controller for ScanMatched {
    fn name(&self) -> &str {
        &self.name
    }

    fn access(&mut self) -> Access<'_> {
        // The wrapped controller's access decides which of the two traits
        // the episode loop drives the wrapper through.
        if matches!(self.inner.access(), Access::MapAware(_)) {
            Access::MapAware(self)
        } else {
            Access::Sensors(self)
        }
    }
}
