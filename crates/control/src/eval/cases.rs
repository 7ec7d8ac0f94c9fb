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
//! - [`Case::GoalMoved`]: start in the region; the goal moved to a point drawn
//!   uniformly from the disc of radius [`SuiteConfig::goal_shift_m`] (0.5 m).
//! - [`Case::ObstacleMoved`]: start in the region; one static obstacle (drawn
//!   uniformly) translated by a vector drawn uniformly from the disc of radius
//!   [`SuiteConfig::obstacle_shift_m`] (0.2 m). A box is clipped to the map, so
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
//! Runs go through rayon and are collected in run order, so the results do
//! not depend on the number of threads.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim2d::Pose2;
use sim2d::map::{Map, MovingObstacle, Shape};

use crate::demonstrator::DemonstratorConfig;
use crate::demonstrator::grid::OccupancyGrid;
use crate::demonstrator::planner::plan;
use crate::episode::EpisodeLimits;
use crate::error::{ControlError, Result, non_negative, positive};
use crate::sampling::{self, draw_disc, draw_range, is_free, moved_shape, shape_inside};

pub use crate::sampling::MAX_DRAWS;

/// One case of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Case {
    /// Starts inside the start region.
    InRegion,
    /// Starts in the grown region, outside the original one.
    BeyondRegion,
    /// The goal moved.
    GoalMoved,
    /// A static obstacle moved.
    ObstacleMoved,
    /// A moving obstacle crossing the path.
    MovingObstacle,
}

impl Case {
    /// All the cases, in report order.
    pub const ALL: [Case; 5] = [
        Case::InRegion,
        Case::BeyondRegion,
        Case::GoalMoved,
        Case::ObstacleMoved,
        Case::MovingObstacle,
    ];

    /// The case's name in reports and file names.
    pub fn name(self) -> &'static str {
        match self {
            Case::InRegion => "in_region",
            Case::BeyondRegion => "beyond_region",
            Case::GoalMoved => "goal_moved",
            Case::ObstacleMoved => "obstacle_moved",
            Case::MovingObstacle => "moving_obstacle",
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
            Case::GoalMoved => format!("goal moved by up to {} m", cfg.goal_shift_m),
            Case::ObstacleMoved => {
                format!("one obstacle moved by up to {} m", cfg.obstacle_shift_m)
            }
            Case::MovingObstacle => format!(
                "a circular obstacle (radius {} m, {} m/s) shuttling across the path",
                cfg.moving_radius_m, cfg.moving_speed_mps
            ),
        }
    }

    fn index(self) -> u64 {
        Case::ALL.iter().position(|&c| c == self).unwrap_or(0) as u64
    }
}

/// Parameters of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SuiteConfig {
    /// Base seed of every run.
    pub seed: u64,
    /// Runs per case and controller (default 50).
    pub runs: usize,
    /// Growth of the start region on each side for [`Case::BeyondRegion`] (m).
    pub grow_m: f64,
    /// Largest goal shift for [`Case::GoalMoved`] (m).
    pub goal_shift_m: f64,
    /// Largest obstacle shift for [`Case::ObstacleMoved`] (m).
    pub obstacle_shift_m: f64,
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
            runs: 50,
            grow_m: 0.5,
            goal_shift_m: 0.5,
            obstacle_shift_m: 0.2,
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
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        if self.runs == 0 {
            return Err(ControlError::InvalidArgument {
                name: "SuiteConfig.runs",
                reason: "0 runs: ask for at least 1".into(),
            });
        }
        non_negative("SuiteConfig.grow_m", self.grow_m)?;
        non_negative("SuiteConfig.goal_shift_m", self.goal_shift_m)?;
        non_negative("SuiteConfig.obstacle_shift_m", self.obstacle_shift_m)?;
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
    splitmix64(splitmix64(seed ^ SALT) ^ splitmix64((case.index() << 32) ^ k as u64))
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
        Case::GoalMoved => {
            let start = start_in_region(&map, &mut rng, clearance)?;
            let mut goal = None;
            for _ in 0..MAX_DRAWS {
                let d = draw_disc(&mut rng, cfg.goal_shift_m);
                let g = [base.goal[0] + d[0], base.goal[1] + d[1]];
                if is_free(&map, g, clearance) {
                    goal = Some(g);
                    break;
                }
            }
            map.goal = goal.ok_or_else(|| too_many("goal"))?;
            start
        }
        Case::ObstacleMoved => {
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
                let d = draw_disc(&mut rng, cfg.obstacle_shift_m);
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
