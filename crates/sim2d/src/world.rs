//! The world: a map turned into Rapier colliders, the robot body, moving
//! obstacles, the depth sensor and odometry, advanced one control period at
//! a time.
//!
//! Each physics step (default 100 Hz): the command is saturated and
//! rate-limited ([`CommandLimiter`]), the robot body's linear and angular
//! velocities are set from the limited (v, ω), moving obstacles are given
//! their next positions, Rapier steps (contacts are solved, CCD on), and
//! odometry integrates the velocity the body actually had. Scans are taken
//! at the sensor rate. [`World::step`] runs `physics_hz / control_hz` such
//! steps.
//!
//! [`World::reset`] rebuilds all physics state, so a run depends only on the
//! map, the configuration, the reset pose, the seed and the commands: never
//! on earlier runs.

use std::collections::VecDeque;

use base::angle::wrap_angle;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d_f64::prelude::*;

use crate::caster::{BodyPose, Caster, Fan, Scene};
use crate::error::{Result, SimError};
use crate::fault::{self, FaultConfig};
use crate::map::{Map, Shape, is_convex, polygon_area, triangulate};
use crate::moving::PathFollower;
use crate::odometry::OdometryIntegrator;
use crate::robot::{self, CommandLimiter, RobotConfig};
use crate::sensor::{
    ScanResult, SensorBackend, SensorConfig, beam_directions, cast_scan, cast_scan_fan,
};
use crate::types::{LaserScan, Observation, Pose2, Twist};

/// Thickness of the implied border walls (m). Thick, so that nothing can
/// tunnel through them even without CCD.
const WALL_THICKNESS: f64 = 1.0;

/// Everything that parametrises a world besides its map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldConfig {
    /// The robot.
    pub robot: RobotConfig,
    /// The depth sensor.
    pub sensor: SensorConfig,
    /// Physics rate (Hz).
    pub physics_hz: f64,
    /// Control rate (Hz): one [`World::step`] lasts `1 / control_hz`;
    /// `physics_hz / control_hz` must be a whole number.
    pub control_hz: f64,
    /// Relative wheel-speed slip noise σ of the odometry (0 = none), see
    /// [`crate::odometry`].
    pub odom_slip: f64,
    /// Injected sensor and actuator faults (default none), see [`crate::fault`].
    pub faults: FaultConfig,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            robot: RobotConfig::default(),
            sensor: SensorConfig::kinect(),
            physics_hz: 100.0,
            control_hz: 20.0,
            odom_slip: 0.0,
            faults: FaultConfig::NONE,
        }
    }
}

impl WorldConfig {
    /// Checks every parameter, including the nested robot and sensor.
    pub fn validate(&self) -> Result<()> {
        self.robot.validate()?;
        self.sensor.validate()?;
        self.substeps().map(|_| ())?;
        self.faults.validate(self.physics_hz)?;
        if !(self.odom_slip.is_finite() && self.odom_slip >= 0.0) {
            return Err(SimError::InvalidArgument {
                name: "odom_slip",
                reason: format!("must be finite and >= 0, found {}", self.odom_slip),
            });
        }
        Ok(())
    }

    /// Physics steps per control step.
    pub fn substeps(&self) -> Result<u32> {
        let bad = |name, reason| Err(SimError::InvalidArgument { name, reason });
        if !(self.physics_hz.is_finite() && self.physics_hz > 0.0) {
            return bad(
                "physics_hz",
                format!(
                    "must be finite and > 0 (the physics dt = 1/physics_hz), found {}",
                    self.physics_hz
                ),
            );
        }
        if !(self.control_hz.is_finite() && self.control_hz > 0.0) {
            return bad(
                "control_hz",
                format!("must be finite and > 0, found {}", self.control_hz),
            );
        }
        let ratio = self.physics_hz / self.control_hz;
        let n = ratio.round();
        if n < 1.0 || (ratio - n).abs() > 1e-9 * ratio || n > 1e6 {
            return bad(
                "control_hz",
                format!(
                    "physics_hz / control_hz must be a whole number >= 1, found {} / {} = {ratio}",
                    self.physics_hz, self.control_hz
                ),
            );
        }
        Ok(n as u32)
    }
}

/// A simulated world with one robot. `Send` and `Sync`, so batches of
/// worlds can be stepped on a thread pool.
///
/// ```
/// use sim2d::world::{World, WorldConfig};
/// use sim2d::{Map, Pose2, Twist};
///
/// let map = Map::builtin("task1")?;
/// let mut world = World::new(&map, WorldConfig::default())?;
/// world.reset(Pose2 { x: 1.0, y: 3.0, theta: 0.0 }, 42)?;
/// for _ in 0..40 {
///     world.step(Twist { v: 0.5, omega: 0.0 })?; // 2 s at 20 Hz
/// }
/// let obs = world.observation();
/// assert!((obs.t - 2.0).abs() < 1e-12 && obs.pose.x > 1.5);
/// // The box obstacle at x = 3.5 is in the Kinect's range straight ahead.
/// let cp = obs.closest_point.expect("obstacle in view");
/// assert!((cp[0] - 3.5).abs() < 1e-6);
/// # Ok::<(), sim2d::SimError>(())
/// ```
pub struct World {
    map: Map,
    config: WorldConfig,
    substeps: u32,
    dt: f64,
    phys: PhysicsWorld,
    robot_body: RigidBodyHandle,
    robot_collider: ColliderHandle,
    movers: Vec<(RigidBodyHandle, PathFollower)>,
    limiter: CommandLimiter,
    odom: OdometryIntegrator,
    sensor_rng: ChaCha8Rng,
    /// Physics steps since reset; time is `step_index * dt`, never a running
    /// sum, so it does not drift.
    step_index: u64,
    scans_taken: u64,
    scan: ScanResult,
    beam_dirs: Vec<[f64; 2]>,
    backend: SensorBackend,
    /// The map's shapes flattened for the analytic caster, built once.
    caster: Caster,
    /// Scratch: the movers' body poses for a scan.
    mover_poses: Vec<BodyPose>,
    /// Scratch of the analytic caster's fan, kept so a scan allocates nothing.
    fan: Fan,
    /// Colliders the robot touched after the last physics step, sorted.
    touching: Vec<ColliderHandle>,
    touching_scratch: Vec<ColliderHandle>,
    contact_count: u64,
    obs: Observation,
    /// The faults' state for the current run (empty without faults).
    faults: FaultState,
}

impl FaultState {
    /// Whether a scan due at `t` is lost to a dropout.
    fn in_dropout(&self, t: f64) -> bool {
        self.dropouts.iter().any(|&[a, b]| t >= a && t < b)
    }
}

/// What the faults of a run need between steps, drawn at reset.
#[derive(Debug, Clone, Default)]
struct FaultState {
    /// `[start, end)` of each scan dropout (s).
    dropouts: Vec<[f64; 2]>,
    /// The odometry jump: its time (s) and displacement (m), until done.
    jump: Option<(f64, [f64; 2])>,
    /// Commands issued but not yet at the base, oldest first.
    latency: VecDeque<Twist>,
    /// Draws the corrupted beams.
    corrupt_rng: Option<ChaCha8Rng>,
    /// Scratch: beam indices for the per-scan draw.
    beam_order: Vec<usize>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("map", &self.map.name)
            .field("config", &self.config)
            .field("t", &self.time())
            .field("pose", &self.pose())
            .field("contact_count", &self.contact_count)
            .finish_non_exhaustive()
    }
}

/// Rapier colliders for a shape, in the frame of the body carrying it.
fn shape_colliders(shape: &Shape) -> Vec<ColliderBuilder> {
    let solid = |b: ColliderBuilder| b.friction(0.0).restitution(0.0);
    match shape {
        Shape::Box([x0, y0, x1, y1]) => vec![solid(
            ColliderBuilder::cuboid(0.5 * (x1 - x0), 0.5 * (y1 - y0))
                .translation(Vector::new(0.5 * (x0 + x1), 0.5 * (y0 + y1))),
        )],
        Shape::Circle([cx, cy, r]) => {
            vec![solid(
                ColliderBuilder::ball(*r).translation(Vector::new(*cx, *cy)),
            )]
        }
        Shape::Polygon(pts) if is_convex(pts) => {
            let mut ccw: Vec<Vector> = pts.iter().map(|p| Vector::new(p[0], p[1])).collect();
            if polygon_area(pts) < 0.0 {
                ccw.reverse();
            }
            ColliderBuilder::convex_polyline(ccw)
                .map(solid)
                .into_iter()
                .collect()
        }
        Shape::Polygon(pts) => {
            let tris = triangulate(pts).unwrap_or_default();
            tris.iter()
                .map(|[a, b, c]| {
                    solid(ColliderBuilder::triangle(
                        Vector::new(a[0], a[1]),
                        Vector::new(b[0], b[1]),
                        Vector::new(c[0], c[1]),
                    ))
                })
                .collect()
        }
    }
}

/// The analytic caster's scene: the border walls and static obstacles in
/// world coordinates, each moving obstacle's shape in its body frame, the
/// same shapes [`World::rebuild`] gives Rapier.
fn build_caster(map: &Map) -> Caster {
    let mut fixed = Scene::default();
    let [w, h] = map.size;
    let t = WALL_THICKNESS;
    for b in [
        [-t, -t, 0.0, h + t],
        [w, -t, w + t, h + t],
        [-t, -t, w + t, 0.0],
        [-t, h, w + t, h + t],
    ] {
        fixed.add_box(b);
    }
    for o in &map.obstacles {
        fixed.add_shape(&o.shape);
    }
    let movers = map
        .moving
        .iter()
        .map(|m| {
            let mut s = Scene::default();
            s.add_shape(&m.shape);
            s
        })
        .collect();
    Caster { fixed, movers }
}

fn pose_of(body: &RigidBody) -> Pose2 {
    let t = body.translation();
    Pose2 {
        x: t.x,
        y: t.y,
        theta: body.rotation().angle(),
    }
}

/// sin(x)/x, with its limit 1 at 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-6 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// Derives independent streams from one seed, so adding noise to one part
/// (sensor, odometry) never changes the random numbers of another.
fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// The Kinect noise coefficient of `config`, its fault's scale applied.
fn sim2d_noise_coeff(config: &WorldConfig) -> f64 {
    crate::sensor::KINECT_NOISE_COEFF * config.faults.range_noise_scale
}

/// The faults' schedule of a run reset with `seed` (module [`crate::fault`]):
/// nothing is drawn for a fault that is off.
fn draw_faults(config: &WorldConfig, seed: u64) -> FaultState {
    let f = &config.faults;
    let mut out = FaultState::default();
    if !f.any() {
        return out;
    }
    let mut rng = stream(seed, fault::SCHEDULE_STREAM);
    let [t0, t1] = f.window_s;
    if f.scan_dropouts > 0 && f.scan_dropout_s > 0.0 {
        let part = (t1 - t0) / f64::from(f.scan_dropouts);
        for i in 0..f.scan_dropouts {
            let lo = t0 + part * f64::from(i);
            let start = lo + rng.random::<f64>() * (part - f.scan_dropout_s);
            out.dropouts.push([start, start + f.scan_dropout_s]);
        }
    }
    if f.odom_jump_m > 0.0 {
        let at = t0 + rng.random::<f64>() * (t1 - t0);
        let phi = rng.random::<f64>() * std::f64::consts::TAU;
        let (s, c) = phi.sin_cos();
        out.jump = Some((at, [f.odom_jump_m * c, f.odom_jump_m * s]));
    }
    let n = f.latency_steps(config.physics_hz);
    out.latency = std::iter::repeat_n(Twist::default(), n).collect();
    if f.corrupt_beam_fraction > 0.0 {
        out.corrupt_rng = Some(stream(seed, fault::CORRUPT_STREAM));
    }
    out
}

/// Corrupts `round(fraction · n)` distinct beams of `out`'s scan, drawn
/// from `rng` (module [`crate::fault`] says with what), and recomputes its
/// closest point from the corrupted ranges.
fn corrupt_scan(
    cfg: &SensorConfig,
    dirs: &[[f64; 2]],
    pose: Pose2,
    fraction: f64,
    rng: &mut ChaCha8Rng,
    order: &mut Vec<usize>,
    out: &mut ScanResult,
) {
    let ranges = &mut out.scan.ranges;
    let n = ranges.len();
    let k = ((fraction * n as f64).round() as usize).min(n);
    order.clear();
    order.extend(0..n);
    // A partial Fisher–Yates shuffle: the first k are a uniform draw.
    for i in 0..k {
        let j = i + ((rng.random::<f64>() * (n - i) as f64) as usize).min(n - i - 1);
        order.swap(i, j);
        let u: f64 = rng.random();
        let v = 1.0 - rng.random::<f64>(); // (0, 1]
        ranges[order[i]] = match (u * 4.0) as u32 {
            0 => f64::NAN,
            1 => -v * cfg.range_max,
            2 => (10.0 + 990.0 * v) * cfg.range_max,
            _ => cfg.range_min + v * (cfg.range_max - cfg.range_min),
        };
    }
    let origin = cfg.origin(pose);
    let (hs, hc) = pose.theta.sin_cos();
    let mut best: Option<(f64, [f64; 2])> = None;
    for (&r, &[bc, bs]) in ranges.iter().zip(dirs) {
        if r.is_finite()
            && r >= cfg.range_min
            && r <= cfg.range_max
            && best.is_none_or(|(b, _)| r < b)
        {
            let (c, s) = (hc * bc - hs * bs, hs * bc + hc * bs);
            best = Some((r, [origin[0] + r * c, origin[1] + r * s]));
        }
    }
    out.closest_point = best.map(|(_, p)| p);
}

impl World {
    /// Builds a world for `map` (validated against the robot radius) and
    /// resets it to the centre of the start region with seed 0.
    pub fn new(map: &Map, config: WorldConfig) -> Result<World> {
        config.validate()?;
        map.validate_for_radius(config.robot.radius)?;
        let substeps = config.substeps()?;
        let start = map.start_centre();
        let mut world = World {
            map: map.clone(),
            config,
            substeps,
            dt: 1.0 / config.physics_hz,
            phys: PhysicsWorld::new(),
            robot_body: RigidBodyHandle::invalid(),
            robot_collider: ColliderHandle::invalid(),
            movers: Vec::new(),
            limiter: CommandLimiter::default(),
            odom: OdometryIntegrator::new(start, 0.0, stream(0, 2)),
            sensor_rng: stream(0, 1),
            step_index: 0,
            scans_taken: 0,
            scan: ScanResult::default(),
            beam_dirs: beam_directions(&config.sensor),
            backend: SensorBackend::default(),
            caster: build_caster(map),
            mover_poses: Vec::new(),
            fan: Fan::default(),
            touching: Vec::new(),
            touching_scratch: Vec::new(),
            contact_count: 0,
            obs: Observation::default(),
            faults: FaultState::default(),
        };
        // The start region's centre may be covered by an obstacle (maps do
        // not forbid it); the caller resets to a real start anyway, so the
        // initial state skips the overlap check rather than fail here.
        world.rebuild(start, 0);
        Ok(world)
    }

    /// Puts the robot at `pose` at rest, moving obstacles at their path
    /// starts, time and contact count at 0, and reseeds the sensor and
    /// odometry noise. Returns the first observation (with a scan at t = 0).
    pub fn reset(&mut self, pose: Pose2, seed: u64) -> Result<Observation> {
        for (name, x) in [
            ("pose.x", pose.x),
            ("pose.y", pose.y),
            ("pose.theta", pose.theta),
        ] {
            if !x.is_finite() {
                return Err(SimError::InvalidArgument {
                    name,
                    reason: format!("must be finite, found {x}"),
                });
            }
        }
        let r = self.config.robot.radius;
        // One rule for walls, static and moving obstacles: the clearance
        // from the centre must leave room for the radius (up to rounding).
        let room = |what: &str, clear: f64, hint: &str| -> Result<()> {
            if clear < r - 1e-9 {
                return Err(SimError::InvalidArgument {
                    name: "pose",
                    reason: format!(
                        "robot at ({}, {}) would overlap {what} (clearance {clear:.3} m < radius {r} m){hint}",
                        pose.x, pose.y
                    ),
                });
            }
            Ok(())
        };
        room(
            "an obstacle or wall",
            self.map.distance_to_obstacles([pose.x, pose.y]),
            "; pick a free start, e.g. Map::sample_start",
        )?;
        for (i, m) in self.map.moving.iter().enumerate() {
            let p0 = m.path[0];
            let d = m.shape.translated(p0[0], p0[1]).distance([pose.x, pose.y]);
            room(&format!("moving[{i}] at its start {p0:?}"), d, "")?;
        }
        self.rebuild(pose, seed);
        Ok(self.obs.clone())
    }

    /// Rebuilds all physics state with the robot at `pose` (finite) and
    /// takes the first scan.
    fn rebuild(&mut self, pose: Pose2, seed: u64) {
        let pose = Pose2 {
            theta: wrap_angle(pose.theta),
            ..pose
        };

        let mut phys = PhysicsWorld::new();
        phys.gravity = Vector::ZERO;
        phys.integration_parameters.dt = self.dt;

        let [w, h] = self.map.size;
        let t = WALL_THICKNESS;
        for (cx, cy, hx, hy) in [
            (-0.5 * t, 0.5 * h, 0.5 * t, 0.5 * h + t),
            (w + 0.5 * t, 0.5 * h, 0.5 * t, 0.5 * h + t),
            (0.5 * w, -0.5 * t, 0.5 * w + t, 0.5 * t),
            (0.5 * w, h + 0.5 * t, 0.5 * w + t, 0.5 * t),
        ] {
            phys.insert_collider(
                ColliderBuilder::cuboid(hx, hy)
                    .translation(Vector::new(cx, cy))
                    .friction(0.0)
                    .restitution(0.0),
                None,
            );
        }
        for o in &self.map.obstacles {
            for c in shape_colliders(&o.shape) {
                phys.insert_collider(c, None);
            }
        }
        self.movers.clear();
        for m in &self.map.moving {
            let follower = PathFollower::new(m);
            let p0 = follower.position(0.0);
            let body = phys.insert_body(
                RigidBodyBuilder::kinematic_position_based().translation(Vector::new(p0[0], p0[1])),
            );
            for c in shape_colliders(&m.shape) {
                phys.insert_collider(c, Some(body));
            }
            self.movers.push((body, follower));
        }
        let (body, collider) = phys.insert(
            robot::body_builder(pose),
            robot::collider_builder(&self.config.robot),
        );
        // The query tree is only rebuilt by a pipeline update: run collision
        // detection once so the first scan sees the freshly added colliders.
        phys.detect_collisions(&(), &());

        self.phys = phys;
        self.robot_body = body;
        self.robot_collider = collider;
        self.limiter.reset(Twist::default());
        self.odom = OdometryIntegrator::new(pose, self.config.odom_slip, stream(seed, 2))
            .with_wheel_scale(self.config.faults.odom_wheel_scale);
        self.sensor_rng = stream(seed, 1);
        self.faults = draw_faults(&self.config, seed);
        self.step_index = 0;
        self.scans_taken = 0;
        self.contact_count = 0;
        self.touching.clear();
        let collided = self.update_contacts();
        self.take_scan();
        self.update_observation(collided);
    }

    /// Advances one control period with command `cmd` (body-frame v in m/s,
    /// ω in rad/s; saturated and rate-limited to the robot's limits).
    /// A non-finite command is an error and leaves the world unchanged.
    pub fn step(&mut self, cmd: Twist) -> Result<Observation> {
        robot::check_command(cmd)?;
        // Scans fall due at the sensor rate; one that a later scan replaces
        // before this control step ends could never be observed, so only
        // the last one due in the step is cast (same output, fewer rays).
        let rate = self.config.sensor.rate_hz;
        let mut taken = self.scans_taken;
        let mut scan_at = None;
        for j in 1..=self.substeps {
            let t = (self.step_index + u64::from(j)) as f64 * self.dt;
            if t * rate + 1e-9 >= taken as f64 {
                // A scan lost to a dropout does not replace an earlier one.
                if !self.faults.in_dropout(t) {
                    scan_at = Some(j);
                }
                taken = (t * rate + 1e-9).floor() as u64 + 1;
            }
        }
        let mut collided = false;
        for j in 1..=self.substeps {
            collided |= self.physics_step(cmd);
            if scan_at == Some(j) {
                self.take_scan();
            }
        }
        self.scans_taken = taken;
        self.update_observation(collided);
        Ok(self.obs.clone())
    }

    fn physics_step(&mut self, cmd: Twist) -> bool {
        let dt = self.dt;
        // Latency: the base gets the command issued `latency.len()` steps ago.
        let cmd = match self.faults.latency.pop_front() {
            Some(old) => {
                self.faults.latency.push_back(cmd);
                old
            }
            None => cmd,
        };
        let mut lim = self.limiter.step(&self.config.robot, cmd, dt);
        let gain = self.config.faults.wheel_gain;
        if gain != [1.0, 1.0] {
            // A weak wheel: the smoother tracks the command, the wheel
            // delivers its gain of what it is driven at.
            let (l, r) = self.config.robot.wheel_speeds(lim);
            lim = self
                .config
                .robot
                .twist_from_wheels(gain[0] * l, gain[1] * r);
        }
        let body = &mut self.phys.bodies[self.robot_body];
        // Rapier moves the body in a straight line over dt. Aiming that line
        // at mid-step heading with the chord's length (v·dt·sinc(ω·dt/2)) puts
        // the body exactly on the arc the twist describes at every step end.
        let half_turn = 0.5 * lim.omega * dt;
        let heading = body.rotation().angle() + half_turn;
        let (s, c) = heading.sin_cos();
        let chord_v = lim.v * sinc(half_turn);
        body.set_linvel(Vector::new(chord_v * c, chord_v * s), true);
        body.set_angvel(lim.omega, true);

        let t_next = (self.step_index + 1) as f64 * dt;
        for (h, follower) in &self.movers {
            let p = follower.position(t_next);
            self.phys.bodies[*h].set_next_kinematic_translation(Vector::new(p[0], p[1]));
        }

        self.phys.step();
        self.step_index += 1;

        let body = &self.phys.bodies[self.robot_body];
        let lv = body.linvel();
        // Back from the chord to the wheel motion: what encoders measure.
        // A sideways slide along a wall has no wheel motion and is dropped.
        let omega = body.angvel();
        let actual = Twist {
            v: (lv.x * c + lv.y * s) / sinc(0.5 * omega * dt),
            omega,
        };
        self.odom.update(&self.config.robot, actual, dt);
        if let Some((at, d)) = self.faults.jump
            && self.time() + 1e-9 >= at
        {
            self.odom.jump(d);
            self.faults.jump = None;
        }
        self.update_contacts()
    }

    /// Updates the set of colliders in contact with the robot; counts the
    /// ones that were not in contact after the previous physics step.
    /// Returns whether the robot touches anything now.
    fn update_contacts(&mut self) -> bool {
        let me = self.robot_collider;
        self.touching_scratch.clear();
        for pair in self.phys.narrow_phase.contact_pairs_with(me) {
            if pair.has_any_active_contact() {
                let other = if pair.collider1 == me {
                    pair.collider2
                } else {
                    pair.collider1
                };
                self.touching_scratch.push(other);
            }
        }
        self.touching_scratch
            .sort_unstable_by_key(|h| h.into_raw_parts());
        self.touching_scratch.dedup();
        let new = self
            .touching_scratch
            .iter()
            .filter(|h| {
                self.touching
                    .binary_search_by_key(&h.into_raw_parts(), |x| x.into_raw_parts())
                    .is_err()
            })
            .count();
        self.contact_count += new as u64;
        std::mem::swap(&mut self.touching, &mut self.touching_scratch);
        !self.touching.is_empty()
    }

    fn take_scan(&mut self) {
        let pose = self.pose();
        let t = self.time();
        let rate = self.config.sensor.rate_hz;
        // × 1.0 without the fault: the nominal coefficient to the bit.
        let coeff = sim2d_noise_coeff(&self.config);
        let noise = self
            .config
            .sensor
            .noise
            .then_some((&mut self.sensor_rng, coeff));
        match self.backend {
            SensorBackend::Analytic => {
                self.mover_poses.clear();
                for (h, _) in &self.movers {
                    let body = &self.phys.bodies[*h];
                    let tr = body.translation();
                    let a = body.rotation().angle();
                    self.mover_poses.push(BodyPose {
                        x: tr.x,
                        y: tr.y,
                        angle: a,
                        cos: a.cos(),
                        sin: a.sin(),
                    });
                }
                cast_scan_fan(
                    &self.config.sensor,
                    &self.beam_dirs,
                    &self.caster,
                    &self.mover_poses,
                    &mut self.fan,
                    pose,
                    t,
                    noise,
                    &mut self.scan,
                );
            }
            SensorBackend::Parry => {
                let filter = QueryFilter::default().exclude_rigid_body(self.robot_body);
                let query = self.phys.query_pipeline_with_filter(filter);
                cast_scan(
                    &self.config.sensor,
                    &self.beam_dirs,
                    |o, d, max| {
                        let ray = Ray::new(Vector::new(o[0], o[1]), Vector::new(d[0], d[1]));
                        query.cast_ray(&ray, max, true).map(|(_, toi)| toi)
                    },
                    pose,
                    t,
                    noise,
                    &mut self.scan,
                );
            }
        }
        if let Some(rng) = self.faults.corrupt_rng.as_mut() {
            corrupt_scan(
                &self.config.sensor,
                &self.beam_dirs,
                pose,
                self.config.faults.corrupt_beam_fraction,
                rng,
                &mut self.faults.beam_order,
                &mut self.scan,
            );
        }
        self.scans_taken = (t * rate + 1e-9).floor() as u64 + 1;
    }

    /// Refreshes the stored observation in place: its scan's buffer is
    /// reused, so a step allocates only the copy it returns.
    fn update_observation(&mut self, collided: bool) {
        let (t, pose, odom) = (self.time(), self.pose(), self.odom.odometry());
        let obs = &mut self.obs;
        obs.t = t;
        obs.pose = pose;
        obs.odom = odom;
        // Field by field (a derived `Clone` has no buffer-reusing
        // `clone_from`); the exhaustive pattern fails to compile if a
        // field is added and not copied here.
        let LaserScan {
            stamp,
            angle_min,
            angle_max,
            angle_increment,
            range_min,
            range_max,
            ref ranges,
        } = self.scan.scan;
        let dst = &mut obs.scan;
        (dst.stamp, dst.angle_min, dst.angle_max) = (stamp, angle_min, angle_max);
        (dst.angle_increment, dst.range_min, dst.range_max) =
            (angle_increment, range_min, range_max);
        dst.ranges.clone_from(ranges);
        obs.closest_point = self.scan.closest_point;
        obs.collided = collided;
        obs.contact_count = self.contact_count;
    }

    /// Chooses the sensor's ray caster (default [`SensorBackend::Analytic`]);
    /// takes effect from the next scan (the next `reset` or `step`).
    pub fn set_sensor_backend(&mut self, backend: SensorBackend) {
        self.backend = backend;
    }

    /// The sensor's ray caster.
    pub fn sensor_backend(&self) -> SensorBackend {
        self.backend
    }

    /// Simulated time since reset (s).
    pub fn time(&self) -> f64 {
        self.step_index as f64 * self.dt
    }

    /// Ground-truth pose of the robot (heading in (-π, π]).
    pub fn pose(&self) -> Pose2 {
        pose_of(&self.phys.bodies[self.robot_body])
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Contacts started since reset (a contact with one collider counts once
    /// until the robot leaves it).
    pub fn contact_count(&self) -> u64 {
        self.contact_count
    }

    /// The latest observation (the one the last `reset`/`step` returned).
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// Ground-truth nearest point of any wall or obstacle (moving ones
    /// included) to the robot centre, in the world frame, and whether the
    /// centre is inside that shape. Unlike the sensor's closest point this
    /// sees all around and at any range.
    pub fn nearest_obstacle_point(&self) -> Option<([f64; 2], bool)> {
        let p = self.pose();
        let filter = QueryFilter::default().exclude_rigid_body(self.robot_body);
        let query = self.phys.query_pipeline_with_filter(filter);
        query
            .project_point(Vector::new(p.x, p.y), f64::MAX, false)
            .map(|(_, proj)| ([proj.point.x, proj.point.y], proj.is_inside))
    }

    /// Ground-truth clearance: the distance from the robot's surface to the
    /// nearest wall or obstacle, moving ones included (negative when
    /// overlapping).
    pub fn clearance(&self) -> f64 {
        let p = self.pose();
        match self.nearest_obstacle_point() {
            Some((q, inside)) => {
                let d = (q[0] - p.x).hypot(q[1] - p.y);
                (if inside { -d } else { d }) - self.config.robot.radius
            }
            None => f64::INFINITY,
        }
    }

    /// Current positions of the moving obstacles' carried points.
    pub fn moving_positions(&self) -> Vec<[f64; 2]> {
        self.movers
            .iter()
            .map(|(h, _)| {
                let t = self.phys.bodies[*h].translation();
                [t.x, t.y]
            })
            .collect()
    }
}
