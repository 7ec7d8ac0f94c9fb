//! The generalisation suite (docs/method.md §11): seeded closed-loop runs of any
//! [`Controller`](crate::episode::Controller) on the cases the paper claims but does not measure.
//!
//! # Cases
//! Each run `k` of a case draws everything it changes from its own
//! `ChaCha8Rng::seed_from_u64(run_seed(seed, case, k))`, so a run does not
//! depend on how many runs come before it, and both controllers see exactly the
//! same start, map and world seed.
//! - [`Case::InRegion`]: start drawn from the map's start region (`Map::sample_start`).
//! - [`Case::BeyondRegion`]: start drawn uniformly from the region grown by
//!   [`SuiteConfig::grow_m`] (0.5 m) on each side, *outside* the original
//!   region (so every start is really beyond it), clipped to the map; the
//!   heading range is the region's.
//! - [`Case::GoalMoved05`], [`Case::GoalMoved10`] (`goal_moved_0.5`,
//!   `goal_moved_1.0`): start in the region; the goal moved to a point drawn
//!   uniformly from the disc of radius 0.5 m / 1.0 m round the map's goal.
//! - [`Case::ObstacleMoved02`], [`Case::ObstacleMoved04`]
//!   (`obstacle_moved_0.2`, `obstacle_moved_0.4`): start in the region; one
//!   static obstacle (drawn uniformly) translated by a vector drawn uniformly
//!   from the disc of radius 0.2 m / 0.4 m. A box is clipped to the map, so
//!   one that hangs from a wall still hangs from it.
//! - [`Case::MovingObstacle`]: start in the region, and one circular moving
//!   obstacle added to the map (see [`crossing_obstacle`]): it shuttles across
//!   the demonstrator's nominal path where the free space across it is widest
//!   (between 55 % and 85 % of its length), perpendicular to it, from a random
//!   point of its track.
//!
//! Every drawn start and goal keeps at least the demonstrator's inflation
//! radius (robot radius + margin, 0.277 m) plus 1 cm from the static geometry
//! (rejection sampling, at most [`MAX_DRAWS`] draws): a start a planner would
//! refuse says nothing about either controller.
//!
//! # Noise
//! Every case runs with the Kinect's range noise (σ(r) = 1.5e-3·r²) and the
//! odometry's wheel slip ([`DEFAULT_ODOM_SLIP_SIGMA`]) on by default
//! ([`SuiteConfig::world_config`]); [`SuiteConfig::noise_free`] turns both off
//! and then gives exactly the noise-free worlds (sim2d draws each noise from
//! its own stream of the run's seed, so nothing else changes).
//!
//! Runs go through rayon and are collected in run order, so the results do
//! not depend on the number of threads.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim2d::Pose2;
use sim2d::map::{Map, MovingObstacle, Shape};
use sim2d::world::WorldConfig;

use crate::demonstrator::DemonstratorConfig;
use crate::demonstrator::grid::OccupancyGrid;
use crate::demonstrator::planner::plan;
use crate::episode::EpisodeLimits;
use crate::error::{ControlError, Result, non_negative, positive};
use crate::sampling::{self, draw_disc, draw_range, is_free, moved_shape, shape_inside};

pub use crate::sampling::MAX_DRAWS;

/// Radius of the goal disc of [`Case::GoalMoved05`] (m).
pub const GOAL_SHIFT_NEAR_M: f64 = 0.5;
/// Radius of the goal disc of [`Case::GoalMoved10`] (m).
pub const GOAL_SHIFT_FAR_M: f64 = 1.0;
/// Radius of the obstacle shift of [`Case::ObstacleMoved02`] (m).
pub const OBSTACLE_SHIFT_NEAR_M: f64 = 0.2;
/// Radius of the obstacle shift of [`Case::ObstacleMoved04`] (m).
pub const OBSTACLE_SHIFT_FAR_M: f64 = 0.4;

/// One case of the suite.
///
/// A case that moves something carries its radius in its name (`goal_moved_0.5`:
/// metres, one decimal, as [`Case::name`] spells it): the radius is part of
/// the case, not a parameter, so a name in a report always means one radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Case {
    /// Starts inside the start region.
    InRegion,
    /// Starts in the grown region, outside the original one.
    BeyondRegion,
    /// The goal moved within [`GOAL_SHIFT_NEAR_M`].
    GoalMoved05,
    /// The goal moved within [`GOAL_SHIFT_FAR_M`].
    GoalMoved10,
    /// A static obstacle moved within [`OBSTACLE_SHIFT_NEAR_M`].
    ObstacleMoved02,
    /// A static obstacle moved within [`OBSTACLE_SHIFT_FAR_M`].
    ObstacleMoved04,
    /// A moving obstacle crossing the path.
    MovingObstacle,
}

impl Serialize for Case {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl Case {
    /// All the cases, in report order.
    pub const ALL: [Case; 7] = [
        Case::InRegion,
        Case::BeyondRegion,
        Case::GoalMoved05,
        Case::GoalMoved10,
        Case::ObstacleMoved02,
        Case::ObstacleMoved04,
        Case::MovingObstacle,
    ];

    /// The case's name in reports and file names.
    pub fn name(self) -> &'static str {
        match self {
            Case::InRegion => "in_region",
            Case::BeyondRegion => "beyond_region",
            Case::GoalMoved05 => "goal_moved_0.5",
            Case::GoalMoved10 => "goal_moved_1.0",
            Case::ObstacleMoved02 => "obstacle_moved_0.2",
            Case::ObstacleMoved04 => "obstacle_moved_0.4",
            Case::MovingObstacle => "moving_obstacle",
        }
    }

    /// The case named `name` ([`Case::name`]), if any.
    pub fn from_name(name: &str) -> Option<Case> {
        Case::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The goal disc's radius of a goal-moved case (m).
    pub fn goal_shift_m(self) -> Option<f64> {
        match self {
            Case::GoalMoved05 => Some(GOAL_SHIFT_NEAR_M),
            Case::GoalMoved10 => Some(GOAL_SHIFT_FAR_M),
            _ => None,
        }
    }

    /// The obstacle shift's radius of an obstacle-moved case (m).
    pub fn obstacle_shift_m(self) -> Option<f64> {
        match self {
            Case::ObstacleMoved02 => Some(OBSTACLE_SHIFT_NEAR_M),
            Case::ObstacleMoved04 => Some(OBSTACLE_SHIFT_FAR_M),
            _ => None,
        }
    }

    /// A one-line description for reports.
    pub fn description(self, cfg: &SuiteConfig) -> String {
        match self {
            Case::InRegion => "starts inside the start region".into(),
            Case::BeyondRegion => format!(
                "starts in the start region grown by {} m each side, outside the original region",
                cfg.grow_m
            ),
            Case::GoalMoved05 | Case::GoalMoved10 => format!(
                "goal moved uniformly within a {} m disc",
                self.goal_shift_m().unwrap_or(0.0)
            ),
            Case::ObstacleMoved02 | Case::ObstacleMoved04 => format!(
                "one obstacle moved uniformly within a {} m disc",
                self.obstacle_shift_m().unwrap_or(0.0)
            ),
            Case::MovingObstacle => format!(
                "a circular obstacle (radius {} m, {} m/s) shuttling across the path",
                cfg.moving_radius_m, cfg.moving_speed_mps
            ),
        }
    }

    /// The index that salts the case's run seeds. The five cases the suite
    /// had before the far radii keep their indices (0–4), so their runs
    /// (starts, moved goals and obstacles, world seeds) are the same as
    /// before; the far cases take 5 and 6.
    fn seed_index(self) -> u64 {
        match self {
            Case::InRegion => 0,
            Case::BeyondRegion => 1,
            Case::GoalMoved05 => 2,
            Case::ObstacleMoved02 => 3,
            Case::MovingObstacle => 4,
            Case::GoalMoved10 => 5,
            Case::ObstacleMoved04 => 6,
        }
    }
}

/// The parameters of one case, for `report.json`'s `suite.cases`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseParams {
    /// The case's name.
    pub case: Case,
    /// Goal disc radius (m), for a goal-moved case.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal_shift_m: Option<f64>,
    /// Obstacle shift radius (m), for an obstacle-moved case.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacle_shift_m: Option<f64>,
    /// What the case changes.
    pub description: String,
}

impl CaseParams {
    /// The parameters of `case` under `cfg`.
    pub fn new(case: Case, cfg: &SuiteConfig) -> Self {
        Self {
            case,
            goal_shift_m: case.goal_shift_m(),
            obstacle_shift_m: case.obstacle_shift_m(),
            description: case.description(cfg),
        }
    }
}

/// The range-noise model of the scans in the suite, as `report.json` records it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorNoise {
    /// `"kinect_quadratic"` (σ(r) = coeff · r², seeded per run) or `"none"`.
    pub model: &'static str,
    /// The coefficient k of σ(r) = k · r² (1/m; 0 when off).
    pub coeff: f64,
}

impl SensorNoise {
    /// sim2d's Kinect model: σ(r) = 1.5e-3 · r² ([`sim2d::sensor::KINECT_NOISE_COEFF`]).
    pub const KINECT: SensorNoise = SensorNoise {
        model: "kinect_quadratic",
        coeff: sim2d::sensor::KINECT_NOISE_COEFF,
    };
    /// Exact ranges.
    pub const NONE: SensorNoise = SensorNoise {
        model: "none",
        coeff: 0.0,
    };

    /// Whether the scans are noisy.
    pub fn is_on(&self) -> bool {
        self.coeff > 0.0
    }
}

/// The default odometry slip σ of the suite: each wheel's measured speed is
/// its true speed × (1 + σ·z), z ~ N(0, 1) per wheel and 100 Hz physics step
/// (sim2d `odometry`). The heading then random-walks with variance
/// Δt_phys·σ²·2·v·L/b² over a path of length L driven at v (b = 0.23 m, the
/// TurtleBot's wheel base): ≈ 1.9° over 30 s at 0.2 m/s, ≈ 3.3° over a
/// task1 run (≈ 7 m at the demonstrator's 0.5 m/s cruise). Integrated along
/// the path, that heading error, not the distance error (< 1 cm), sets the
/// position error: measured at the end of the demonstrator's task1 runs,
/// median 0.14 m, 90th percentile 0.28 m, about 2 % of the distance driven,
/// the order usually quoted for wheel odometry (docs/method.md §16, which
/// also shows what this bounds for a controller without a map). Because
/// the noise is white per physics step, its effect depends on the physics
/// rate (variance ∝ Δt_phys) and grows with speed: keep `physics_hz` at 100
/// when comparing with these numbers.
pub const DEFAULT_ODOM_SLIP_SIGMA: f64 = 0.05;

/// Parameters of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SuiteConfig {
    /// Base seed of every run.
    pub seed: u64,
    /// Runs per case and controller (default 200: at n = 200 a 95 % Wilson
    /// interval is about ±3 points near 95 %, docs/method.md §11).
    pub runs: usize,
    /// Growth of the start region on each side for [`Case::BeyondRegion`] (m).
    pub grow_m: f64,
    /// The scans' range noise (default [`SensorNoise::KINECT`]; `--no-noise`: [`SensorNoise::NONE`]).
    pub sensor_noise: SensorNoise,
    /// The odometry's relative wheel-slip σ (default
    /// [`DEFAULT_ODOM_SLIP_SIGMA`]; `--no-noise`: 0, exact odometry).
    pub odom_slip_sigma: f64,
    /// Radius of the moving obstacle (m).
    pub moving_radius_m: f64,
    /// Speed of the moving obstacle (m/s).
    pub moving_speed_mps: f64,
    /// Half-length of the moving obstacle's track, each side of the path (m).
    pub moving_half_track_m: f64,
    /// Clearance every drawn start and goal keeps from the static geometry (m).
    pub min_clearance_m: f64,
    /// Episode limits; success = within `goal_tolerance_m` (0.15) of the goal,
    /// no contact, within `max_time_s`.
    pub limits: EpisodeLimits,
}

impl Default for SuiteConfig {
    fn default() -> Self {
        let inflation = DemonstratorConfig::default().grid.inflation_radius();
        Self {
            seed: 0,
            runs: 200,
            grow_m: 0.5,
            sensor_noise: SensorNoise::KINECT,
            odom_slip_sigma: DEFAULT_ODOM_SLIP_SIGMA,
            moving_radius_m: 0.15,
            moving_speed_mps: 0.2,
            moving_half_track_m: 1.2,
            min_clearance_m: inflation + 0.01,
            limits: EpisodeLimits {
                goal_tolerance_m: 0.15,
                ..EpisodeLimits::default()
            },
        }
    }
}

impl SuiteConfig {
    /// The same suite without sensor noise and with exact odometry (`--no-noise`):
    /// the worlds are then exactly those of `WorldConfig::default()`.
    pub fn noise_free(self) -> Self {
        Self {
            sensor_noise: SensorNoise::NONE,
            odom_slip_sigma: 0.0,
            ..self
        }
    }

    /// `base` with this suite's sensor noise and odometry slip (everything else kept).
    pub fn world_config(&self, base: &WorldConfig) -> WorldConfig {
        let mut w = *base;
        w.sensor.noise = self.sensor_noise.is_on();
        w.odom_slip = self.odom_slip_sigma;
        w
    }

    /// The parameters of every case, for `report.json`.
    pub fn case_params(&self) -> Vec<CaseParams> {
        Case::ALL
            .iter()
            .map(|&c| CaseParams::new(c, self))
            .collect()
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.runs == 0 {
            return Err(ControlError::InvalidArgument {
                name: "SuiteConfig.runs",
                reason: "0 runs: ask for at least 1".into(),
            });
        }
        non_negative("SuiteConfig.grow_m", self.grow_m)?;
        non_negative("SuiteConfig.odom_slip_sigma", self.odom_slip_sigma)?;
        non_negative("SuiteConfig.sensor_noise.coeff", self.sensor_noise.coeff)?;
        if self.sensor_noise.is_on() && self.sensor_noise != SensorNoise::KINECT {
            return Err(ControlError::InvalidArgument {
                name: "SuiteConfig.sensor_noise",
                reason: format!(
                    "{:?}: sim2d models only the Kinect's σ(r) = {}·r²; use SensorNoise::KINECT or SensorNoise::NONE",
                    self.sensor_noise,
                    sim2d::sensor::KINECT_NOISE_COEFF
                ),
            });
        }
        positive("SuiteConfig.moving_radius_m", self.moving_radius_m)?;
        positive("SuiteConfig.moving_speed_mps", self.moving_speed_mps)?;
        positive("SuiteConfig.moving_half_track_m", self.moving_half_track_m)?;
        non_negative("SuiteConfig.min_clearance_m", self.min_clearance_m)?;
        self.limits.validate()
    }
}

/// The seed of run `k` of `case` (SplitMix64 of the three): distinct from the
/// `demo` binary's run seeds (a different salt), so the starts are unseen.
pub fn run_seed(seed: u64, case: Case, k: usize) -> u64 {
    use base::seed::splitmix64;
    const SALT: u64 = 0x7472_6163_6b00_0000; // "track"
    splitmix64(splitmix64(seed ^ SALT) ^ splitmix64((case.seed_index() << 32) ^ k as u64))
}

/// One prepared run: the map it runs on, its start and its world seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSetup {
    /// The case.
    pub case: Case,
    /// Run index within the case.
    pub index: usize,
    /// The world's seed (also the seed everything was drawn from).
    pub seed: u64,
    /// The map of this run (goal, obstacles and moving obstacles as changed by the case).
    pub map: Map,
    /// The start pose.
    pub start: Pose2,
}

fn too_many(what: &'static str) -> ControlError {
    sampling::too_many(what, "SuiteConfig.min_clearance_m")
}

/// A start drawn from the region (rejecting starts closer than the clearance).
fn start_in_region(map: &Map, rng: &mut impl Rng, clearance: f64) -> Result<Pose2> {
    for _ in 0..MAX_DRAWS {
        let s = map.sample_start(rng);
        if is_free(map, [s.x, s.y], clearance) {
            return Ok(s);
        }
    }
    Err(too_many("start"))
}

/// A start in the region grown by `grow` each side (clipped to the map), outside the region.
fn start_beyond(map: &Map, rng: &mut impl Rng, grow: f64, clearance: f64) -> Result<Pose2> {
    let r = map.start;
    let gx = [(r.x[0] - grow).max(0.0), (r.x[1] + grow).min(map.size[0])];
    let gy = [(r.y[0] - grow).max(0.0), (r.y[1] + grow).min(map.size[1])];
    for _ in 0..MAX_DRAWS {
        let (x, y, theta) = (
            draw_range(rng, gx),
            draw_range(rng, gy),
            draw_range(rng, r.theta),
        );
        let inside = x >= r.x[0] && x <= r.x[1] && y >= r.y[0] && y <= r.y[1];
        if !inside && is_free(map, [x, y], clearance) {
            return Ok(Pose2 { x, y, theta });
        }
    }
    Err(too_many("start"))
}

/// Clearance (m) the crossing obstacle keeps from the static geometry beyond
/// its own radius, so that it never grazes a wall or an obstacle on its track.
const CROSSING_KEEP_M: f64 = 0.05;
/// Half the arc-length baseline (m) over which the plan's tangent is measured
/// at a candidate crossing point: long enough to smooth the plan's 5 cm legs.
const CROSSING_TANGENT_HALF_BASE_M: f64 = 0.1;
/// Step (m) of the walk out along the normal that finds each end of the track.
const CROSSING_REACH_STEP_M: f64 = 0.01;
/// The first candidate crossing point, as a fraction of the plan's length:
/// past half way, so the robot has left the start region when it meets the
/// obstacle.
const CROSSING_FIRST_FRACTION: f64 = 0.55;
/// Spacing of the candidate crossing points (fraction of the plan's length).
const CROSSING_FRACTION_STEP: f64 = 0.05;
/// Candidates after the first (55 % … 85 % with the two constants above).
const CROSSING_MORE_CANDIDATES: u32 = 6;

/// The moving obstacle of [`Case::MovingObstacle`] on `map`: a circle of
/// `cfg.moving_radius_m` shuttling at `cfg.moving_speed_mps` along a straight
/// track across the demonstrator's plan from the centre of the start region to
/// the goal, perpendicular to the plan, reaching `cfg.moving_half_track_m`
/// each side (shortened so the circle stays 5 cm off the static geometry),
/// through the point between 55 % and 85 % of the plan's length (steps of 5 %)
/// where that track is longest: it crosses the path in the open rather than
/// shuttling inside a gap. `phase` in [0, 1) picks where on its closed track it
/// is at t = 0.
pub fn crossing_obstacle(map: &Map, cfg: &SuiteConfig, phase: f64) -> Result<MovingObstacle> {
    let dconf = DemonstratorConfig::default();
    let grid = OccupancyGrid::from_map(map, &dconf.grid)?;
    let c = map.start_centre();
    let path = plan(&grid, [c.x, c.y], map.goal, &dconf.planner)?;
    let keep = cfg.moving_radius_m + CROSSING_KEEP_M;
    // The track through the point at fraction `f` of the plan, perpendicular to it.
    let track_at = |f: f64| {
        let s = f * path.length();
        let p = path.point_at(s);
        let a = path.point_at((s - CROSSING_TANGENT_HALF_BASE_M).max(0.0));
        let b = path.point_at((s + CROSSING_TANGENT_HALF_BASE_M).min(path.length()));
        let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
        let norm = tx.hypot(ty).max(1e-12);
        let n = [-ty / norm, tx / norm];
        let reach = |sign: f64| {
            // Walk out along the normal until the circle would come too close to the geometry.
            let mut d = 0.0;
            let step = CROSSING_REACH_STEP_M;
            while d + step <= cfg.moving_half_track_m {
                let q = [
                    p[0] + sign * (d + step) * n[0],
                    p[1] + sign * (d + step) * n[1],
                ];
                if !is_free(map, q, keep) {
                    break;
                }
                d += step;
            }
            [p[0] + sign * d * n[0], p[1] + sign * d * n[1]]
        };
        (reach(-1.0), reach(1.0))
    };
    let len = |(e0, e1): ([f64; 2], [f64; 2])| (e1[0] - e0[0]).hypot(e1[1] - e0[1]);
    // Where the free space across the path is widest (first maximum), so the
    // obstacle crosses the path rather than plugging a gap.
    let mut best = track_at(CROSSING_FIRST_FRACTION);
    for i in 1..=CROSSING_MORE_CANDIDATES {
        let t = track_at(CROSSING_FIRST_FRACTION + CROSSING_FRACTION_STEP * f64::from(i));
        if len(t) > len(best) + 1e-9 {
            best = t;
        }
    }
    let (e0, e1) = best;
    // A closed track e0 → e1 → e0 started at `phase` of its perimeter.
    let u = phase.clamp(0.0, 1.0);
    let lerp = |t: f64| [e0[0] + t * (e1[0] - e0[0]), e0[1] + t * (e1[1] - e0[1])];
    let path = if u < 0.5 {
        vec![lerp(2.0 * u), e1, e0]
    } else {
        vec![lerp(2.0 - 2.0 * u), e0, e1]
    };
    Ok(MovingObstacle {
        shape: Shape::Circle([0.0, 0.0, cfg.moving_radius_m]),
        path,
        speed: cfg.moving_speed_mps,
    })
}

/// Prepares run `k` of `case` on `base` (pure: the same arguments give the same setup).
pub fn setup_run(base: &Map, case: Case, k: usize, cfg: &SuiteConfig) -> Result<RunSetup> {
    let seed = run_seed(cfg.seed, case, k);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let clearance = cfg.min_clearance_m;
    let mut map = base.clone();
    let start = match case {
        Case::InRegion => start_in_region(&map, &mut rng, clearance)?,
        Case::BeyondRegion => start_beyond(&map, &mut rng, cfg.grow_m, clearance)?,
        Case::GoalMoved05 | Case::GoalMoved10 => {
            let shift = case.goal_shift_m().unwrap_or(0.0);
            let start = start_in_region(&map, &mut rng, clearance)?;
            let mut goal = None;
            for _ in 0..MAX_DRAWS {
                let d = draw_disc(&mut rng, shift);
                let g = [base.goal[0] + d[0], base.goal[1] + d[1]];
                if is_free(&map, g, clearance) {
                    goal = Some(g);
                    break;
                }
            }
            map.goal = goal.ok_or_else(|| too_many("goal"))?;
            start
        }
        Case::ObstacleMoved02 | Case::ObstacleMoved04 => {
            let shift = case.obstacle_shift_m().unwrap_or(0.0);
            if map.obstacles.is_empty() {
                return Err(ControlError::InvalidArgument {
                    name: "map.obstacles",
                    reason: format!(
                        "map `{}` has no static obstacle to move: the obstacle_moved case needs one",
                        map.name
                    ),
                });
            }
            let mut moved = None;
            for _ in 0..MAX_DRAWS {
                let i = (rng.random::<f64>() * map.obstacles.len() as f64) as usize;
                let i = i.min(map.obstacles.len() - 1);
                let d = draw_disc(&mut rng, shift);
                let shape = moved_shape(&base.obstacles[i].shape, d, map.size);
                let mut m = base.clone();
                m.obstacles[i].shape = shape;
                if shape_inside(&m.obstacles[i].shape, m.size) && is_free(&m, m.goal, clearance) {
                    moved = Some(m);
                    break;
                }
            }
            map = moved.ok_or_else(|| too_many("obstacle"))?;
            start_in_region(&map, &mut rng, clearance)?
        }
        Case::MovingObstacle => {
            let start = start_in_region(&map, &mut rng, clearance)?;
            let phase = rng.random::<f64>();
            map.moving.push(crossing_obstacle(base, cfg, phase)?);
            start
        }
    };
    map.validate()?;
    Ok(RunSetup {
        case,
        index: k,
        seed,
        map,
        start,
    })
}
