//! The depth sensor: a fan of rays cast against the map's shapes (by the
//! analytic caster, or through Rapier's query pipeline, see [`SensorBackend`]),
//! reported as a ROS `sensor_msgs/LaserScan`.
//!
//! Conventions (REP 117): `ranges[i]` is the range of the beam at
//! `angle_min + i * angle_increment` in the sensor frame (0 = the robot's
//! forward axis, counter-clockwise positive). A beam that hits nothing
//! within `range_max` reports `+∞`; a beam whose hit is closer than
//! `range_min` reports `-∞` (the sensor cannot see that close, but it is
//! blocked, which a consumer must not read as free space). Ranges are
//! measured from the sensor origin, which sits `mount_offset` metres ahead of
//! the robot centre along its heading.

use multiversion::multiversion;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::caster::{BodyPose, Caster, Fan, FanGeom};
use crate::error::{Result, SimError};
use crate::types::{LaserScan, Pose2};

/// Parameters of the depth sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig {
    /// Horizontal field of view (rad), centred on the forward axis.
    /// `2π` (or more) makes a full ring whose first and last beams do not
    /// coincide.
    pub fov: f64,
    /// Number of beams (≥ 1).
    pub n_beams: usize,
    /// Minimum valid range (m), ≥ 0.
    pub range_min: f64,
    /// Maximum range (m), > `range_min`.
    pub range_max: f64,
    /// Sensor origin ahead of the robot centre along the heading (m).
    pub mount_offset: f64,
    /// Scan rate (Hz), > 0; scans are taken at the first physics step at or
    /// after each multiple of `1 / rate_hz`.
    pub rate_hz: f64,
    /// Adds seeded Gaussian range noise σ(r) = 1.5e-3 · r² m.
    pub noise: bool,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig::kinect()
    }
}

/// Coefficient of the quadratic Kinect range noise model σ(r) = k · r².
pub const KINECT_NOISE_COEFF: f64 = 1.5e-3;

impl SensorConfig {
    /// A Kinect v1 turned into a scan (as TurtleBot's `depthimage_to_laserscan`):
    /// 57°, 640 beams, 0.45–4.0 m, 30 Hz, mounted at the robot centre.
    pub fn kinect() -> Self {
        SensorConfig {
            fov: 57f64.to_radians(),
            n_beams: 640,
            range_min: 0.45,
            range_max: 4.0,
            mount_offset: 0.0,
            rate_hz: 30.0,
            noise: false,
        }
    }

    /// A 360° lidar (TurtleBot 3's LDS-01-like): 360 beams, 0.12–3.5 m,
    /// 10 Hz, mounted at the robot centre.
    pub fn lidar360() -> Self {
        SensorConfig {
            fov: std::f64::consts::TAU,
            n_beams: 360,
            range_min: 0.12,
            range_max: 3.5,
            mount_offset: 0.0,
            rate_hz: 10.0,
            noise: false,
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name: &'static str, reason: String| Err(SimError::InvalidArgument { name, reason });
        if !(self.fov.is_finite() && self.fov > 0.0) {
            return bad(
                "sensor.fov",
                format!("must be finite and > 0 rad, found {}", self.fov),
            );
        }
        if self.n_beams == 0 {
            return bad("sensor.n_beams", "must be at least 1".into());
        }
        if !(self.range_min.is_finite() && self.range_min >= 0.0) {
            return bad(
                "sensor.range_min",
                format!("must be finite and >= 0 m, found {}", self.range_min),
            );
        }
        if !(self.range_max.is_finite() && self.range_max > self.range_min) {
            return bad(
                "sensor.range_max",
                format!(
                    "must be finite and > range_min ({} m), found {}",
                    self.range_min, self.range_max
                ),
            );
        }
        if !self.mount_offset.is_finite() {
            return bad(
                "sensor.mount_offset",
                format!("must be finite, found {}", self.mount_offset),
            );
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return bad(
                "sensor.rate_hz",
                format!("must be finite and > 0 Hz, found {}", self.rate_hz),
            );
        }
        Ok(())
    }

    /// `(angle_min, angle_max, angle_increment)` of the beams.
    pub fn angles(&self) -> (f64, f64, f64) {
        if self.n_beams == 1 {
            return (0.0, 0.0, 0.0);
        }
        let n = self.n_beams as f64;
        let full_ring = self.fov >= std::f64::consts::TAU - 1e-12;
        let inc = if full_ring {
            self.fov / n
        } else {
            self.fov / (n - 1.0)
        };
        let min = -0.5 * self.fov;
        (min, min + inc * (n - 1.0), inc)
    }

    /// The sensor's origin in the world for a robot pose.
    pub fn origin(&self, pose: Pose2) -> [f64; 2] {
        let (s, c) = pose.theta.sin_cos();
        [
            pose.x + self.mount_offset * c,
            pose.y + self.mount_offset * s,
        ]
    }
}

/// One scan and its closest valid return.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScanResult {
    /// The scan.
    pub scan: LaserScan,
    /// World point of the smallest valid range, if any beam had one.
    pub closest_point: Option<[f64; 2]>,
}

/// Unit directions `(cos, sin)` of the beams in the sensor frame, computed
/// once per world so a scan costs one `sin_cos` instead of one per beam.
pub(crate) fn beam_directions(cfg: &SensorConfig) -> Vec<[f64; 2]> {
    let (angle_min, _, inc) = cfg.angles();
    (0..cfg.n_beams)
        .map(|i| {
            let (s, c) = (angle_min + inc * i as f64).sin_cos();
            [c, s]
        })
        .collect()
}

/// Which ray caster the sensor uses. Both give the same scan up to the
/// last bits of a time of impact (see `crate::caster`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SensorBackend {
    /// The map's shapes flattened once into half-plane cells and circles,
    /// each ray cast analytically against all of them (the default, several
    /// times faster).
    #[default]
    Analytic,
    /// Every ray through Rapier's query pipeline (parry's ray casts): the
    /// reference the analytic caster is tested against.
    Parry,
}

/// Casts the fan of rays (`dirs` from [`beam_directions`]) from `pose`
/// with `cast(origin, unit direction, max_toi)` (which must not see the
/// robot itself) into `out`, reusing its allocation; `noise` is the range
/// noise's generator and coefficient k of σ(r) = k · r². One ray at a time:
/// the path of [`SensorBackend::Parry`].
pub(crate) fn cast_scan(
    cfg: &SensorConfig,
    dirs: &[[f64; 2]],
    mut cast: impl FnMut([f64; 2], [f64; 2], f64) -> Option<f64>,
    pose: Pose2,
    stamp: f64,
    noise: Option<(&mut ChaCha8Rng, f64)>,
    out: &mut ScanResult,
) {
    let origin = cfg.origin(pose);
    let (hs, hc) = pose.theta.sin_cos();
    let mut w = ScanWriter::start(cfg, origin, stamp, noise, out);
    for &[bc, bs] in dirs {
        // Beam direction rotated into the world frame.
        let (c, s) = (hc * bc - hs * bs, hs * bc + hc * bs);
        w.beam(cast(origin, [c, s], cfg.range_max), c, s);
    }
    w.finish();
}

/// [`cast_scan`] with the analytic caster's whole fan at once
/// ([`Caster::cast_fan`]: beams in lanes, shapes culled per scan), the
/// path of [`SensorBackend::Analytic`]. The same scan, bit for bit, as
/// `cast_scan` with `Caster::cast` per ray; `fan` is scratch kept
/// between scans.
#[allow(clippy::too_many_arguments)] // The scan's inputs, each one thing.
pub(crate) fn cast_scan_fan(
    cfg: &SensorConfig,
    dirs: &[[f64; 2]],
    caster: &Caster,
    mover_poses: &[BodyPose],
    fan: &mut Fan,
    pose: Pose2,
    stamp: f64,
    noise: Option<(&mut ChaCha8Rng, f64)>,
    out: &mut ScanResult,
) {
    let (angle_min, _, inc) = cfg.angles();
    let origin = cfg.origin(pose);
    let (hs, hc) = pose.theta.sin_cos();
    fan.resize(dirs.len());
    for ((&[bc, bs], x), y) in dirs.iter().zip(&mut fan.dx).zip(&mut fan.dy) {
        // Beam direction rotated into the world frame, as `cast_scan` does.
        *x = hc * bc - hs * bs;
        *y = hs * bc + hc * bs;
    }
    let geom = FanGeom {
        heading: pose.theta,
        angle_min,
        inc,
        n: dirs.len(),
    };
    caster.cast_fan(origin, cfg.range_max, mover_poses, &geom, fan);
    let mut w = ScanWriter::start(cfg, origin, stamp, noise, out);
    if w.noise.is_some() {
        // One draw per hit, in beam order: beam by beam.
        for i in 0..dirs.len() {
            let toi = (fan.hit[i] != 0.0).then_some(fan.toi[i]);
            w.beam(toi, fan.dx[i], fan.dy[i]);
        }
    } else if let Some(i) = noiseless_ranges(
        cfg,
        &fan.toi[..dirs.len()],
        &fan.hit[..dirs.len()],
        &mut w.out.scan.ranges,
    ) {
        let r = w.out.scan.ranges[i];
        w.best = Some((r, [origin[0] + r * fan.dx[i], origin[1] + r * fan.dy[i]]));
    }
    w.finish();
}

/// The ranges of a scan without noise, written into `ranges` (emptied
/// first) from each beam's time of impact and hit flag, as
/// [`ScanWriter::beam`] writes them one by one; returns the index of the
/// closest valid return (the first of equal ones, as `beam` keeps it).
/// Branch-free loops the vectoriser turns into lanes, compiled for AVX2
/// and AVX-512 besides the baseline (no float operation here rounds).
#[multiversion(targets("x86_64+avx2+fma+avx512f+avx512vl+avx512dq", "x86_64+avx2+fma"))]
fn noiseless_ranges(
    cfg: &SensorConfig,
    toi: &[f64],
    hit: &[f64],
    ranges: &mut Vec<f64>,
) -> Option<usize> {
    let (lo, hi) = (cfg.range_min, cfg.range_max);
    // One beam: its range, and the key the closest return is chosen by
    // (the range where valid, +∞ elsewhere), as selects.
    let beam = |t: f64, h: f64| {
        let miss = h == 0.0 || t > hi;
        let near = t < lo;
        let r = if near { f64::NEG_INFINITY } else { t };
        let r = if miss { f64::INFINITY } else { r };
        let key = if miss || near { f64::INFINITY } else { t };
        (r, key)
    };
    ranges.clear();
    ranges.extend_from_slice(toi);
    // Per lane: the smallest key and the first beam that has it (a tie
    // keeps the earlier beam, as `ScanWriter::beam` does); beam indices as
    // f64, exact far beyond any beam count, so the lanes stay one type.
    let mut m = [f64::INFINITY; 8];
    let mut at = [0.0f64; 8];
    let mut r8s = ranges.chunks_exact_mut(8);
    let h8s = hit.chunks_exact(8);
    let h1 = h8s.remainder();
    for (k, (r8, h8)) in (&mut r8s).zip(h8s).enumerate() {
        let r8: &mut [f64; 8] = r8.try_into().expect("a chunk of 8");
        let h8: &[f64; 8] = h8.try_into().expect("a chunk of 8");
        let first = (8 * k) as f64;
        for l in 0..8 {
            let (r, key) = beam(r8[l], h8[l]);
            r8[l] = r;
            let better = key < m[l];
            m[l] = if better { key } else { m[l] };
            at[l] = if better { first + l as f64 } else { at[l] };
        }
    }
    let base = toi.len() - h1.len();
    for (l, (r, &h)) in r8s.into_remainder().iter_mut().zip(h1).enumerate() {
        let key;
        (*r, key) = beam(*r, h);
        if key < m[l] {
            m[l] = key;
            at[l] = (base + l) as f64;
        }
    }
    // Across lanes: the smallest key, at its earliest beam.
    let mut best: Option<(f64, f64)> = None;
    for l in 0..8 {
        if m[l] < f64::INFINITY
            && best.is_none_or(|(bm, bi)| m[l] < bm || (m[l] == bm && at[l] < bi))
        {
            best = Some((m[l], at[l]));
        }
    }
    best.map(|(_, i)| i as usize)
}

/// Turns times of impact into a scan's ranges, beam by beam in beam
/// order (the noise is drawn in that order, one draw per hit), and
/// tracks the closest valid return.
struct ScanWriter<'a, 'r> {
    cfg: &'a SensorConfig,
    origin: [f64; 2],
    noise: Option<(&'r mut ChaCha8Rng, f64)>,
    out: &'a mut ScanResult,
    best: Option<(f64, [f64; 2])>,
}

impl<'a, 'r> ScanWriter<'a, 'r> {
    fn start(
        cfg: &'a SensorConfig,
        origin: [f64; 2],
        stamp: f64,
        noise: Option<(&'r mut ChaCha8Rng, f64)>,
        out: &'a mut ScanResult,
    ) -> Self {
        let (angle_min, angle_max, inc) = cfg.angles();
        let scan = &mut out.scan;
        scan.stamp = stamp;
        scan.angle_min = angle_min;
        scan.angle_max = angle_max;
        scan.angle_increment = inc;
        scan.range_min = cfg.range_min;
        scan.range_max = cfg.range_max;
        scan.ranges.clear();
        scan.ranges.reserve(cfg.n_beams);
        ScanWriter {
            cfg,
            origin,
            noise,
            out,
            best: None,
        }
    }

    /// The next beam: its time of impact (none: no hit within range) and
    /// world direction `(c, s)`.
    #[inline]
    fn beam(&mut self, toi: Option<f64>, c: f64, s: f64) {
        let cfg = self.cfg;
        let range = match toi {
            None => f64::INFINITY,
            Some(toi) => {
                let r = match self.noise.as_mut() {
                    Some((rng, coeff)) => {
                        let z: f64 = StandardNormal.sample(*rng);
                        toi + *coeff * toi * toi * z
                    }
                    None => toi,
                };
                if r < cfg.range_min {
                    f64::NEG_INFINITY
                } else if r > cfg.range_max {
                    f64::INFINITY
                } else {
                    if self.best.is_none_or(|(b, _)| r < b) {
                        let o = self.origin;
                        self.best = Some((r, [o[0] + r * c, o[1] + r * s]));
                    }
                    r
                }
            }
        };
        self.out.scan.ranges.push(range);
    }

    fn finish(self) {
        self.out.closest_point = self.best.map(|(_, p)| p);
    }
}
