//! The sensor-side boundary: every scan is sanitised once, before any
//! controller sees it, as a robot's driver stack would (docs/method.md §20).
//!
//! The episode loop ([`crate::episode::run_episode`]) and the Python
//! environment build each [`SensorView`] through a [`ScanSanitiser`], so the
//! learned policies, the safety layer, the baselines and the demonstrator
//! all read the same sanitised scan. The recording keeps the raw scan: it is
//! what the sensor sent.
//!
//! # What a beam means after sanitising (REP 117, `sensor_msgs/LaserScan`)
//! | raw range | sanitised | why |
//! |---|---|---|
//! | finite in `[range_min, range_max]`, supported (below) | unchanged | a return |
//! | `+∞` | unchanged | no return within `range_max` |
//! | `−∞` | unchanged | something closer than `range_min` |
//! | NaN | NaN | invalid: no information on this beam |
//! | finite outside `[range_min, range_max]` (negative, below `range_min`, beyond `range_max`) | NaN | physically impossible for this sensor: `LaserScan.msg` says such values are discarded, and REP 117 gives meanings only to `±∞`. The too-close meaning is `−∞`'s alone, so garbage never reads as an obstacle at the bumper |
//! | in range but **unsupported** while the scan is suspect | NaN | a phantom: see below |
//!
//! Every consumer already reads NaN as "no information for this beam": the
//! perception stores nothing and clears nothing on it (so a remembered
//! obstacle behind a dropped beam stays remembered), the state policy's
//! sector minimum skips it, the demonstrator's follower and the paper
//! policy's closest point ignore it.
//!
//! # Phantom returns: the support check
//! A sensor that emits impossible values is malfunctioning, and its in-range
//! values are then suspect too (the corrupt-beam fault puts plausible
//! garbage among them). A scan is **suspect** when any of its beams was
//! invalid (NaN or impossible). In a suspect scan, an in-range return `rᵢ`
//! is kept only if it is **supported**:
//! - a beam `j` with `1 ≤ |i − j| ≤ k` ([`ScanCheckConfig::support_beams`])
//!   is an in-range return with `|rⱼ − rᵢ| ≤ τ + rᵢ·|i − j|·Δφ·tan α`
//!   (τ [`ScanCheckConfig::support_tolerance_m`], Δφ the beam spacing, α
//!   [`ScanCheckConfig::max_incidence_deg`]: a surface seen at incidence up
//!   to α from its normal changes range by about `r·Δφ·tan α` per beam), or
//!   is `−∞` while `rᵢ ≤ range_min + τ` (an obstacle at the near limit); or
//! - the beams are too sparse at `rᵢ` to check it: `2·rᵢ·Δφ` exceeds
//!   [`ScanCheckConfig::min_obstacle_width_m`], so an obstacle that narrow
//!   could be hit by one beam alone. Such a return is trusted.
//!
//! **Why this cannot drop a real obstacle**: an obstacle at least
//! `min_obstacle_width_m` wide at range r covers at least
//! `w / (r·Δφ) ≥ 2` adjacent beams, whose ranges agree within the tolerance
//! (the surface is continuous, and its incidence is below α except at a
//! grazing edge). So each of its returns is supported unless all `2k`
//! beams around it were corrupted (with 10 % corruption and k = 2, one in
//! 10⁴; at the obstacle's edge the `k` on its side, one in 10²), and the
//! obstacle as a whole (tens of beams for the Kinect's
//! 1.55 mrad at 4 m) always keeps supported returns. A phantom, uniform in
//! `[range_min, range_max]`, survives only if it falls within the tolerance
//! of a real neighbour's range, that is, right beside a real surface, where
//! it adds nothing a planner did not already avoid.
//!
//! **Why gated on suspect scans**: a healthy scan is passed through bit for
//! bit, so nothing changes for a sensor that never emits impossible values
//! (every nominal case: sim2d's Kinect returns only in-range values, `+∞`
//! and `−∞`). A temporal check (a return the previous scan supports) is not
//! needed for this sensor: the spatial one already keeps every obstacle
//! wider than 2 beams, which is every obstacle at its resolution.

use sim2d::{LaserScan, Observation};

use crate::controller::{RobotSpec, SensorView};
use crate::error::{ControlError, Result, non_negative, positive};

/// Parameters of the support check (module docs); [`Default`] is what the
/// episode loop uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanCheckConfig {
    /// Neighbours looked at on each side, k ≥ 1 (default 2).
    pub support_beams: usize,
    /// Range agreement τ of neighbouring returns beyond the incidence term
    /// (m), ≥ 0 (default 0.08: above 3σ of the Kinect's range noise
    /// difference of two beams at 4 m, √2·1.5e-3·4² = 0.034 m).
    pub support_tolerance_m: f64,
    /// Largest incidence angle α (deg) from a surface's normal at which its
    /// neighbouring ranges count as one surface, in [0, 89] (default 80).
    pub max_incidence_deg: f64,
    /// Narrowest obstacle the check must never drop (m), > 0 (default
    /// 0.05): returns where two beams are farther apart than half of it
    /// are trusted unchecked.
    pub min_obstacle_width_m: f64,
}

impl Default for ScanCheckConfig {
    fn default() -> Self {
        Self {
            support_beams: 2,
            support_tolerance_m: 0.08,
            max_incidence_deg: 80.0,
            min_obstacle_width_m: 0.05,
        }
    }
}

impl ScanCheckConfig {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        if self.support_beams == 0 {
            return Err(ControlError::InvalidArgument {
                name: "ScanCheckConfig.support_beams",
                reason: "0: a return needs at least one neighbour on each side to be checked against; use 1 or more".into(),
            });
        }
        non_negative(
            "ScanCheckConfig.support_tolerance_m",
            self.support_tolerance_m,
        )?;
        let a = self.max_incidence_deg;
        if !(0.0..=89.0).contains(&a) {
            return Err(ControlError::InvalidArgument {
                name: "ScanCheckConfig.max_incidence_deg",
                reason: format!("{a} must be in [0, 89] degrees (tan α grows without bound at 90)"),
            });
        }
        positive(
            "ScanCheckConfig.min_obstacle_width_m",
            self.min_obstacle_width_m,
        )?;
        Ok(())
    }
}

/// What sanitising one scan changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanCheckSummary {
    /// Beams that were NaN or a finite range outside `[range_min, range_max]`.
    pub invalid: usize,
    /// In-range returns of a suspect scan dropped as unsupported.
    pub unsupported: usize,
}

impl ScanCheckSummary {
    /// Whether the scan was suspect (any invalid beam), so the support
    /// check ran.
    pub fn suspect(&self) -> bool {
        self.invalid > 0
    }
}

/// Whether `r` is an in-range return of a sensor with these limits.
fn in_range(r: f64, range_min: f64, range_max: f64) -> bool {
    r.is_finite() && r >= range_min && r <= range_max
}

/// Writes the sanitised `raw` into `out` (module docs), reusing its
/// allocation, and says what changed.
///
/// A scan whose limits or beam spacing are not finite (a broken driver, not
/// a bad beam) is copied unchanged: the perception reports it as an error
/// naming the field.
///
/// ```
/// use control::sanitise::{ScanCheckConfig, sanitise_scan};
/// use sim2d::LaserScan;
///
/// let mut raw = LaserScan {
///     angle_min: -0.5,
///     angle_max: 0.5,
///     angle_increment: 0.01,
///     range_min: 0.45,
///     range_max: 4.0,
///     ranges: vec![2.0; 101],
///     ..LaserScan::default()
/// };
/// raw.ranges[10] = -1.3; // impossible: invalid, not "too close"
/// raw.ranges[60] = 0.9; // a lone phantom in a suspect scan
/// let mut out = LaserScan::default();
/// let s = sanitise_scan(&ScanCheckConfig::default(), &raw, &mut out);
/// assert!(out.ranges[10].is_nan() && out.ranges[60].is_nan());
/// assert_eq!((s.invalid, s.unsupported), (1, 1));
/// assert_eq!(out.ranges[30], 2.0); // the wall stays
/// ```
pub fn sanitise_scan(
    cfg: &ScanCheckConfig,
    raw: &LaserScan,
    out: &mut LaserScan,
) -> ScanCheckSummary {
    out.clone_from(raw);
    let (lo, hi) = (raw.range_min, raw.range_max);
    let dphi = raw.angle_increment.abs();
    if !(lo.is_finite() && hi.is_finite() && dphi.is_finite()) {
        return ScanCheckSummary::default();
    }
    let mut summary = ScanCheckSummary::default();
    for r in &mut out.ranges {
        let impossible = r.is_nan() || (r.is_finite() && !(*r >= lo && *r <= hi));
        if impossible {
            summary.invalid += 1;
            *r = f64::NAN;
        }
    }
    if !summary.suspect() {
        return summary;
    }
    let n = raw.ranges.len();
    let k = cfg.support_beams;
    let slope = dphi * cfg.max_incidence_deg.to_radians().tan();
    let tol = cfg.support_tolerance_m;
    for i in 0..n {
        let ri = raw.ranges[i];
        if !in_range(ri, lo, hi) || 2.0 * ri * dphi > cfg.min_obstacle_width_m {
            continue;
        }
        let supported = (i.saturating_sub(k)..(i + k + 1).min(n))
            .filter(|&j| j != i)
            .any(|j| {
                let rj = raw.ranges[j];
                let gap = i.abs_diff(j) as f64;
                if in_range(rj, lo, hi) {
                    (rj - ri).abs() <= tol + ri * gap * slope
                } else {
                    rj == f64::NEG_INFINITY && ri <= lo + tol
                }
            });
        if !supported {
            out.ranges[i] = f64::NAN;
            summary.unsupported += 1;
        }
    }
    summary
}

/// The episode's sanitiser: it sanitises each new scan once (by its stamp)
/// and builds the [`SensorView`]s on the sanitised copy.
#[derive(Debug, Clone)]
pub struct ScanSanitiser {
    config: ScanCheckConfig,
    scan: LaserScan,
    /// The raw scan's stamp and length the copy was made from.
    source: Option<(u64, usize)>,
    summary: ScanCheckSummary,
    totals: ScanCheckSummary,
}

impl ScanSanitiser {
    /// A sanitiser; fails on an invalid `config`, naming the field.
    pub fn new(config: ScanCheckConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            scan: LaserScan::default(),
            source: None,
            summary: ScanCheckSummary::default(),
            totals: ScanCheckSummary::default(),
        })
    }

    /// Forgets the last scan and the totals (a new episode).
    pub fn reset(&mut self) {
        self.source = None;
        self.summary = ScanCheckSummary::default();
        self.totals = ScanCheckSummary::default();
    }

    /// The sanitised copy of `raw`, sanitised again only when `raw` is a new
    /// scan (another stamp or length).
    pub fn scan(&mut self, raw: &LaserScan) -> &LaserScan {
        let key = (raw.stamp.to_bits(), raw.ranges.len());
        if self.source != Some(key) {
            self.summary = sanitise_scan(&self.config, raw, &mut self.scan);
            self.totals.invalid += self.summary.invalid;
            self.totals.unsupported += self.summary.unsupported;
            self.source = Some(key);
        }
        &self.scan
    }

    /// The robot's side of `obs` (as [`SensorView::from_observation`]),
    /// with the sanitised scan.
    pub fn view<'a>(
        &'a mut self,
        obs: &Observation,
        goal: [f64; 2],
        spec: &'a RobotSpec,
    ) -> SensorView<'a> {
        let (t, odom) = (obs.t, obs.odom);
        SensorView {
            t,
            odom,
            scan: self.scan(&obs.scan),
            goal,
            spec,
        }
    }

    /// What sanitising the last scan changed.
    pub fn last_summary(&self) -> ScanCheckSummary {
        self.summary
    }

    /// What sanitising changed over every scan since the reset.
    pub fn totals(&self) -> ScanCheckSummary {
        self.totals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(n: usize, r: f64) -> LaserScan {
        LaserScan {
            angle_min: -0.5,
            angle_max: 0.5,
            angle_increment: 1.0 / (n as f64 - 1.0),
            range_min: 0.45,
            range_max: 4.0,
            ranges: vec![r; n],
            ..LaserScan::default()
        }
    }

    #[test]
    fn a_healthy_scan_passes_bit_for_bit() {
        let mut raw = wall(640, 2.0);
        raw.ranges[3] = f64::NEG_INFINITY;
        raw.ranges[100] = f64::INFINITY;
        // A lone in-range return: kept, since nothing says the sensor is faulty.
        raw.ranges[300] = 0.7;
        let mut out = LaserScan::default();
        let s = sanitise_scan(&ScanCheckConfig::default(), &raw, &mut out);
        assert_eq!(s, ScanCheckSummary::default());
        assert_eq!(
            out.ranges.iter().map(|r| r.to_bits()).collect::<Vec<_>>(),
            raw.ranges.iter().map(|r| r.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn impossible_values_are_invalid_not_obstacles() {
        let mut raw = wall(640, f64::INFINITY);
        for (i, v) in [-1.0, -1e-9, 0.2, 4.5, 1e6, f64::NAN]
            .into_iter()
            .enumerate()
        {
            raw.ranges[10 * i] = v;
        }
        raw.ranges[200] = f64::NEG_INFINITY;
        let mut out = LaserScan::default();
        let s = sanitise_scan(&ScanCheckConfig::default(), &raw, &mut out);
        assert_eq!(s.invalid, 6);
        for i in 0..6 {
            assert!(out.ranges[10 * i].is_nan());
        }
        assert_eq!(out.ranges[200], f64::NEG_INFINITY);
        assert_eq!(out.ranges[201], f64::INFINITY);
    }

    /// A real surface keeps its returns in a suspect scan, also a narrow
    /// obstacle, a slanted wall and a face at the near limit beside `−∞`.
    #[test]
    fn real_surfaces_stay_in_a_suspect_scan() {
        let n = 640;
        let mut raw = wall(n, f64::INFINITY);
        let dphi = raw.angle_increment;
        raw.ranges[0] = f64::NAN; // suspect
        // A 5 cm pole at 3.9 m: w / (r·Δφ) ≈ 8 beams.
        for i in 100..108 {
            raw.ranges[i] = 3.9;
        }
        // A wall at 75° incidence: range grows by r·Δφ·tan 75° per beam.
        let mut r = 1.0;
        for i in 200..260 {
            raw.ranges[i] = r;
            r += r * dphi * 75f64.to_radians().tan();
        }
        // A face at the near limit, half of it too close.
        for i in 400..410 {
            raw.ranges[i] = if i % 2 == 0 { f64::NEG_INFINITY } else { 0.46 };
        }
        let mut out = LaserScan::default();
        let s = sanitise_scan(&ScanCheckConfig::default(), &raw, &mut out);
        assert_eq!(s.unsupported, 0, "{s:?}");
        for i in (100..108).chain(200..260).chain(400..410) {
            assert_eq!(out.ranges[i].to_bits(), raw.ranges[i].to_bits(), "beam {i}");
        }
    }

    #[test]
    fn sparse_beams_are_trusted() {
        // 11 beams over 1 rad: 0.1 rad apart, 2·r·Δφ > 5 cm from 0.25 m.
        let mut raw = wall(11, f64::INFINITY);
        raw.ranges[0] = f64::NAN;
        raw.ranges[5] = 1.0;
        let mut out = LaserScan::default();
        sanitise_scan(&ScanCheckConfig::default(), &raw, &mut out);
        assert_eq!(out.ranges[5], 1.0);
    }

    #[test]
    fn bad_config_names_the_field() {
        let c = ScanCheckConfig {
            max_incidence_deg: 90.0,
            ..Default::default()
        };
        let e = ScanSanitiser::new(c).unwrap_err().to_string();
        assert!(e.contains("max_incidence_deg"), "{e}");
        let c = ScanCheckConfig {
            support_beams: 0,
            ..Default::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("support_beams")
        );
    }

    #[test]
    fn a_scan_is_sanitised_once_per_stamp() {
        let mut s = ScanSanitiser::new(ScanCheckConfig::default()).unwrap();
        let mut raw = wall(64, 2.0);
        raw.ranges[5] = -1.0;
        assert!(s.scan(&raw).ranges[5].is_nan());
        assert!(s.scan(&raw).ranges[5].is_nan());
        assert_eq!(s.totals().invalid, 1);
        raw.stamp = 0.1;
        s.scan(&raw);
        assert_eq!(s.totals().invalid, 2);
        s.reset();
        assert_eq!(s.totals(), ScanCheckSummary::default());
    }
}
