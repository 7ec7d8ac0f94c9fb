//! The classical baselines: a Dynamic Window Approach local planner
//! ([`dwa`], `dwa` in reports) and an artificial potential field ([`apf`],
//! `apf`), the controllers a robotics user would pick instead of a learned
//! policy. They are not learned: nothing here reads a model file.
//!
//! # What they see
//! Both are **map-aware** ([`MapAwareController`](crate::controller::MapAwareController)): like nav2, they plan a
//! global path on the static map file, and drive it with a local planner
//! that sees the world through the sensors only.
//!
//! - **The map** is used once per episode, at reset, for the demonstrator's
//!   global A* plan ([`crate::demonstrator::planner::plan`] on the same
//!   inflated costmap, [`crate::demonstrator::grid`]), from the start to the
//!   goal. It is not used after that: the local planners' obstacles come
//!   from the scan alone (the perception's memory and tracks, as nav2's
//!   local costmap comes from its obstacle layer), so moving obstacles,
//!   which the map file does not hold, are seen only as the sensor sees them.
//! - **The pose is the odometry's**, never the [`Localisation`](crate::controller::Localisation) the episode
//!   loop hands a map-aware controller: that is the simulator's ground truth
//!   (the stand-in for AMCL, see [`crate::controller`]), and a baseline that
//!   followed it would know more than the learned policies, which drive on
//!   odometry. The odometry frame is the map frame at reset (sim2d starts
//!   the odometry at the start pose, as a robot told its initial pose in
//!   RViz), so the path, planned in the map frame, is followed in the
//!   odometry frame and odometry drift bends the run as it would a robot
//!   without localisation. The `loc` argument of the trait's methods is
//!   therefore ignored, and the tests check that a corrupted `loc` changes
//!   nothing.
//! - **The scan** goes through [`crate::perception::Perception`]: the returns
//!   remembered in the odometry frame for 2.5 s (what left the Kinect's 57°
//!   cone is still known), and the tracks of moving clusters with their
//!   constant-velocity prediction. [`Surroundings`] turns them into what a
//!   local planner needs: a nearest-obstacle field of the remembered static
//!   returns, and the moving obstacles as predicted discs.
//!
//! # Tuned once
//! Every parameter is a default of [`dwa::DwaConfig`] / [`apf::ApfConfig`],
//! the robot's limits come from the [`RobotSpec`](crate::controller::RobotSpec)
//! of the view, and nothing depends on the map: the same controller runs
//! every map. The defaults were set on task1's nominal start and its moving
//! obstacle, and left alone for task2 and the corridor.
//!
//! # The registry
//! [`BaselineKind`] names and builds them, as
//! [`crate::policy::kind::PolicyKind`] does the learned policies;
//! `track --policy dwa|apf` selects one, `--policy all` runs them after the
//! learned ones (`crate::policy::kind::PolicySelection`).

/// The controller impls every baseline shares: map-aware access (it reads
/// the map file), `reset` plans from the **odometry** pose with the type's
/// `start(map, view)`, `command` is its `step(view)`. The ground-truth
/// [`Localisation`](crate::controller::Localisation) the episode loop
/// passes is never read (module docs).
macro_rules! map_aware_on_odometry {
    ($ty:ty, $name:literal) => {
        impl $crate::controller::Controller for $ty {
            fn name(&self) -> &str {
                $name
            }

            fn access(&mut self) -> $crate::controller::Access<'_> {
                $crate::controller::Access::MapAware(self)
            }
        }

        impl $crate::controller::MapAwareController for $ty {
            /// Plans on `map` from the odometry pose; `_loc` is not used.
            fn reset(
                &mut self,
                map: &sim2d::map::Map,
                view: &$crate::controller::SensorView<'_>,
                _loc: &$crate::controller::Localisation,
            ) -> $crate::error::Result<()> {
                self.start(map, view)
            }

            /// The command from the view's odometry and scan; `_loc` is not used.
            fn command(
                &mut self,
                view: &$crate::controller::SensorView<'_>,
                _loc: &$crate::controller::Localisation,
            ) -> $crate::error::Result<sim2d::Twist> {
                self.step(view)
            }
        }
    };
}

pub mod apf;
pub mod dwa;
pub mod field;

use sim2d::map::{Map, Obstacle};
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Pose2};

use crate::controller::{Controller, SensorView};
use crate::demonstrator::grid::{GridConfig, OccupancyGrid};
use crate::demonstrator::path::Path;
use crate::demonstrator::planner::{PlannerConfig, plan};
use crate::error::{ControlError, Result};
use crate::perception::{Beam, Perception, PerceptionConfig};
use field::NearestField;

/// One classical baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BaselineKind {
    /// The Dynamic Window Approach with nav2 DWB's critics, [`dwa::Dwa`].
    Dwa,
    /// The artificial potential field, [`apf::Apf`].
    Apf,
}

impl BaselineKind {
    /// Every baseline, in report order.
    pub const ALL: [BaselineKind; 2] = [BaselineKind::Dwa, BaselineKind::Apf];

    /// The name in reports, file names and `--policy` (the controller's
    /// [`Controller::name`]).
    pub fn name(self) -> &'static str {
        match self {
            BaselineKind::Dwa => "dwa",
            BaselineKind::Apf => "apf",
        }
    }

    /// The baseline named `name`, if any.
    pub fn from_name(name: &str) -> Option<BaselineKind> {
        BaselineKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// A fresh controller of this kind with its defaults for `world` (the
    /// costmap's robot radius; the limits are read from each view's spec).
    ///
    /// # Errors
    /// An invalid default configuration for this world (e.g. a zero radius).
    pub fn make(self, world: &WorldConfig) -> Result<Box<dyn Controller>> {
        match self {
            BaselineKind::Dwa => Ok(Box::new(dwa::Dwa::new(dwa::DwaConfig::for_world(world))?)),
            BaselineKind::Apf => Ok(Box::new(apf::Apf::new(apf::ApfConfig::for_world(world))?)),
        }
    }
}

/// What the costmap depends on: the map's size and static obstacles.
type GridKey = ([f64; 2], Vec<Obstacle>);

/// How far behind its progress (m of arc length) the robot is looked for on
/// the path: a little, for odometry noise and a stop, while the progress
/// itself never decreases (as the demonstrator's follower).
const PROJECTION_BEHIND_M: f64 = 0.1;
/// How far ahead it is looked for: more than a control step at any speed,
/// less than the gap between two passes of a path that comes back near
/// itself.
const PROJECTION_AHEAD_M: f64 = 1.0;

/// The global plan and the progress along it.
#[derive(Debug, Clone)]
pub struct Route {
    path: Path,
    progress: f64,
}

impl Route {
    /// A route along `path`, at its start.
    pub fn new(path: Path) -> Self {
        Self {
            path,
            progress: 0.0,
        }
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The arc length reached (m); it never decreases.
    pub fn progress(&self) -> f64 {
        self.progress
    }

    /// Moves the progress to the projection of `p`, searched in a window
    /// round the current progress; a non-finite `p` changes nothing.
    pub fn advance(&mut self, p: [f64; 2]) {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return;
        }
        let (s, _) = self.path.project(
            p,
            self.progress - PROJECTION_BEHIND_M,
            self.progress + PROJECTION_AHEAD_M,
        );
        if s.is_finite() {
            self.progress = self.progress.max(s);
        }
    }

    /// The path point `ahead` metres of arc length past the progress (the
    /// goal near the end).
    pub fn ahead(&self, ahead: f64) -> [f64; 2] {
        self.path.point_at(self.progress + ahead)
    }

    /// Points of the path between `behind` and `ahead` metres of arc length
    /// round the progress, at most `spacing` apart.
    pub fn window(&self, behind: f64, ahead: f64, spacing: f64) -> impl Iterator<Item = [f64; 2]> {
        let s0 = (self.progress - behind).max(0.0);
        let s1 = (self.progress + ahead).min(self.path.length());
        let n = (((s1 - s0) / spacing.max(1e-3)).ceil() as usize).min(100_000);
        let path = &self.path;
        (0..=n).map(move |i| path.point_at(s0 + (s1 - s0) * i as f64 / n.max(1) as f64))
    }
}

/// The global planner's part of a baseline: the costmap of the last map
/// (rebuilt only when its geometry changes) and the plan of this episode.
#[derive(Debug, Clone)]
pub(crate) struct GlobalPlanner {
    grid_config: GridConfig,
    planner: PlannerConfig,
    grid: Option<(GridKey, OccupancyGrid)>,
}

impl GlobalPlanner {
    pub(crate) fn new(grid_config: GridConfig, planner: PlannerConfig) -> Result<Self> {
        grid_config.validate()?;
        planner.validate()?;
        Ok(Self {
            grid_config,
            planner,
            grid: None,
        })
    }

    /// The route from `start` to `goal` on `map`.
    ///
    /// # Errors
    /// [`ControlError::Blocked`] / [`ControlError::NoPath`] as the planner
    /// gives them (the suite counts such a run as refused).
    pub(crate) fn route(&mut self, map: &Map, start: [f64; 2], goal: [f64; 2]) -> Result<Route> {
        let key: GridKey = (map.size, map.obstacles.clone());
        if self.grid.as_ref().is_none_or(|(k, _)| *k != key) {
            let grid = OccupancyGrid::from_map(map, &self.grid_config)?;
            self.grid = Some((key, grid));
        }
        let (_, grid) = self
            .grid
            .as_ref()
            .ok_or_else(|| ControlError::NotReset("baseline costmap".into()))?;
        Ok(Route::new(plan(grid, start, goal, &self.planner)?))
    }
}

/// A moving obstacle as a local planner sees it: a disc predicted at
/// constant velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mover {
    /// Centre at the view's time (m, odometry frame).
    pub centre: [f64; 2],
    /// Velocity (m/s, odometry frame).
    pub velocity: [f64; 2],
    /// Radius (m).
    pub radius: f64,
}

impl Mover {
    /// Its centre `dt` seconds after the view.
    #[inline]
    pub fn at(&self, dt: f64) -> [f64; 2] {
        [
            self.centre[0] + dt * self.velocity[0],
            self.centre[1] + dt * self.velocity[1],
        ]
    }
}

/// Parameters of [`Surroundings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurroundingsConfig {
    /// Half-side of the square field round the robot (m): above the longest
    /// rollout (0.7 m/s × 1.7 s = 1.19 m) plus the robot's radius and the
    /// obstacle cost's reach; default 2.0.
    pub half: f64,
    /// Cell side of the field (m); default 0.05, nav2's costmap resolution.
    pub res: f64,
    /// Added to a track's extent for a mover's radius (m): a cluster is the
    /// visible side only, whose centroid sits π/4 · r in front of a circle's
    /// centre; default 0.05.
    pub mover_pad: f64,
    /// Smallest mover radius (m); default 0.1.
    pub mover_min_radius: f64,
    /// Remembered returns within a mover's radius plus this of its
    /// position are the mover itself and leave the static field (m):
    /// the prediction stands for them; default 0.1.
    pub mover_exclusion: f64,
}

impl Default for SurroundingsConfig {
    fn default() -> Self {
        Self {
            half: 2.0,
            res: 0.05,
            mover_pad: 0.05,
            mover_min_radius: 0.1,
            mover_exclusion: 0.1,
        }
    }
}

impl SurroundingsConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        use crate::error::{non_negative, positive};
        positive("SurroundingsConfig.half", self.half)?;
        positive("SurroundingsConfig.res", self.res)?;
        non_negative("SurroundingsConfig.mover_pad", self.mover_pad)?;
        non_negative("SurroundingsConfig.mover_min_radius", self.mover_min_radius)?;
        non_negative("SurroundingsConfig.mover_exclusion", self.mover_exclusion)
    }
}

/// The obstacles round the robot, from the perception (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct Surroundings {
    /// Nearest-return field of the static returns.
    pub field: NearestField,
    /// The moving obstacles.
    pub movers: Vec<Mover>,
}

impl Surroundings {
    /// Rebuilds from `perception` (updated with `view`) round the robot at
    /// `pose` (odometry). With `predict`, the confirmed moving tracks become
    /// [`Mover`]s and their returns leave the static field; without, every
    /// remembered return is static.
    ///
    /// The static seeds are the remembered returns, and for each beam of
    /// the current scan that reports something closer than `range_min`
    /// (`−∞`), points along its ray from the robot's surface to `range_min`:
    /// where on the ray is unknown, so all of it is taken as blocked.
    pub fn update(
        &mut self,
        cfg: &SurroundingsConfig,
        perception: &Perception,
        view: &SensorView<'_>,
        pose: Pose2,
        predict: bool,
    ) {
        self.movers.clear();
        let mut exclusion: Vec<([f64; 2], f64)> = Vec::new();
        if predict {
            for t in perception.tracks() {
                if !(t.confirmed() && t.moving()) {
                    continue;
                }
                let radius = (t.extent() + cfg.mover_pad).max(cfg.mover_min_radius);
                let centre = t.predicted_position(view.t);
                let velocity = t.velocity();
                if !(centre.iter().chain(&velocity).all(|v| v.is_finite()) && radius.is_finite()) {
                    continue;
                }
                self.movers.push(Mover {
                    centre,
                    velocity,
                    radius,
                });
                exclusion.push((t.position(), radius + cfg.mover_exclusion));
            }
        }
        let static_returns = perception
            .memory()
            .points()
            .iter()
            .map(|m| m.p)
            .filter(|p| {
                exclusion
                    .iter()
                    .all(|(c, r)| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) > r * r)
            });
        let too_close = too_close_points(
            view.scan,
            pose,
            view.spec.sensor.mount_offset,
            view.spec.body.radius,
        );
        self.field.build(
            [pose.x, pose.y],
            cfg.half,
            cfg.res,
            static_returns.chain(too_close),
        );
    }
}

/// Points along the rays of the `−∞` beams of `scan` taken from `pose`
/// (odometry), from just outside the robot's surface to `range_min`, 5 cm
/// apart.
pub(crate) fn too_close_points(
    scan: &LaserScan,
    pose: Pose2,
    mount_offset: f64,
    radius: f64,
) -> impl Iterator<Item = [f64; 2]> + '_ {
    let (s, c) = pose.theta.sin_cos();
    let origin = [pose.x + mount_offset * c, pose.y + mount_offset * s];
    // From 1 cm beyond the surface (seen from the sensor), so that the
    // robot itself is not in collision with the ray's first point.
    let r0 = (radius - mount_offset).max(0.0) + 0.01;
    let r1 = scan.range_min.max(r0);
    let steps = if r1.is_finite() {
        (((r1 - r0) / 0.05).ceil() as usize).min(40)
    } else {
        0
    };
    scan.ranges.iter().enumerate().flat_map(move |(i, &r)| {
        let blocked = matches!(
            Beam::classify(r, scan.range_min, scan.range_max),
            Beam::TooClose
        );
        let a = pose.theta + scan.angle_min + scan.angle_increment * i as f64;
        let (sa, ca) = a.sin_cos();
        let n = if blocked && a.is_finite() {
            steps + 1
        } else {
            0
        };
        (0..n).map(move |k| {
            let rr = r0 + (r1 - r0) * k as f64 / steps.max(1) as f64;
            [origin[0] + rr * ca, origin[1] + rr * sa]
        })
    })
}

/// The perception configuration of both baselines: the defaults.
pub(crate) fn perception_config() -> PerceptionConfig {
    PerceptionConfig::default()
}

/// `x` if finite, else `fallback`: the last guard before a command leaves a
/// baseline.
#[inline]
pub(crate) fn finite_or(x: f64, fallback: f64) -> f64 {
    if x.is_finite() { x } else { fallback }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Hand-made views for the baselines' unit tests.

    use sim2d::map::{Map, StartRegion};
    use sim2d::robot::RobotConfig;
    use sim2d::sensor::SensorConfig;
    use sim2d::{LaserScan, Odometry, Pose2, Twist};

    use crate::controller::RobotSpec;

    /// The default robot and Kinect at 20 Hz.
    pub fn spec() -> RobotSpec {
        RobotSpec {
            body: RobotConfig::default(),
            sensor: SensorConfig::kinect(),
            control_dt: 0.05,
        }
    }

    /// A Kinect scan from `pose` of the segments `walls` (each `[x0, y0,
    /// x1, y1]`, world frame), exact ranges, `+∞` where nothing is hit.
    pub fn scan_of(spec: &RobotSpec, pose: Pose2, stamp: f64, walls: &[[f64; 4]]) -> LaserScan {
        let s = &spec.sensor;
        let n = s.n_beams;
        let inc = s.fov / (n - 1) as f64;
        let angle_min = -0.5 * s.fov;
        let ranges = (0..n)
            .map(|i| {
                let a = pose.theta + angle_min + inc * i as f64;
                let (dx, dy) = (a.cos(), a.sin());
                let mut best = f64::INFINITY;
                for w in walls {
                    // Ray–segment intersection.
                    let (ex, ey) = (w[2] - w[0], w[3] - w[1]);
                    let den = dx * ey - dy * ex;
                    if den.abs() < 1e-12 {
                        continue;
                    }
                    let (qx, qy) = (w[0] - pose.x, w[1] - pose.y);
                    let t = (qx * ey - qy * ex) / den;
                    let u = (qx * dy - qy * dx) / den;
                    if t > 0.0 && (0.0..=1.0).contains(&u) {
                        best = best.min(t);
                    }
                }
                if best < s.range_min {
                    f64::NEG_INFINITY
                } else if best > s.range_max {
                    f64::INFINITY
                } else {
                    best
                }
            })
            .collect();
        LaserScan {
            stamp,
            angle_min,
            angle_max: -angle_min,
            angle_increment: inc,
            range_min: s.range_min,
            range_max: s.range_max,
            ranges,
        }
    }

    /// Odometry at `pose` with twist `twist`.
    pub fn odom(pose: Pose2, twist: Twist) -> Odometry {
        Odometry { pose, twist }
    }

    /// An empty 7.5 × 5 m room with the goal at `goal`.
    pub fn room(goal: [f64; 2]) -> Map {
        Map {
            name: "room".into(),
            size: [7.5, 5.0],
            obstacles: vec![],
            goal,
            start: StartRegion {
                x: [0.5, 1.0],
                y: [2.0, 3.0],
                theta: [0.0, 0.0],
            },
            moving: vec![],
        }
    }
}
