//! DTW and gmm-core's trajectory preprocessing for Python.

use gmm_core::dtw::{dtw as rs_dtw, dtw_multi};
use gmm_core::trajectory::{
    moving_average_columns, resample_uniform, savitzky_golay_columns, trim_still, unwrap_angles,
};
use nalgebra::DMatrix;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::conv::{Int, array, mat_out, vec_out, vector};
use crate::errors::{IntoPyResult, ShapeError, guard};
use crate::gmm::count;

/// A series given as (n,) or (n, d): the matrix and whether it was 1-D.
fn series(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(DMatrix<f64>, bool)> {
    let a = array(obj, name, None)?;
    match a.shape.as_slice() {
        [n] if *n > 0 => Ok((DMatrix::from_column_slice(*n, 1, &a.data), true)),
        [n, d] if *n > 0 && *d > 0 => Ok((crate::conv::from_rows(*n, *d, &a.data), false)),
        s => Err(ShapeError::new_err(format!(
            "{name} must be a non-empty (n,) or (n, d) array, got shape {s:?}"
        ))),
    }
}

/// Same kind of array back: (n,) when the input was 1-D.
fn series_out<'py>(py: Python<'py>, m: &DMatrix<f64>, one_d: bool) -> Bound<'py, PyAny> {
    if one_d {
        vec_out(py, m.as_slice()).into_any()
    } else {
        mat_out(py, m).into_any()
    }
}

fn path_out<'py>(py: Python<'py>, path: &[(usize, usize)]) -> Bound<'py, PyArray2<i64>> {
    Array2::from_shape_fn((path.len(), 2), |(i, j)| {
        let (a, b) = path[i];
        if j == 0 { a as i64 } else { b as i64 }
    })
    .into_pyarray(py)
}

/// DTW: (distance, path (L, 2), correlation). 1-D series use |a − b|; 2-D
/// series (rows = time) the Euclidean distance, with one correlation per column.
#[pyfunction]
#[pyo3(signature = (a, b, band = None))]
pub fn dtw<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    band: Option<Int>,
) -> PyResult<Bound<'py, PyTuple>> {
    let band = band.map(|w| count("band", w, 0)).transpose()?;
    let (a, a1) = series(a, "a")?;
    let (b, b1) = series(b, "b")?;
    if a1 && b1 {
        let r = py.detach(|| guard(|| rs_dtw(a.as_slice(), b.as_slice(), band).py()))?;
        let corr = r.correlation.into_pyobject(py)?.into_any();
        let dist = r.distance.into_pyobject(py)?.into_any();
        PyTuple::new(py, [dist, path_out(py, &r.path).into_any(), corr])
    } else {
        let r = py.detach(|| guard(|| dtw_multi(&a, &b, band).py()))?;
        let corr = r.correlations.into_pyobject(py)?.into_any();
        let dist = r.distance.into_pyobject(py)?.into_any();
        PyTuple::new(py, [dist, path_out(py, &r.path).into_any(), corr])
    }
}

/// The index range [start, stop) to keep once the still head and tail are cut.
#[pyfunction]
#[pyo3(signature = (t, positions, speed_threshold = 0.01))]
pub fn trim_still_range(
    t: &Bound<'_, PyAny>,
    positions: &Bound<'_, PyAny>,
    speed_threshold: f64,
) -> PyResult<(usize, usize)> {
    let t = vector(t, "t")?;
    let (p, _) = series(positions, "positions")?;
    let r = guard(|| trim_still(&t, &p, speed_threshold).py())?;
    Ok((r.start, r.end))
}

/// Centred moving average of each column (or of a 1-D series).
#[pyfunction]
pub fn moving_average<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    window: Int,
) -> PyResult<Bound<'py, PyAny>> {
    let window = count("window", window, 1)?;
    let (m, one) = series(x, "x")?;
    let r = guard(|| moving_average_columns(&m, window).py())?;
    Ok(series_out(py, &r, one))
}

/// Savitzky–Golay smoothing of each column (scipy's savgol_filter, mode="interp").
#[pyfunction]
pub fn savitzky_golay<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    window: Int,
    polyorder: Int,
) -> PyResult<Bound<'py, PyAny>> {
    let window = count("window", window, 1)?;
    let polyorder = count("polyorder", polyorder, 0)?;
    let (m, one) = series(x, "x")?;
    let r = guard(|| savitzky_golay_columns(&m, window, polyorder).py())?;
    Ok(series_out(py, &r, one))
}

/// Removes 2π jumps from a series of angles (as numpy.unwrap).
#[pyfunction]
pub fn unwrap<'py>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let x = vector(x, "x")?;
    let r = guard(|| unwrap_angles(&x).py())?;
    Ok(vec_out(py, &r))
}

/// Linear resampling onto `n_points` uniform times: (t_new, values_new).
#[pyfunction]
#[pyo3(signature = (t, values, n_points = Int(200)), text_signature = "(t, values, n_points=200)")]
pub fn resample<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    values: &Bound<'py, PyAny>,
    n_points: Int,
) -> PyResult<Bound<'py, PyTuple>> {
    let n_points = crate::gmm::rows("n_points", n_points, 0)?;
    let t = vector(t, "t")?;
    let (v, one) = series(values, "values")?;
    let (tn, vn) = guard(|| resample_uniform(&t, &v, n_points).py())?;
    PyTuple::new(py, [vec_out(py, &tn).into_any(), series_out(py, &vn, one)])
}
