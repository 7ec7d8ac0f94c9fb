//! Running the suite: one seeded run of a controller ([`run_one`]) and a whole
//! case over rayon ([`run_case`]), collected in run order so that results do
//! not depend on the thread count.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim2d::Twist;
use sim2d::map::Map;
use sim2d::record::{RecordOptions, Recorder};
use sim2d::world::{World, WorldConfig};

use super::cases::{Case, RunSetup, SuiteConfig, setup_run};
use crate::controller::Controller;
use crate::episode::{EpisodeLimits, Outcome, run_episode};
use crate::error::{ControlError, Result};

/// What a run measured, as `report.json` lists it per run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Success: within the goal tolerance, no contact, within the time limit.
    pub success: bool,
    /// Contacts during the run.
    pub collisions: u64,
    /// Minimum robot-surface clearance (m).
    pub min_clearance_m: f64,
    /// Ground-truth path length (m).
    pub path_length_m: f64,
    /// Duration (s).
    pub time_s: f64,
    /// Distance from the goal at the end (m).
    pub final_goal_distance_m: f64,
}

/// What one run gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// The run's setup (map, start, seed).
    pub setup: RunSetup,
    /// The controller's name.
    pub controller: String,
    /// `None` when the controller refused the run (e.g. the demonstrator found
    /// no path); then `error` says why.
    pub outcome: Option<Outcome>,
    /// Why the run did not take place.
    pub error: Option<String>,
    /// What the run measured.
    #[serde(flatten)]
    pub metrics: RunMetrics,
    /// Ground-truth path, for figures.
    pub path: Vec<[f64; 2]>,
    /// Commands issued.
    pub cmds: Vec<Twist>,
    /// The MCAP file of the run, when recorded.
    pub file: Option<String>,
}

/// Where and how runs are recorded.
#[derive(Debug, Clone)]
pub struct RecordTo {
    /// Folder of the MCAP files.
    pub dir: std::path::PathBuf,
}

/// Runs one setup with a fresh controller from `make`; records to
/// `record/<case>/<controller>_<k>.mcap` when asked.
pub fn run_one(
    setup: RunSetup,
    make: &(dyn Fn() -> Result<Box<dyn Controller>> + Sync),
    world_config: &WorldConfig,
    limits: EpisodeLimits,
    record: Option<&RecordTo>,
) -> Result<RunResult> {
    let mut controller = make()?;
    let name = controller.name().to_string();
    // A fault case's faults on top of the suite's world (idempotent).
    let world_config = &setup.case.world_config(world_config);
    let mut world = World::new(&setup.map, *world_config)?;
    let mut recorder = None;
    let mut file = None;
    if let Some(rec) = record {
        let rel = format!("{}/{}_{:03}.mcap", setup.case.name(), name, setup.index);
        let path = rec.dir.join(&rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|e| ControlError::InvalidArgument {
                name: "output folder",
                reason: format!("cannot create {}: {e}", parent.display()),
            })?;
        }
        let mut metadata = std::collections::BTreeMap::new();
        metadata.insert("map".to_string(), setup.map.name.clone());
        metadata.insert("case".to_string(), setup.case.name().to_string());
        metadata.insert("run".to_string(), setup.index.to_string());
        metadata.insert("run_seed".to_string(), setup.seed.to_string());
        metadata.insert("controller".to_string(), name.clone());
        let s = setup.start;
        metadata.insert(
            "start".to_string(),
            format!("[{}, {}, {}]", s.x, s.y, s.theta),
        );
        let options = RecordOptions {
            metadata,
            sensor_offset: world_config.sensor.mount_offset,
        };
        recorder = Some(Recorder::create_with(&path, &setup.map, options)?);
        file = Some(rel);
    }
    let ep = run_episode(
        &mut world,
        controller.as_mut(),
        setup.start,
        setup.seed,
        limits,
        recorder.as_mut(),
    );
    let ep = match ep {
        Ok(ep) => {
            if let Some(r) = recorder {
                r.finish()?;
            }
            ep
        }
        Err(e @ (ControlError::Blocked { .. } | ControlError::NoPath { .. })) => {
            // Dropping an unfinished recorder removes its partial file.
            drop(recorder);
            let start_clearance = setup
                .map
                .distance_to_obstacles([setup.start.x, setup.start.y])
                - world_config.robot.radius;
            return Ok(RunResult {
                setup,
                controller: name,
                outcome: None,
                error: Some(e.to_string()),
                metrics: RunMetrics {
                    success: false,
                    collisions: 0,
                    min_clearance_m: start_clearance,
                    path_length_m: 0.0,
                    time_s: 0.0,
                    final_goal_distance_m: 0.0,
                },
                path: Vec::new(),
                cmds: Vec::new(),
                file: None,
            });
        }
        Err(e) => return Err(e),
    };
    Ok(RunResult {
        metrics: RunMetrics {
            success: ep.outcome == Outcome::Reached,
            collisions: ep.collisions,
            min_clearance_m: ep.min_clearance_m,
            path_length_m: ep.path_length_m,
            time_s: ep.time_s,
            final_goal_distance_m: ep.final_goal_distance_m,
        },
        controller: name,
        outcome: Some(ep.outcome),
        error: None,
        path: ep.poses.iter().map(|p| [p.x, p.y]).collect(),
        cmds: ep.cmds,
        file,
        setup,
    })
}

/// Runs `cfg.runs` runs of `case` with controllers from `make`, in parallel,
/// results in run order; `progress` is called once per finished run.
pub fn run_case(
    base: &Map,
    case: Case,
    cfg: &SuiteConfig,
    make: &(dyn Fn() -> Result<Box<dyn Controller>> + Sync),
    world_config: &WorldConfig,
    record: Option<&RecordTo>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunResult>> {
    run_case_range(
        base,
        case,
        cfg,
        0..cfg.runs,
        make,
        world_config,
        record,
        progress,
    )
}

/// Runs `runs` (a sub-range of `0..cfg.runs`) of `case`, as [`run_case`]
/// runs them: run `k` is the same run whichever batch it is in, since its
/// setup and seed depend only on `cfg.seed`, `case` and `k`. What the
/// Python `gmrnav.scale` sends to a worker as one batch.
///
/// # Errors
/// An invalid `cfg`, a range that is empty-reversed or reaches past
/// `cfg.runs`, and any run's error.
#[allow(clippy::too_many_arguments)]
pub fn run_case_range(
    base: &Map,
    case: Case,
    cfg: &SuiteConfig,
    runs: std::ops::Range<usize>,
    make: &(dyn Fn() -> Result<Box<dyn Controller>> + Sync),
    world_config: &WorldConfig,
    record: Option<&RecordTo>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunResult>> {
    cfg.validate()?;
    if runs.start > runs.end || runs.end > cfg.runs {
        return Err(ControlError::InvalidArgument {
            name: "runs",
            reason: format!(
                "[{}, {}) is not a range of the suite's runs [0, {}): give 0 <= start <= end <= runs",
                runs.start, runs.end, cfg.runs
            ),
        });
    }
    runs.into_par_iter()
        .map(|k| {
            let setup = setup_run(base, case, k, cfg)?;
            let r = run_one(setup, make, world_config, cfg.limits, record);
            progress();
            r
        })
        .collect()
}
