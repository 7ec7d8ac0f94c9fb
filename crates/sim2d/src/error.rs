//! The one error type of sim2d. Messages name the field or argument that is
//! wrong and say how to fix it.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong in sim2d.
#[derive(Debug, Error)]
pub enum SimError {
    /// A map file is invalid; `field` is a JSON path such as `obstacles[2].circle`.
    #[error("map {source_name}: field `{field}`: {reason}")]
    Map {
        /// The file path or map name.
        source_name: String,
        /// Which field is wrong.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A command or parameter is invalid (NaN velocity, negative dt, ...).
    #[error("invalid {name}: {reason}")]
    InvalidArgument {
        /// The argument's name.
        name: &'static str,
        /// What is wrong and what would be valid.
        reason: String,
    },
    /// A recording could not be written or read.
    #[error("recording {}: {reason}", path.display())]
    Recording {
        /// The file's path (or the source name given for bytes).
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Filesystem error, with the path involved.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Result alias of sim2d.
pub type Result<T> = std::result::Result<T, SimError>;
