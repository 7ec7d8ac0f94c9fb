//! An artificial potential field (Khatib 1986, "Real-time obstacle avoidance
//! for manipulators and mobile robots"); `apf` in reports.
//!
//! # The field
//! The robot, a point `p` (odometry), moves down the gradient of an
//! attractive plus a repulsive potential; the force is their negative
//! gradient, `F = F_att + F_rep`:
//!
//! - **Attraction**, to the *carrot*: the global path's point `lookahead`
//!   (0.6 m) of arc length past the robot's progress (the goal at the end).
//!   A conic potential `U_att = k_att·|c − p|`, so `F_att = k_att·(c − p)/|c − p|`,
//!   of constant magnitude `k_att` = 1. **Why the carrot and not the goal**:
//!   attraction to the goal alone pulls the robot straight at the box that
//!   stands between task1's start region and the goal, where the repulsion
//!   balances it — the classic local minimum of a potential field. The
//!   carrot on a path planned round the box moves round it with the robot.
//! - **Repulsion**, from every remembered return `o` (the perception's
//!   memory, 2.5 s, and the `−∞` rays of the current scan; see
//!   [`super::Surroundings`]) whose surface clearance `d = |p − o| − R` (R
//!   the robot's radius) is within the influence distance `ρ₀` (0.5 m):
//!   `U_rep = ½·k_rep·w·(1/d − 1/ρ₀)²`, so
//!   `F_rep = Σ k_rep·w·(1/d − 1/ρ₀)/d² · (p − o)/|p − o|`, with `d` floored
//!   at `min_clearance` (1 cm). The weight `w` is the memory's cell side
//!   (3 cm): the returns of a wall are one every 3 cm along it, so the sum is
//!   a line integral over the wall and a wall pushes as hard whatever the
//!   density of its returns. `k_rep` = 0.02 puts the balance with the
//!   attraction (|F_rep| = 1 straight at a wall) at about 15 cm of clearance.
//!
//! Moving obstacles are repelled where their returns are, as any return:
//! the field has no prediction (that is [`super::dwa`]'s part).
//!
//! # From force to command
//! With `e` the angle from the heading to `F`:
//! `ω = clamp(k_ω·e, ±ω_max)` (k_ω = 2.5 /s), and
//! `v = v_cruise · max(0, cos e) · min(1, |F|/k_att)` (v_cruise = 0.5 m/s,
//! the demonstrator's), 0 while `|e|` > `turn_in_place` (1.2 rad): a
//! differential drive cannot move sideways, so it turns first; the
//! `|F|/k_att` factor slows the robot where the repulsion cancels the pull.
//! Near the goal `v ≤ √(2·decel·d_goal)` (decel = 0.5 m/s²), and within
//! `goal_tolerance` (6 cm, by odometry) the command is (0, 0). The robot's
//! base applies its acceleration limits.
//!
//! Its weakness is the field's: where attraction and repulsion cancel (a
//! gap narrower than the influence on both sides, an obstacle straight on
//! the path) the robot stops, and nothing gets it out.

use sim2d::map::Map;
use sim2d::world::WorldConfig;
use sim2d::{Pose2, Twist};

use super::{GlobalPlanner, Route, finite_or, perception_config, too_close_points};
use crate::controller::SensorView;
use crate::demonstrator::DemonstratorConfig;
use crate::demonstrator::grid::GridConfig;
use crate::demonstrator::planner::PlannerConfig;
use crate::error::{ControlError, Result, non_negative, positive};
use crate::perception::Perception;

/// Parameters of the [`Apf`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApfConfig {
    /// Carrot: arc length past the progress (m); default 0.6.
    pub lookahead: f64,
    /// Magnitude k_att of the attraction; default 1.
    pub attraction: f64,
    /// Gain k_rep of the repulsion (m²); default 0.02.
    pub repulsion: f64,
    /// Weight w of one return (m): the memory's cell side; default 0.03.
    pub point_weight: f64,
    /// Influence distance ρ₀ of the repulsion (m of surface clearance); default 0.5.
    pub influence: f64,
    /// Floor of the clearance in the repulsion (m); default 0.01.
    pub min_clearance: f64,
    /// Cruise speed (m/s); default 0.5.
    pub cruise_v: f64,
    /// Yaw-rate gain k_ω (1/s); default 2.5.
    pub heading_gain: f64,
    /// Heading error above which the robot turns in place (rad); default 1.2.
    pub turn_in_place: f64,
    /// Deceleration of the approach to the goal (m/s²); default 0.5.
    pub decel: f64,
    /// Goal tolerance by odometry (m); default 0.06.
    pub goal_tolerance: f64,
    /// Distance from the goal beyond which an arrived robot drives again (m); default 0.15.
    pub rearm_radius: f64,
    /// The global planner's costmap (the demonstrator's).
    pub grid: GridConfig,
    /// The global planner (the demonstrator's).
    pub planner: PlannerConfig,
}

impl Default for ApfConfig {
    fn default() -> Self {
        Self::for_world(&WorldConfig::default())
    }
}

impl ApfConfig {
    /// The defaults, with the demonstrator's costmap for `world`'s robot.
    pub fn for_world(world: &WorldConfig) -> Self {
        let dem = DemonstratorConfig::for_world(world);
        Self {
            lookahead: 0.6,
            attraction: 1.0,
            repulsion: 0.02,
            point_weight: 0.03,
            influence: 0.5,
            min_clearance: 0.01,
            cruise_v: 0.5,
            heading_gain: 2.5,
            turn_in_place: 1.2,
            decel: 0.5,
            goal_tolerance: 0.06,
            rearm_radius: 0.15,
            grid: dem.grid,
            planner: dem.planner,
        }
    }

    /// Checks every field, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        positive("ApfConfig.lookahead", self.lookahead)?;
        positive("ApfConfig.attraction", self.attraction)?;
        non_negative("ApfConfig.repulsion", self.repulsion)?;
        positive("ApfConfig.point_weight", self.point_weight)?;
        positive("ApfConfig.influence", self.influence)?;
        positive("ApfConfig.min_clearance", self.min_clearance)?;
        positive("ApfConfig.cruise_v", self.cruise_v)?;
        positive("ApfConfig.heading_gain", self.heading_gain)?;
        positive("ApfConfig.turn_in_place", self.turn_in_place)?;
        positive("ApfConfig.decel", self.decel)?;
        positive("ApfConfig.goal_tolerance", self.goal_tolerance)?;
        if self.rearm_radius.is_nan() || self.rearm_radius < self.goal_tolerance {
            return Err(ControlError::InvalidArgument {
                name: "ApfConfig.rearm_radius",
                reason: format!(
                    "{} must be at least goal_tolerance ({})",
                    self.rearm_radius, self.goal_tolerance
                ),
            });
        }
        self.grid.validate()?;
        self.planner.validate()
    }
}

/// The two parts of the force at a point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// F_att.
    pub attraction: [f64; 2],
    /// F_rep.
    pub repulsion: [f64; 2],
}

impl Force {
    /// F_att + F_rep.
    pub fn total(&self) -> [f64; 2] {
        [
            self.attraction[0] + self.repulsion[0],
            self.attraction[1] + self.repulsion[1],
        ]
    }
}

/// The force of the module docs at `p` for a robot of `radius`, pulled to
/// `carrot`, pushed by `obstacles`. Non-finite obstacle points are skipped;
/// the result is finite for finite `p` and `carrot`.
pub fn force(
    cfg: &ApfConfig,
    radius: f64,
    p: [f64; 2],
    carrot: [f64; 2],
    obstacles: impl IntoIterator<Item = [f64; 2]>,
) -> Force {
    let (dx, dy) = (carrot[0] - p[0], carrot[1] - p[1]);
    let d = dx.hypot(dy);
    let attraction = if d > 1e-9 && d.is_finite() {
        [cfg.attraction * dx / d, cfg.attraction * dy / d]
    } else {
        [0.0, 0.0]
    };
    let mut rep = [0.0, 0.0];
    let reach = radius + cfg.influence;
    for o in obstacles {
        let (ox, oy) = (p[0] - o[0], p[1] - o[1]);
        let r2 = ox * ox + oy * oy;
        if r2.is_nan() || r2 >= reach * reach || r2 < 1e-18 {
            continue;
        }
        let r = r2.sqrt();
        let d = (r - radius).max(cfg.min_clearance);
        let m = cfg.repulsion * cfg.point_weight * (1.0 / d - 1.0 / cfg.influence) / (d * d);
        rep[0] += m * ox / r;
        rep[1] += m * oy / r;
    }
    Force {
        attraction,
        repulsion: rep,
    }
}

/// The potential-field controller (see the module docs).
#[derive(Debug, Clone)]
pub struct Apf {
    config: ApfConfig,
    global: GlobalPlanner,
    route: Option<Route>,
    perception: Perception,
    arrived: bool,
    last_force: Force,
}

impl Apf {
    /// An APF with validated parameters.
    pub fn new(config: ApfConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            global: GlobalPlanner::new(config.grid, config.planner)?,
            route: None,
            perception: Perception::new(perception_config())?,
            arrived: false,
            last_force: Force::default(),
        })
    }

    /// Its parameters.
    pub fn config(&self) -> &ApfConfig {
        &self.config
    }

    /// The route (after a reset).
    pub fn route(&self) -> Option<&Route> {
        self.route.as_ref()
    }

    /// The force of the last step.
    pub fn last_force(&self) -> Force {
        self.last_force
    }

    fn start(&mut self, map: &Map, view: &SensorView<'_>) -> Result<()> {
        let p = view.odom.pose;
        self.route = Some(self.global.route(map, [p.x, p.y], view.goal)?);
        self.perception.reset();
        self.arrived = false;
        self.last_force = Force::default();
        Ok(())
    }

    fn step(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        let cfg = self.config;
        let route = self
            .route
            .as_mut()
            .ok_or_else(|| ControlError::NotReset("apf".into()))?;
        self.perception.update(view)?;
        let pose: Pose2 = view.odom.pose;
        let p = [pose.x, pose.y];
        route.advance(p);
        let goal = view.goal;
        let d_goal = (goal[0] - p[0]).hypot(goal[1] - p[1]);
        if self.arrived && d_goal <= cfg.rearm_radius {
            return Ok(Twist::default());
        }
        self.arrived = d_goal <= cfg.goal_tolerance;
        if self.arrived {
            return Ok(Twist::default());
        }
        let body = view.spec.body;
        let carrot = route.ahead(cfg.lookahead);
        let returns = self.perception.memory().points().iter().map(|m| m.p);
        let close = too_close_points(view.scan, pose, view.spec.sensor.mount_offset, body.radius);
        let f = force(&cfg, body.radius, p, carrot, returns.chain(close));
        self.last_force = f;
        let [fx, fy] = f.total();
        let mag = fx.hypot(fy);
        if !(mag > 1e-9 && mag.is_finite()) {
            return Ok(Twist::default());
        }
        let e = base::angle::wrap_angle(fy.atan2(fx) - finite_or(pose.theta, 0.0));
        let omega = (cfg.heading_gain * e).clamp(-body.max_omega, body.max_omega);
        let mut v = if e.abs() > cfg.turn_in_place {
            0.0
        } else {
            cfg.cruise_v * e.cos().max(0.0) * (mag / cfg.attraction).min(1.0)
        };
        v = v
            .min((2.0 * cfg.decel * d_goal).sqrt())
            .min(body.max_v)
            .max(0.0);
        Ok(Twist {
            v: finite_or(v, 0.0),
            omega: finite_or(omega, 0.0),
        })
    }
}

map_aware_on_odometry!(Apf, "apf");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_support::{odom, room, scan_of, spec};
    use crate::controller::{Localisation, MapAwareController};

    /// The gradient by hand: attraction a unit vector to the carrot; one
    /// return straight left at 0.3 m from the centre pushes straight right
    /// with k_rep·w·(1/d − 1/ρ₀)/d², d = 0.3 − R.
    #[test]
    fn force_is_the_hand_computed_gradient() {
        let cfg = ApfConfig::default();
        let r = 0.177;
        let f = force(&cfg, r, [1.0, 1.0], [4.0, 5.0], []);
        assert!((f.attraction[0] - 0.6).abs() < 1e-12 && (f.attraction[1] - 0.8).abs() < 1e-12);
        assert_eq!(f.repulsion, [0.0, 0.0]);
        let f = force(&cfg, r, [0.0, 0.0], [1.0, 0.0], [[0.0, 0.3]]);
        let d: f64 = 0.3 - r;
        let m = 0.02 * 0.03 * (1.0 / d - 1.0 / 0.5) / (d * d);
        assert!(f.repulsion[0].abs() < 1e-12);
        assert!(
            (f.repulsion[1] + m).abs() < 1e-12,
            "{:?} vs {}",
            f.repulsion,
            -m
        );
        // Beyond the influence: nothing.
        let f = force(&cfg, r, [0.0, 0.0], [1.0, 0.0], [[0.0, r + 0.51]]);
        assert_eq!(f.repulsion, [0.0, 0.0]);
        // A wall of returns every 3 cm, 15 cm from the surface straight
        // ahead, about balances the attraction (module docs).
        let wall: Vec<[f64; 2]> = (-40..=40).map(|i| [r + 0.15, 0.03 * i as f64]).collect();
        let f = force(&cfg, r, [0.0, 0.0], [1.0, 0.0], wall);
        assert!(f.repulsion[1].abs() < 1e-9);
        assert!((-f.repulsion[0] - 1.0).abs() < 0.35, "{:?}", f.repulsion);
        // Garbage points are skipped.
        let f = force(
            &cfg,
            r,
            [0.0, 0.0],
            [0.0, 0.0],
            [[f64::NAN, 0.0], [0.0, 0.0]],
        );
        assert_eq!(f.total(), [0.0, 0.0]);
    }

    #[test]
    fn drives_to_the_carrot_and_turns_from_a_wall_on_the_left() {
        let spec = spec();
        let map = room([5.0, 2.5]);
        let pose = Pose2 {
            x: 1.0,
            y: 2.5,
            theta: 0.0,
        };
        let loc = Localisation {
            pose: Pose2::default(),
        };
        let mut apf = Apf::new(ApfConfig::default()).unwrap();
        let scan = scan_of(&spec, pose, 0.0, &[]);
        let view = SensorView {
            t: 0.0,
            odom: odom(pose, Twist::default()),
            scan: &scan,
            goal: map.goal,
            spec: &spec,
        };
        apf.reset(&map, &view, &loc).unwrap();
        let c = apf.command(&view, &loc).unwrap();
        assert!((c.v - 0.5).abs() < 1e-9 && c.omega.abs() < 1e-9, "{c:?}");
        // A wall ahead-left, seen at an angle: the robot turns right.
        let wall = [[1.3, 2.65, 2.5, 3.2]];
        let scan = scan_of(&spec, pose, 0.05, &wall);
        let view = SensorView {
            t: 0.05,
            scan: &scan,
            ..view
        };
        let c = apf.command(&view, &loc).unwrap();
        assert!(c.omega < 0.0, "{c:?} {:?}", apf.last_force());
    }

    #[test]
    fn no_nan_on_empty_or_garbage_scans() {
        let spec = spec();
        let map = room([5.0, 2.5]);
        let pose = Pose2 {
            x: 1.0,
            y: 2.5,
            theta: 0.3,
        };
        let loc = Localisation {
            pose: Pose2::default(),
        };
        let mut apf = Apf::new(ApfConfig::default()).unwrap();
        let mut scan = scan_of(&spec, pose, 0.0, &[]);
        scan.ranges.clear();
        let view = SensorView {
            t: 0.0,
            odom: odom(pose, Twist::default()),
            scan: &scan,
            goal: map.goal,
            spec: &spec,
        };
        apf.reset(&map, &view, &loc).unwrap();
        assert!(apf.command(&view, &loc).unwrap().v.is_finite());
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            0.0,
            1e300,
            0.5,
        ];
        for k in 1..40 {
            let mut s = scan_of(&spec, pose, k as f64 * 0.05, &[]);
            for (i, r) in s.ranges.iter_mut().enumerate() {
                *r = specials[(i * 3 + k) % specials.len()];
            }
            let view = SensorView {
                t: k as f64 * 0.05,
                scan: &s,
                ..view
            };
            let c = apf.command(&view, &loc).unwrap();
            assert!(c.v.is_finite() && c.omega.is_finite(), "{c:?}");
            let f = apf.last_force().total();
            assert!(f[0].is_finite() && f[1].is_finite());
        }
    }
}
