//! What drives the robot, laid out as the pipeline's stages:
//!
//! - [`demonstrator`]: the demonstrator, a small navigation stack (costmap,
//!   A*, pure pursuit) that drives the demonstrations;
//! - [`controller`]: what a controller may see: the sensor-side view for
//!   every controller, the map only for one that declares it needs it;
//! - [`episode`]: closed-loop runs of a [`controller::Controller`];
//! - [`sanitise`]: the sensor-side boundary: each scan sanitised once
//!   (impossible ranges and a faulty scan's phantom returns made invalid)
//!   before any controller sees it;
//! - [`learn`]: recorded runs → dataset → one GMM per variable → the model file;
//! - [`policy`]: the learned controllers;
//! - [`baselines`]: the classical map-aware baselines (DWA, potential field);
//! - [`localise`]: scan-matched odometry, a pose that does not drift, from
//!   the scan and odometry alone, for the policies without a map;
//! - [`perception`]: obstacle memory, clusters and tracks from the scan and
//!   odometry, for local planners;
//! - [`safety`]: a safety layer that wraps any controller and changes its
//!   command minimally to keep a predicted clearance;
//! - [`eval`]: the generalisation suite's cases and runs, the paper's tracking
//!   experiment, `report.json`;
//! - [`figures`]: the paper's figures (drawing behind the `figures` feature);
//! - [`jobs`]: `demo`, `train` and `track` as library functions, which the
//!   binaries and the tests call.
//!
//! `ARCHITECTURE.md` at the repository root draws the data flow.

pub mod baselines;
pub mod controller;
pub mod demonstrator;
pub mod episode;
pub mod error;
pub mod eval;
pub mod exact_math;
pub mod figures;
pub mod jobs;
pub mod learn;
pub mod localise;
pub mod perception;
pub mod policy;
pub mod safety;
pub mod sampling;
pub mod sanitise;

pub use error::{ControlError, Result};
