//! What one control step records: [`Frame`], and the paper's variables
//! derived from it ([`PaperVariables`], the `/paper` channel).

use crate::record::schema::{PaperVariablesMsg, Vector2};
use crate::types::{LaserScan, Observation, Odometry, Pose2, Twist};

/// One recorded control step.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time (s since reset); non-decreasing along a run.
    pub t: f64,
    /// Ground-truth pose.
    pub pose: Pose2,
    /// Odometry.
    pub odom: Odometry,
    /// The latest scan. It is written to `/scan` only when its stamp differs
    /// from the previous frame's; a scan whose content changes without a new
    /// stamp is an error.
    pub scan: LaserScan,
    /// The command sent at this observation (applied over the next
    /// control period).
    pub cmd: Twist,
    /// Closest point seen by the sensor, world frame; `None` when nothing is in range.
    pub closest_point: Option<[f64; 2]>,
    /// The goal `[x, y]` (m); constant along a run.
    pub goal: [f64; 2],
    /// Contacts started since reset.
    pub contact_count: u64,
}

impl Frame {
    /// The frame of an observation, the command sent at it (the one about
    /// to be applied by the next `World::step`) and the goal.
    pub fn from_observation(obs: &Observation, cmd: Twist, goal: [f64; 2]) -> Frame {
        Frame {
            t: obs.t,
            pose: obs.pose,
            odom: obs.odom,
            scan: obs.scan.clone(),
            cmd,
            closest_point: obs.closest_point,
            goal,
            contact_count: obs.contact_count,
        }
    }

    /// The paper's variables at this frame (what `/paper` holds).
    pub fn paper_variables(&self) -> PaperVariables {
        let p = self.odom.pose;
        let d_ro = match self.closest_point {
            Some(c) => {
                // The sensor measures the offset in the body frame; the robot
                // puts it in the world with its own (odometry) heading. With
                // exact odometry this is exactly c − position.
                let dx = c[0] - self.pose.x;
                let dy = c[1] - self.pose.y;
                let err = p.theta - self.pose.theta;
                if err == 0.0 {
                    [dx, dy]
                } else {
                    let (s, co) = err.sin_cos();
                    [co * dx - s * dy, s * dx + co * dy]
                }
            }
            // Nothing within range: the farthest the sensor can vouch for,
            // straight ahead (range_max along the odometry heading).
            None => {
                let r = self.scan.range_max;
                [r * p.theta.cos(), r * p.theta.sin()]
            }
        };
        PaperVariables {
            t: self.t,
            x: p.x,
            y: p.y,
            theta: p.theta,
            has_obstacle: self.closest_point.is_some(),
            d_ro,
            d_rg: [self.goal[0] - p.x, self.goal[1] - p.y],
        }
    }
}

/// The variables of Zhang et al. 2016 at one frame, as written on `/paper`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperVariables {
    /// Simulated time (s).
    pub t: f64,
    /// Odometry x (m).
    pub x: f64,
    /// Odometry y (m).
    pub y: f64,
    /// Odometry heading θ (rad).
    pub theta: f64,
    /// Whether the sensor saw anything within range.
    pub has_obstacle: bool,
    /// d_ro: robot → closest seen point in the world frame (m), the
    /// body-frame measurement rotated by the odometry heading. When nothing
    /// is in range (`has_obstacle == false`) it is `range_max` straight
    /// ahead: `range_max · (cos θ, sin θ)`.
    pub d_ro: [f64; 2],
    /// d_rg = goal − (x, y) (m).
    pub d_rg: [f64; 2],
}

impl From<&PaperVariables> for PaperVariablesMsg {
    fn from(p: &PaperVariables) -> Self {
        PaperVariablesMsg {
            t: p.t,
            x: p.x,
            y: p.y,
            theta: p.theta,
            has_obstacle: p.has_obstacle,
            d_ro: Some(Vector2 {
                x: p.d_ro[0],
                y: p.d_ro[1],
            }),
            d_rg: Some(Vector2 {
                x: p.d_rg[0],
                y: p.d_rg[1],
            }),
        }
    }
}
