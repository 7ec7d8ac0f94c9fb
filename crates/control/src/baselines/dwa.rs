//! The Dynamic Window Approach (Fox, Burgard & Thrun 1997, "The dynamic
//! window approach to collision avoidance"), scored with critics in the
//! manner of nav2's DWB local planner; `dwa` in reports.
//!
//! # One control step
//! 1. **Perception and progress.** The scan goes into the
//!    [`crate::perception::Perception`]; the odometry pose is
//!    projected on the global path ([`super::Route`]).
//! 2. **Dynamic window.** From the measured twist `(v₀, ω₀)` (odometry), the
//!    velocities reachable within one control period Δt under the robot's
//!    acceleration limits, intersected with its velocity limits:
//!    `v ∈ [max(v_min, v₀ − a·Δt), min(v_max, v₀ + a·Δt)]`,
//!    `ω ∈ [max(−ω_max, ω₀ − α·Δt), min(ω_max, ω₀ + α·Δt)]`, sampled on
//!    an even `n_v × n_ω` grid (20 × 21; nav2's `vx_samples` and
//!    `vtheta_samples` are 20, and an odd ω count keeps the current yaw
//!    rate a sample). `v_min` = 0: the Kinect sees nothing behind.
//! 3. **Rollouts.** Each sample is held for `sim_time` (1.7 s, nav2's
//!    default) and the pose taken every `sim_dt` (0.1 s): the exact arc
//!    `x(t) = x₀ + v·g(ω, t)`, `g = [(sin(θ₀+ωt) − sin θ₀)/ω, (cos θ₀ −
//!    cos(θ₀+ωt))/ω]` (`t·[cos θ₀, sin θ₀]` as ω → 0). `g` depends on ω
//!    alone, so it is computed once per ω column and every rollout of the
//!    column is `v` times it: 20 × 17 sines and cosines per step, not 6800.
//! 4. **Admissible.** A pose collides when its clearance (robot surface to
//!    the nearest static return, or to a mover's predicted disc at the
//!    pose's time) is below `safety`. A rollout that collides within its
//!    horizon is dropped, as nav2 drops a trajectory through a lethal cell,
//!    as long as some rollout does not collide. When every one does (the
//!    robot is boxed in, or a mover is predicted onto every rollout), Fox et
//!    al.'s admissibility decides: the robot must be able to brake to a stop
//!    before the first collision, `v·t_before ≥ v²/(2a) + stop_margin`; a
//!    turn in place (v = 0) always is.
//! 5. **Critics** (lower is better; distances in costmap cells of
//!    `cell` = 5 cm, so the weights read as nav2's, which are per cell):
//!    with `E` the rollout's end pose, `F` the point `forward_point` (0.325 m,
//!    nav2's `forward_point_distance`) ahead of `E` along its heading, and
//!    `L` the local goal, the path point `local_goal_ahead` (1.5 m, the edge
//!    of nav2's 3 m local costmap) past the progress:
//!    - **path distance** `|E − path|` (weight 32, nav2's `PathDist.scale`):
//!      stay on the global path;
//!    - **path align** `|F − path|` (32, `PathAlign.scale`): point along it;
//!    - **goal distance** `min_k |x_k − L|` (24, `GoalDist.scale`): make
//!      progress. nav2 scores the end pose; the rollout's closest approach
//!      is the same while `L` is out of reach (1.19 m of rollout against
//!      1.5 m), and at the final goal it rewards driving into the goal
//!      rather than ending on it, whose best speed is `d/1.7 s`: an
//!      exponential approach that creeps the last decimetres;
//!    - **goal align** `|F − L|` (24, `GoalAlign.scale`): face the local goal;
//!    - **obstacle** `exp(−c/λ)` with `c` the rollout's smallest clearance
//!      (1 if it collides), λ = 8 cm, weight 300.
//!
//!    The two align critics are dropped once a rollout's forward point can
//!    pass the goal (`d_goal < forward_point + v_max·sim_time`, 1.5 m): past
//!    the path's end `F` is off the path and beyond `L`, so they would hold
//!    `E` a forward point short of the goal and the robot would stall
//!    there. nav2 drops them within `forward_point` of the goal only, which
//!    its 25 cm goal tolerance hides; the suite asks for 15 cm. Distances to the path are to its points within
//!    `[progress − path_behind, progress + path_ahead]` of arc length, so a
//!    path that comes back near itself cannot pull the robot to its later
//!    part.
//! 6. **Command**: the collision-free sample of least total cost, else the
//!    admissible one (ties: the first in (ω, v) order, so a step is
//!    deterministic). If none is admissible (something appeared closer than
//!    the braking distance), the robot brakes at `a` and takes ω₀ towards 0.
//!
//! On the final approach the window's top is capped at
//! `√(2·approach_decel·(d_goal − goal_tolerance/2))` (0.5 m/s²), so the
//! robot can stop at the goal; within `goal_tolerance` (6 cm) of the goal by
//! odometry, the command is (0, 0) until the robot is pushed
//! `rearm_radius` (15 cm) away: nav2's goal checker.
//!
//! # Why these weights
//! The path and goal critics keep nav2's weights and units. nav2's obstacle
//! critic is weak (0.02 per cost unit, at most 5 per pose against 32 per
//! cell off the path) because its costmap's lethal cells reject any colliding
//! rollout outright and the global planner replans round what the sensors
//! add. Here the global path is planned once on the static map, so the
//! obstacle critic must also steer round what the map does not hold, and
//! before a rollout collides: weight 300 makes a pose at the safety
//! clearance cost as much as ending 7 cells (35 cm) off the path, and λ = 8 cm lets it fade
//! within the band the planner keeps from walls (10 cm of body clearance at
//! the tightest corner costs 86, so the robot does not leave the path for
//! walls it passes at the planned distance). Movers are scored at their
//! predicted positions, so a rollout that would meet a crossing obstacle
//! where it will be, not where it is, is the one avoided: slowing down to
//! let it pass costs little path progress, while driving into its predicted
//! track costs the full obstacle weight.

use sim2d::Twist;
use sim2d::map::Map;
use sim2d::world::WorldConfig;

use super::field::NearestField;
use super::{GlobalPlanner, Route, Surroundings, SurroundingsConfig, finite_or, perception_config};
use crate::controller::SensorView;
use crate::demonstrator::DemonstratorConfig;
use crate::demonstrator::grid::GridConfig;
use crate::demonstrator::planner::PlannerConfig;
use crate::error::{ControlError, Result, non_negative, positive};
use crate::perception::Perception;

/// Parameters of the [`Dwa`] (see the module docs for each one's role).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwaConfig {
    /// Linear velocity samples, ≥ 1; default 20.
    pub v_samples: usize,
    /// Angular velocity samples, ≥ 1; default 21 (odd, so that the window's
    /// centre, the current yaw rate, is a sample: with an even count a
    /// robot driving straight alternates between ±half a step of ω).
    pub omega_samples: usize,
    /// Rollout duration (s); default 1.7.
    pub sim_time: f64,
    /// Time between the poses of a rollout (s); default 0.1.
    pub sim_dt: f64,
    /// Lowest linear velocity sampled (m/s), ≥ 0; default 0.
    pub min_v: f64,
    /// Unit of the path and goal critics (m); default 0.05.
    pub cell: f64,
    /// Weight of the path distance critic (per cell); default 32.
    pub path_dist_weight: f64,
    /// Weight of the path align critic (per cell); default 32.
    pub path_align_weight: f64,
    /// Weight of the goal distance critic (per cell); default 24.
    pub goal_dist_weight: f64,
    /// Weight of the goal align critic (per cell); default 24.
    pub goal_align_weight: f64,
    /// Weight of the obstacle critic; default 300.
    pub obstacle_weight: f64,
    /// Decay length λ of the obstacle critic (m); default 0.08.
    pub obstacle_scale: f64,
    /// Clearance below which a rollout pose collides (m); default 0.04.
    pub safety: f64,
    /// Distance kept when braking to a stop before a collision (m); default 0.05.
    pub stop_margin: f64,
    /// Distance of the align critics' point ahead of the end pose (m); default 0.325.
    pub forward_point: f64,
    /// Local goal: arc length past the progress (m); default 1.5.
    pub local_goal_ahead: f64,
    /// Path kept for the path critics behind the progress (m); default 0.3.
    pub path_behind: f64,
    /// Path kept for the path critics ahead of the progress (m); default 2.0.
    pub path_ahead: f64,
    /// Goal tolerance by odometry (m); default 0.06.
    pub goal_tolerance: f64,
    /// Deceleration the final approach plans with (m/s²); default 0.5.
    pub approach_decel: f64,
    /// Distance from the goal beyond which an arrived robot drives again (m); default 0.15.
    pub rearm_radius: f64,
    /// The obstacle field and movers.
    pub surroundings: SurroundingsConfig,
    /// The global planner's costmap (the demonstrator's).
    pub grid: GridConfig,
    /// The global planner (the demonstrator's).
    pub planner: PlannerConfig,
}

impl Default for DwaConfig {
    fn default() -> Self {
        Self::for_world(&WorldConfig::default())
    }
}

impl DwaConfig {
    /// The defaults, with the demonstrator's costmap for `world`'s robot.
    pub fn for_world(world: &WorldConfig) -> Self {
        let dem = DemonstratorConfig::for_world(world);
        Self {
            v_samples: 20,
            omega_samples: 21,
            sim_time: 1.7,
            sim_dt: 0.1,
            min_v: 0.0,
            cell: 0.05,
            path_dist_weight: 32.0,
            path_align_weight: 32.0,
            goal_dist_weight: 24.0,
            goal_align_weight: 24.0,
            obstacle_weight: 300.0,
            obstacle_scale: 0.08,
            safety: 0.04,
            stop_margin: 0.05,
            forward_point: 0.325,
            local_goal_ahead: 1.5,
            path_behind: 0.3,
            path_ahead: 2.0,
            goal_tolerance: 0.06,
            approach_decel: 0.5,
            rearm_radius: 0.15,
            surroundings: SurroundingsConfig::default(),
            grid: dem.grid,
            planner: dem.planner,
        }
    }

    /// Checks every field, naming the bad one.
    pub fn validate(&self) -> Result<()> {
        for (name, n) in [
            ("DwaConfig.v_samples", self.v_samples),
            ("DwaConfig.omega_samples", self.omega_samples),
        ] {
            if !(1..=1000).contains(&n) {
                return Err(ControlError::InvalidArgument {
                    name,
                    reason: format!("{n}: use between 1 and 1000 samples"),
                });
            }
        }
        positive("DwaConfig.sim_time", self.sim_time)?;
        positive("DwaConfig.sim_dt", self.sim_dt)?;
        if self.sim_time / self.sim_dt > 1000.0 {
            return Err(ControlError::InvalidArgument {
                name: "DwaConfig.sim_dt",
                reason: format!(
                    "{} s gives more than 1000 poses per {} s rollout: raise it",
                    self.sim_dt, self.sim_time
                ),
            });
        }
        non_negative("DwaConfig.min_v", self.min_v)?;
        positive("DwaConfig.cell", self.cell)?;
        non_negative("DwaConfig.path_dist_weight", self.path_dist_weight)?;
        non_negative("DwaConfig.path_align_weight", self.path_align_weight)?;
        non_negative("DwaConfig.goal_dist_weight", self.goal_dist_weight)?;
        non_negative("DwaConfig.goal_align_weight", self.goal_align_weight)?;
        non_negative("DwaConfig.obstacle_weight", self.obstacle_weight)?;
        positive("DwaConfig.obstacle_scale", self.obstacle_scale)?;
        non_negative("DwaConfig.safety", self.safety)?;
        non_negative("DwaConfig.stop_margin", self.stop_margin)?;
        non_negative("DwaConfig.forward_point", self.forward_point)?;
        positive("DwaConfig.local_goal_ahead", self.local_goal_ahead)?;
        non_negative("DwaConfig.path_behind", self.path_behind)?;
        positive("DwaConfig.path_ahead", self.path_ahead)?;
        positive("DwaConfig.goal_tolerance", self.goal_tolerance)?;
        positive("DwaConfig.approach_decel", self.approach_decel)?;
        if self.rearm_radius.is_nan() || self.rearm_radius < self.goal_tolerance {
            return Err(ControlError::InvalidArgument {
                name: "DwaConfig.rearm_radius",
                reason: format!(
                    "{} must be at least goal_tolerance ({})",
                    self.rearm_radius, self.goal_tolerance
                ),
            });
        }
        self.surroundings.validate()?;
        self.grid.validate()?;
        self.planner.validate()
    }
}

/// The scores of one sampled command (for inspection and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scored {
    /// The command.
    pub cmd: Twist,
    /// Whether the rollout collides within its horizon.
    pub collides: bool,
    /// Whether the robot could stop before the rollout's first collision
    /// (always, for one that does not collide).
    pub admissible: bool,
    /// Path distance critic (cells).
    pub path_dist: f64,
    /// Path align critic (cells; 0 near the goal).
    pub path_align: f64,
    /// Goal distance critic (cells).
    pub goal_dist: f64,
    /// Goal align critic (cells; 0 near the goal).
    pub goal_align: f64,
    /// Obstacle critic, in [0, 1].
    pub obstacle: f64,
    /// The weighted sum.
    pub total: f64,
}

/// The DWA controller (see the module docs).
#[derive(Debug, Clone)]
pub struct Dwa {
    config: DwaConfig,
    global: GlobalPlanner,
    route: Option<Route>,
    perception: Perception,
    surroundings: Surroundings,
    path_field: NearestField,
    arrived: bool,
    /// Per ω sample and rollout pose: the unit-speed displacement g and the heading.
    arcs: Vec<([f64; 2], f64)>,
    scores: Vec<Scored>,
}

impl Dwa {
    /// A DWA with validated parameters.
    pub fn new(config: DwaConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            global: GlobalPlanner::new(config.grid, config.planner)?,
            route: None,
            perception: Perception::new(perception_config())?,
            surroundings: Surroundings::default(),
            path_field: NearestField::new(),
            arrived: false,
            arcs: Vec::new(),
            scores: Vec::new(),
        })
    }

    /// Its parameters.
    pub fn config(&self) -> &DwaConfig {
        &self.config
    }

    /// The route (after a reset).
    pub fn route(&self) -> Option<&Route> {
        self.route.as_ref()
    }

    /// The perception.
    pub fn perception(&self) -> &Perception {
        &self.perception
    }

    /// The obstacles of the last step.
    pub fn surroundings(&self) -> &Surroundings {
        &self.surroundings
    }

    /// Every sample of the last step that rolled out, in (ω, v) order
    /// (empty when the last step stopped at the goal).
    pub fn scores(&self) -> &[Scored] {
        &self.scores
    }

    /// Prepares for an episode: plans on `map` from the odometry pose.
    fn start(&mut self, map: &Map, view: &SensorView<'_>) -> Result<()> {
        let p = view.odom.pose;
        self.route = Some(self.global.route(map, [p.x, p.y], view.goal)?);
        self.perception.reset();
        self.arrived = false;
        self.scores.clear();
        Ok(())
    }

    /// One control step (module docs).
    fn step(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        let cfg = self.config;
        let route = self
            .route
            .as_mut()
            .ok_or_else(|| ControlError::NotReset("dwa".into()))?;
        self.perception.update(view)?;
        let pose = view.odom.pose;
        let p0 = [pose.x, pose.y];
        route.advance(p0);
        self.scores.clear();
        let goal = view.goal;
        let d_goal = (goal[0] - p0[0]).hypot(goal[1] - p0[1]);
        if self.arrived && d_goal <= cfg.rearm_radius {
            return Ok(Twist::default());
        }
        self.arrived = d_goal <= cfg.goal_tolerance;
        if self.arrived {
            return Ok(Twist::default());
        }
        let body = view.spec.body;
        let dt = view.spec.control_dt;
        self.surroundings
            .update(&cfg.surroundings, &self.perception, view, pose, true);
        self.path_field.build(
            p0,
            cfg.surroundings.half,
            cfg.surroundings.res,
            route.window(cfg.path_behind, cfg.path_ahead, 0.5 * cfg.surroundings.res),
        );
        let local_goal = route.ahead(cfg.local_goal_ahead);
        // Off once a rollout's forward point can pass the goal (module docs).
        let align = d_goal > cfg.forward_point + body.max_v * cfg.sim_time;

        // The dynamic window.
        let v0 = finite_or(view.odom.twist.v, 0.0).clamp(cfg.min_v.min(body.max_v), body.max_v);
        let w0 = finite_or(view.odom.twist.omega, 0.0).clamp(-body.max_omega, body.max_omega);
        let (v_lo, v_hi) = window(
            v0,
            body.max_accel * dt,
            cfg.min_v.min(body.max_v),
            body.max_v,
        );
        // The final approach: no faster than can stop at the goal.
        let v_cap =
            (2.0 * cfg.approach_decel * (d_goal - 0.5 * cfg.goal_tolerance).max(0.0)).sqrt();
        let v_hi = v_hi.min(v_cap).max(v_lo);
        let (w_lo, w_hi) = window(w0, body.max_alpha * dt, -body.max_omega, body.max_omega);
        let vs = linspace(v_lo, v_hi, cfg.v_samples);
        let ws = linspace(w_lo, w_hi, cfg.omega_samples);

        // Unit-speed arcs per ω.
        let k_poses = (cfg.sim_time / cfg.sim_dt).round().max(1.0) as usize;
        self.arcs.clear();
        let th0 = finite_or(pose.theta, 0.0);
        let (s0, c0) = th0.sin_cos();
        for &w in &ws {
            for k in 1..=k_poses {
                let t = k as f64 * cfg.sim_dt;
                let th = th0 + w * t;
                let (s, c) = th.sin_cos();
                let g = if (w * t).abs() < 1e-6 {
                    [t * c0, t * s0]
                } else {
                    [(s - s0) / w, (c0 - c) / w]
                };
                self.arcs.push((g, th));
            }
        }

        let r_body = body.radius + cfg.safety;
        let field = &self.surroundings.field;
        let movers = &self.surroundings.movers;
        let (mut best_free, mut best_brakeable): (Option<Scored>, Option<Scored>) = (None, None);
        for (iw, &w) in ws.iter().enumerate() {
            let arcs = &self.arcs[iw * k_poses..(iw + 1) * k_poses];
            for &v in &vs {
                let mut min_clear = f64::INFINITY;
                let mut hit_at = None;
                let mut closest_goal = f64::INFINITY;
                for (k, &(g, _)) in arcs.iter().enumerate() {
                    let q = [p0[0] + v * g[0], p0[1] + v * g[1]];
                    closest_goal = closest_goal
                        .min((q[0] - local_goal[0]).powi(2) + (q[1] - local_goal[1]).powi(2));
                    let mut c = field.distance(q) - r_body;
                    let t = (k + 1) as f64 * cfg.sim_dt;
                    for m in movers {
                        let o = m.at(t);
                        let d = ((q[0] - o[0]).powi(2) + (q[1] - o[1]).powi(2)).sqrt() - m.radius;
                        c = c.min(d - r_body);
                    }
                    if c < 0.0 {
                        hit_at = Some(k);
                        break;
                    }
                    min_clear = min_clear.min(c);
                }
                let admissible = match hit_at {
                    None => true,
                    Some(_) if v <= 0.0 => true,
                    Some(k) => {
                        let before = v * k as f64 * cfg.sim_dt;
                        before >= v * v / (2.0 * body.max_accel) + cfg.stop_margin
                    }
                };
                let obstacle = if hit_at.is_some() {
                    1.0
                } else {
                    (-min_clear / cfg.obstacle_scale).exp()
                };
                let (g, th) = arcs[k_poses - 1];
                let e = [p0[0] + v * g[0], p0[1] + v * g[1]];
                let f = [
                    e[0] + cfg.forward_point * th.cos(),
                    e[1] + cfg.forward_point * th.sin(),
                ];
                let to_cells = |d: f64| finite_or(d / cfg.cell, 1e6);
                let path_dist = to_cells(self.path_field.polyline_distance(e));
                let goal_dist = to_cells(closest_goal.sqrt());
                let (path_align, goal_align) = if align {
                    (
                        to_cells(self.path_field.polyline_distance(f)),
                        to_cells((f[0] - local_goal[0]).hypot(f[1] - local_goal[1])),
                    )
                } else {
                    (0.0, 0.0)
                };
                let total = cfg.path_dist_weight * path_dist
                    + cfg.path_align_weight * path_align
                    + cfg.goal_dist_weight * goal_dist
                    + cfg.goal_align_weight * goal_align
                    + cfg.obstacle_weight * obstacle;
                let s = Scored {
                    cmd: Twist { v, omega: w },
                    collides: hit_at.is_some(),
                    admissible,
                    path_dist,
                    path_align,
                    goal_dist,
                    goal_align,
                    obstacle,
                    total,
                };
                self.scores.push(s);
                let slot = if s.collides {
                    &mut best_brakeable
                } else {
                    &mut best_free
                };
                if admissible && slot.is_none_or(|b| total < b.total) {
                    *slot = Some(s);
                }
            }
        }
        let cmd = match best_free.or(best_brakeable) {
            Some(b) => b.cmd,
            None => Twist {
                v: (v0 - body.max_accel * dt).max(0.0),
                omega: w0 - (body.max_alpha * dt).min(w0.abs()) * w0.signum(),
            },
        };
        Ok(Twist {
            v: finite_or(cmd.v, 0.0),
            omega: finite_or(cmd.omega, 0.0),
        })
    }
}

/// `[x₀ − reach, x₀ + reach] ∩ [lo, hi]`; when `x₀` lies so far outside the
/// limits that the intersection is empty, the limit nearest to it.
fn window(x0: f64, reach: f64, lo: f64, hi: f64) -> (f64, f64) {
    let (a, b) = ((x0 - reach).max(lo), (x0 + reach).min(hi));
    if a <= b {
        (a, b)
    } else {
        let edge = x0.clamp(lo, hi);
        (edge, edge)
    }
}

/// `n` evenly spaced values from `a` to `b` (both included; `a` alone for n = 1).
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

map_aware_on_odometry!(Dwa, "dwa");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_support::{odom, room, scan_of, spec};
    use crate::controller::{Localisation, MapAwareController};
    use sim2d::Pose2;

    fn loc() -> Localisation {
        // Deliberately wrong: the baselines must not use it.
        Localisation {
            pose: Pose2 {
                x: 0.0,
                y: 0.0,
                theta: 2.0,
            },
        }
    }

    /// Drives `dwa` for `steps` control steps with perfect odometry and the
    /// scan of `walls`, the robot following each command exactly within
    /// the acceleration limits; returns the commands and the final pose.
    fn drive(
        dwa: &mut Dwa,
        map: &Map,
        start: Pose2,
        v0: f64,
        walls: &[[f64; 4]],
        steps: usize,
    ) -> (Vec<Twist>, Pose2) {
        let spec = spec();
        let mut pose = start;
        let mut tw = Twist { v: v0, omega: 0.0 };
        let scan = scan_of(&spec, pose, 0.0, walls);
        let view = SensorView {
            t: 0.0,
            odom: odom(pose, tw),
            scan: &scan,
            goal: map.goal,
            spec: &spec,
        };
        dwa.reset(map, &view, &loc()).unwrap();
        let mut cmds = Vec::new();
        for k in 0..steps {
            let t = k as f64 * spec.control_dt;
            let scan = scan_of(&spec, pose, t, walls);
            let view = SensorView {
                t,
                odom: odom(pose, tw),
                scan: &scan,
                goal: map.goal,
                spec: &spec,
            };
            let cmd = dwa.command(&view, &loc()).unwrap();
            cmds.push(cmd);
            let b = spec.body;
            let dt = spec.control_dt;
            tw.v += (cmd.v - tw.v).clamp(-b.max_accel * dt, b.max_accel * dt);
            tw.omega += (cmd.omega - tw.omega).clamp(-b.max_alpha * dt, b.max_alpha * dt);
            pose.theta += tw.omega * dt;
            pose.x += tw.v * dt * pose.theta.cos();
            pose.y += tw.v * dt * pose.theta.sin();
        }
        (cmds, pose)
    }

    #[test]
    fn straight_to_a_goal_in_free_space() {
        let map = room([5.0, 2.5]);
        let mut dwa = Dwa::new(DwaConfig::default()).unwrap();
        let start = Pose2 {
            x: 1.0,
            y: 2.5,
            theta: 0.0,
        };
        let (cmds, _) = drive(&mut dwa, &map, start, 0.3, &[], 1);
        // Faster, and straight: the top of the window, ω = 0.
        let c = cmds[0];
        assert!((c.v - 0.35).abs() < 1e-9, "{c:?}");
        assert!(c.omega.abs() < 0.02, "{c:?}");
        // Driven on, it accelerates to the limit and stays on the line.
        let (cmds, pose) = drive(&mut dwa, &map, start, 0.3, &[], 30);
        assert!(cmds[29].v > 0.65, "{:?}", cmds[29]);
        assert!(
            (pose.y - 2.5).abs() < 0.01 && pose.theta.abs() < 0.02,
            "{pose:?}"
        );
    }

    #[test]
    fn turns_away_from_a_wall_ahead() {
        // A wall the map does not know, 1 m ahead of a robot at full speed,
        // its end 16 cm left of the straight path: driving on would touch
        // it (the radius is 17.7 cm) and the window cannot brake in time,
        // while a turn to the right clears it.
        let map = room([5.0, 2.5]);
        let walls = [[1.9, 2.66, 1.9, 4.0]];
        let spec = spec();
        let mut dwa = Dwa::new(DwaConfig::default()).unwrap();
        let start = Pose2 {
            x: 0.9,
            y: 2.5,
            theta: 0.0,
        };
        let (cmds, _) = drive(&mut dwa, &map, start, 0.7, &walls, 1);
        assert!(cmds[0].omega < 0.0, "turns right at once: {:?}", cmds[0]);
        // The straight-on rollouts were seen to collide.
        assert!(
            dwa.scores()
                .iter()
                .any(|s| s.collides && s.cmd.omega.abs() < 1e-9)
        );
        // Without the wall it drives straight.
        let (free, _) = drive(&mut dwa, &map, start, 0.7, &[], 1);
        assert!(free[0].omega.abs() < 1e-9, "{:?}", free[0]);
        let mut min_y = f64::INFINITY;
        let mut pose = start;
        for steps in (5..=60).step_by(5) {
            let (_, p) = drive(&mut dwa, &map, start, 0.7, &walls, steps);
            min_y = min_y.min(p.y);
            // Clear of the wall at every sampled time.
            let d = (p.x - 1.9).abs().hypot((2.66 - p.y).max(0.0));
            assert!(d > spec.body.radius, "touched the wall at {p:?}");
            pose = p;
        }
        assert!(min_y < 2.5 - 0.03, "swerved right: {min_y}");
        assert!(pose.x > 2.3, "went past the wall: {pose:?}");
    }

    #[test]
    fn no_nan_on_empty_or_garbage_scans() {
        let map = room([5.0, 2.5]);
        let spec = spec();
        let mut dwa = Dwa::new(DwaConfig::default()).unwrap();
        let pose = Pose2 {
            x: 1.0,
            y: 2.5,
            theta: 0.0,
        };
        let mut scan = scan_of(&spec, pose, 0.0, &[]);
        scan.ranges.clear();
        let view = SensorView {
            t: 0.0,
            odom: odom(pose, Twist { v: 0.2, omega: 0.0 }),
            scan: &scan,
            goal: map.goal,
            spec: &spec,
        };
        dwa.reset(&map, &view, &loc()).unwrap();
        let c = dwa.command(&view, &loc()).unwrap();
        assert!(c.v.is_finite() && c.omega.is_finite());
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
                *r = specials[(i * 7 + k) % specials.len()];
            }
            let v = SensorView {
                t: k as f64 * 0.05,
                scan: &s,
                ..view
            };
            let c = dwa.command(&v, &loc()).unwrap();
            assert!(c.v.is_finite() && c.omega.is_finite(), "{c:?}");
            assert!(c.v >= 0.0 && c.v <= spec.body.max_v);
            for sc in dwa.scores() {
                assert!(!sc.total.is_nan(), "{sc:?}");
            }
        }
    }

    #[test]
    fn window_and_linspace() {
        assert_eq!(window(0.3, 0.05, 0.0, 0.7), (0.25, 0.35));
        assert_eq!(window(0.0, 0.05, 0.0, 0.7), (0.0, 0.05));
        assert_eq!(window(2.0, 0.05, 0.0, 0.7), (0.7, 0.7));
        assert_eq!(linspace(0.0, 1.0, 3), vec![0.0, 0.5, 1.0]);
        assert_eq!(linspace(0.2, 1.0, 1), vec![0.2]);
        assert!(
            DwaConfig {
                v_samples: 0,
                ..DwaConfig::default()
            }
            .validate()
            .unwrap_err()
            .to_string()
            .contains("v_samples")
        );
    }
}
