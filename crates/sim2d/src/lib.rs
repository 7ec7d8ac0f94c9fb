//! A deterministic 2D world for a differential-drive robot.
//!
//! Maps are data files ([`map`]); the robot is a Rapier rigid body driven
//! by (v, ω) ([`robot`], [`world`]); a fan of rays gives a ROS-style
//! `LaserScan` ([`sensor`]); odometry integrates the wheel motion the physics
//! produced ([`odometry`]); moving obstacles follow closed paths
//! ([`moving`]); runs are recorded to MCAP with Foxglove schemas and read
//! back as arrays ([`record`], [`read`]).
//!
//! Frames follow ROS REP 103: x right, y up, angles counter-clockwise in
//! radians, the robot's x axis forward. Units are SI.

mod caster;
pub mod error;
pub mod fault;
pub mod map;
pub mod moving;
pub mod odometry;
pub mod read;
pub mod record;
pub mod robot;
pub mod sensor;
pub mod types;
pub mod world;

pub use error::SimError;
pub use fault::FaultConfig;
pub use map::Map;
pub use types::{LaserScan, Observation, Odometry, Pose2, Twist};
