//! A constant-velocity tracker of the scan's clusters.
//!
//! # Model
//! One Kalman filter per track, state `x = [px, py, vx, vy]` in the
//! odometry frame, covariance `P`.
//!
//! - **Predict** over `dt` with `F = [[I, dt·I], [0, I]]` and the
//!   continuous white-noise-acceleration process noise of spectral density
//!   `q` ([`TrackerConfig::accel_noise`], m²/s³):
//!   `Q = q · [[dt³/3 · I, dt²/2 · I], [dt²/2 · I, dt · I]]`.
//!   `q = 0.005` lets the velocity wander by about `√(q · t)` = 0.07 m/s over
//!   a second (an obstacle that changes pace smoothly) and gives a steady
//!   speed standard deviation of about 4 cm/s at 30 scans/s, reached within
//!   a second; `q = 0.05` would follow sharper turns but leaves 10 cm/s of
//!   velocity noise, too much to tell a 0.2 m/s crossing from a static box.
//! - **Measure** the cluster centroid, `z = [px, py] + v`, `v ~ N(0, σ²I)`
//!   with σ = [`TrackerConfig::meas_sigma`] (2 cm: the jitter of the centroid
//!   of a few dozen returns as beams slide over the outline) or
//!   [`TrackerConfig::clipped_sigma`] (25 cm) for a clipped cluster, whose
//!   centroid slides as more or less of it is seen.
//!
//! The centroid of the visible surface sits nearer the sensor than the
//! object's centre (by π/4 · radius for a circle), so a crossing object's
//! sideways speed is under-estimated by that offset over its range: 6 %
//! (0.017 m/s at 0.3 m/s) for a 0.15 m circle 2 m away.
//!
//! # Association
//! Every live track is predicted to the scan's stamp. A (track, cluster)
//! pair is a candidate when the Mahalanobis distance `d² = yᵀ S⁻¹ y` of the
//! innovation is within [`TrackerConfig::gate_chi2`] (9.21: 99 % for two
//! degrees of freedom) and the centroids are within
//! [`TrackerConfig::gate_distance`]. Candidates are taken greedily in order
//! of `d²` (ties by index: deterministic), each track and cluster once:
//! nearest-neighbour within the gate.
//!
//! # Life
//! - **Birth**: an unassigned cluster that is not structure starts a
//!   tentative track at its centroid with zero velocity and a velocity
//!   standard deviation of [`TrackerConfig::init_speed_sigma`].
//! - **First full view**: while every measurement of a track came from a
//!   clipped cluster (an obstacle entering the cone or coming out from
//!   behind another), its velocity was learnt from a centroid that slides as
//!   more of the outline shows, and is biased (by 0.1–0.15 m/s for a
//!   0.15 m circle entering the Kinect's cone at 0.3 m/s). At its first
//!   unclipped measurement the track restarts from it: position at the
//!   centroid, velocity forgotten (zero, σ = `init_speed_sigma`).
//!   [`Track::full_view_since`] says when; the velocity settles within a
//!   second after it.
//! - **Confirmation**: after [`TrackerConfig::confirm_hits`] updates.
//! - **Death**: a tentative track not updated for
//!   [`TrackerConfig::tentative_timeout`], a confirmed one not updated for
//!   [`TrackerConfig::coast_timeout`] (it coasts at constant velocity
//!   meanwhile: an obstacle that left the cone is still predicted).
//!   At most [`TrackerConfig::max_tracks`] live at once; births beyond
//!   are dropped.
//! - **Moving**: a confirmed track, in full view at least
//!   [`TrackerConfig::moving_min_age`] ago, whose speed minus
//!   [`TrackerConfig::moving_sigmas`] standard deviations of the speed (along
//!   the velocity) is above [`TrackerConfig::moving_speed`]. A static object
//!   seen with odometry drift or a sliding centroid may show a small
//!   speed; it is not called moving unless the filter is sure.

use nalgebra::{Matrix2, Matrix4, Matrix4x2, Vector2, Vector4};

use super::cluster::Cluster;
use crate::error::{ControlError, Result, non_negative, positive};

/// Parameters of the [`Tracker`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerConfig {
    /// Spectral density q of the white-noise acceleration (m²/s³), > 0.
    pub accel_noise: f64,
    /// Standard deviation of a centroid measurement (m), > 0.
    pub meas_sigma: f64,
    /// Standard deviation of a clipped cluster's centroid (m), > 0.
    pub clipped_sigma: f64,
    /// Standard deviation of a new track's velocity (m/s), > 0.
    pub init_speed_sigma: f64,
    /// Mahalanobis gate on the innovation (χ², 2 degrees of freedom), > 0.
    pub gate_chi2: f64,
    /// Euclidean gate between prediction and centroid (m), > 0.
    pub gate_distance: f64,
    /// Updates after which a track is confirmed, ≥ 1.
    pub confirm_hits: u32,
    /// Time without update after which a tentative track dies (s), ≥ 0.
    pub tentative_timeout: f64,
    /// Time without update after which a confirmed track dies (s), ≥ 0.
    pub coast_timeout: f64,
    /// Speed above which a track may be moving (m/s), ≥ 0.
    pub moving_speed: f64,
    /// Standard deviations the speed must clear `moving_speed` by, ≥ 0.
    pub moving_sigmas: f64,
    /// Time since the first full view before a track may be moving (s), ≥ 0.
    pub moving_min_age: f64,
    /// Most live tracks, ≥ 1.
    pub max_tracks: usize,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            accel_noise: 0.005,
            meas_sigma: 0.02,
            clipped_sigma: 0.25,
            init_speed_sigma: 1.0,
            gate_chi2: 9.21,
            gate_distance: 0.5,
            confirm_hits: 3,
            tentative_timeout: 0.2,
            coast_timeout: 1.0,
            moving_speed: 0.1,
            moving_sigmas: 2.0,
            moving_min_age: 0.5,
            max_tracks: 64,
        }
    }
}

impl TrackerConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        positive("TrackerConfig.accel_noise", self.accel_noise)?;
        positive("TrackerConfig.meas_sigma", self.meas_sigma)?;
        positive("TrackerConfig.clipped_sigma", self.clipped_sigma)?;
        positive("TrackerConfig.init_speed_sigma", self.init_speed_sigma)?;
        positive("TrackerConfig.gate_chi2", self.gate_chi2)?;
        positive("TrackerConfig.gate_distance", self.gate_distance)?;
        non_negative("TrackerConfig.tentative_timeout", self.tentative_timeout)?;
        non_negative("TrackerConfig.coast_timeout", self.coast_timeout)?;
        non_negative("TrackerConfig.moving_speed", self.moving_speed)?;
        non_negative("TrackerConfig.moving_sigmas", self.moving_sigmas)?;
        non_negative("TrackerConfig.moving_min_age", self.moving_min_age)?;
        let count = |name, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(ControlError::InvalidArgument {
                    name,
                    reason: "must be at least 1".into(),
                })
            }
        };
        count("TrackerConfig.confirm_hits", self.confirm_hits >= 1)?;
        count("TrackerConfig.max_tracks", self.max_tracks >= 1)
    }
}

/// One tracked obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    id: u64,
    x: Vector4<f64>,
    p: Matrix4<f64>,
    /// Time the state refers to (s).
    t: f64,
    born: f64,
    last_update: f64,
    hits: u32,
    extent: f64,
    full_view_since: Option<f64>,
    confirmed: bool,
    moving: bool,
}

impl Track {
    /// A number unique within the tracker's life.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Estimated position (m, odometry frame) at [`Track::time`].
    pub fn position(&self) -> [f64; 2] {
        [self.x[0], self.x[1]]
    }

    /// Estimated velocity (m/s, odometry frame).
    pub fn velocity(&self) -> [f64; 2] {
        [self.x[2], self.x[3]]
    }

    /// Estimated speed (m/s).
    pub fn speed(&self) -> f64 {
        self.x[2].hypot(self.x[3])
    }

    /// The 4 × 4 state covariance, row-major, in `[x, y, vx, vy]` order.
    pub fn covariance(&self) -> [[f64; 4]; 4] {
        let mut c = [[0.0; 4]; 4];
        for (i, row) in c.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.p[(i, j)];
            }
        }
        c
    }

    /// Time the estimate refers to (s): the last processed scan's stamp.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Time of the track's first measurement (s).
    pub fn born(&self) -> f64 {
        self.born
    }

    /// Time of its last measurement (s).
    pub fn last_update(&self) -> f64 {
        self.last_update
    }

    /// Time of its first measurement from an unclipped cluster (s), from
    /// which its velocity was learnt (see the module docs).
    pub fn full_view_since(&self) -> Option<f64> {
        self.full_view_since
    }

    /// Number of measurements.
    pub fn hits(&self) -> u32 {
        self.hits
    }

    /// Extent of the last cluster it was updated with (m).
    pub fn extent(&self) -> f64 {
        self.extent
    }

    /// Whether it has been confirmed (see the module docs).
    pub fn confirmed(&self) -> bool {
        self.confirmed
    }

    /// Whether it is confidently moving (see the module docs).
    pub fn moving(&self) -> bool {
        self.moving
    }

    /// Where the constant-velocity model puts it at time `t` (s).
    pub fn predicted_position(&self, t: f64) -> [f64; 2] {
        let dt = t - self.t;
        [self.x[0] + dt * self.x[2], self.x[1] + dt * self.x[3]]
    }

    /// The speed's standard deviation along the estimated velocity (m/s);
    /// the largest velocity standard deviation when the speed is zero.
    pub fn speed_sigma(&self) -> f64 {
        let pv = self.p.fixed_view::<2, 2>(2, 2).into_owned();
        let v = Vector2::new(self.x[2], self.x[3]);
        let s = v.norm();
        if s > 1e-12 {
            let u = v / s;
            (u.dot(&(pv * u))).max(0.0).sqrt()
        } else {
            pv.symmetric_eigenvalues().max().max(0.0).sqrt()
        }
    }

    /// Restarts the filter at `z` (variance `r`) with an unknown velocity.
    fn restart(&mut self, z: [f64; 2], r: f64, speed_sigma: f64) {
        let v0 = speed_sigma * speed_sigma;
        self.x = Vector4::new(z[0], z[1], 0.0, 0.0);
        self.p = Matrix4::from_diagonal(&Vector4::new(r, r, v0, v0));
    }

    fn predict(&mut self, t: f64, q: f64) {
        let dt = t - self.t;
        if dt <= 0.0 {
            return;
        }
        let mut f = Matrix4::identity();
        f[(0, 2)] = dt;
        f[(1, 3)] = dt;
        let (a, b, c) = (q * dt * dt * dt / 3.0, q * dt * dt / 2.0, q * dt);
        let qm = Matrix4::new(
            a, 0.0, b, 0.0, //
            0.0, a, 0.0, b, //
            b, 0.0, c, 0.0, //
            0.0, b, 0.0, c,
        );
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + qm;
        self.t = t;
    }

    /// Innovation and its covariance for a measurement `z` with variance `r`.
    fn innovation(&self, z: [f64; 2], r: f64) -> (Vector2<f64>, Matrix2<f64>) {
        let y = Vector2::new(z[0] - self.x[0], z[1] - self.x[1]);
        let s = self.p.fixed_view::<2, 2>(0, 0).into_owned() + Matrix2::identity() * r;
        (y, s)
    }

    fn update(&mut self, z: [f64; 2], r: f64) {
        let (y, s) = self.innovation(z, r);
        // S is P's position block plus r·I with r > 0: positive definite.
        let Some(s_inv) = s.try_inverse() else {
            return;
        };
        let pht: Matrix4x2<f64> = self.p.fixed_view::<4, 2>(0, 0).into_owned();
        let k = pht * s_inv;
        self.x += k * y;
        // Joseph form keeps P symmetric positive semi-definite.
        let mut kh = Matrix4::zeros();
        kh.fixed_view_mut::<4, 2>(0, 0).copy_from(&k);
        let ikh = Matrix4::identity() - kh;
        self.p = ikh * self.p * ikh.transpose() + k * (Matrix2::identity() * r) * k.transpose();
    }
}

/// The tracker (see the module docs).
#[derive(Debug, Clone)]
pub struct Tracker {
    config: TrackerConfig,
    tracks: Vec<Track>,
    next_id: u64,
    /// Scratch: candidate pairs `(d², track, cluster)`.
    pairs: Vec<(f64, usize, usize)>,
}

impl Tracker {
    /// No tracks; fails on an invalid `config`.
    pub fn new(config: TrackerConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            tracks: Vec::new(),
            next_id: 0,
            pairs: Vec::new(),
        })
    }

    /// The parameters.
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// The live tracks, oldest first.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// Drops every track (ids keep counting up).
    pub fn clear(&mut self) {
        self.tracks.clear();
    }

    /// Predicts every track to `t`, associates `clusters`, updates, creates
    /// and deletes tracks. A `t` not after the last call only associates.
    pub fn update(&mut self, t: f64, clusters: &[Cluster]) {
        let cfg = self.config;
        for tr in &mut self.tracks {
            tr.predict(t, cfg.accel_noise);
        }
        let sigma = |c: &Cluster| {
            if c.clipped {
                cfg.clipped_sigma
            } else {
                cfg.meas_sigma
            }
        };
        self.pairs.clear();
        for (i, tr) in self.tracks.iter().enumerate() {
            for (j, c) in clusters.iter().enumerate() {
                if c.structure {
                    continue;
                }
                let s = sigma(c);
                let (y, sm) = tr.innovation(c.centroid, s * s);
                if y.norm() > cfg.gate_distance {
                    continue;
                }
                let Some(inv) = sm.try_inverse() else {
                    continue;
                };
                let d2 = y.dot(&(inv * y));
                if d2 <= cfg.gate_chi2 {
                    self.pairs.push((d2, i, j));
                }
            }
        }
        self.pairs
            .sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut track_used = vec![false; self.tracks.len()];
        let mut cluster_used = vec![false; clusters.len()];
        for &(_, i, j) in &self.pairs {
            if track_used[i] || cluster_used[j] {
                continue;
            }
            track_used[i] = true;
            cluster_used[j] = true;
            let c = &clusters[j];
            let s = sigma(c);
            let tr = &mut self.tracks[i];
            if tr.full_view_since.is_none() && !c.clipped {
                tr.restart(c.centroid, s * s, cfg.init_speed_sigma);
                tr.full_view_since = Some(t);
            } else {
                tr.update(c.centroid, s * s);
            }
            tr.last_update = t;
            tr.hits = tr.hits.saturating_add(1);
            tr.extent = c.extent;
        }
        self.tracks.retain(|tr| {
            let idle = t - tr.last_update;
            if tr.confirmed {
                idle <= cfg.coast_timeout
            } else {
                idle <= cfg.tentative_timeout
            }
        });
        for (j, c) in clusters.iter().enumerate() {
            if cluster_used[j] || c.structure || self.tracks.len() >= cfg.max_tracks {
                continue;
            }
            let s = sigma(c);
            let mut track = Track {
                id: self.next_id,
                x: Vector4::zeros(),
                p: Matrix4::identity(),
                t,
                born: t,
                last_update: t,
                hits: 1,
                extent: c.extent,
                full_view_since: (!c.clipped).then_some(t),
                confirmed: false,
                moving: false,
            };
            track.restart(c.centroid, s * s, cfg.init_speed_sigma);
            self.tracks.push(track);
            self.next_id += 1;
        }
        for tr in &mut self.tracks {
            tr.confirmed |= tr.hits >= cfg.confirm_hits;
            tr.moving = tr.confirmed
                && tr
                    .full_view_since
                    .is_some_and(|s| t - s >= cfg.moving_min_age)
                && tr.speed() - cfg.moving_sigmas * tr.speed_sigma() > cfg.moving_speed;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(x: f64, y: f64) -> Cluster {
        Cluster {
            centroid: [x, y],
            extent: 0.1,
            bbox: [x - 0.1, y - 0.1, x + 0.1, y + 0.1],
            n_points: 20,
            first_beam: 0,
            last_beam: 19,
            min_range: 1.0,
            clipped: false,
            structure: false,
        }
    }

    #[test]
    fn constant_velocity_is_learnt_and_flagged() {
        let mut tr = Tracker::new(TrackerConfig::default()).unwrap();
        for k in 0..60 {
            let t = k as f64 / 30.0;
            tr.update(t, &[blob(1.0 + 0.3 * t, 2.0), blob(3.0, 0.0)]);
        }
        assert_eq!(tr.tracks().len(), 2);
        let mover = &tr.tracks()[0];
        assert!(
            (mover.velocity()[0] - 0.3).abs() < 0.01,
            "{:?}",
            mover.velocity()
        );
        assert!(mover.velocity()[1].abs() < 0.01);
        assert!(
            mover.moving() && mover.confirmed(),
            "speed {} sigma {}",
            mover.speed(),
            mover.speed_sigma()
        );
        let still = &tr.tracks()[1];
        assert!(still.speed() < 1e-9 && !still.moving());
        // Coasting, then death.
        let t_last = 59.0 / 30.0;
        tr.update(t_last + 0.5, &[]);
        assert_eq!(tr.tracks().len(), 2);
        let p = tr.tracks()[0].position();
        assert!((p[0] - (1.0 + 0.3 * (t_last + 0.5))).abs() < 0.02);
        tr.update(t_last + 1.1, &[]);
        assert!(tr.tracks().is_empty());
    }

    #[test]
    fn structure_and_far_clusters_start_nothing() {
        let mut tr = Tracker::new(TrackerConfig::default()).unwrap();
        let wall = Cluster {
            structure: true,
            ..blob(0.0, 0.0)
        };
        tr.update(0.0, &[wall]);
        assert!(tr.tracks().is_empty());
        tr.update(0.1, &[blob(0.0, 0.0)]);
        tr.update(0.2, &[blob(2.0, 0.0)]);
        // The jump is outside the gate: a new track, and the first, tentative
        // and missed, times out later.
        assert_eq!(tr.tracks().len(), 2);
        tr.update(0.5, &[blob(2.0, 0.0)]);
        assert_eq!(tr.tracks().len(), 1);
        assert_eq!(tr.tracks()[0].id(), 1);
    }

    #[test]
    fn bad_config_is_named() {
        let e = Tracker::new(TrackerConfig {
            confirm_hits: 0,
            ..TrackerConfig::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("confirm_hits"), "{e}");
    }
}
