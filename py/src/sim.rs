//! sim2d for Python: `World`, its observations, recording to MCAP and
//! reading a recording back as numpy arrays.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim2d::map::Map;
use sim2d::record::{Frame, Recorder};
use sim2d::sensor::SensorConfig;
use sim2d::world::{World as SimWorld, WorldConfig};
use sim2d::{LaserScan as SimScan, Observation as SimObs, Pose2, Twist};

use crate::conv::{Seed, rows_out, vec_out, vector_len};
use crate::errors::{ControllerError, IntoPyResult, ParameterError, RecordingError, guard, lock};

/// A world and the recording in progress, if any.
pub struct WorldState {
    /// The simulator.
    pub world: SimWorld,
    /// Where steps are recorded, between `record` and `finish_recording`.
    pub recorder: Option<Recorder>,
}

/// A simulated world with one TurtleBot (sim2d's `World`).
#[pyclass(module = "gmrnav._gmrnav")]
pub struct World {
    /// The state; a mutex so that heavy calls can run without the GIL.
    pub state: Mutex<WorldState>,
    /// Set while `run_episode` drives a Python controller in this world:
    /// the controller runs on the thread that holds the lock, so its use of
    /// the world must be an error, not a deadlock.
    pub busy: AtomicBool,
}

fn config(
    sensor: &str,
    control_hz: f64,
    physics_hz: f64,
    odom_slip: f64,
    scan_noise: bool,
) -> PyResult<WorldConfig> {
    let mut sensor = match sensor {
        "kinect" => SensorConfig::kinect(),
        "lidar360" => SensorConfig::lidar360(),
        other => {
            return Err(ParameterError::new_err(format!(
                "sensor is {other:?}; it must be \"kinect\" or \"lidar360\""
            )));
        }
    };
    sensor.noise = scan_noise;
    Ok(WorldConfig {
        sensor,
        control_hz,
        physics_hz,
        odom_slip,
        ..WorldConfig::default()
    })
}

impl World {
    fn build(map: Map, cfg: WorldConfig) -> PyResult<Self> {
        guard(|| {
            let world = SimWorld::new(&map, cfg).py()?;
            Ok(World {
                state: Mutex::new(WorldState {
                    world,
                    recorder: None,
                }),
                busy: AtomicBool::new(false),
            })
        })
    }
}

impl World {
    /// Locks the state, or refuses while a Python controller drives this
    /// world (see `busy`).
    pub fn lock(&self) -> PyResult<MutexGuard<'_, WorldState>> {
        if self.busy.load(Ordering::Acquire) {
            return Err(ControllerError::new_err(
                "this World is in use by run_episode: a controller must not use the world it drives \
                 (it sees the world through its view and observation)",
            ));
        }
        lock(&self.state, "World")
    }
}

/// Reads a pose given as (x, y, theta).
pub fn pose_in(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Pose2> {
    let p = vector_len(obj, name, 3)?;
    Ok(Pose2 {
        x: p[0],
        y: p[1],
        theta: p[2],
    })
}

#[pymethods]
impl World {
    /// A world on a built-in map ("task1" or "task2").
    #[staticmethod]
    #[pyo3(signature = (name, *, sensor = "kinect", control_hz = 20.0, physics_hz = 100.0,
        odom_slip = 0.0, scan_noise = false))]
    fn from_map(
        name: &str,
        sensor: &str,
        control_hz: f64,
        physics_hz: f64,
        odom_slip: f64,
        scan_noise: bool,
    ) -> PyResult<Self> {
        let map = Map::builtin(name).py()?;
        Self::build(
            map,
            config(sensor, control_hz, physics_hz, odom_slip, scan_noise)?,
        )
    }

    /// A world on a map file (JSON, see sim2d's README).
    #[staticmethod]
    #[pyo3(signature = (path, *, sensor = "kinect", control_hz = 20.0, physics_hz = 100.0,
        odom_slip = 0.0, scan_noise = false))]
    fn load(
        path: PathBuf,
        sensor: &str,
        control_hz: f64,
        physics_hz: f64,
        odom_slip: f64,
        scan_noise: bool,
    ) -> PyResult<Self> {
        let map = Map::load(&path).py()?;
        Self::build(
            map,
            config(sensor, control_hz, physics_hz, odom_slip, scan_noise)?,
        )
    }

    /// A world on a map given as JSON text.
    #[staticmethod]
    #[pyo3(signature = (text, *, sensor = "kinect", control_hz = 20.0, physics_hz = 100.0,
        odom_slip = 0.0, scan_noise = false))]
    fn from_json(
        text: &str,
        sensor: &str,
        control_hz: f64,
        physics_hz: f64,
        odom_slip: f64,
        scan_noise: bool,
    ) -> PyResult<Self> {
        let map = Map::from_json(text, "map text").py()?;
        Self::build(
            map,
            config(sensor, control_hz, physics_hz, odom_slip, scan_noise)?,
        )
    }

    /// Puts the robot at `pose` (x, y, theta) at rest, or, when `pose` is
    /// None, at a start drawn from the map's start region with `seed`.
    #[pyo3(signature = (pose = None, seed = Seed(0)), text_signature = "(self, pose=None, seed=0)")]
    fn reset(
        &self,
        py: Python<'_>,
        pose: Option<&Bound<'_, PyAny>>,
        seed: Seed,
    ) -> PyResult<Observation> {
        let Seed(seed) = seed;
        let pose = pose.map(|p| pose_in(p, "pose")).transpose()?;
        // The lock is taken and released without the GIL, so that a thread
        // waiting for it while holding the GIL cannot deadlock with us.
        let obs = py.detach(|| {
            guard(|| {
                let mut s = self.lock()?;
                let pose = pose.unwrap_or_else(|| {
                    s.world
                        .map()
                        .sample_start(&mut ChaCha8Rng::seed_from_u64(seed))
                });
                s.world.reset(pose, seed).py()
            })
        })?;
        Ok(Observation { inner: obs })
    }

    /// Advances one control period with command (v m/s, omega rad/s).
    /// While recording, the frame (the current observation and this
    /// command) is written first.
    fn step(&self, py: Python<'_>, v: f64, omega: f64) -> PyResult<Observation> {
        let cmd = Twist { v, omega };
        let obs = py.detach(|| {
            guard(|| {
                let mut s = self.lock()?;
                let s = &mut *s;
                if let Some(rec) = s.recorder.as_mut() {
                    let goal = s.world.map().goal;
                    rec.write(&Frame::from_observation(s.world.observation(), cmd, goal))
                        .py()?;
                }
                s.world.step(cmd).py()
            })
        })?;
        Ok(Observation { inner: obs })
    }

    /// Starts recording every following `step` to the MCAP file `path`
    /// (written as `path.partial` until `finish_recording`).
    fn record(&self, path: PathBuf) -> PyResult<()> {
        let mut s = self.lock()?;
        if let Some(r) = &s.recorder {
            return Err(RecordingError::new_err(format!(
                "already recording to {}; call finish_recording() first",
                r.path().display()
            )));
        }
        let rec = guard(|| Recorder::create(&path, s.world.map()).py())?;
        s.recorder = Some(rec);
        Ok(())
    }

    /// Finishes the recording; returns the path of the complete file.
    fn finish_recording(&self) -> PyResult<PathBuf> {
        let mut s = self.lock()?;
        let rec = s
            .recorder
            .take()
            .ok_or_else(|| RecordingError::new_err("not recording; call record(path) first"))?;
        guard(|| rec.finish().py())
    }

    /// Whether a recording is in progress.
    #[getter]
    fn recording(&self) -> PyResult<bool> {
        Ok(self.lock()?.recorder.is_some())
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.lock()?.world.time())
    }

    /// Ground-truth pose (x, y, theta).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.lock()?.world.pose();
        Ok(vec_out(py, &[p.x, p.y, p.theta]))
    }

    /// The latest observation.
    #[getter]
    fn observation(&self) -> PyResult<Observation> {
        Ok(Observation {
            inner: self.lock()?.world.observation().clone(),
        })
    }

    /// Contacts started since the last reset.
    #[getter]
    fn contact_count(&self) -> PyResult<u64> {
        Ok(self.lock()?.world.contact_count())
    }

    /// The map's name.
    #[getter]
    fn map_name(&self) -> PyResult<String> {
        Ok(self.lock()?.world.map().name.clone())
    }

    /// The map's goal (x, y).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.lock()?.world.map().goal;
        Ok(vec_out(py, &g))
    }

    /// The map's size (width, height) in m.
    #[getter]
    fn size<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.lock()?.world.map().size;
        Ok(vec_out(py, &g))
    }

    /// The map as JSON text (the map file format).
    #[getter]
    fn map_json(&self) -> PyResult<String> {
        Ok(self.lock()?.world.map().to_json())
    }

    /// The robot's radius (m).
    #[getter]
    fn robot_radius(&self) -> PyResult<f64> {
        Ok(self.lock()?.world.config().robot.radius)
    }

    /// Exact distance (m) from point (x, y) to the nearest static obstacle or wall.
    fn distance_to_obstacles(&self, point: &Bound<'_, PyAny>) -> PyResult<f64> {
        let p = vector_len(point, "point", 2)?;
        Ok(self.lock()?.world.map().distance_to_obstacles([p[0], p[1]]))
    }

    fn __repr__(&self) -> PyResult<String> {
        let s = self.lock()?;
        let p = s.world.pose();
        Ok(format!(
            "World(map={:?}, t={:.2}, pose=({:.3}, {:.3}, {:.3}))",
            s.world.map().name,
            s.world.time(),
            p.x,
            p.y,
            p.theta
        ))
    }
}

/// What the robot senses after a reset or a step.
#[pyclass(module = "gmrnav._gmrnav", frozen)]
pub struct Observation {
    /// The observation.
    pub inner: SimObs,
}

#[pymethods]
impl Observation {
    /// Time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.inner.t
    }
    /// Ground-truth pose (x, y, theta).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = self.inner.pose;
        vec_out(py, &[p.x, p.y, p.theta])
    }
    /// Wheel odometry.
    #[getter]
    fn odom(&self) -> Odometry {
        Odometry {
            inner: self.inner.odom,
        }
    }
    /// The latest depth scan.
    #[getter]
    fn scan(&self) -> LaserScan {
        LaserScan {
            inner: self.inner.scan.clone(),
        }
    }
    /// Closest point of the latest scan (x, y) in the world frame, or None.
    #[getter]
    fn closest_point<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.closest_point.map(|p| vec_out(py, &p))
    }
    /// Whether the robot touched something during the last step.
    #[getter]
    fn collided(&self) -> bool {
        self.inner.collided
    }
    /// Contacts started since the reset.
    #[getter]
    fn contact_count(&self) -> u64 {
        self.inner.contact_count
    }
    fn __repr__(&self) -> String {
        let p = self.inner.pose;
        format!(
            "Observation(t={:.3}, pose=({:.3}, {:.3}, {:.3}), collided={})",
            self.inner.t, p.x, p.y, p.theta, self.inner.collided
        )
    }
}

/// Wheel odometry: pose (x, y, theta) and twist (v, omega).
#[pyclass(module = "gmrnav._gmrnav", frozen)]
pub struct Odometry {
    /// The odometry.
    pub inner: sim2d::Odometry,
}

#[pymethods]
impl Odometry {
    /// Odometry pose (x, y, theta).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let p = self.inner.pose;
        vec_out(py, &[p.x, p.y, p.theta])
    }
    /// Measured twist (v, omega).
    #[getter]
    fn twist<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &[self.inner.twist.v, self.inner.twist.omega])
    }
    fn __repr__(&self) -> String {
        let (p, t) = (self.inner.pose, self.inner.twist);
        format!(
            "Odometry(pose=({:.3}, {:.3}, {:.3}), twist=({:.3}, {:.3}))",
            p.x, p.y, p.theta, t.v, t.omega
        )
    }
}

/// A ROS-style laser scan: `ranges[i]` at `angle_min + i * angle_increment`
/// (robot frame, counter-clockwise), +inf where there is no return.
#[pyclass(module = "gmrnav._gmrnav", frozen)]
pub struct LaserScan {
    /// The scan.
    pub inner: SimScan,
}

#[pymethods]
impl LaserScan {
    /// Time of the scan (s).
    #[getter]
    fn stamp(&self) -> f64 {
        self.inner.stamp
    }
    /// Angle of the first beam (rad).
    #[getter]
    fn angle_min(&self) -> f64 {
        self.inner.angle_min
    }
    /// Angle of the last beam (rad).
    #[getter]
    fn angle_max(&self) -> f64 {
        self.inner.angle_max
    }
    /// Angle between beams (rad).
    #[getter]
    fn angle_increment(&self) -> f64 {
        self.inner.angle_increment
    }
    /// Minimum valid range (m).
    #[getter]
    fn range_min(&self) -> f64 {
        self.inner.range_min
    }
    /// Maximum range (m).
    #[getter]
    fn range_max(&self) -> f64 {
        self.inner.range_max
    }
    /// Ranges (n_beams,) in m.
    #[getter]
    fn ranges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.inner.ranges)
    }
    /// Beam angles (n_beams,) in the robot frame (rad).
    #[getter]
    fn angles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let s = &self.inner;
        let a: Vec<f64> = (0..s.ranges.len())
            .map(|i| s.angle_min + i as f64 * s.angle_increment)
            .collect();
        vec_out(py, &a)
    }
    fn __len__(&self) -> usize {
        self.inner.ranges.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "LaserScan(stamp={:.3}, n_beams={}, angle_min={:.4}, angle_max={:.4})",
            self.inner.stamp,
            self.inner.ranges.len(),
            self.inner.angle_min,
            self.inner.angle_max
        )
    }
}

/// Reads a recorded run into a dict of numpy arrays (see `gmrnav.sim.read_run`).
#[pyfunction]
pub fn read_run<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let run = py.detach(|| guard(|| sim2d::read::read_run(&path).py()))?;
    let d = PyDict::new(py);
    let n = run.len();
    let poses =
        |ps: &[Pose2]| -> Vec<[f64; 3]> { ps.iter().map(|p| [p.x, p.y, p.theta]).collect() };
    d.set_item("map_name", &run.map_name)?;
    d.set_item("map_json", run.map.to_json())?;
    d.set_item("goal", vec_out(py, &run.goal))?;
    d.set_item("t", vec_out(py, &run.t))?;
    d.set_item("pose", rows_out(py, &poses(&run.pose)))?;
    let odom_pose: Vec<Pose2> = run.odom.iter().map(|o| o.pose).collect();
    d.set_item("odom_pose", rows_out(py, &poses(&odom_pose)))?;
    let twist: Vec<[f64; 2]> = run
        .odom
        .iter()
        .map(|o| [o.twist.v, o.twist.omega])
        .collect();
    d.set_item("odom_twist", rows_out(py, &twist))?;
    let cmd: Vec<[f64; 2]> = run.cmd.iter().map(|c| [c.v, c.omega]).collect();
    d.set_item("cmd", rows_out(py, &cmd))?;
    // numpy has no missing value for floats other than NaN; the mask says
    // which rows are real.
    let cp: Vec<[f64; 2]> = run
        .closest_point
        .iter()
        .map(|p| p.unwrap_or([f64::NAN, f64::NAN]))
        .collect();
    let has: Vec<bool> = run.closest_point.iter().map(|p| p.is_some()).collect();
    d.set_item("closest_point", rows_out(py, &cp))?;
    d.set_item("has_closest_point", has.into_pyarray(py))?;
    let beams = run.scans.iter().map(|s| s.ranges.len()).max().unwrap_or(0);
    if run.scans.iter().any(|s| s.ranges.len() != beams) {
        return Err(RecordingError::new_err(format!(
            "{}: scans have different numbers of beams; read them with the Rust reader",
            path.display()
        )));
    }
    let ranges = Array2::from_shape_fn((n, beams), |(i, j)| run.scans[i].ranges[j]);
    d.set_item("ranges", ranges.into_pyarray(py))?;
    let stamps: Vec<f64> = run.scans.iter().map(|s| s.stamp).collect();
    d.set_item("scan_stamp", vec_out(py, &stamps))?;
    if let Some(s) = run.scans.first() {
        for (k, v) in [
            ("angle_min", s.angle_min),
            ("angle_max", s.angle_max),
            ("angle_increment", s.angle_increment),
            ("range_min", s.range_min),
            ("range_max", s.range_max),
        ] {
            d.set_item(k, v)?;
        }
    }
    let contacts: Vec<u64> = run.contacts.clone();
    d.set_item("contacts", contacts.into_pyarray(py))?;
    d.set_item("contact_count", run.contact_count)?;
    let meta = PyDict::new(py);
    for (k, v) in &run.metadata {
        meta.set_item(k, v)?;
    }
    d.set_item("metadata", meta)?;
    Ok(d)
}
