//! Plain data exchanged with the world: poses, twists, scans, observations.

use serde::{Deserialize, Serialize};

/// A planar pose in the world frame: position (m) and heading θ (rad, CCW from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
}

/// A differential-drive twist in the body frame: forward speed v (m/s) and
/// yaw rate ω (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Forward speed (m/s).
    pub v: f64,
    /// Yaw rate (rad/s, CCW positive).
    pub omega: f64,
}

/// Odometry: the pose and twist integrated from the wheel motion.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Integrated pose in the odometry frame (= world frame at reset).
    pub pose: Pose2,
    /// Measured body twist.
    pub twist: Twist,
}

/// A range scan with ROS `sensor_msgs/LaserScan` conventions:
/// `ranges[i]` is at `angle_min + i * angle_increment` in the sensor frame
/// (0 = forward, CCW positive); `+∞` means no return within `range_max`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScan {
    /// Time of the scan (s since reset).
    pub stamp: f64,
    /// Angle of the first beam (rad).
    pub angle_min: f64,
    /// Angle of the last beam (rad).
    pub angle_max: f64,
    /// Angle between beams (rad).
    pub angle_increment: f64,
    /// Minimum valid range (m).
    pub range_min: f64,
    /// Maximum valid range (m).
    pub range_max: f64,
    /// Ranges (m).
    pub ranges: Vec<f64>,
}

/// What the world reports after a step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observation {
    /// Simulated time (s since reset).
    pub t: f64,
    /// Ground-truth pose.
    pub pose: Pose2,
    /// Odometry.
    pub odom: Odometry,
    /// The latest scan (refreshed at the sensor rate).
    pub scan: LaserScan,
    /// Closest point seen by the sensor, in the world frame (the paper's
    /// d_ro is `closest_point - position`); `None` when nothing is in range.
    pub closest_point: Option<[f64; 2]>,
    /// Whether the robot touched anything during this step.
    pub collided: bool,
    /// Contacts started since reset.
    pub contact_count: u64,
}
