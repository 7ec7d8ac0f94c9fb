//! Sensor and actuator faults a world can inject ([`FaultConfig`], in
//! [`WorldConfig::faults`](crate::world::WorldConfig::faults)). All are off
//! by default, and a world without faults draws nothing for them: its runs
//! are bit for bit those of a world built before faults existed.
//!
//! What each fault does (times in seconds since reset, physics at
//! `physics_hz`):
//! - **Scan dropout** ([`FaultConfig::scan_dropouts`] ×
//!   [`FaultConfig::scan_dropout_s`]): the window [`FaultConfig::window_s`]
//!   is cut into `scan_dropouts` equal parts and one dropout starts at a time
//!   drawn uniformly in each part (so dropouts never overlap), early enough
//!   that it ends inside its part. While a dropout lasts, scans that fall
//!   due are not taken: the observation keeps the last scan, **with its old
//!   stamp** (a consumer can tell that the scan is stale by its stamp, as a
//!   ROS node can by the header's). The scan at reset is always taken.
//! - **Corrupt beams** ([`FaultConfig::corrupt_beam_fraction`] = f): in
//!   every scan, `round(f · n_beams)` distinct beams, drawn uniformly per
//!   scan, have their range replaced, each with probability ¼ by: NaN; a
//!   negative range −u·`range_max` (u uniform in (0, 1]); a huge range
//!   (10 + 990·u)·`range_max`; or a plausible wrong range uniform in
//!   [`range_min`, `range_max`). The scan's closest point is then recomputed
//!   from the corrupted ranges by the valid-return rule (finite, in
//!   [`range_min`, `range_max`]), as a consumer of the scan would compute it.
//! - **Range noise scale** ([`FaultConfig::range_noise_scale`] = s): the
//!   Kinect noise becomes σ(r) = s · 1.5e-3 · r² (only when
//!   [`SensorConfig::noise`](crate::sensor::SensorConfig::noise) is on).
//! - **Systematic odometry slip** ([`FaultConfig::odom_wheel_scale`]): each
//!   wheel's encoder reads its factor times the wheel's true travel, on top
//!   of the white slip noise `odom_slip` (e.g. `[1.05, 1.05]`: a floor on
//!   which both driven wheels spin 5 % more than they roll).
//! - **Odometry jump** ([`FaultConfig::odom_jump_m`] = d): once, at a time
//!   drawn uniformly in the window, the odometry position jumps by d in a
//!   direction drawn uniformly (the heading is kept).
//! - **Command latency** ([`FaultConfig::command_latency_s`] = τ): a command
//!   reaches the base (its limiter and wheels) τ after it is issued: a queue
//!   of τ · `physics_hz` physics steps, full of rest at reset.
//! - **Weak wheel** ([`FaultConfig::wheel_gain`]): each wheel turns at its
//!   gain times the speed the base commands it (after the limiter); the
//!   odometry measures the true wheel motion (with the nominal noise).
//!
//! Randomness: the dropouts' and the jump's times and direction come from
//! the world's stream 3 of the reset seed, the corrupted beams from stream 4
//! (the sensor noise has 1, the odometry slip 2): a fault never changes the
//! random numbers of another part.

use serde::Serialize;

use crate::error::{Result, SimError};

/// Stream id of the fault schedule (dropout times, the jump's time and direction).
pub(crate) const SCHEDULE_STREAM: u64 = 3;
/// Stream id of the beam corruption.
pub(crate) const CORRUPT_STREAM: u64 = 4;

/// Upper bound of [`FaultConfig::scan_dropouts`]: more is a configuration error.
pub const MAX_SCAN_DROPOUTS: u32 = 1000;
/// Upper bound of [`FaultConfig::command_latency_s`] (s).
pub const MAX_COMMAND_LATENCY_S: f64 = 10.0;

/// The faults of a world (module docs); [`Default`] is none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultConfig {
    /// `[t0, t1]` (s) in which the timed faults (dropouts, the jump) are drawn.
    pub window_s: [f64; 2],
    /// Number of scan dropouts (0 = none).
    pub scan_dropouts: u32,
    /// Duration of each scan dropout (s).
    pub scan_dropout_s: f64,
    /// Fraction of every scan's beams corrupted, in [0, 1] (0 = none).
    pub corrupt_beam_fraction: f64,
    /// Factor on the Kinect range noise coefficient (1 = nominal).
    pub range_noise_scale: f64,
    /// Encoder reading per unit of true wheel travel, `[left, right]` (1 = exact).
    pub odom_wheel_scale: [f64; 2],
    /// Size of the single odometry jump (m; 0 = none).
    pub odom_jump_m: f64,
    /// Command latency (s; a whole number of physics steps; 0 = none).
    pub command_latency_s: f64,
    /// Actual wheel speed per unit of commanded speed, `[left, right]` (1 = as commanded).
    pub wheel_gain: [f64; 2],
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig::NONE
    }
}

impl FaultConfig {
    /// No fault.
    pub const NONE: FaultConfig = FaultConfig {
        window_s: [1.0, 10.0],
        scan_dropouts: 0,
        scan_dropout_s: 0.0,
        corrupt_beam_fraction: 0.0,
        range_noise_scale: 1.0,
        odom_wheel_scale: [1.0, 1.0],
        odom_jump_m: 0.0,
        command_latency_s: 0.0,
        wheel_gain: [1.0, 1.0],
    };

    /// Whether any fault is on.
    pub fn any(&self) -> bool {
        FaultConfig {
            window_s: FaultConfig::NONE.window_s,
            ..*self
        } != FaultConfig::NONE
    }

    /// Checks every field; `physics_hz` (already valid) sets the latency's step.
    pub fn validate(&self, physics_hz: f64) -> Result<()> {
        let bad = |name: &'static str, reason: String| -> Result<()> {
            Err(SimError::InvalidArgument { name, reason })
        };
        let [t0, t1] = self.window_s;
        if !(t0.is_finite() && t1.is_finite() && t0 >= 0.0 && t1 > t0) {
            return bad(
                "faults.window_s",
                format!("must be finite with 0 <= t0 < t1 (s), found [{t0}, {t1}]"),
            );
        }
        if self.scan_dropouts > MAX_SCAN_DROPOUTS {
            return bad(
                "faults.scan_dropouts",
                format!("at most {MAX_SCAN_DROPOUTS}, found {}", self.scan_dropouts),
            );
        }
        let d = self.scan_dropout_s;
        if !(d.is_finite() && d >= 0.0) {
            return bad(
                "faults.scan_dropout_s",
                format!("must be finite and >= 0 s, found {d}"),
            );
        }
        if self.scan_dropouts > 0 {
            let part = (t1 - t0) / f64::from(self.scan_dropouts);
            if d > part {
                return bad(
                    "faults.scan_dropout_s",
                    format!(
                        "{} dropouts of {d} s do not fit apart in the window [{t0}, {t1}] s ({part:.3} s each): shorten them, use fewer, or widen faults.window_s",
                        self.scan_dropouts
                    ),
                );
            }
        }
        let f = self.corrupt_beam_fraction;
        if !(0.0..=1.0).contains(&f) {
            return bad(
                "faults.corrupt_beam_fraction",
                format!("must be in [0, 1], found {f}"),
            );
        }
        let s = self.range_noise_scale;
        if !(s.is_finite() && s >= 0.0) {
            return bad(
                "faults.range_noise_scale",
                format!("must be finite and >= 0 (1 = nominal), found {s}"),
            );
        }
        for (name, pair) in [
            ("faults.odom_wheel_scale", self.odom_wheel_scale),
            ("faults.wheel_gain", self.wheel_gain),
        ] {
            if !pair.iter().all(|x| x.is_finite() && *x >= 0.0) {
                return bad(
                    name,
                    format!("[left, right] must be finite and >= 0 (1 = none), found {pair:?}"),
                );
            }
        }
        let j = self.odom_jump_m;
        if !(j.is_finite() && j >= 0.0) {
            return bad(
                "faults.odom_jump_m",
                format!("must be finite and >= 0 m, found {j}"),
            );
        }
        let l = self.command_latency_s;
        if !(l.is_finite() && (0.0..=MAX_COMMAND_LATENCY_S).contains(&l)) {
            return bad(
                "faults.command_latency_s",
                format!("must be finite, in [0, {MAX_COMMAND_LATENCY_S}] s, found {l}"),
            );
        }
        let steps = l * physics_hz;
        if (steps - steps.round()).abs() > 1e-6 {
            return bad(
                "faults.command_latency_s",
                format!(
                    "{l} s is not a whole number of physics steps (1/{physics_hz} s): use a multiple of {} s",
                    1.0 / physics_hz
                ),
            );
        }
        Ok(())
    }

    /// The latency in physics steps (after [`FaultConfig::validate`]).
    pub(crate) fn latency_steps(&self, physics_hz: f64) -> usize {
        (self.command_latency_s * physics_hz).round() as usize
    }
}
