//! The base's response to commands, estimated online from odometry: how
//! fast each wheel turns per unit it is commanded (docs/method.md §16).
//!
//! The filter predicts the motion of a command `u = (v, ω)`. With nominal
//! kinematics the motion is `u`; a wheel that delivers less than it is
//! driven at (`fault_weak_wheel`), a worn tyre or a soft floor make it
//! something else, and a layer that predicts `u` checks an arc the robot
//! does not drive.
//!
//! # Model
//! Each wheel's ground speed is its gain times what the base drives it at:
//! with half the wheel separation `h`, the commanded wheel speeds are
//! `v_l = v − h·ω`, `v_r = v + h·ω`, the realised ones `g_l·v_l`, `g_r·v_r`,
//! so the realised twist is linear in `u`:
//!
//! ```text
//! M(g) = | ḡ    δ·h |      ḡ = (g_l + g_r)/2,  δ = (g_r − g_l)/2,
//!        | δ/h  ḡ   |      motion = M(g)·u.
//! ```
//!
//! # Estimate
//! At every step the layer pairs the command the base was tracking over the
//! last period (the rate limiter's state, which it replays exactly) with
//! the odometry's measured twist at the end of that period, both turned
//! into wheel speeds `c` (commanded) and `m` (measured). A sample counts
//! for a wheel when `|c|` ≥ [`ResponseConfig::min_wheel_speed`] (a wheel
//! at rest says nothing about its gain). Per wheel, the exponentially
//! weighted least-squares gain (forgetting factor `λ = exp(−Δt/τ)` per
//! counted sample, τ = [`ResponseConfig::memory_s`] of driving: standing
//! still forgets nothing) is
//! `ĝ = Σλᵏ·c·m / Σλᵏ·c²`, with residual variance
//! `s² = (Σλᵏ·m² − ĝ·Σλᵏ·c·m) / (n − 1)` (n = Σλᵏ) and standard error
//! `SE = s / √(Σλᵏ·c²)`.
//!
//! # When it is used
//! Only when the evidence says the base is not nominal: for some wheel,
//! `|ĝ − 1|` exceeds both [`ResponseConfig::min_deviation`] and
//! [`ResponseConfig::z`] standard errors, after at least
//! [`ResponseConfig::min_samples`] of weight. Otherwise the filter predicts
//! with the nominal kinematics, exactly as without the estimate: the
//! nominal odometry noise (5 % per wheel, white) gives standard errors near
//! 0.005, far from the 0.05 deviation, so a healthy base is never
//! "corrected" by its own noise. A one-sided gain of 0.8 is a deviation of
//! 0.2, seen within the first second of driving.
//!
//! Odometry that misreads the wheels (`fault_odom_slip`: both encoders
//! over-read 5 %) is estimated as a response too. That is the right model
//! for the layer, whose scene lives in the odometry frame: there the robot
//! does travel the over-read distance.

use sim2d::Twist;

use crate::error::{Result, non_negative, positive};

/// Parameters of the [`ResponseEstimator`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponseConfig {
    /// Memory τ of the estimate (s), > 0 (default 5).
    pub memory_s: f64,
    /// Smallest gain deviation from 1 acted on, ≥ 0 (default 0.05).
    pub min_deviation: f64,
    /// Standard errors a deviation must exceed, ≥ 0 (default 4).
    pub z: f64,
    /// Least total weight Σλᵏ of samples before acting (default 20: one
    /// second at 20 Hz).
    pub min_samples: f64,
    /// Commanded wheel speed (m/s) below which a sample carries no
    /// information and is skipped, ≥ 0 (default 0.02).
    pub min_wheel_speed: f64,
}

impl Default for ResponseConfig {
    fn default() -> Self {
        Self {
            memory_s: 5.0,
            min_deviation: 0.05,
            z: 4.0,
            min_samples: 20.0,
            min_wheel_speed: 0.02,
        }
    }
}

impl ResponseConfig {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        positive("ResponseConfig.memory_s", self.memory_s)?;
        non_negative("ResponseConfig.min_deviation", self.min_deviation)?;
        non_negative("ResponseConfig.z", self.z)?;
        non_negative("ResponseConfig.min_samples", self.min_samples)?;
        non_negative("ResponseConfig.min_wheel_speed", self.min_wheel_speed)?;
        Ok(())
    }
}

/// The realised twist per commanded twist, `motion = M·u` (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// `M` row by row: `[[∂v/∂v, ∂v/∂ω], [∂ω/∂v, ∂ω/∂ω]]`.
    pub m: [[f64; 2]; 2],
}

impl Response {
    /// The response of wheel gains `[left, right]` on a base whose wheels
    /// are `half_track` (m) from its centre.
    pub fn from_gains(gains: [f64; 2], half_track: f64) -> Self {
        let mean = 0.5 * (gains[0] + gains[1]);
        let diff = 0.5 * (gains[1] - gains[0]);
        Self {
            m: [[mean, diff * half_track], [diff / half_track, mean]],
        }
    }

    /// The twist realised for command `u`.
    pub fn motion(&self, u: Twist) -> Twist {
        let m = &self.m;
        Twist {
            v: m[0][0] * u.v + m[0][1] * u.omega,
            omega: m[1][0] * u.v + m[1][1] * u.omega,
        }
    }
}

/// Per-wheel weighted sums `[Σc², Σc·m, Σm², Σ1]`.
type Sums = [f64; 4];

/// The online estimate of each wheel's gain (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseEstimator {
    config: ResponseConfig,
    sums: [Sums; 2],
}

impl ResponseEstimator {
    /// A fresh estimate; fails on an invalid `config`, naming the field.
    pub fn new(config: ResponseConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            sums: [[0.0; 4]; 2],
        })
    }

    /// Forgets every sample (a new episode).
    pub fn reset(&mut self) {
        self.sums = [[0.0; 4]; 2];
    }

    /// Adds one period of length `dt` (s) in which the base tracked
    /// `commanded` and the odometry measured `measured` at its end, on a base
    /// of half track `half_track` (m). Non-finite values are skipped.
    pub fn update(&mut self, commanded: Twist, measured: Twist, half_track: f64, dt: f64) {
        let finite = [
            commanded.v,
            commanded.omega,
            measured.v,
            measured.omega,
            half_track,
            dt,
        ]
        .iter()
        .all(|x| x.is_finite());
        if !finite || half_track <= 0.0 || dt <= 0.0 {
            return;
        }
        let lambda = (-dt / self.config.memory_s).exp();
        let c = [
            commanded.v - half_track * commanded.omega,
            commanded.v + half_track * commanded.omega,
        ];
        let m = [
            measured.v - half_track * measured.omega,
            measured.v + half_track * measured.omega,
        ];
        for w in 0..2 {
            // Forgetting per informative sample, not per second: a robot
            // standing still learns nothing about its wheels, and must not
            // forget what it learned (it would fall back to the nominal
            // model exactly where a weak wheel makes a turn in place creep).
            if c[w].abs() >= self.config.min_wheel_speed {
                let s = &mut self.sums[w];
                for x in s.iter_mut() {
                    *x *= lambda;
                }
                s[0] += c[w] * c[w];
                s[1] += c[w] * m[w];
                s[2] += m[w] * m[w];
                s[3] += 1.0;
            }
        }
    }

    /// Each wheel's `(gain, standard error)`, once it has samples.
    pub fn gains(&self) -> [Option<(f64, f64)>; 2] {
        self.sums.map(|[cc, cm, mm, n]| {
            if cc <= 0.0 || n <= 1.0 {
                return None;
            }
            let g = cm / cc;
            let var = ((mm - g * cm) / (n - 1.0)).max(0.0);
            Some((g, (var / cc).sqrt()))
        })
    }

    /// The response to predict with: `Some` only when some wheel's gain is
    /// confidently off nominal (module docs), `None` for nominal kinematics.
    pub fn response(&self, half_track: f64) -> Option<Response> {
        let c = &self.config;
        let gains = self.gains();
        let off = self.sums.iter().zip(&gains).any(|(s, g)| {
            g.is_some_and(|(g, se)| {
                s[3] >= c.min_samples && (g - 1.0).abs() > c.min_deviation.max(c.z * se)
            })
        });
        if !(off && half_track.is_finite() && half_track > 0.0) {
            return None;
        }
        let g = gains.map(|g| g.map_or(1.0, |(g, _)| g));
        Some(Response::from_gains(g, half_track))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_map_to_the_twist_the_wheels_make() {
        let h = 0.115;
        let r = Response::from_gains([0.8, 1.0], h);
        let u = Twist { v: 0.5, omega: 0.2 };
        let (l, rr) = (0.8 * (u.v - h * u.omega), u.v + h * u.omega);
        let m = r.motion(u);
        assert!((m.v - 0.5 * (l + rr)).abs() < 1e-12);
        assert!((m.omega - (rr - l) / (2.0 * h)).abs() < 1e-12);
        let id = Response::from_gains([1.0, 1.0], h);
        assert_eq!(id.motion(u), u);
    }

    /// Nominal noise never adopts a response; a weak wheel soon does, with
    /// the right gain.
    #[test]
    fn a_weak_wheel_is_found_and_noise_is_not() {
        use rand::{RngExt, SeedableRng};
        let h = 0.115;
        let dt = 0.05;
        for (gains, expect) in [([1.0, 1.0], false), ([0.8, 1.0], true)] {
            let mut e = ResponseEstimator::new(ResponseConfig::default()).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
            let mut adopted_at = None;
            for k in 0..1200 {
                let u = Twist {
                    v: 0.5,
                    omega: 0.6 * (k as f64 * 0.01).sin(),
                };
                let (l, r) = (u.v - h * u.omega, u.v + h * u.omega);
                // 5 % white slip per wheel, as sim2d's nominal odometry.
                let nl: f64 = 1.0 + 0.05 * (rng.random::<f64>() - 0.5) * 3.46;
                let nr: f64 = 1.0 + 0.05 * (rng.random::<f64>() - 0.5) * 3.46;
                let (ml, mr) = (gains[0] * l * nl, gains[1] * r * nr);
                let meas = Twist {
                    v: 0.5 * (ml + mr),
                    omega: (mr - ml) / (2.0 * h),
                };
                e.update(u, meas, h, dt);
                let got = e.response(h);
                if expect {
                    if got.is_some() && adopted_at.is_none() {
                        adopted_at = Some(k);
                    }
                } else {
                    assert!(got.is_none(), "step {k}: {:?}", e.gains());
                }
            }
            if expect {
                assert!(adopted_at.is_some_and(|k| k <= 40), "{adopted_at:?}");
                let [l, r] = e.gains();
                assert!((l.unwrap().0 - 0.8).abs() < 0.02 && (r.unwrap().0 - 1.0).abs() < 0.02);
            }
        }
    }

    #[test]
    fn bad_samples_are_skipped_and_bad_config_is_named() {
        let mut e = ResponseEstimator::new(ResponseConfig::default()).unwrap();
        e.update(
            Twist {
                v: f64::NAN,
                omega: 0.0,
            },
            Twist::default(),
            0.115,
            0.05,
        );
        assert_eq!(e.gains(), [None, None]);
        let c = ResponseConfig {
            memory_s: 0.0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("memory_s"));
    }
}
