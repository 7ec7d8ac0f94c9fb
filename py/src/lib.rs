//! Python bindings of gmrnav: conversions and errors only; every algorithm
//! lives in the Rust crates. The Python package `gmrnav` (in `python/`)
//! wraps this extension module, `gmrnav._gmrnav`.

pub mod byo;
pub mod control;
pub mod conv;
pub mod errors;
pub mod gmm;
pub mod gym;
pub mod preprocess;
pub mod scale;
pub mod sim;

use pyo3::prelude::*;

/// Test-only, not part of the API: panics inside Rust with `message`, at
/// the boundary every function has, so that the test suite sees a real
/// panic reach Python as `InternalError` (no input makes gmrnav panic).
#[pyfunction]
fn _panic_for_tests(message: &str) -> PyResult<()> {
    errors::guard(|| panic!("{message}"))
}

/// The extension module.
#[pymodule]
fn _gmrnav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<gmm::Mixture>()?;
    m.add_function(wrap_pyfunction!(gmm::fit, m)?)?;
    m.add_function(wrap_pyfunction!(gmm::select_n_components, m)?)?;
    m.add_function(wrap_pyfunction!(gmm::selection_task, m)?)?;
    m.add_function(wrap_pyfunction!(gmm::combine_selection, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess::dtw, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess::trim_still_range, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess::moving_average, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess::savitzky_golay, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess::unwrap, m)?)?;
    m.add_function(wrap_pyfunction!(preprocess::resample, m)?)?;
    m.add_class::<sim::World>()?;
    m.add_class::<sim::Observation>()?;
    m.add_class::<sim::Odometry>()?;
    m.add_class::<sim::LaserScan>()?;
    m.add_function(wrap_pyfunction!(sim::read_run, m)?)?;
    m.add_class::<control::Controller>()?;
    m.add_class::<control::Demonstrator>()?;
    m.add_class::<control::TrackingPolicy>()?;
    m.add_function(wrap_pyfunction!(control::run_episode, m)?)?;
    m.add_function(wrap_pyfunction!(control::train_policy, m)?)?;
    m.add_class::<byo::SensorView>()?;
    m.add_class::<gym::EnvState>()?;
    m.add_class::<gym::VecEnvState>()?;
    scale::register(m)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
