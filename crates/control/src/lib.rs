//! What drives the robot: the demonstrator (grid planner and path follower),
//! the GMR tracking policy, closed-loop runs and their evaluation.
//!
//! - [`grid`], [`planner`], [`path`], [`follower`], [`demonstrator`]: the
//!   demonstrator, a small navigation stack (costmap, A*, pure pursuit).
//! - [`episode`]: the [`episode::Controller`] trait and closed-loop runs.

pub mod demonstrator;
pub mod episode;
pub mod error;
pub mod follower;
pub mod geometry;
pub mod grid;
pub mod path;
pub mod planner;

pub use error::{ControlError, Result};
pub mod dataset;
pub mod policy;
pub mod policy_model;
pub mod training;
