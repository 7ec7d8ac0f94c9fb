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
//! - The seeded dynamic cases ([`dynamic_obstacles`]): each run draws its
//!   obstacles' tracks, phases and speeds (uniform in
//!   [`SuiteConfig::dynamic_speed_mps`], 0.2–0.5 m/s) from its seed, then a
//!   start at least 0.3 m + radius + clearance from where they begin.
//!   [`Case::MovingCrossing`] crosses at a point drawn in
//!   [`RANDOM_CROSSING_FRACTIONS`] of the plan; [`Case::MovingHeadOn`]
//!   shuttles along the plan within [`HEAD_ON_FRACTIONS`], first towards the
//!   robot; [`Case::MovingTwo`] has two such crossings at least 0.5 m apart
//!   along the plan; [`Case::MovingFromBehind`] crosses
//!   [`FROM_BEHIND_OFFSET_M`] past the end of the plan's closest pass by a
//!   static obstacle, starting from that obstacle's side. A crossing reaches
//!   at least 0.6 m of free floor on each side of the plan.
//!
//! - The fault cases ([`Case::FAULTS`], `fault_*`, seed indices 11–17):
//!   an in-region start, and the world of the run gets the case's sim2d
//!   faults ([`Case::faults`], [`Case::world_config`]) on top of the suite's
//!   nominal noise: `fault_scan_dropout` (two 0.5 s dropouts, the stale scan
//!   kept with its old stamp), `fault_corrupt_beams` (10 % of every scan
//!   NaN, negative, huge or a random range), `fault_noise_3x` (3× the
//!   Kinect coefficient, on even with `--no-noise`), `fault_odom_slip` (both
//!   encoders read 5 % more travel than the wheels made), `fault_odom_jump`
//!   (one 0.2 m jump of the odometry position), `fault_latency` (commands
//!   reach the wheels 100 ms late), `fault_weak_wheel` (the left wheel turns
//!   at 80 % of its command). Timed faults fall in [`FAULT_WINDOW_S`].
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
use sim2d::fault::FaultConfig;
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

/// The window in which the fault cases draw their fault times (s): the
/// first ten seconds of driving, after the first second (task1's runs take
/// 12–20 s), so a timed fault hits a robot under way.
pub const FAULT_WINDOW_S: [f64; 2] = [1.0, 10.0];
/// Scan dropouts per run of [`Case::FaultScanDropout`].
pub const FAULT_SCAN_DROPOUTS: u32 = 2;
/// Duration of each scan dropout (s).
pub const FAULT_SCAN_DROPOUT_S: f64 = 0.5;
/// Fraction of every scan's beams [`Case::FaultCorruptBeams`] corrupts.
pub const FAULT_CORRUPT_BEAM_FRACTION: f64 = 0.1;
/// Factor on the Kinect noise coefficient of [`Case::FaultNoise3x`].
pub const FAULT_NOISE_SCALE: f64 = 3.0;
/// Systematic encoder over-read of [`Case::FaultOdomSlip`] (both wheels).
pub const FAULT_ODOM_SLIP: f64 = 0.05;
/// Size of the odometry jump of [`Case::FaultOdomJump`] (m).
pub const FAULT_ODOM_JUMP_M: f64 = 0.2;
/// Command latency of [`Case::FaultLatency`] (s).
pub const FAULT_LATENCY_S: f64 = 0.1;
/// Actuation gain of the weak (left) wheel of [`Case::FaultWeakWheel`].
pub const FAULT_WEAK_WHEEL_GAIN: f64 = 0.8;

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
    /// A moving obstacle crossing at a random point of the path, at a random speed.
    MovingCrossing,
    /// A moving obstacle shuttling along the path, meeting the robot head-on.
    MovingHeadOn,
    /// Two obstacles crossing the path at once.
    MovingTwo,
    /// An obstacle coming out from behind a static obstacle across the path.
    MovingFromBehind,
    /// No new scan for [`FAULT_SCAN_DROPOUT_S`], [`FAULT_SCAN_DROPOUTS`] times.
    FaultScanDropout,
    /// [`FAULT_CORRUPT_BEAM_FRACTION`] of every scan's ranges NaN or garbage.
    FaultCorruptBeams,
    /// [`FAULT_NOISE_SCALE`] × the Kinect range noise.
    FaultNoise3x,
    /// Both wheels' encoders read [`FAULT_ODOM_SLIP`] more travel than the wheels made.
    FaultOdomSlip,
    /// Once, the odometry jumps by [`FAULT_ODOM_JUMP_M`].
    FaultOdomJump,
    /// Commands reach the wheels [`FAULT_LATENCY_S`] after they are issued.
    FaultLatency,
    /// The left wheel turns at [`FAULT_WEAK_WHEEL_GAIN`] of its command.
    FaultWeakWheel,
}

impl Serialize for Case {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl Case {
    /// All the cases, in report order: the nominal ones, then the faults.
    pub const ALL: [Case; 18] = [
        Case::InRegion,
        Case::BeyondRegion,
        Case::GoalMoved05,
        Case::GoalMoved10,
        Case::ObstacleMoved02,
        Case::ObstacleMoved04,
        Case::MovingObstacle,
        Case::MovingCrossing,
        Case::MovingHeadOn,
        Case::MovingTwo,
        Case::MovingFromBehind,
        Case::FaultScanDropout,
        Case::FaultCorruptBeams,
        Case::FaultNoise3x,
        Case::FaultOdomSlip,
        Case::FaultOdomJump,
        Case::FaultLatency,
        Case::FaultWeakWheel,
    ];

    /// The fault cases (`fault_*`), in report order.
    pub const FAULTS: [Case; 7] = [
        Case::FaultScanDropout,
        Case::FaultCorruptBeams,
        Case::FaultNoise3x,
        Case::FaultOdomSlip,
        Case::FaultOdomJump,
        Case::FaultLatency,
        Case::FaultWeakWheel,
    ];

    /// The cases without a fault, in report order.
    pub const NOMINAL: [Case; 11] = [
        Case::InRegion,
        Case::BeyondRegion,
        Case::GoalMoved05,
        Case::GoalMoved10,
        Case::ObstacleMoved02,
        Case::ObstacleMoved04,
        Case::MovingObstacle,
        Case::MovingCrossing,
        Case::MovingHeadOn,
        Case::MovingTwo,
        Case::MovingFromBehind,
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
            Case::MovingCrossing => "moving_crossing",
            Case::MovingHeadOn => "moving_head_on",
            Case::MovingTwo => "moving_two",
            Case::MovingFromBehind => "moving_from_behind",
            Case::FaultScanDropout => "fault_scan_dropout",
            Case::FaultCorruptBeams => "fault_corrupt_beams",
            Case::FaultNoise3x => "fault_noise_3x",
            Case::FaultOdomSlip => "fault_odom_slip",
            Case::FaultOdomJump => "fault_odom_jump",
            Case::FaultLatency => "fault_latency",
            Case::FaultWeakWheel => "fault_weak_wheel",
        }
    }

    /// The case named `name` ([`Case::name`]), if any.
    pub fn from_name(name: &str) -> Option<Case> {
        Case::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The cases `spec` names: a comma-separated list of case names
    /// ([`Case::name`]) and groups (`all`, `nominal`, `faults`), in report
    /// order, each once.
    ///
    /// # Errors
    /// An unknown name, named with the valid ones.
    pub fn parse_list(spec: &str) -> Result<Vec<Case>> {
        let mut want = std::collections::BTreeSet::new();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item {
                "all" => want.extend(Case::ALL),
                "nominal" => want.extend(Case::NOMINAL),
                "faults" => want.extend(Case::FAULTS),
                name => match Case::from_name(name) {
                    Some(c) => {
                        want.insert(c);
                    }
                    None => {
                        let names: Vec<&str> = Case::ALL.iter().map(|c| c.name()).collect();
                        return Err(ControlError::InvalidArgument {
                            name: "cases",
                            reason: format!(
                                "unknown case `{name}`: use all, nominal, faults or a comma-separated list of {}",
                                names.join(", ")
                            ),
                        });
                    }
                },
            }
        }
        if want.is_empty() {
            return Err(ControlError::InvalidArgument {
                name: "cases",
                reason: format!("`{spec}` names no case: use all, nominal, faults or case names"),
            });
        }
        Ok(Case::ALL.into_iter().filter(|c| want.contains(c)).collect())
    }

    /// Whether the case injects a fault (`fault_*`).
    pub fn is_fault(self) -> bool {
        self.faults().is_some()
    }

    /// The faults the case injects into sim2d (docs/method.md, "Fault cases").
    pub fn faults(self) -> Option<FaultConfig> {
        let none = FaultConfig {
            window_s: FAULT_WINDOW_S,
            ..FaultConfig::NONE
        };
        Some(match self {
            Case::FaultScanDropout => FaultConfig {
                scan_dropouts: FAULT_SCAN_DROPOUTS,
                scan_dropout_s: FAULT_SCAN_DROPOUT_S,
                ..none
            },
            Case::FaultCorruptBeams => FaultConfig {
                corrupt_beam_fraction: FAULT_CORRUPT_BEAM_FRACTION,
                ..none
            },
            Case::FaultNoise3x => FaultConfig {
                range_noise_scale: FAULT_NOISE_SCALE,
                ..none
            },
            Case::FaultOdomSlip => FaultConfig {
                odom_wheel_scale: [1.0 + FAULT_ODOM_SLIP; 2],
                ..none
            },
            Case::FaultOdomJump => FaultConfig {
                odom_jump_m: FAULT_ODOM_JUMP_M,
                ..none
            },
            Case::FaultLatency => FaultConfig {
                command_latency_s: FAULT_LATENCY_S,
                ..none
            },
            Case::FaultWeakWheel => FaultConfig {
                wheel_gain: [FAULT_WEAK_WHEEL_GAIN, 1.0],
                ..none
            },
            _ => return None,
        })
    }

    /// The world of a run of this case: `base` (the suite's world, its
    /// nominal noise included) with the case's faults. `fault_noise_3x`
    /// turns the range noise on even when `base` has it off (`--no-noise`):
    /// the case is the 3× noise, not 3× nothing.
    pub fn world_config(self, base: &WorldConfig) -> WorldConfig {
        let mut w = *base;
        if let Some(f) = self.faults() {
            w.faults = f;
            if self == Case::FaultNoise3x {
                w.sensor.noise = true;
            }
        }
        w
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
            Case::MovingCrossing => format!(
                "a circular obstacle (radius {} m, {}–{} m/s) shuttling across the path at a random point of it",
                cfg.moving_radius_m, cfg.dynamic_speed_mps[0], cfg.dynamic_speed_mps[1]
            ),
            Case::MovingHeadOn => format!(
                "a circular obstacle (radius {} m, {}–{} m/s) shuttling along the path, first towards the robot",
                cfg.moving_radius_m, cfg.dynamic_speed_mps[0], cfg.dynamic_speed_mps[1]
            ),
            Case::MovingTwo => format!(
                "two circular obstacles (radius {} m, {}–{} m/s each) shuttling across the path at two random points",
                cfg.moving_radius_m, cfg.dynamic_speed_mps[0], cfg.dynamic_speed_mps[1]
            ),
            Case::MovingFromBehind => format!(
                "a circular obstacle (radius {} m, {}–{} m/s) coming out from behind the static obstacle the path passes nearest, across the path",
                cfg.moving_radius_m, cfg.dynamic_speed_mps[0], cfg.dynamic_speed_mps[1]
            ),
            Case::FaultScanDropout => format!(
                "in-region start; no new scan for {FAULT_SCAN_DROPOUT_S} s, {FAULT_SCAN_DROPOUTS} times, at seeded times in the window {:?} s (one in each half); the observation keeps the stale scan with its old stamp",
                FAULT_WINDOW_S
            ),
            Case::FaultCorruptBeams => format!(
                "in-region start; {} % of every scan's beams (drawn per scan) NaN, negative, huge (10–1000 × range_max) or a random range in [range_min, range_max], a quarter each on average",
                100.0 * FAULT_CORRUPT_BEAM_FRACTION
            ),
            Case::FaultNoise3x => format!(
                "in-region start; Kinect range noise σ(r) = {FAULT_NOISE_SCALE} × {}·r² (on even with --no-noise)",
                sim2d::sensor::KINECT_NOISE_COEFF
            ),
            Case::FaultOdomSlip => format!(
                "in-region start; both wheels' encoders read {} % more travel than the wheels made (a floor they spin on), on top of the nominal slip noise",
                100.0 * FAULT_ODOM_SLIP
            ),
            Case::FaultOdomJump => format!(
                "in-region start; once, at a seeded time in {:?} s, the odometry position jumps {FAULT_ODOM_JUMP_M} m in a seeded direction",
                FAULT_WINDOW_S
            ),
            Case::FaultLatency => format!(
                "in-region start; commands reach the wheels {} ms after they are issued",
                1000.0 * FAULT_LATENCY_S
            ),
            Case::FaultWeakWheel => format!(
                "in-region start; the left wheel turns at {} % of its command (the odometry measures the true motion)",
                100.0 * FAULT_WEAK_WHEEL_GAIN
            ),
        }
    }

    /// The index that salts the case's run seeds. The five cases the suite
    /// had before the far radii keep their indices (0–4), so their runs
    /// (starts, moved goals and obstacles, world seeds) are the same as
    /// before; the far cases take 5 and 6, the seeded dynamic cases 7–10.
    fn seed_index(self) -> u64 {
        match self {
            Case::InRegion => 0,
            Case::BeyondRegion => 1,
            Case::GoalMoved05 => 2,
            Case::ObstacleMoved02 => 3,
            Case::MovingObstacle => 4,
            Case::GoalMoved10 => 5,
            Case::ObstacleMoved04 => 6,
            Case::MovingCrossing => 7,
            Case::MovingHeadOn => 8,
            Case::MovingTwo => 9,
            Case::MovingFromBehind => 10,
            Case::FaultScanDropout => 11,
            Case::FaultCorruptBeams => 12,
            Case::FaultNoise3x => 13,
            Case::FaultOdomSlip => 14,
            Case::FaultOdomJump => 15,
            Case::FaultLatency => 16,
            Case::FaultWeakWheel => 17,
        }
    }

    /// Whether the case adds moving obstacles.
    pub fn is_dynamic(self) -> bool {
        matches!(
            self,
            Case::MovingObstacle
                | Case::MovingCrossing
                | Case::MovingHeadOn
                | Case::MovingTwo
                | Case::MovingFromBehind
        )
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
    /// The faults injected (sim2d's `FaultConfig`, every field), for a fault case.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultConfig>,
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
            faults: case.faults(),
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
/// the order usually quoted for wheel odometry (docs/method.md §17, which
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
    /// `[lo, hi]` of the speed the seeded dynamic cases (`moving_crossing`,
    /// `moving_head_on`, `moving_two`, `moving_from_behind`) draw uniformly
    /// per obstacle (m/s).
    pub dynamic_speed_mps: [f64; 2],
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
            dynamic_speed_mps: [0.2, 0.5],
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
        let [lo, hi] = self.dynamic_speed_mps;
        positive("SuiteConfig.dynamic_speed_mps[0]", lo)?;
        positive("SuiteConfig.dynamic_speed_mps[1]", hi)?;
        if hi < lo {
            return Err(ControlError::InvalidArgument {
                name: "SuiteConfig.dynamic_speed_mps",
                reason: format!("[{lo}, {hi}]: the upper speed must be at least the lower"),
            });
        }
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
    let path = nominal_plan(map)?;
    let keep = cfg.moving_radius_m + CROSSING_KEEP_M;
    let track_at =
        |f: f64| track_across(map, &path, f * path.length(), keep, cfg.moving_half_track_m);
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

/// The demonstrator's plan from the centre of the start region to the goal:
/// the nominal path the moving obstacles are placed on.
fn nominal_plan(map: &Map) -> Result<crate::demonstrator::path::Path> {
    let dconf = DemonstratorConfig::default();
    let grid = OccupancyGrid::from_map(map, &dconf.grid)?;
    let c = map.start_centre();
    plan(&grid, [c.x, c.y], map.goal, &dconf.planner)
}

/// The unit normal (left of travel) of `path` at arc length `s`, from the
/// chord over ±[`CROSSING_TANGENT_HALF_BASE_M`].
fn normal_at(path: &crate::demonstrator::path::Path, s: f64) -> [f64; 2] {
    let a = path.point_at((s - CROSSING_TANGENT_HALF_BASE_M).max(0.0));
    let b = path.point_at((s + CROSSING_TANGENT_HALF_BASE_M).min(path.length()));
    let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
    let norm = tx.hypot(ty).max(1e-12);
    [-ty / norm, tx / norm]
}

/// How far from `p` along `sign · n` a circle can go while keeping `keep`
/// from the static geometry, up to `half`: the end of a track.
fn reach_along(map: &Map, p: [f64; 2], n: [f64; 2], sign: f64, keep: f64, half: f64) -> [f64; 2] {
    // Walk out along the normal until the circle would come too close to the geometry.
    let mut d = 0.0;
    let step = CROSSING_REACH_STEP_M;
    while d + step <= half {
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
}

/// The track across `path` at arc length `s`, perpendicular to it, reaching
/// up to `half` each side while keeping `keep` from the static geometry:
/// (right end, left end).
fn track_across(
    map: &Map,
    path: &crate::demonstrator::path::Path,
    s: f64,
    keep: f64,
    half: f64,
) -> ([f64; 2], [f64; 2]) {
    let p = path.point_at(s);
    let n = normal_at(path, s);
    (
        reach_along(map, p, n, -1.0, keep, half),
        reach_along(map, p, n, 1.0, keep, half),
    )
}

/// The closed loop through `points` (`points[0] → … → points[n-1] → points[0]`)
/// started at fraction `u` ∈ [0, 1) of its perimeter: sim2d starts a moving
/// obstacle at its first waypoint.
fn loop_from(points: &[[f64; 2]], u: f64) -> Vec<[f64; 2]> {
    let n = points.len();
    let seg = |i: usize| {
        let (a, b) = (points[i], points[(i + 1) % n]);
        (b[0] - a[0]).hypot(b[1] - a[1])
    };
    let perimeter: f64 = (0..n).map(seg).sum();
    let mut target = u.clamp(0.0, 1.0) * perimeter;
    for i in 0..n {
        let l = seg(i);
        if target <= l || i == n - 1 {
            let t = if l > 0.0 {
                (target / l).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a, b) = (points[i], points[(i + 1) % n]);
            let start = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            // From the start on: the rest of segment i, then round to it.
            let mut out = vec![start];
            out.extend((1..=n).map(|k| points[(i + k) % n]));
            out.dedup_by(|x, y| (x[0] - y[0]).hypot(x[1] - y[1]) < 1e-9);
            if out.len() > 1
                && (out[0][0] - out[out.len() - 1][0]).hypot(out[0][1] - out[out.len() - 1][1])
                    < 1e-9
            {
                out.pop();
            }
            return out;
        }
        target -= l;
    }
    points.to_vec()
}

/// A shuttle between `e0` and `e1` started at `phase` of its loop.
fn shuttle(e0: [f64; 2], e1: [f64; 2], phase: f64, speed: f64, radius: f64) -> MovingObstacle {
    MovingObstacle {
        shape: Shape::Circle([0.0, 0.0, radius]),
        path: loop_from(&[e0, e1], phase),
        speed,
    }
}

/// Room (m) a seeded dynamic case's start keeps from where each moving
/// obstacle begins, beyond the start clearance and the obstacle's radius: a
/// run does not open with a collision no controller could avoid.
const DYNAMIC_START_GAP_M: f64 = 0.3;

/// Fractions of the plan's length within which [`Case::MovingCrossing`]
/// draws its crossing point: past the start region's edge, before the goal.
pub const RANDOM_CROSSING_FRACTIONS: [f64; 2] = [0.3, 0.85];
/// The part of the plan [`Case::MovingHeadOn`] shuttles along (fractions of its length).
pub const HEAD_ON_FRACTIONS: [f64; 2] = [0.4, 0.9];
/// Spacing of the waypoints of the head-on track along the plan (m).
const HEAD_ON_STEP_M: f64 = 0.1;
/// `[lo, hi]` of how far past the end of the plan's closest pass by a
/// static obstacle [`Case::MovingFromBehind`] crosses (m): just round the
/// corner.
pub const FROM_BEHIND_OFFSET_M: [f64; 2] = [0.3, 0.8];

/// Least distance along the plan (m) between the two crossings of
/// [`Case::MovingTwo`]: two obstacles, not one wide one.
const MOVING_TWO_APART_M: f64 = 0.5;

/// Free room (m) a random crossing's track must reach on each side of the
/// plan: half the configured half-track, so the obstacle crosses open floor
/// rather than shuttling inside a gap it would plug (task1's 1.1 m gap
/// under the box leaves 0.35 m a side).
const CROSSING_MIN_SIDE_M: f64 = 0.6;

/// A track crossing the plan at a fraction drawn from `range`, perpendicular
/// to it; redrawn while either side reaches less than
/// [`CROSSING_MIN_SIDE_M`] (a gap it would plug). Returns the ends and the
/// crossing's arc length along the plan.
fn random_crossing(
    map: &Map,
    path: &crate::demonstrator::path::Path,
    range: [f64; 2],
    cfg: &SuiteConfig,
    rng: &mut impl Rng,
) -> Result<([f64; 2], [f64; 2], f64)> {
    let keep = cfg.moving_radius_m + CROSSING_KEEP_M;
    for _ in 0..MAX_DRAWS {
        let f = draw_range(rng, range);
        let s = f * path.length();
        let (e0, e1) = track_across(map, path, s, keep, cfg.moving_half_track_m);
        let p = path.point_at(s);
        let side = |e: [f64; 2]| (e[0] - p[0]).hypot(e[1] - p[1]);
        let min_side = CROSSING_MIN_SIDE_M.min(cfg.moving_half_track_m);
        if side(e0) >= min_side - 1e-9 && side(e1) >= min_side - 1e-9 {
            return Ok((e0, e1, s));
        }
    }
    Err(too_many("moving obstacle track"))
}

/// The moving obstacles of a seeded dynamic case on `map`, drawn from `rng`
/// (docs of [`Case`] and the module).
pub fn dynamic_obstacles(
    map: &Map,
    case: Case,
    cfg: &SuiteConfig,
    rng: &mut impl Rng,
) -> Result<Vec<MovingObstacle>> {
    let path = nominal_plan(map)?;
    let r = cfg.moving_radius_m;
    let speed = |rng: &mut dyn rand::Rng| {
        let u: f64 = rng.random();
        cfg.dynamic_speed_mps[0] + u * (cfg.dynamic_speed_mps[1] - cfg.dynamic_speed_mps[0])
    };
    match case {
        Case::MovingCrossing => {
            let (e0, e1, _) = random_crossing(map, &path, RANDOM_CROSSING_FRACTIONS, cfg, rng)?;
            let v = speed(rng);
            Ok(vec![shuttle(e0, e1, rng.random(), v, r)])
        }
        Case::MovingTwo => {
            // Two crossings from the whole range, at least
            // MOVING_TWO_APART_M apart along the plan.
            let first = random_crossing(map, &path, RANDOM_CROSSING_FRACTIONS, cfg, rng)?;
            let mut second = None;
            for _ in 0..MAX_DRAWS {
                let t = random_crossing(map, &path, RANDOM_CROSSING_FRACTIONS, cfg, rng)?;
                if (t.2 - first.2).abs() >= MOVING_TWO_APART_M {
                    second = Some(t);
                    break;
                }
            }
            let second = second.ok_or_else(|| too_many("second moving obstacle track"))?;
            let mut out = Vec::new();
            for (e0, e1, _) in [first, second] {
                let v = speed(rng);
                out.push(shuttle(e0, e1, rng.random(), v, r));
            }
            Ok(out)
        }
        Case::MovingHeadOn => {
            let [f0, f1] = HEAD_ON_FRACTIONS;
            let (s0, s1) = (f0 * path.length(), f1 * path.length());
            // The far end first: the obstacle starts towards the robot.
            let n = ((s1 - s0) / HEAD_ON_STEP_M).ceil().max(1.0) as usize;
            let forth: Vec<[f64; 2]> = (0..=n)
                .map(|i| path.point_at(s1 - (s1 - s0) * i as f64 / n as f64))
                .collect();
            let mut points = forth.clone();
            points.extend(forth[1..n].iter().rev());
            // Its first 40 % of the loop: somewhere on the way in.
            let phase = 0.4 * rng.random::<f64>();
            let v = speed(rng);
            Ok(vec![MovingObstacle {
                shape: Shape::Circle([0.0, 0.0, r]),
                path: loop_from(&points, phase),
                speed: v,
            }])
        }
        Case::MovingFromBehind => {
            if map.obstacles.is_empty() {
                return Err(ControlError::InvalidArgument {
                    name: "map.obstacles",
                    reason: format!(
                        "map `{}` has no static obstacle to come out from behind: the moving_from_behind case needs one",
                        map.name
                    ),
                });
            }
            // Where the plan passes nearest to a static obstacle (5 cm
            // steps), and where that close pass ends (the last point within
            // 10 cm of the nearest distance): the corner it comes round.
            let near = |p: [f64; 2]| {
                map.obstacles
                    .iter()
                    .map(|o| o.shape.distance(p))
                    .fold(f64::INFINITY, f64::min)
            };
            let steps = (path.length() / 0.05).ceil() as usize;
            let at = |i: usize| (i as f64 * 0.05).min(path.length());
            let d_near = (0..=steps)
                .map(|i| near(path.point_at(at(i))))
                .fold(f64::INFINITY, f64::min);
            let s_exit = (0..=steps)
                .map(at)
                .filter(|&s| near(path.point_at(s)) <= d_near + 0.1)
                .fold(0.0, f64::max);
            let keep = r + CROSSING_KEEP_M;
            let s = (s_exit + draw_range(rng, FROM_BEHIND_OFFSET_M)).min(path.length());
            let p = path.point_at(s);
            let n = normal_at(&path, s);
            // The obstacle's side is where the geometry is nearer along the normal.
            let probe = |sign: f64| near([p[0] + sign * 0.5 * n[0], p[1] + sign * 0.5 * n[1]]);
            let side = if probe(1.0) <= probe(-1.0) { 1.0 } else { -1.0 };
            let hidden = reach_along(map, p, n, side, keep, cfg.moving_half_track_m);
            let open = reach_along(map, p, n, -side, keep, cfg.moving_half_track_m);
            let v = speed(rng);
            // Starts at the hidden end, in its first 30 % of the loop: coming out.
            let phase = 0.3 * rng.random::<f64>();
            Ok(vec![shuttle(hidden, open, phase, v, r)])
        }
        _ => Ok(Vec::new()),
    }
}

/// Prepares run `k` of `case` on `base` (pure: the same arguments give the same setup).
pub fn setup_run(base: &Map, case: Case, k: usize, cfg: &SuiteConfig) -> Result<RunSetup> {
    let seed = run_seed(cfg.seed, case, k);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let clearance = cfg.min_clearance_m;
    let mut map = base.clone();
    let start = match case {
        // A fault case changes the world, not the setup: an in-region start.
        Case::InRegion
        | Case::FaultScanDropout
        | Case::FaultCorruptBeams
        | Case::FaultNoise3x
        | Case::FaultOdomSlip
        | Case::FaultOdomJump
        | Case::FaultLatency
        | Case::FaultWeakWheel => start_in_region(&map, &mut rng, clearance)?,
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
        Case::MovingCrossing | Case::MovingHeadOn | Case::MovingTwo | Case::MovingFromBehind => {
            map.moving = dynamic_obstacles(base, case, cfg, &mut rng)?;
            // A start the obstacles do not begin on top of.
            let gap = clearance + cfg.moving_radius_m + DYNAMIC_START_GAP_M;
            let mut start = None;
            for _ in 0..MAX_DRAWS {
                let s = start_in_region(&map, &mut rng, clearance)?;
                let clear = map.moving.iter().all(|m| {
                    let p = m.path[0];
                    (p[0] - s.x).hypot(p[1] - s.y) >= gap
                });
                if clear {
                    start = Some(s);
                    break;
                }
            }
            start.ok_or_else(|| too_many("start"))?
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
