//! What drives the robot: the demonstrator (grid planner and path follower),
//! the GMR tracking policy, closed-loop runs and their evaluation.
//!
//! - [`grid`], [`planner`], [`path`], [`follower`], [`demonstrator`]: the
//!   demonstrator, a small navigation stack (costmap, A*, pure pursuit).
//! - [`episode`]: the [`episode::Controller`] trait and closed-loop runs.
//! - [`dataset`], [`training`], [`policy_model`], [`policy`]: preprocessing,
//!   GMM training, the model bundle and the GMR tracking policy.
//! - [`eval`], [`tracking_experiment`], [`report`], [`figures`], [`track_job`]:
//!   the generalisation suite, the paper's tracking experiment, `report.json`,
//!   the figures and the `track` job.
//! - [`cli`], [`staging`]: what the binaries share (exit codes, `--map`) and
//!   output folders replaced whole.

pub mod cli;
pub mod dataset;
pub mod demonstrator;
pub mod episode;
pub mod error;
pub mod eval;
pub mod figures;
pub mod follower;
pub mod geometry;
pub mod grid;
pub mod path;
pub mod planner;
pub mod policy;
pub mod policy_model;
pub mod reference;
pub mod report;
pub mod staging;
pub mod track_job;
pub mod tracking_experiment;
pub mod training;

pub use error::{ControlError, Result};
