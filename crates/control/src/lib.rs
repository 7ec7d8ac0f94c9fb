//! What drives the robot: the demonstrator (grid planner and path follower),
//! the GMR tracking policy, closed-loop runs and their evaluation.

pub mod error;
pub mod follower;
pub mod geometry;
pub mod grid;
pub mod path;
pub mod planner;

pub use error::{ControlError, Result};
