//! The demonstrator: the stand-in for the ROS navigation stack the paper used
//! to drive its demonstrations. An inflated costmap of the map
//! ([`self::grid`]), a global A* plan from the start to the goal
//! ([`self::planner`]) and a pure-pursuit follower that uses the depth scan
//! ([`self::follower`]).
//!
//! It is a [`MapAwareController`]: it needs the map to plan, and it plans once
//! per episode, at [`MapAwareController::reset`], from its [`Localisation`]
//! (the ground-truth pose, the stand-in for the pose a localisation stack such
//! as AMCL would supply), and follows that pose; odometry drift therefore does
//! not bend the demonstrations. The grid is rebuilt only when the map's static
//! geometry changes.

pub mod follower;
pub mod geometry;
pub mod grid;
pub mod path;
pub mod planner;
pub mod variation;

use sim2d::Twist;
use sim2d::map::{Map, Obstacle};
use sim2d::world::WorldConfig;

use self::follower::{FollowerConfig, FollowerState, follow};
use self::grid::{GridConfig, OccupancyGrid};
use self::path::Path;
use self::planner::{PlannerConfig, plan};
use crate::controller::{Access, Controller, Localisation, MapAwareController, SensorView};
use crate::error::{ControlError, Result, positive};

/// Parameters of the demonstrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstratorConfig {
    /// The costmap.
    pub grid: GridConfig,
    /// The global planner.
    pub planner: PlannerConfig,
    /// The local follower.
    pub follower: FollowerConfig,
    /// Control period (s); default 0.05 (20 Hz).
    pub control_dt: f64,
}

impl Default for DemonstratorConfig {
    fn default() -> Self {
        Self::for_world(&WorldConfig::default())
    }
}

impl DemonstratorConfig {
    /// Defaults matched to a world: the robot's radius and limits, the sensor's
    /// mount offset and the control period.
    pub fn for_world(world: &WorldConfig) -> Self {
        let r = &world.robot;
        let grid = GridConfig {
            robot_radius: r.radius,
            ..GridConfig::default()
        };
        let follower = FollowerConfig {
            max_v: r.max_v,
            max_omega: r.max_omega,
            max_accel: r.max_accel,
            max_alpha: r.max_alpha,
            robot_radius: r.radius,
            sensor_offset: [world.sensor.mount_offset, 0.0],
            ..FollowerConfig::default()
        };
        let mut follower = follower;
        follower.cruise_v = follower.cruise_v.min(r.max_v);
        follower.decel = follower.decel.min(r.max_accel);
        Self {
            grid,
            planner: PlannerConfig::default(),
            follower,
            control_dt: 1.0 / world.control_hz,
        }
    }

    /// Checks every part.
    pub fn validate(&self) -> Result<()> {
        self.grid.validate()?;
        self.planner.validate()?;
        self.follower.validate()?;
        positive("DemonstratorConfig.control_dt", self.control_dt)
    }
}

/// What the costmap depends on: the map's size and static obstacles.
type GridKey = ([f64; 2], Vec<Obstacle>);

/// The planner-and-follower controller that records the demonstrations.
#[derive(Debug, Clone)]
pub struct Demonstrator {
    config: DemonstratorConfig,
    grid: Option<(GridKey, OccupancyGrid)>,
    path: Option<Path>,
    state: FollowerState,
}

impl Demonstrator {
    /// A demonstrator with validated parameters.
    pub fn new(config: DemonstratorConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            grid: None,
            path: None,
            state: FollowerState::default(),
        })
    }

    /// Its parameters.
    pub fn config(&self) -> &DemonstratorConfig {
        &self.config
    }

    /// The current plan (after a reset).
    pub fn path(&self) -> Option<&Path> {
        self.path.as_ref()
    }

    /// The costmap of the last map (after a reset).
    pub fn grid(&self) -> Option<&OccupancyGrid> {
        self.grid.as_ref().map(|(_, g)| g)
    }

    /// The follower's state.
    pub fn state(&self) -> &FollowerState {
        &self.state
    }
}

impl Controller for Demonstrator {
    fn name(&self) -> &str {
        "demonstrator"
    }

    fn access(&mut self) -> Access<'_> {
        Access::MapAware(self)
    }
}

impl MapAwareController for Demonstrator {
    fn reset(&mut self, map: &Map, view: &SensorView<'_>, loc: &Localisation) -> Result<()> {
        let key: GridKey = (map.size, map.obstacles.clone());
        if self.grid.as_ref().is_none_or(|(k, _)| *k != key) {
            let grid = OccupancyGrid::from_map(map, &self.config.grid)?;
            self.grid = Some((key, grid));
        }
        let grid = self
            .grid()
            .ok_or_else(|| ControlError::NotReset(self.name().into()))?;
        self.path = Some(plan(
            grid,
            [loc.pose.x, loc.pose.y],
            view.goal,
            &self.config.planner,
        )?);
        self.state = FollowerState::default();
        Ok(())
    }

    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> Result<Twist> {
        let path = self
            .path
            .as_ref()
            .ok_or_else(|| ControlError::NotReset("demonstrator".into()))?;
        follow(
            &self.config.follower,
            &mut self.state,
            &loc.pose,
            path,
            view.scan,
            self.config.control_dt,
        )
    }
}
