//! Bring your own controller: a Python object with `reset(view, obs)` and
//! `command(obs) -> (v, omega)` driven by the control crate's episode loop
//! as a [`SensorController`], side by side with the built-in ones.
//!
//! # Rules
//! - It sees what the built-in learned policies see and nothing more: at
//!   reset a [`SensorView`] (clock, odometry, scan with ±∞ kept, goal in the
//!   world frame, the robot's specification), and at every step the
//!   observation dict of `gmrnav.gym` built from that same view (scan with
//!   +∞ read as `range_max` and −∞ as 0, odometry pose and twist, goal in
//!   the body frame). So a controller written for `gmrnav.gym` runs in
//!   `run_episode` unchanged. Its clock is the step count: each command
//!   lasts `view.control_dt`.
//! - The loop runs without the GIL; each call takes it for the call only.
//! - A Python exception inside the controller stops the episode and is
//!   raised as `ControllerError` naming the controller, the method and the
//!   time, with the original exception as its `__cause__`; so is a command
//!   that is not two finite numbers.
//! - The controller must not use the world it is driving: the episode holds
//!   its lock on the controller's own thread, so the world refuses every
//!   call meanwhile (a `ControllerError`, raised through the controller)
//!   instead of deadlocking.
//!
//! # Choices
//! - **A control-crate [`RsController`]**, not a special case of the
//!   episode loop: anything that takes a boxed controller (the evaluation's
//!   per-run factories, a later `gmrnav.scale.evaluate(...,
//!   controllers=[...])`) takes a Python one the same way. A factory there
//!   would give each run its own object (`copy.deepcopy` of the one given),
//!   since a controller keeps state between steps; the GIL serialises the
//!   Python calls, so such runs are correct on rayon but gain little from it.
//! - **The error is kept aside** and raised by the binding after the loop
//!   returns: the control crate's error type stays free of Python, and the
//!   original exception survives as `__cause__` with its traceback.

use control::ControlError;
use control::controller::{
    Access, Controller as RsController, SensorController, SensorView as RsView,
};
use numpy::PyArray1;
use pyo3::prelude::*;
use sim2d::{Observation as SimObs, Twist};

use crate::conv::{vec_out, vector_len};
use crate::errors::ControllerError;
use crate::gym::obs_dict;
use crate::sim::{LaserScan, Odometry};

/// What a controller is given at reset: the sensor-side view of the
/// control crate (clock, odometry, scan, goal, the robot's specification).
#[pyclass(module = "gmrnav._gmrnav", frozen)]
pub struct SensorView {
    t: f64,
    odom: sim2d::Odometry,
    scan: sim2d::LaserScan,
    goal: [f64; 2],
    spec: control::controller::RobotSpec,
}

impl SensorView {
    /// A copy of `view`.
    pub fn of(view: &RsView<'_>) -> Self {
        Self {
            t: view.t,
            odom: view.odom,
            scan: view.scan.clone(),
            goal: view.goal,
            spec: *view.spec,
        }
    }
}

#[pymethods]
impl SensorView {
    /// Time (s since reset).
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }
    /// Wheel odometry (pose in the odometry frame, measured twist).
    #[getter]
    fn odom(&self) -> Odometry {
        Odometry { inner: self.odom }
    }
    /// The latest scan (+inf: no return, -inf: closer than range_min).
    #[getter]
    fn scan(&self) -> LaserScan {
        LaserScan {
            inner: self.scan.clone(),
        }
    }
    /// The navigation goal (x, y) in the world (= odometry at reset) frame.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.goal)
    }
    /// The control period (s): one command lasts this long.
    #[getter]
    fn control_dt(&self) -> f64 {
        self.spec.control_dt
    }
    /// The robot's radius (m).
    #[getter]
    fn radius(&self) -> f64 {
        self.spec.body.radius
    }
    /// The robot's maximum |v| (m/s).
    #[getter]
    fn max_v(&self) -> f64 {
        self.spec.body.max_v
    }
    /// The robot's maximum |omega| (rad/s).
    #[getter]
    fn max_omega(&self) -> f64 {
        self.spec.body.max_omega
    }
    /// The robot's maximum |dv/dt| (m/s²).
    #[getter]
    fn max_accel(&self) -> f64 {
        self.spec.body.max_accel
    }
    /// The robot's maximum |domega/dt| (rad/s²).
    #[getter]
    fn max_alpha(&self) -> f64 {
        self.spec.body.max_alpha
    }
    /// The sensor's mount offset ahead of the centre (m).
    #[getter]
    fn mount_offset(&self) -> f64 {
        self.spec.sensor.mount_offset
    }
    fn __repr__(&self) -> String {
        format!(
            "SensorView(t={:.3}, n_beams={}, goal=({:.3}, {:.3}))",
            self.t,
            self.scan.ranges.len(),
            self.goal[0],
            self.goal[1]
        )
    }
}

/// Where the controllers of a batch of runs leave the first error that
/// stopped one of them (what, and the exception): each run's controller is
/// dropped inside the control crate's run, so its own slot is gone by the
/// time the batch returns.
pub type ErrorSink = std::sync::Arc<std::sync::Mutex<Option<(String, PyErr)>>>;

/// A Python controller as a control-crate controller (module docs).
pub struct PyController {
    obj: Py<PyAny>,
    name: String,
    /// What stopped the episode (where, and the exception), kept for the caller.
    error: Option<(String, PyErr)>,
    /// Also told the first error, when set ([`PyController::with_sink`]).
    sink: Option<ErrorSink>,
}

impl PyController {
    /// Wraps `obj`, or None when it has no `reset` and `command` methods.
    pub fn new(obj: &Bound<'_, PyAny>) -> PyResult<Option<Self>> {
        for m in ["reset", "command"] {
            if !obj.hasattr(m)? || !obj.getattr(m)?.is_callable() {
                return Ok(None);
            }
        }
        let name = match obj
            .getattr("name")
            .ok()
            .and_then(|n| n.extract::<String>().ok())
        {
            Some(n) => n,
            None => obj.get_type().qualname()?.to_string(),
        };
        Ok(Some(Self {
            obj: obj.clone().unbind(),
            name,
            error: None,
            sink: None,
        }))
    }

    /// The same controller, also leaving its error in `sink` (the first
    /// error of the batch wins).
    pub fn with_sink(mut self, sink: ErrorSink) -> Self {
        self.sink = Some(sink);
        self
    }

    /// The controller's name: its `name` attribute, else its class name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// After a failed episode: the Python error to raise, if the failure
    /// was this controller's.
    pub fn take_error(&mut self, py: Python<'_>) -> Option<PyErr> {
        self.error.take().map(|(what, e)| {
            let err = ControllerError::new_err(format!("controller `{}`: {what}", self.name));
            err.set_cause(py, Some(e));
            err
        })
    }

    fn fail(&mut self, what: &str, t: f64, e: PyErr) -> ControlError {
        let (msg, copy) = Python::attach(|py| {
            let msg = format!(
                "{what} at t = {t:.2} s raised {}: {}",
                e.get_type(py)
                    .qualname()
                    .map(|n| n.to_string())
                    .unwrap_or_default(),
                e.value(py)
            );
            (msg, self.sink.as_ref().map(|_| e.clone_ref(py)))
        });
        if let (Some(sink), Some(copy)) = (&self.sink, copy)
            && let Ok(mut slot) = sink.lock()
            && slot.is_none()
        {
            *slot = Some((msg.clone(), copy));
        }
        self.error = Some((msg, e));
        ControlError::InvalidArgument {
            name: "controller",
            reason: format!("Python controller `{}` raised in {what}", self.name),
        }
    }

    fn obs(py: Python<'_>, view: &RsView<'_>) -> PyResult<Py<PyAny>> {
        // The dict is built from the view alone: nothing else is in reach.
        let obs = SimObs {
            t: view.t,
            odom: view.odom,
            scan: view.scan.clone(),
            ..SimObs::default()
        };
        Ok(obs_dict(py, &obs, view.goal)?.into_any().unbind())
    }
}

impl SensorController for PyController {
    fn reset(&mut self, view: &RsView<'_>) -> control::Result<()> {
        let r = Python::attach(|py| -> PyResult<()> {
            let v = Py::new(py, SensorView::of(view))?;
            let obs = Self::obs(py, view)?;
            self.obj.call_method1(py, "reset", (v, obs))?;
            Ok(())
        });
        r.map_err(|e| self.fail("reset()", view.t, e))
    }

    fn command(&mut self, view: &RsView<'_>) -> control::Result<Twist> {
        let r = Python::attach(|py| -> PyResult<Twist> {
            let obs = Self::obs(py, view)?;
            let out = self.obj.call_method1(py, "command", (obs,))?;
            let c = vector_len(out.bind(py), "the command (v, omega)", 2)?;
            Ok(Twist {
                v: c[0],
                omega: c[1],
            })
        });
        r.map_err(|e| self.fail("command()", view.t, e))
    }
}

impl RsController for PyController {
    fn name(&self) -> &str {
        &self.name
    }
    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}
