//! The checks a frame passes before anything of it is written.

use super::{Frame, Recorder};
use crate::error::{Result, SimError};

/// Largest simulated time accepted (s): ~31 years, far inside u64 nanoseconds.
pub(super) const MAX_T: f64 = 1e9;

pub(super) fn bad(name: &'static str, reason: String) -> SimError {
    SimError::InvalidArgument { name, reason }
}

pub(super) fn check_finite(name: &'static str, values: &[f64]) -> Result<()> {
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(bad(name, format!("must be finite, got {v}")));
    }
    Ok(())
}

impl Recorder {
    /// Checks `f` against the run so far: finite values, time order, one goal,
    /// no NaN range, a scan that changes only with its stamp.
    pub(super) fn validate(&self, f: &Frame) -> Result<()> {
        if !(f.t.is_finite() && (0.0..=MAX_T).contains(&f.t)) {
            return Err(bad(
                "frame.t",
                format!("must be in [0, {MAX_T}] s, got {}", f.t),
            ));
        }
        if self.frames > 0 && f.t < self.last_t {
            return Err(bad(
                "frame.t",
                format!(
                    "went back in time: {} after {}; frames must be in time order",
                    f.t, self.last_t
                ),
            ));
        }
        check_finite("frame.pose", &[f.pose.x, f.pose.y, f.pose.theta])?;
        let o = &f.odom;
        check_finite(
            "frame.odom",
            &[o.pose.x, o.pose.y, o.pose.theta, o.twist.v, o.twist.omega],
        )?;
        check_finite("frame.cmd", &[f.cmd.v, f.cmd.omega])?;
        check_finite("frame.goal", &f.goal)?;
        if let Some(c) = f.closest_point {
            check_finite("frame.closest_point", &c)?;
        }
        if let Some(g) = self.goal
            && g != f.goal
        {
            return Err(bad(
                "frame.goal",
                format!(
                    "changed mid-run from {g:?} to {:?}; record one goal per file",
                    f.goal
                ),
            ));
        }
        let s = &f.scan;
        check_finite(
            "frame.scan",
            &[
                s.stamp,
                s.angle_min,
                s.angle_max,
                s.angle_increment,
                s.range_min,
                s.range_max,
            ],
        )?;
        if !(0.0..=MAX_T).contains(&s.stamp) {
            return Err(bad(
                "frame.scan.stamp",
                format!("must be in [0, {MAX_T}] s, got {}", s.stamp),
            ));
        }
        if let Some(i) = s.ranges.iter().position(|r| r.is_nan()) {
            return Err(bad(
                "frame.scan.ranges",
                format!("beam {i} is NaN; use +inf for no return (REP 117)"),
            ));
        }
        if u32::try_from(s.ranges.len()).is_err() {
            return Err(bad("frame.scan.ranges", "more than 2^32 beams".to_string()));
        }
        if let Some(last) = &self.last_scan
            && last.stamp == s.stamp
            && last != s
        {
            return Err(bad(
                "frame.scan",
                format!(
                    "changed without a new stamp ({}); give each new scan its own stamp",
                    s.stamp
                ),
            ));
        }
        Ok(())
    }
}
