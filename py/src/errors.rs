//! The one boundary where Rust errors become Python exceptions. The
//! exception classes live in `gmrnav/errors.py` (so that they can derive
//! from several built-in exceptions, e.g. `ValueError` and `TypeError`);
//! this module maps every error enum of the crates onto them and turns a
//! panic into `InternalError` so that no panic ever reaches Python.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Mutex, MutexGuard};

use control::ControlError;
use gmm_core::GmmError;
use pyo3::{PyErr, PyResult, Python};
use sim2d::SimError;

#[allow(missing_docs)] // the doc is the Python class's
mod classes {
    pyo3::import_exception!(gmrnav.errors, InvalidInputError);
    pyo3::import_exception!(gmrnav.errors, ShapeError);
    pyo3::import_exception!(gmrnav.errors, DTypeError);
    pyo3::import_exception!(gmrnav.errors, NonFiniteError);
    pyo3::import_exception!(gmrnav.errors, ParameterError);
    pyo3::import_exception!(gmrnav.errors, FitError);
    pyo3::import_exception!(gmrnav.errors, ModelFileError);
    pyo3::import_exception!(gmrnav.errors, MapError);
    pyo3::import_exception!(gmrnav.errors, RecordingError);
    pyo3::import_exception!(gmrnav.errors, FileError);
    pyo3::import_exception!(gmrnav.errors, PlanningError);
    pyo3::import_exception!(gmrnav.errors, ControllerError);
    pyo3::import_exception!(gmrnav.errors, InternalError);
}
pub use classes::*;

/// Maps a gmm-core error onto the exception a Python user expects.
pub fn gmm(e: GmmError) -> PyErr {
    let msg = e.to_string();
    match e {
        GmmError::InvalidParameter { .. } => ParameterError::new_err(msg),
        GmmError::NonFinite { .. } => NonFiniteError::new_err(msg),
        GmmError::ShapeMismatch { .. } | GmmError::TooFewSamples { .. } => ShapeError::new_err(msg),
        GmmError::NotPositiveDefinite { .. }
        | GmmError::EmptyComponent { .. }
        | GmmError::Numerical { .. }
        | GmmError::Singular { .. } => FitError::new_err(msg),
        // A failed fit inside the sweep keeps the class of its cause.
        GmmError::Selection { source, .. } => {
            let inner = gmm(*source);
            Python::attach(|py| {
                let ty = inner.get_type(py);
                PyErr::from_type(ty, msg)
            })
        }
        GmmError::ModelFile { .. } => ModelFileError::new_err(msg),
    }
}

/// Maps a sim2d error.
pub fn sim(e: SimError) -> PyErr {
    let msg = e.to_string();
    match e {
        SimError::Map { .. } => MapError::new_err(msg),
        SimError::InvalidArgument { .. } => ParameterError::new_err(msg),
        SimError::Recording { .. } => RecordingError::new_err(msg),
        SimError::Io { .. } => FileError::new_err(msg),
    }
}

/// Maps a control error.
pub fn control(e: ControlError) -> PyErr {
    let msg = e.to_string();
    match e {
        ControlError::InvalidArgument { .. } => ParameterError::new_err(msg),
        ControlError::Blocked { .. } | ControlError::NoPath { .. } => PlanningError::new_err(msg),
        ControlError::NotReset(_) | ControlError::NonFiniteCommand { .. } => {
            ControllerError::new_err(msg)
        }
        ControlError::Sim(s) => sim(s),
        ControlError::Gmm(g) => gmm(g),
        ControlError::Dataset { .. } => InvalidInputError::new_err(msg),
        ControlError::Model { .. } => ModelFileError::new_err(msg),
        ControlError::File(_) => FileError::new_err(msg),
    }
}

/// `Result` of any of the crates → `PyResult`, with the mapping above.
pub trait IntoPyResult<T> {
    /// Converts the error.
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for Result<T, GmmError> {
    fn py(self) -> PyResult<T> {
        self.map_err(gmm)
    }
}

impl<T> IntoPyResult<T> for Result<T, SimError> {
    fn py(self) -> PyResult<T> {
        self.map_err(sim)
    }
}

impl<T> IntoPyResult<T> for Result<T, ControlError> {
    fn py(self) -> PyResult<T> {
        self.map_err(control)
    }
}

/// Runs `f`, turning a panic into `InternalError` (with the panic message)
/// instead of pyo3's `PanicException`, which derives from `BaseException`
/// and would escape `except Exception`.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(InternalError::new_err(format!(
                "internal error (a bug in gmrnav, please report it): {what}"
            )))
        }
    }
}

/// Locks a mutex of a Python object; a mutex poisoned by an earlier caught
/// panic means the object's state is unknown, which is reported, not hidden.
pub fn lock<'a, T>(m: &'a Mutex<T>, what: &str) -> PyResult<MutexGuard<'a, T>> {
    m.lock().map_err(|_| {
        InternalError::new_err(format!(
            "this {what} is in an unknown state after an internal error; create a new one"
        ))
    })
}
