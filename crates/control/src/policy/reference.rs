//! Pluggable reference trajectories for the tracking policy.
//!
//! By default the policy tracks the GMR means of its model. A [`Reference`]
//! replaces the *means* (x̂, θ̂ and its rate, d̂_rg, d̂_ro) by another desired
//! trajectory while the *weights* still come from the model's GMR
//! covariances at the matching model time (the method's covariance
//! weighting). The paper's tracking experiment (§5, figs. 11–12) uses this to
//! follow its second demonstration: [`RecordedReference`].

use crate::error::{ControlError, Result};
use crate::learn::dataset::Demo;

/// The desired means at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePoint {
    /// x̂ (m, world frame).
    pub x: [f64; 2],
    /// θ̂ (rad, unwrapped).
    pub theta: f64,
    /// dθ̂/dt (rad/s), the heading feed-forward.
    pub theta_rate: f64,
    /// d̂_rg (m).
    pub d_rg: [f64; 2],
    /// d̂_ro (m).
    pub d_ro: [f64; 2],
}

/// A desired trajectory on its own time axis [0, `duration`].
pub trait Reference: std::fmt::Debug + Send + Sync {
    /// Its duration (s); queries beyond it are clamped.
    fn duration(&self) -> f64;
    /// The model time (s on the GMR's axis) whose covariances weight time `t`.
    fn model_time(&self, t: f64) -> f64;
    /// The means at `t` (clamped to [0, duration]).
    fn at(&self, t: f64) -> ReferencePoint;
}

/// A preprocessed demonstration as a reference: its T rows spread uniformly
/// over its own duration (so it is followed at its recorded speed), linearly
/// interpolated; its time is mapped to the model's by the ratio of the
/// durations (every demonstration was stretched to the mean duration D̄
/// for training, so row i of the demonstration is model time i/(T−1)·D̄).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedReference {
    duration: f64,
    model_duration: f64,
    /// Rows (x, y, θ, d_rg,x, d_rg,y, d_ro,x, d_ro,y).
    rows: Vec<[f64; 7]>,
}

impl RecordedReference {
    /// From a preprocessed demonstration and the model's mean duration D̄.
    pub fn from_demo(demo: &Demo, model_duration: f64) -> Result<Self> {
        let n = demo.theta.len();
        let bad = |reason: String| ControlError::InvalidArgument {
            name: "reference demonstration",
            reason: format!("`{}`: {reason}", demo.source),
        };
        if n < 2 || demo.x.nrows() != n || demo.d_rg.nrows() != n || demo.d_ro.nrows() != n {
            return Err(bad(format!(
                "needs >= 2 rows of x, θ, d_rg, d_ro of equal length (got {}, {n}, {}, {})",
                demo.x.nrows(),
                demo.d_rg.nrows(),
                demo.d_ro.nrows()
            )));
        }
        if !(demo.duration.is_finite() && demo.duration > 0.0) {
            return Err(bad(format!("duration {} must be > 0", demo.duration)));
        }
        if !(model_duration.is_finite() && model_duration > 0.0) {
            return Err(ControlError::InvalidArgument {
                name: "model_duration",
                reason: format!("{model_duration} must be > 0 s"),
            });
        }
        let rows: Vec<[f64; 7]> = (0..n)
            .map(|i| {
                [
                    demo.x[(i, 0)],
                    demo.x[(i, 1)],
                    demo.theta[i],
                    demo.d_rg[(i, 0)],
                    demo.d_rg[(i, 1)],
                    demo.d_ro[(i, 0)],
                    demo.d_ro[(i, 1)],
                ]
            })
            .collect();
        if let Some(i) = rows.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(bad(format!("row {i} is not finite: {:?}", rows[i])));
        }
        Ok(Self {
            duration: demo.duration,
            model_duration,
            rows,
        })
    }

    /// The reference path (x̂ of every row).
    pub fn path(&self) -> Vec<[f64; 2]> {
        self.rows.iter().map(|r| [r[0], r[1]]).collect()
    }

    /// The start pose (x̂(0), θ̂(0)).
    pub fn start(&self) -> sim2d::Pose2 {
        let r = self.rows[0];
        sim2d::Pose2 {
            x: r[0],
            y: r[1],
            theta: r[2],
        }
    }

    fn row_step(&self) -> f64 {
        self.duration / (self.rows.len() - 1) as f64
    }
}

impl Reference for RecordedReference {
    fn duration(&self) -> f64 {
        self.duration
    }

    fn model_time(&self, t: f64) -> f64 {
        t.clamp(0.0, self.duration) * self.model_duration / self.duration
    }

    fn at(&self, t: f64) -> ReferencePoint {
        let h = self.row_step();
        let s = t.clamp(0.0, self.duration) / h;
        let last = self.rows.len() - 1;
        let i = (s.floor() as usize).min(last - 1);
        let u = (s - i as f64).clamp(0.0, 1.0);
        let (a, b) = (&self.rows[i], &self.rows[i + 1]);
        let l = |k: usize| a[k] + u * (b[k] - a[k]);
        // The heading rate of the segment; 0 once the trajectory has ended.
        let theta_rate = if t < self.duration {
            (b[2] - a[2]) / h
        } else {
            0.0
        };
        ReferencePoint {
            x: [l(0), l(1)],
            theta: l(2),
            theta_rate,
            d_rg: [l(3), l(4)],
            d_ro: [l(5), l(6)],
        }
    }
}
