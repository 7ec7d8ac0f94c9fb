//! A safety layer for any controller: it wraps a [`Controller`] (a learned
//! policy, the demonstrator, a baseline) and changes its command (v, ω) as
//! little as it can so that the robot's predicted clearance to the obstacles
//! it remembers and predicts stays above a margin over a horizon, within the
//! robot's acceleration limits (docs/method.md §16).
//!
//! # What it sees
//! The layer keeps its own [`Perception`] (memory and tracker), fed from the
//! scan and odometry of the [`SensorView`] at every step, whatever the
//! wrapped controller sees: it never reads the map or a localisation. A
//! wrapped map-aware controller stays map-aware (the layer passes the map
//! and pose through to it and reports [`Access::MapAware`]); a sensor-only
//! one stays sensor-only. The report names the pair `<name>+safety`.
//!
//! # The scene
//! In the robot's frame at the view's time (odometry pose):
//! - **static points**: the memory's returns (renewed while a `−∞` beam
//!   passes through them: the sensor still sees something there, too near
//!   to range), except a mover's trail, plus, for each `−∞` beam of the
//!   latest scan (something closer than `range_min`, range unknown), a
//!   point at `range_min` along it (the farthest it can be);
//! - **movers**: the tracks flagged moving, and the confirmed tracks of at
//!   most [`SafetyConfig::max_mover_extent`] whose speed less one standard
//!   deviation exceeds [`SafetyConfig::mover_speed`] (likely movers), each
//!   a disc of radius `r = track_radius_factor · extent` (clamped to
//!   [`SafetyConfig::min_track_radius`, `max_track_radius`]) about its
//!   predicted centroid, moving at its estimated velocity. The centroid of
//!   the visible side of a circle of radius r sits about 0.64–0.79 r in front
//!   of its centre and the cluster's extent (largest centroid–return
//!   distance) is about 1.2 r, so a disc of 1.5 × extent about the centroid
//!   covers the circle.
//!
//! **A mover's trail.** At every step the layer records each mover's state
//! `(tᵢ, pᵢ, vᵢ, rᵢ)` (odometry frame) in [`history::Trails`], kept as long
//! as the memory keeps returns. A return seen at `q` at time `t` is the
//! trail of a mover, and left out of the static points, when for the
//! mover's recorded state nearest in time `|pᵢ + vᵢ·(t − tᵢ) − q| ≤ rᵢ +`
//! [`SafetyConfig::trail_margin`], and `t` is at most 0.1 s after the
//! mover's last recorded state (a return seen later may be the object
//! having stopped). Why, from the suite's runs (docs/method.md §16): a
//! return is stamped where the mover *was*; kept as a static point, it
//! stops the robot in the mover's path. The `moving_*` obstacles go back
//! and forth across the path, so a robot held there by the trail of one
//! that has just crossed (out of the 57° cone beside it, its track lost
//! after coasting 1 s) is hit when it comes back: with the trail among the
//! static points (and a likely mover's trail always was, a sure mover's
//! once its track died or lost its flag) the layer *added* collided runs
//! to the demonstrator (task1, 40 runs: moving_two 20 → 23,
//! moving_from_behind 10 → 14). The margin (0.1 m) covers the returns of a
//! mover seen as a sliver at the cone's edge, whose extent, and so its
//! disc, is smaller than the object. The trail is explained by where the
//! mover was at each return's stamp, not by its current state run
//! backwards, so a track that turned, slowed or died still explains what
//! it left. A return counts as a trail only when the mover was there at
//! both the first and the last scan that saw a return in its cell (the
//! memory's `since` and `seen` stamps): a mover brings its surface into a
//! cell, so the cell's first return is its own, while a static surface was
//! there before any track passed. Without the first-sighting test, a box
//! face that a track took for a likely mover (a sliver sliding along the
//! face at the cone's edge while a weak wheel turned the robot) lost its
//! returns beside the robot, which drove into it (`fault_weak_wheel`,
//! tpgmm-map+safety, 1 run of 30; with the test none, and the moving cases'
//! counts at 40 runs unchanged but for one fewer collided run of
//! paper+safety in moving_crossing). A static object taken for a likely
//! mover still loses the returns first seen while it was so taken, the
//! risk the likely-mover rule already takes with its disc.
//!
//! # The admissible set (a dynamic window)
//! The robot's velocity `c = (v₀, ω₀)` is the rate limiter's state, which
//! the layer replays from its own commands (the world clamps each axis to
//! `|Δv| ≤ a·Δt`, `|Δω| ≤ α·Δt` per period Δt, so the replay is exact). A
//! command `u` is reached within one period inside the window
//! `W = [v₀ ± a·Δt] × [ω₀ ± α·Δt]` ∩ the speed limits (v ≥ 0 unless
//! [`SafetyConfig::allow_reverse`]); a command outside `W` is what the
//! limiter makes of it, `clamp_W(u)`.
//!
//! From `u = (v, ω)` the centre follows the arc of curvature κ = ω / v. Two
//! continuations after the first period are predicted over the horizon `T`:
//! - **brake**: along the same arc at the deceleration
//!   `b = min(a, α·|v/ω|)` (then ω = κv falls at ≤ α), to a stop after
//!   `s_stop = v·Δt + v²/2b`, then stand;
//! - **keep**: hold `u` to `T` (checked only when a mover is near: against
//!   static points alone a stopped robot is safe, and the brake path is a
//!   prefix of the kept one).
//!
//! `u` is **admissible** when under at least one continuation, for all
//! `t ∈ [0, T]`:
//! - every static point `p` stays at least `dₚ = min(r + m_s, |p| − ε)` from
//!   the centre (r the robot's radius, m_s the static margin; a point already
//!   closer than the margin may not come more than ε = 0.1 µm nearer, so a
//!   robot that found itself close can still move away, but cannot creep
//!   in: at ε per period it would close at most 2 µm/s. The earlier 10 µm
//!   let a weak wheel's turn in place, which translates the robot 9 µm a
//!   period, creep 2 mm into sim2d's 2 cm contact distance, docs/method.md
//!   §20);
//! - every mover `j` stays at least
//!   `min(r + r_j + m_m + k·σ_j·t, d_j(0) − ε)` from it, with `σ_j` its
//!   speed's standard deviation (the prediction's spread grows as σ·t).
//!
//! The first static contact along an arc is exact: the centre runs on the
//! circle of radius R = 1/|κ| about C; at travel angle φ its distance to p
//! is `√(ρ² + R² − 2ρR·cos(φ − Δ))` (ρ = |p − C|, Δ the travel angle nearest
//! to p), which first drops to dₚ at `φ = Δ − acos((ρ² + R² − dₚ²)/2ρR)`
//! ([`filter::first_hit`]); the arc length `s_hit = R·φ` is compared with
//! the length travelled by the continuation within `T`. Movers are checked
//! at every control period up to `T`. The first period is taken at `u`
//! itself rather than the ramp from `c` to it: the two differ by at most
//! `a·Δt²/2` = 1.3 mm and `α·Δt²/2` = 0.004 rad.
//!
//! # The choice
//! 1. If `clamp_W(u_w)` of the wrapped command `u_w` is admissible, `u_w` is
//!    returned **unchanged, bit for bit**.
//! 2. Else the admissible command of `W` nearest to `u_w` in
//!    `‖((v − v_w)/a·Δt, (ω − ω_w)/α·Δt)‖` (each axis in what one period can
//!    change): the best of a `v_samples × omega_samples` grid over `W`,
//!    then `refine_steps` bisections towards `clamp_W(u_w)`, the nearest
//!    point of `W` (along that segment the distance falls monotonically, and
//!    the bisection always keeps an admissible end).
//! 3. If none is admissible (something reaches the robot faster than any
//!    command avoids it), the command whose first predicted violation comes
//!    latest, ties to the nearest.
//!
//! Bad input never becomes a NaN: beams of any value go through the
//! perception (which stores none of NaN / ±∞), an empty scan gives an empty
//! scene, and a non-finite wrapped command is judged as a stop request.

pub mod filter;
pub mod history;
pub mod response;

use sim2d::Twist;
use sim2d::map::Map;

use crate::controller::{
    Access, Controller, Localisation, MapAwareController, SensorController, SensorView,
};
use crate::error::{ControlError, Result, non_negative, positive};
use crate::perception::{Beam, Perception, PerceptionConfig};
use filter::{Decision, Limits, Mover, Scene, Scratch};
use history::Trails;
use response::{ResponseConfig, ResponseEstimator};

/// The layer's memory keeps the points beside the robot that the sensor
/// cannot see within this radius of the sensor (m): the longest braking
/// path from full speed, v·Δt + v²/2a = 0.035 + 0.245 m, plus the body
/// (0.176 m) and the static margin (0.03 m) is 0.49 m; rounded up.
pub const HOLD_UNSEEN_M: f64 = 0.6;

/// Parameters of the [`SafetyLayer`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyConfig {
    /// Clearance kept from static points beyond the robot's radius (m), ≥ 0.
    /// 3 cm: above the memory's 3 cm cells and the range noise at a few
    /// metres, small enough not to block the gaps the policies drive through.
    pub static_margin: f64,
    /// Clearance kept from a mover beyond both radii (m), ≥ 0.
    pub moving_margin: f64,
    /// Prediction horizon T (s), > 0: 2 s sees a 0.5 m/s obstacle and the
    /// robot at 0.7 m/s close 2.4 m.
    pub horizon: f64,
    /// A mover's covering radius per metre of its cluster's extent, > 0.
    pub track_radius_factor: f64,
    /// Smallest covering radius of a mover (m), > 0.
    pub min_track_radius: f64,
    /// Largest covering radius of a mover (m), ≥ `min_track_radius`.
    pub max_track_radius: f64,
    /// Standard deviations of a mover's speed kept clear per second of
    /// prediction, ≥ 0.
    pub track_sigmas: f64,
    /// Speed (m/s), ≥ 0, above which (less one standard deviation) a
    /// confirmed track of at most `max_mover_extent` counts as a mover even
    /// before the tracker flags it moving: the flag waits for two standard
    /// deviations and half a second of full view, which an obstacle at the
    /// edge of the 57° cone may never give, and a safety check would rather
    /// predict a static object's slow drift than miss a crossing one.
    pub mover_speed: f64,
    /// Largest cluster extent (m) of such a likely mover, > 0: the sliding
    /// end of a wall or box (0.3 m and more) is no mover.
    pub max_mover_extent: f64,
    /// How much nearer than now a point already inside the margin may come
    /// per step (m), > 0: tiny (1e-7), or the robot creeps in by it every
    /// period; it only absorbs rounding in the arc test.
    pub inside_tolerance: f64,
    /// Whether the layer may choose a reverse command itself (the 57° sensor
    /// sees nothing behind: off by default). A wrapped reverse command is
    /// still checked and kept when admissible.
    pub allow_reverse: bool,
    /// Samples of v across the dynamic window, ≥ 2.
    pub v_samples: usize,
    /// Samples of ω across the dynamic window, ≥ 2.
    pub omega_samples: usize,
    /// Bisection steps towards the wrapped command after the grid.
    pub refine_steps: u32,
    /// The online estimate of the base's response to commands
    /// ([`response`]): what the filter predicts a command's motion with.
    pub response: ResponseConfig,
    /// Distance (m), ≥ 0, beyond a mover's covering radius within which a
    /// remembered return, seen while the track was a mover (sure or
    /// likely), is taken as its trail and left out of the static points
    /// (see the module docs, "The scene").
    pub trail_margin: f64,
    /// The layer's own perception: the defaults, with
    /// [`MemoryConfig::hold_too_close`](crate::perception::memory::MemoryConfig::hold_too_close)
    /// on, so a box the robot stopped in front of is not forgotten while
    /// it is too near for the sensor to range.
    pub perception: PerceptionConfig,
}

/// How long after a track's last sure-mover state its returns are still
/// taken as its trail (s): two control periods, the time between a state
/// and the next scan it is updated from.
const TRAIL_GAP_S: f64 = 0.1;

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            static_margin: 0.03,
            moving_margin: 0.05,
            horizon: 2.0,
            track_radius_factor: 1.5,
            min_track_radius: 0.1,
            max_track_radius: 0.5,
            track_sigmas: 1.0,
            mover_speed: 0.1,
            max_mover_extent: 0.25,
            inside_tolerance: 1e-7,
            allow_reverse: false,
            v_samples: 11,
            omega_samples: 11,
            refine_steps: 8,
            response: ResponseConfig::default(),
            trail_margin: 0.1,
            perception: PerceptionConfig {
                memory: crate::perception::memory::MemoryConfig {
                    hold_too_close: true,
                    hold_unseen_m: HOLD_UNSEEN_M,
                    ..Default::default()
                },
                ..PerceptionConfig::default()
            },
        }
    }
}

impl SafetyConfig {
    /// Checks every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<()> {
        non_negative("SafetyConfig.static_margin", self.static_margin)?;
        non_negative("SafetyConfig.moving_margin", self.moving_margin)?;
        positive("SafetyConfig.horizon", self.horizon)?;
        positive("SafetyConfig.track_radius_factor", self.track_radius_factor)?;
        positive("SafetyConfig.min_track_radius", self.min_track_radius)?;
        positive("SafetyConfig.max_track_radius", self.max_track_radius)?;
        if self.max_track_radius < self.min_track_radius {
            return Err(ControlError::InvalidArgument {
                name: "SafetyConfig.max_track_radius",
                reason: format!(
                    "{} is below min_track_radius {}: raise it or lower min_track_radius",
                    self.max_track_radius, self.min_track_radius
                ),
            });
        }
        non_negative("SafetyConfig.track_sigmas", self.track_sigmas)?;
        self.response.validate()?;
        non_negative("SafetyConfig.mover_speed", self.mover_speed)?;
        positive("SafetyConfig.max_mover_extent", self.max_mover_extent)?;
        positive("SafetyConfig.inside_tolerance", self.inside_tolerance)?;
        non_negative("SafetyConfig.trail_margin", self.trail_margin)?;
        for (name, n) in [
            ("SafetyConfig.v_samples", self.v_samples),
            ("SafetyConfig.omega_samples", self.omega_samples),
        ] {
            if n < 2 {
                return Err(ControlError::InvalidArgument {
                    name,
                    reason: format!("{n}: the grid needs both ends of the window, at least 2"),
                });
            }
        }
        Ok(())
    }
}

/// How often the layer changed the wrapped command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SafetyStats {
    /// Control steps filtered since the last reset.
    pub steps: u64,
    /// Steps whose command was changed.
    pub interventions: u64,
    /// Steps where no admissible command existed.
    pub infeasible: u64,
}

/// A controller wrapped by the safety filter (module docs).
pub struct SafetyLayer {
    inner: Box<dyn Controller>,
    name: String,
    config: SafetyConfig,
    perception: Perception,
    scene: Scene,
    scratch: Scratch,
    /// Where the sure movers were (their trails).
    trails: Trails,
    /// The rate limiter's state, replayed from the issued commands.
    current: Twist,
    /// The base's response, estimated from `current` and the odometry.
    response: ResponseEstimator,
    stats: SafetyStats,
    last: Option<Decision>,
}

impl std::fmt::Debug for SafetyLayer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SafetyLayer")
            .field("name", &self.name)
            .field("config", &self.config)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

/// The report-name suffix of a wrapped controller.
pub const SUFFIX: &str = "+safety";

impl SafetyLayer {
    /// Wraps `inner`; fails on an invalid `config`, naming the field.
    pub fn new(inner: Box<dyn Controller>, config: SafetyConfig) -> Result<Self> {
        config.validate()?;
        let name = format!("{}{SUFFIX}", inner.name());
        Ok(Self {
            inner,
            name,
            config,
            perception: Perception::new(config.perception)?,
            scene: Scene::default(),
            scratch: Scratch::default(),
            trails: Trails::default(),
            current: Twist::default(),
            response: ResponseEstimator::new(config.response)?,
            stats: SafetyStats::default(),
            last: None,
        })
    }

    /// A layer in this one's state (perception, velocity, statistics)
    /// wrapping `inner` instead: to branch a run, or to time one step from
    /// the same state again and again.
    pub fn with_inner(&self, inner: Box<dyn Controller>) -> SafetyLayer {
        SafetyLayer {
            name: format!("{}{SUFFIX}", inner.name()),
            inner,
            config: self.config,
            perception: self.perception.clone(),
            scene: self.scene.clone(),
            scratch: self.scratch.clone(),
            trails: self.trails.clone(),
            current: self.current,
            response: self.response.clone(),
            stats: self.stats,
            last: self.last,
        }
    }

    /// The parameters.
    pub fn config(&self) -> &SafetyConfig {
        &self.config
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &dyn Controller {
        self.inner.as_ref()
    }

    /// Interventions since the last reset.
    pub fn stats(&self) -> SafetyStats {
        self.stats
    }

    /// The last decision, if a step was filtered since the reset.
    pub fn last_decision(&self) -> Option<Decision> {
        self.last
    }

    /// The scene the last decision was taken in (robot frame).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The layer's perception.
    pub fn perception(&self) -> &Perception {
        &self.perception
    }

    fn limits(&self, view: &SensorView<'_>) -> Limits {
        let b = &view.spec.body;
        let c = &self.config;
        Limits {
            radius: b.radius,
            max_v: b.max_v,
            max_omega: b.max_omega,
            max_accel: b.max_accel,
            max_alpha: b.max_alpha,
            dt: view.spec.control_dt,
            static_margin: c.static_margin,
            moving_margin: c.moving_margin,
            track_sigmas: c.track_sigmas,
            horizon: c.horizon,
            inside_tolerance: c.inside_tolerance,
            allow_reverse: c.allow_reverse,
            v_samples: c.v_samples,
            omega_samples: c.omega_samples,
            refine_steps: c.refine_steps,
            response: self.response.response(0.5 * b.wheel_separation),
        }
    }

    fn start(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.perception.reset();
        self.response.reset();
        self.trails.clear();
        self.stats = SafetyStats::default();
        self.last = None;
        let tw = view.odom.twist;
        self.current = if tw.v.is_finite() && tw.omega.is_finite() {
            tw
        } else {
            Twist::default()
        };
        self.perception.update(view)?;
        Ok(())
    }

    /// Fills the scene from the perception, in the robot frame at `view`.
    fn build_scene(&mut self, view: &SensorView<'_>) {
        let c = self.config;
        let pose = view.odom.pose;
        let (s, co) = pose.theta.sin_cos();
        let to_robot = |p: [f64; 2]| {
            let (dx, dy) = (p[0] - pose.x, p[1] - pose.y);
            [co * dx + s * dy, -s * dx + co * dy]
        };
        let rot = |v: [f64; 2]| [co * v[0] + s * v[1], -s * v[0] + co * v[1]];
        self.scene.clear();
        // (track, covering radius, whether the tracker is sure it moves).
        let movers: Vec<(&crate::perception::tracker::Track, f64, bool)> = self
            .perception
            .tracks()
            .iter()
            .filter(|t| {
                t.moving()
                    || (t.confirmed()
                        && t.extent() <= c.max_mover_extent
                        && t.speed() - t.speed_sigma() > c.mover_speed)
            })
            .map(|t| {
                let r = (c.track_radius_factor * t.extent())
                    .clamp(c.min_track_radius, c.max_track_radius);
                (t, r, t.moving())
            })
            .collect();
        // Older samples could only explain returns the memory has dropped:
        // those seen before the retention time, unless a hold kept them
        // (their `seen` stamp is then older; a held trail must stay
        // explained), and the first sightings (`since`) of the cells kept.
        let oldest_sighting = self
            .perception
            .memory()
            .points()
            .iter()
            .fold(view.t, |a, m| a.min(m.since));
        self.trails
            .prune((view.t - c.perception.memory.retention).min(oldest_sighting) - TRAIL_GAP_S);
        for &(t, radius, _) in &movers {
            self.scene.movers.push(Mover {
                p: to_robot(t.predicted_position(view.t)),
                v: rot(t.velocity()),
                radius,
                speed_sigma: t.speed_sigma(),
            });
            self.trails.push(
                t.id(),
                view.t,
                t.predicted_position(view.t),
                t.velocity(),
                radius + c.trail_margin,
            );
        }
        for m in self.perception.memory().points() {
            // A mover's trail: its prediction replaces it, for as long as
            // the returns are remembered, also after its track has died or
            // lost the flag (module docs, "The scene").
            // Matched at the stamps of the scans that saw it, not at a
            // hold's renewal: where the mover was when it left the return,
            // and when the cell first held one (module docs).
            if !(self.trails.explains(m.p, m.seen, TRAIL_GAP_S)
                && self.trails.explains(m.p, m.since, TRAIL_GAP_S))
            {
                self.scene.points.push(to_robot(m.p));
            }
        }
        // `−∞` beams of the latest scan: something nearer than range_min.
        let scan = view.scan;
        let off = view.spec.sensor.mount_offset;
        if scan.range_min.is_finite()
            && scan.angle_min.is_finite()
            && scan.angle_increment.is_finite()
        {
            // The perception's directions of this layout when it has them
            // (the same angles, so the same bits): no sin and cos per beam.
            let dirs = self.perception.beam_directions(scan);
            for (i, &r) in scan.ranges.iter().enumerate() {
                if Beam::classify(r, scan.range_min, scan.range_max) == Beam::TooClose {
                    let [c, s] = dirs.map_or_else(
                        || {
                            let a = scan.angle_min + scan.angle_increment * i as f64;
                            [a.cos(), a.sin()]
                        },
                        |d| d[i],
                    );
                    self.scene
                        .points
                        .push([off + scan.range_min * c, scan.range_min * s]);
                }
            }
        }
    }

    /// Feeds the perception with `view` and filters `wrapped` (module docs).
    ///
    /// # Errors
    /// A non-finite time, odometry pose, scan stamp or beam layout (see
    /// [`Perception::update`]).
    pub fn filter(&mut self, view: &SensorView<'_>, wrapped: Twist) -> Result<Twist> {
        self.perception.update(view)?;
        // The period that just ended: the base tracked `current`, the
        // odometry measured what the wheels made of it.
        self.response.update(
            self.current,
            view.odom.twist,
            0.5 * view.spec.body.wheel_separation,
            view.spec.control_dt,
        );
        self.build_scene(view);
        let lim = self.limits(view);
        let d = filter::choose(&mut self.scratch, &self.scene, self.current, wrapped, &lim);
        self.stats.steps += 1;
        self.stats.interventions += u64::from(d.intervened);
        self.stats.infeasible += u64::from(!d.admissible);
        self.last = Some(d);
        // The world's limiter: each axis clamped to the speed limits and
        // moved at most a·Δt, α·Δt towards the command.
        let b = &view.spec.body;
        let (dv, dw) = (b.max_accel * lim.dt, b.max_alpha * lim.dt);
        let tv = d.cmd.v.clamp(-b.max_v, b.max_v);
        let tw = d.cmd.omega.clamp(-b.max_omega, b.max_omega);
        self.current = Twist {
            v: self.current.v + (tv - self.current.v).clamp(-dv, dv),
            omega: self.current.omega + (tw - self.current.omega).clamp(-dw, dw),
        };
        Ok(d.cmd)
    }

    fn mismatch(&self) -> ControlError {
        crate::controller::access_changed("SafetyLayer", self.inner.name())
    }
}

impl SensorController for SafetyLayer {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.start(view)?;
        match self.inner.access() {
            Access::Sensors(c) => c.reset(view),
            Access::MapAware(_) => Err(self.mismatch()),
        }
    }

    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        let wrapped = match self.inner.access() {
            Access::Sensors(c) => c.command(view)?,
            Access::MapAware(_) => return Err(self.mismatch()),
        };
        self.filter(view, wrapped)
    }
}

impl MapAwareController for SafetyLayer {
    fn reset(&mut self, map: &Map, view: &SensorView<'_>, loc: &Localisation) -> Result<()> {
        self.start(view)?;
        match self.inner.access() {
            Access::MapAware(c) => c.reset(map, view, loc),
            Access::Sensors(_) => Err(self.mismatch()),
        }
    }

    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> Result<Twist> {
        let wrapped = match self.inner.access() {
            Access::MapAware(c) => c.command(view, loc)?,
            Access::Sensors(_) => return Err(self.mismatch()),
        };
        self.filter(view, wrapped)
    }
}

impl Controller for SafetyLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn access(&mut self) -> Access<'_> {
        // The wrapped controller's access decides which of the two traits
        // the episode loop drives the layer through.
        let map_aware = matches!(self.inner.access(), Access::MapAware(_));
        if map_aware {
            Access::MapAware(self)
        } else {
            Access::Sensors(self)
        }
    }
}

/// Which controllers `track --safety` runs: without the layer, with it, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafetyMode {
    /// The controllers as they are.
    Off,
    /// Each controller wrapped in the layer (`<name>+safety`) only.
    On,
    /// Each controller as it is, then wrapped.
    Both,
}

impl SafetyMode {
    /// Whether the unwrapped controllers run.
    pub fn plain(self) -> bool {
        self != SafetyMode::On
    }

    /// Whether the wrapped controllers run.
    pub fn wrapped(self) -> bool {
        self != SafetyMode::Off
    }

    /// Controllers per base controller (1 or 2).
    pub fn variants(self) -> usize {
        usize::from(self.plain()) + usize::from(self.wrapped())
    }

    /// Parses `off`, `on` or `both`.
    ///
    /// # Errors
    /// Any other word; the message lists the valid ones.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "off" => Ok(SafetyMode::Off),
            "on" => Ok(SafetyMode::On),
            "both" => Ok(SafetyMode::Both),
            _ => Err(ControlError::InvalidArgument {
                name: "--safety",
                reason: format!("unknown mode `{s}`: use off, on or both"),
            }),
        }
    }
}

impl std::str::FromStr for SafetyMode {
    type Err = ControlError;

    fn from_str(s: &str) -> Result<Self> {
        SafetyMode::parse(s)
    }
}
