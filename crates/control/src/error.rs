//! The one error type of the control crate. Messages name the argument or
//! field that is wrong and say how to fix it.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong while planning, following or running an episode.
#[derive(Debug, Error)]
pub enum ControlError {
    /// A parameter is out of range (NaN, negative resolution, ...).
    #[error("invalid {name}: {reason}")]
    InvalidArgument {
        /// The parameter's name, e.g. `GridConfig.resolution`.
        name: &'static str,
        /// What is wrong and what would be valid.
        reason: String,
    },
    /// The start or the goal lies in an obstacle or its inflation band.
    #[error(
        "{which} ({x:.3}, {y:.3}) is {reason}: move it at least {needed:.3} m away from obstacles and walls, or lower the inflation margin"
    )]
    Blocked {
        /// "start" or "goal".
        which: &'static str,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// Why it is blocked (inside an obstacle, inside the inflation band, outside the map).
        reason: &'static str,
        /// The clearance needed (robot radius + margin, m).
        needed: f64,
    },
    /// A* exhausted the free space without reaching the goal.
    #[error(
        "no collision-free path from ({sx:.3}, {sy:.3}) to ({gx:.3}, {gy:.3}) on the inflated grid: the gaps are narrower than 2 x (robot radius + margin); lower the margin or the grid resolution"
    )]
    NoPath {
        /// Start x (m).
        sx: f64,
        /// Start y (m).
        sy: f64,
        /// Goal x (m).
        gx: f64,
        /// Goal y (m).
        gy: f64,
    },
    /// The controller was asked for a command before `reset`.
    #[error(
        "controller `{0}` was not reset: call its reset before its first command (run_episode does)"
    )]
    NotReset(String),
    /// A controller returned a NaN or infinite command in an episode: a bug
    /// of that controller, caught before the command reaches the world.
    #[error(
        "controller `{controller}` returned a non-finite command (v = {v}, ω = {omega}) at t = {t_s:.2} s: commands must be finite; the controller is broken on this input (a NaN in its computation, e.g. from a NaN range of the scan)"
    )]
    NonFiniteCommand {
        /// The controller's name.
        controller: String,
        /// Simulated time of the step (s).
        t_s: f64,
        /// The forward speed it returned.
        v: f64,
        /// The yaw rate it returned.
        omega: f64,
    },
    /// An error from the simulator.
    #[error(transparent)]
    Sim(#[from] sim2d::SimError),
    /// A file could not be written or read (the path and the system's reason).
    #[error(transparent)]
    File(#[from] base::file::FileError),
    /// An error from the mixture-model math (EM, selection, GMR, the tracking solve).
    #[error(transparent)]
    Gmm(#[from] gmm_core::GmmError),
    /// The recorded demonstrations cannot be used for training.
    #[error("demonstrations {}: {reason}", path.display())]
    Dataset {
        /// The folder or file at fault.
        path: PathBuf,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A policy model file is missing, corrupt, of another version, or for another map.
    #[error("policy model {}: {reason}", path.display())]
    Model {
        /// The file (or source name, e.g. `<string>`) at fault.
        path: PathBuf,
        /// What is wrong and how to fix it.
        reason: String,
    },
}

/// Result alias of the control crate.
pub type Result<T> = std::result::Result<T, ControlError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidArgument {
            name,
            reason: format!("{value} must be a finite number > 0"),
        })
    }
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidArgument {
            name,
            reason: format!("{value} must be a finite number >= 0"),
        })
    }
}
