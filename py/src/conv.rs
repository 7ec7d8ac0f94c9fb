//! numpy ↔ nalgebra. Every input goes through [`array()`]: anything
//! `numpy.asarray` understands, of any integer or float dtype, is converted
//! to f64; other dtypes, the wrong number of dimensions and non-finite
//! values are refused with a message that names the argument.

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{DTypeError, NonFiniteError, ParameterError, ShapeError};

/// A `seed` argument: an integer in [0, 2**64). Anything else is a
/// `ParameterError` naming the seed; pyo3's own `u64` conversion raises
/// `OverflowError` (-1, 2**64) or `TypeError`, which are not gmrnav's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Seed(pub u64);

impl<'a, 'py> FromPyObject<'a, 'py> for Seed {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        obj.extract::<u64>().map(Seed).map_err(|_| {
            let shown = obj
                .repr()
                .map_or_else(|_| "an object".to_string(), |r| r.to_string());
            ParameterError::new_err(format!(
                "seed is {shown}; it must be an integer in [0, 2**64)"
            ))
        })
    }
}

/// An integer argument of any size: pyo3's own `i64` conversion raises
/// `OverflowError` from 2**63 on, and `TypeError` for a non-integer, which
/// are not gmrnav's errors. The range checks ([`crate::gmm::count`]) then
/// name the argument; beyond ±2**127 (no argument's range) the value is
/// refused here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Int(pub i128);

impl<'a, 'py> FromPyObject<'a, 'py> for Int {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Ok(v) = obj.extract::<i128>() {
            return Ok(Int(v));
        }
        let shown = obj
            .repr()
            .map_or_else(|_| "an object".to_string(), |r| r.to_string());
        Err(ParameterError::new_err(
            if obj.is_instance_of::<pyo3::types::PyInt>() {
                format!(
                    "an integer argument is {shown}; no argument of gmrnav takes one beyond ±2**127"
                )
            } else {
                format!("an integer argument is {shown}; it must be an integer")
            },
        ))
    }
}

/// An f64 copy of an input array of any real dtype, with its shape.
pub struct F64Array {
    /// The shape.
    pub shape: Vec<usize>,
    /// The values in row-major (C) order.
    pub data: Vec<f64>,
}

impl F64Array {
    /// The flat index's position as "row i, column j" (or "index i") for messages.
    fn where_is(&self, flat: usize) -> String {
        let mut idx = vec![0; self.shape.len()];
        let mut rest = flat;
        for (d, n) in self.shape.iter().enumerate().rev() {
            idx[d] = rest % n;
            rest /= n;
        }
        match idx.as_slice() {
            [i] => format!("index {i}"),
            [i, j] => format!("row {i}, column {j}"),
            _ => format!("index {idx:?}"),
        }
    }
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

/// Converts `obj` to an f64 array with `ndim` dimensions (any when `None`),
/// checking that every value is finite.
pub fn array(obj: &Bound<'_, PyAny>, name: &str, ndim: Option<usize>) -> PyResult<F64Array> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        ShapeError::new_err(format!(
            "{name} is not an array of numbers ({}); pass a numpy array or a (nested) list of numbers",
            e.value(py)
        ))
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(DTypeError::new_err(format!(
            "{name} has dtype {}; it must hold real numbers (an integer or float dtype)",
            dtype.str()?
        )));
    }
    // One C-ordered float64 copy made by numpy (none when the input already
    // is one), then a memcpy: element-wise iteration over a strided view is
    // several times slower.
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let f = np.call_method("ascontiguousarray", (arr,), Some(&kwargs))?;
    let f = f.cast::<PyArrayDyn<f64>>()?;
    let ro = f.readonly();
    let shape = ro.shape().to_vec();
    if let Some(n) = ndim
        && shape.len() != n
    {
        let hint = match (n, shape.len()) {
            (2, 1) => {
                "; reshape it with x.reshape(-1, 1) for one feature or x.reshape(1, -1) for one sample"
            }
            _ => "",
        };
        return Err(ShapeError::new_err(format!(
            "{name} must be a {n}-D array, got a {}-D array of shape {}{hint}",
            shape.len(),
            shape_text(&shape)
        )));
    }
    let data = match ro.as_slice() {
        Ok(s) => s.to_vec(),
        // Not reachable after ascontiguousarray, but a layout numpy did not
        // fix is still read correctly in logical order.
        Err(_) => ro.as_array().iter().copied().collect(),
    };
    let out = F64Array { shape, data };
    // A sum is finite iff every term is (barring overflow, rechecked below):
    // one pass without branches in the common case.
    let finite =
        out.data.iter().sum::<f64>().is_finite() || !out.data.iter().any(|v| !v.is_finite());
    if !finite && let Some(i) = out.data.iter().position(|v| !v.is_finite()) {
        return Err(NonFiniteError::new_err(format!(
            "{name} contains {} at {}: remove or impute non-finite values",
            out.data[i],
            out.where_is(i)
        )));
    }
    Ok(out)
}

/// A 2-D input as a matrix (one sample per row).
pub fn matrix(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<DMatrix<f64>> {
    let a = array(obj, name, Some(2))?;
    let (r, c) = (a.shape[0], a.shape[1]);
    if r == 0 || c == 0 {
        return Err(ShapeError::new_err(format!(
            "{name} has shape {}; it needs at least one row and one column",
            shape_text(&a.shape)
        )));
    }
    Ok(from_rows(r, c, &a.data))
}

/// A matrix from row-major values: a plain transposing loop, which stays
/// fast in the dev profile where generic nalgebra constructors do not.
pub fn from_rows(r: usize, c: usize, data: &[f64]) -> DMatrix<f64> {
    let mut v = vec![0.0; r * c];
    for (i, row) in data.chunks_exact(c).enumerate() {
        for (dst, x) in v[i..].iter_mut().step_by(r).zip(row) {
            *dst = *x;
        }
    }
    DMatrix::from_vec(r, c, v)
}

/// A 2-D input with exactly `cols` columns.
pub fn matrix_cols(obj: &Bound<'_, PyAny>, name: &str, cols: usize) -> PyResult<DMatrix<f64>> {
    let m = matrix(obj, name)?;
    if m.ncols() != cols {
        return Err(ShapeError::new_err(format!(
            "{name} has {} columns but the model has {cols} features",
            m.ncols()
        )));
    }
    Ok(m)
}

/// A 1-D input (non-empty).
pub fn vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = array(obj, name, Some(1))?;
    if a.data.is_empty() {
        return Err(ShapeError::new_err(format!("{name} is empty")));
    }
    Ok(a.data)
}

/// A 1-D input of exactly `len` values.
pub fn vector_len(obj: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let v = array(obj, name, Some(1))?;
    if v.data.len() != len {
        return Err(ShapeError::new_err(format!(
            "{name} must have shape ({len},), got {}",
            shape_text(&v.shape)
        )));
    }
    Ok(v.data)
}

/// Matrix → (rows, cols) C-ordered numpy array.
pub fn mat_out<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    let src = m.as_slice(); // column-major
    let mut v = Vec::with_capacity(r * c);
    for i in 0..r {
        v.extend(src[i..].iter().step_by(r).take(c));
    }
    Array2::from_shape_vec((r, c), v)
        .expect("r * c values")
        .into_pyarray(py)
}

/// Vector → (n,) numpy array.
pub fn vec_out<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

/// DVector → (n,) numpy array.
pub fn dvec_out<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    vec_out(py, v.as_slice())
}

/// Equal-shaped matrices → (n, rows, cols) numpy array.
pub fn mats_out<'py>(
    py: Python<'py>,
    ms: &[DMatrix<f64>],
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray3<f64>> {
    let mut v = Vec::with_capacity(ms.len() * rows * cols);
    for m in ms {
        let src = m.as_slice();
        for i in 0..rows {
            v.extend(src[i..].iter().step_by(rows).take(cols));
        }
    }
    Array3::from_shape_vec((ms.len(), rows, cols), v)
        .expect("n * rows * cols values")
        .into_pyarray(py)
}

/// `n` row-major `rows × cols` matrices laid end to end → (n, rows, cols)
/// numpy array, without a copy.
pub fn cube_out<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray3<f64>> {
    let n = v.len() / (rows * cols).max(1);
    Array3::from_shape_vec((n, rows, cols), v)
        .expect("n * rows * cols values")
        .into_pyarray(py)
}

/// Rows of `n × width` values → (n, width) numpy array.
pub fn rows_out<'py, const W: usize>(
    py: Python<'py>,
    rows: &[[f64; W]],
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.len(), W), |(i, j)| rows[i][j]).into_pyarray(py)
}

/// A list of distinct non-negative indices < `bound` (feature indices).
pub fn indices(obj: &Bound<'_, PyAny>, name: &str, bound: usize) -> PyResult<Vec<usize>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if !(matches!(kind.as_str(), "i" | "u") && ndim <= 1) {
        return Err(DTypeError::new_err(format!(
            "{name} must be an integer or a list of integer feature indices"
        )));
    }
    let raw: Vec<i64> = arr
        .call_method1("reshape", (-1,))?
        .call_method0("tolist")?
        .extract()?;
    if raw.is_empty() {
        return Err(ShapeError::new_err(format!(
            "{name} is empty; give at least one index"
        )));
    }
    let mut out = Vec::with_capacity(raw.len());
    for v in raw {
        if v < 0 || v as usize >= bound {
            return Err(ShapeError::new_err(format!(
                "{name} contains {v}; indices must be in 0..{bound} (the model's features)"
            )));
        }
        if out.contains(&(v as usize)) {
            return Err(ShapeError::new_err(format!("{name} repeats index {v}")));
        }
        out.push(v as usize);
    }
    Ok(out)
}
