//! Shared helpers of the recording tests: a small map and synthetic frames
//! (no World needed).

#![allow(dead_code)]

use sim2d::map::{Map, MovingObstacle, Obstacle, Shape, StartRegion};
use sim2d::record::Frame;
use sim2d::{LaserScan, Odometry, Pose2, Twist};

/// A 7.5 m × 5 m map with one of each shape and a moving obstacle.
pub fn test_map() -> Map {
    Map {
        name: "record-test".to_string(),
        size: [7.5, 5.0],
        obstacles: vec![
            Obstacle {
                shape: Shape::Box([3.5, 1.1, 4.1, 5.0]),
            },
            Obstacle {
                shape: Shape::Circle([2.0, 1.0, 0.3]),
            },
            Obstacle {
                shape: Shape::Polygon(vec![[5.0, 1.0], [6.0, 1.0], [5.5, 2.0]]),
            },
        ],
        goal: [6.5, 1.0],
        start: StartRegion {
            x: [0.5, 1.5],
            y: [0.5, 4.5],
            theta: [-0.5, 0.5],
        },
        moving: vec![MovingObstacle {
            shape: Shape::Circle([0.0, 0.0, 0.2]),
            path: vec![[1.0, 2.5], [3.0, 2.5]],
            speed: 0.3,
        }],
    }
}

pub const BEAMS: usize = 64;

/// `n` frames at 20 Hz with a scan refreshed every other frame, +∞ ranges
/// in every scan, no closest point on every third frame, headings past π,
/// and a rising contact count.
pub fn frames(n: usize) -> Vec<Frame> {
    let dt = 0.05;
    let mut out = Vec::with_capacity(n);
    let mut scan = LaserScan::default();
    let mut t = 0.0;
    for k in 0..n {
        let theta = 0.2 * k as f64 - 1.0;
        if k % 2 == 0 {
            let angle_min = -0.497;
            let angle_increment = 0.994 / (BEAMS - 1) as f64;
            scan = LaserScan {
                stamp: t,
                angle_min,
                angle_max: angle_min + (BEAMS - 1) as f64 * angle_increment,
                angle_increment,
                range_min: 0.45,
                range_max: 4.0,
                ranges: (0..BEAMS)
                    .map(|i| {
                        if (i + k) % 5 == 0 {
                            f64::INFINITY
                        } else {
                            0.5 + 0.01 * i as f64 + 0.001 * k as f64
                        }
                    })
                    .collect(),
            };
        }
        let pose = Pose2 {
            x: 1.0 + 0.03 * k as f64,
            y: 2.0 - 0.01 * k as f64,
            theta,
        };
        out.push(Frame {
            t,
            pose,
            odom: Odometry {
                pose: Pose2 {
                    x: pose.x + 1e-3,
                    y: pose.y,
                    theta: theta + 1e-4 * k as f64,
                },
                twist: Twist {
                    v: 0.6,
                    omega: 0.2 / dt,
                },
            },
            scan: scan.clone(),
            cmd: Twist {
                v: 0.7 - 0.001 * k as f64,
                omega: -0.3,
            },
            closest_point: if k % 3 == 0 {
                None
            } else {
                Some([pose.x + 0.8, pose.y - 0.1])
            },
            goal: [6.5, 1.0],
            contact_count: (k / 4) as u64,
        });
        t += dt;
    }
    out
}
