//! gmm-core's mixture, EM, GMR and model selection for Python. The
//! scikit-learn-style estimator is `gmrnav.GaussianMixture` (Python); it
//! holds a [`Mixture`] once fitted and calls [`fit`] to get one.

use std::path::PathBuf;

use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::gmr::Gmr;
use gmm_core::model_file::ModelFile;
use gmm_core::selection::select_n_components as select;
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::conv::{
    Int, Seed, array, cube_out, dvec_out, indices, mat_out, matrix, matrix_cols, mats_out,
    vector_len,
};
use crate::errors::{IntoPyResult, ParameterError, ShapeError, guard};

/// An integer parameter that must be ≥ `min`, named in the error.
pub fn count(name: &str, v: Int, min: i64) -> PyResult<usize> {
    let Int(v) = v;
    if v < i128::from(min) {
        return Err(ParameterError::new_err(format!(
            "{name} is {v}; it must be an integer >= {min}"
        )));
    }
    usize::try_from(v).map_err(|_| {
        ParameterError::new_err(format!(
            "{name} is {v}; it must be an integer in [{min}, 2**64)"
        ))
    })
}

/// The most rows an output array may have ([`rows`]): an allocation that
/// fails aborts the process instead of raising, so a request far beyond
/// any memory is refused first.
pub const MAX_ROWS: usize = 100_000_000;

/// A count of output rows: [`count`], and at most [`MAX_ROWS`].
pub fn rows(name: &str, v: Int, min: i64) -> PyResult<usize> {
    let n = count(name, v, min)?;
    if n > MAX_ROWS {
        return Err(ParameterError::new_err(format!(
            "{name} is {n}; at most {MAX_ROWS} rows are made at once: ask for fewer"
        )));
    }
    Ok(n)
}

/// A seed: a non-negative integer below 2**64.
pub fn seed(name: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    v.extract::<u64>().map_err(|_| {
        ParameterError::new_err(format!(
            "{name} must be None or an integer in [0, 2**64), got {}",
            v.repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })
}

/// "full" | "diag" → CovarianceType.
pub fn parse_covariance_type(s: &str) -> PyResult<CovarianceType> {
    match s {
        "full" => Ok(CovarianceType::Full),
        "diag" => Ok(CovarianceType::Diag),
        _ => Err(ParameterError::new_err(format!(
            "covariance_type is {s:?}; it must be \"full\" or \"diag\""
        ))),
    }
}

fn covariance_name(t: CovarianceType) -> &'static str {
    match t {
        CovarianceType::Full => "full",
        CovarianceType::Diag => "diag",
    }
}

/// Covariances given as (K, D, D), or (K, D) diagonals for a diagonal model.
fn covariances_in(
    obj: &Bound<'_, PyAny>,
    name: &str,
    k: usize,
    d: usize,
    diag: bool,
) -> PyResult<Vec<DMatrix<f64>>> {
    let a = array(obj, name, None)?;
    match a.shape.as_slice() {
        [kk, dd, ee] if *kk == k && *dd == d && *ee == d => Ok((0..k)
            .map(|c| DMatrix::from_row_slice(d, d, &a.data[c * d * d..(c + 1) * d * d]))
            .collect()),
        [kk, dd] if diag && *kk == k && *dd == d => Ok((0..k)
            .map(|c| {
                DMatrix::from_diagonal(&DVector::from_column_slice(&a.data[c * d..(c + 1) * d]))
            })
            .collect()),
        s => Err(ShapeError::new_err(format!(
            "{name} must have shape ({k}, {d}, {d}){}, got {s:?}",
            if diag {
                format!(" or ({k}, {d}) for diag")
            } else {
                String::new()
            }
        ))),
    }
}

/// Weights, means and covariances of a mixture.
type MixtureParams = (DVector<f64>, Vec<DVector<f64>>, Vec<DMatrix<f64>>);

/// (weights, means, covariances) from Python arrays, checked for shape.
fn params_in(
    weights: &Bound<'_, PyAny>,
    means: &Bound<'_, PyAny>,
    covariances: &Bound<'_, PyAny>,
    diag: bool,
    prefix: &str,
) -> PyResult<MixtureParams> {
    let means = matrix(means, &format!("means{prefix}"))?;
    let (k, d) = (means.nrows(), means.ncols());
    let w = vector_len(weights, &format!("weights{prefix}"), k)?;
    let covs = covariances_in(covariances, &format!("covariances{prefix}"), k, d, diag)?;
    let means = (0..k).map(|c| means.row(c).transpose()).collect();
    Ok((DVector::from_vec(w), means, covs))
}

/// A fitted Gaussian mixture (gmm-core's `GaussianMixture`).
#[pyclass(module = "gmrnav._gmrnav", frozen)]
#[derive(Clone)]
pub struct Mixture {
    /// The model.
    pub inner: GaussianMixture,
}

impl Mixture {
    fn data(&self, x: &Bound<'_, PyAny>) -> PyResult<DMatrix<f64>> {
        matrix_cols(x, "X", self.inner.n_features())
    }
}

#[pymethods]
impl Mixture {
    /// Builds a mixture from its parameters (validated by gmm-core).
    #[staticmethod]
    #[pyo3(signature = (weights, means, covariances, covariance_type = "full"))]
    fn from_params(
        weights: &Bound<'_, PyAny>,
        means: &Bound<'_, PyAny>,
        covariances: &Bound<'_, PyAny>,
        covariance_type: &str,
    ) -> PyResult<Self> {
        let t = parse_covariance_type(covariance_type)?;
        let (w, m, c) = params_in(weights, means, covariances, t == CovarianceType::Diag, "")?;
        guard(|| {
            Ok(Self {
                inner: GaussianMixture::from_params(w, m, c, t).py()?,
            })
        })
    }

    /// Mixing weights (K,).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        dvec_out(py, self.inner.weights())
    }

    /// Means (K, D).
    #[getter]
    fn means<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (k, d) = (self.inner.n_components(), self.inner.n_features());
        let m = DMatrix::from_fn(k, d, |c, j| self.inner.means()[c][j]);
        mat_out(py, &m)
    }

    /// Covariances (K, D, D) (full) or their diagonals (K, D) (diag), as scikit-learn.
    #[getter]
    fn covariances<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let (k, d) = (self.inner.n_components(), self.inner.n_features());
        let covs = self.inner.covariances();
        match self.inner.covariance_type() {
            CovarianceType::Full => mats_out(py, covs, d, d).into_any(),
            CovarianceType::Diag => {
                mat_out(py, &DMatrix::from_fn(k, d, |c, j| covs[c][(j, j)])).into_any()
            }
        }
    }

    /// Full covariance matrices (K, D, D) whatever the covariance type.
    #[getter]
    fn full_covariances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let d = self.inner.n_features();
        mats_out(py, self.inner.covariances(), d, d)
    }

    /// "full" or "diag".
    #[getter]
    fn covariance_type(&self) -> &'static str {
        covariance_name(self.inner.covariance_type())
    }

    /// K.
    #[getter]
    fn n_components(&self) -> usize {
        self.inner.n_components()
    }

    /// D.
    #[getter]
    fn n_features(&self) -> usize {
        self.inner.n_features()
    }

    /// Number of free parameters (for BIC/AIC).
    #[getter]
    fn n_parameters(&self) -> usize {
        self.inner.n_parameters()
    }

    /// Log-density of each sample (n,).
    fn score_samples<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = self.data(x)?;
        let r = py.detach(|| guard(|| self.inner.score_samples(&x).py()))?;
        Ok(dvec_out(py, &r))
    }

    /// Mean log-likelihood per sample.
    fn score(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = self.data(x)?;
        py.detach(|| guard(|| self.inner.score(&x).py()))
    }

    /// Responsibilities (n, K).
    fn predict_proba<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = self.data(x)?;
        let r = py.detach(|| guard(|| self.inner.predict_proba(&x).py()))?;
        Ok(mat_out(py, &r))
    }

    /// Most likely component of each sample (n,) int64.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let x = self.data(x)?;
        let r = py.detach(|| guard(|| self.inner.predict(&x).py()))?;
        Ok(Array1::from_iter(r.into_iter().map(|c| c as i64)).into_pyarray(py))
    }

    /// `n` samples and their component labels, from `seed`.
    fn sample<'py>(&self, py: Python<'py>, n: Int, seed: Seed) -> PyResult<Bound<'py, PyTuple>> {
        let Seed(seed) = seed;
        let n = rows("n_samples", n, 1)?;
        let (x, labels) = py.detach(|| guard(|| Ok(self.inner.sample(n, seed))))?;
        let labels = Array1::from_iter(labels.into_iter().map(|c| c as i64)).into_pyarray(py);
        PyTuple::new(py, [mat_out(py, &x).into_any(), labels.into_any()])
    }

    /// Bayesian information criterion on X (lower is better).
    fn bic(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = self.data(x)?;
        py.detach(|| guard(|| self.inner.bic(&x).py()))
    }

    /// Akaike information criterion on X (lower is better).
    fn aic(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = self.data(x)?;
        py.detach(|| guard(|| self.inner.aic(&x).py()))
    }

    /// GMR over a batch of queries: (mean (n, d_out), cov (n, d_out, d_out) or None).
    #[pyo3(signature = (x_in, in_dims, out_dims = None, return_cov = true))]
    fn regress<'py>(
        &self,
        py: Python<'py>,
        x_in: &Bound<'py, PyAny>,
        in_dims: &Bound<'py, PyAny>,
        out_dims: Option<&Bound<'py, PyAny>>,
        return_cov: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let d = self.inner.n_features();
        let input = indices(in_dims, "in_dims", d)?;
        let output = match out_dims {
            Some(o) => indices(o, "out_dims", d)?,
            None => (0..d).filter(|i| !input.contains(i)).collect(),
        };
        if output.is_empty() {
            return Err(ShapeError::new_err(format!(
                "in_dims covers all {d} features; leave at least one output dimension"
            )));
        }
        if let Some(i) = output.iter().find(|i| input.contains(i)) {
            return Err(ShapeError::new_err(format!(
                "feature {i} is in both in_dims and out_dims"
            )));
        }
        let x = query_matrix(x_in, input.len())?;
        // Both branches are vectorised across queries: with covariances
        // the fast batch path, without them the mean-only batch.
        let (mean, covs) = py.detach(|| {
            guard(|| {
                let gmr = Gmr::new(&self.inner, &input, &output).py()?;
                if return_cov {
                    // The fast batch path, the covariances written straight
                    // into the buffer that becomes the numpy array.
                    let (n, d_o) = (x.nrows(), output.len());
                    let mut means = DMatrix::zeros(n, d_o);
                    let mut covs = vec![0.0; n * d_o * d_o];
                    gmr.predict_batch_into(&x, &mut means, Some(&mut covs))
                        .py()
                        .map(|()| (means, Some(covs)))
                } else {
                    gmr.predict_mean_batch(&x).py().map(|m| (m, None))
                }
            })
        })?;
        let d_out = output.len();
        let mean = mat_out(py, &mean).into_any();
        let cov = match covs {
            Some(covs) => cube_out(py, covs, d_out, d_out).into_any(),
            None => py.None().into_bound(py),
        };
        PyTuple::new(py, [mean, cov])
    }

    /// The conditional mixture over the features not in `in_dims`, given them = x.
    fn condition(
        &self,
        py: Python<'_>,
        in_dims: &Bound<'_, PyAny>,
        x: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let input = indices(in_dims, "in_dims", self.inner.n_features())?;
        let x = vector_len(x, "x", input.len())?;
        let inner = py.detach(|| guard(|| self.inner.condition(&input, &x).py()))?;
        Ok(Self { inner })
    }

    /// Saves the model file atomically with JSON `metadata` (a string).
    #[pyo3(signature = (path, metadata = None))]
    fn save(&self, path: PathBuf, metadata: Option<&str>) -> PyResult<()> {
        let metadata = match metadata {
            Some(s) => serde_json::from_str(s)
                .map_err(|e| ParameterError::new_err(format!("metadata is not valid JSON: {e}")))?,
            None => serde_json::Value::Null,
        };
        guard(|| {
            ModelFile {
                model: self.inner.clone(),
                metadata,
            }
            .save(&path)
            .py()
        })
    }

    /// Loads a model file: (mixture, metadata as a JSON string).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<(Self, String)> {
        guard(|| {
            let f = ModelFile::load(&path).py()?;
            Ok((Self { inner: f.model }, f.metadata.to_string()))
        })
    }

    /// The model file's JSON text.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    fn __repr__(&self) -> String {
        format!(
            "Mixture(n_components={}, n_features={}, covariance_type={:?})",
            self.inner.n_components(),
            self.inner.n_features(),
            covariance_name(self.inner.covariance_type())
        )
    }
}

/// Queries: (n, d_in), or one query as (d_in,).
fn query_matrix(obj: &Bound<'_, PyAny>, d_in: usize) -> PyResult<DMatrix<f64>> {
    let a = array(obj, "X_in", None)?;
    let m = match a.shape.as_slice() {
        [n] if *n == d_in => DMatrix::from_row_slice(1, d_in, &a.data),
        [n, c] if *c == d_in && *n > 0 => crate::conv::from_rows(*n, d_in, &a.data),
        s => {
            return Err(ShapeError::new_err(format!(
                "X_in must have shape (n, {d_in}) (one column per input dimension), got {s:?}"
            )));
        }
    };
    Ok(m)
}

/// The estimator's parameters as a `GmmParams` (checked by gmm-core at fit).
#[allow(clippy::too_many_arguments)]
fn gmm_params(
    n_components: Int,
    covariance_type: &str,
    tol: f64,
    reg_covar: f64,
    max_iter: Int,
    n_init: Int,
    init_params: &str,
    kbins_column: Int,
    seed: u64,
) -> PyResult<GmmParams> {
    let init = match init_params {
        "kmeans++" | "kmeans" | "k-means++" => InitMethod::KMeansPlusPlus,
        "kbins" => InitMethod::KBins {
            column: count("kbins_column", kbins_column, 0)?,
        },
        "random" => InitMethod::Random,
        other => {
            return Err(ParameterError::new_err(format!(
                "init_params is {other:?}; it must be \"kmeans++\", \"kbins\" or \"random\""
            )));
        }
    };
    Ok(GmmParams::new(count("n_components", n_components, 1)?)
        .covariance_type(parse_covariance_type(covariance_type)?)
        .tol(tol)
        .reg_covar(reg_covar)
        .max_iter(count("max_iter", max_iter, 1)?)
        .n_init(count("n_init", n_init, 1)?)
        .init(init)
        .seed(seed))
}

/// EM fit: (mixture, converged, n_iter, log-likelihood trace, lower bound).
#[pyfunction]
#[pyo3(signature = (x, n_components, covariance_type, tol, reg_covar, max_iter, n_init,
    init_params, kbins_column, weights_init, means_init, covariances_init, seed))]
#[allow(clippy::too_many_arguments)]
pub fn fit<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    n_components: Int,
    covariance_type: &str,
    tol: f64,
    reg_covar: f64,
    max_iter: Int,
    n_init: Int,
    init_params: &str,
    kbins_column: Int,
    weights_init: Option<&Bound<'py, PyAny>>,
    means_init: Option<&Bound<'py, PyAny>>,
    covariances_init: Option<&Bound<'py, PyAny>>,
    seed: u64,
) -> PyResult<Bound<'py, PyTuple>> {
    let data = matrix(x, "X")?;
    let mut params = gmm_params(
        n_components,
        covariance_type,
        tol,
        reg_covar,
        max_iter,
        n_init,
        init_params,
        kbins_column,
        seed,
    )?;
    match (weights_init, means_init, covariances_init) {
        (None, None, None) => {}
        (Some(w), Some(m), Some(c)) => {
            let diag = covariance_type == "diag";
            let (w, m, c) = params_in(w, m, c, diag, "_init")?;
            if w.len() != params.n_components() {
                return Err(ShapeError::new_err(format!(
                    "weights_init, means_init and covariances_init have {} components but n_components is {}",
                    w.len(),
                    params.n_components()
                )));
            }
            params = params.init(InitMethod::Given {
                weights: w,
                means: m,
                covariances: c,
            });
        }
        _ => {
            return Err(ParameterError::new_err(
                "weights_init, means_init and covariances_init must be given together (or none of them)",
            ));
        }
    }
    let fitted = py.detach(|| guard(|| params.fit(&data).py()))?;
    let trace = fitted.log_likelihood_trace().to_vec().into_pyarray(py);
    let out = (
        Mixture {
            inner: fitted.model().clone(),
        },
        fitted.converged(),
        fitted.n_iter(),
        trace,
        fitted.lower_bound(),
    );
    out.into_pyobject(py)
}

/// The model-selection sweep: (dict of k, bic, cv_loglik arrays, chosen k).
#[pyfunction]
#[pyo3(signature = (x, groups, ks, n_folds, covariance_type, tol, reg_covar, max_iter, n_init,
    init_params, kbins_column, seed))]
#[allow(clippy::too_many_arguments)]
pub fn select_n_components<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    groups: Vec<usize>,
    ks: Vec<Int>,
    n_folds: Int,
    covariance_type: &str,
    tol: f64,
    reg_covar: f64,
    max_iter: Int,
    n_init: Int,
    init_params: &str,
    kbins_column: Int,
    seed: u64,
) -> PyResult<(Bound<'py, PyDict>, usize)> {
    let s = Sweep::parse(
        x,
        ks,
        n_folds,
        covariance_type,
        tol,
        reg_covar,
        max_iter,
        n_init,
        init_params,
        kbins_column,
        seed,
    )?;
    let sel = py.detach(|| guard(|| select(&s.data, &groups, &s.ks, s.n_folds, &s.params).py()))?;
    selection_table(py, &sel)
}

/// The inputs of the model-selection sweep, parsed and checked once for
/// both of its entry points (the whole sweep, and one of its tasks).
struct Sweep {
    data: DMatrix<f64>,
    ks: Vec<usize>,
    n_folds: usize,
    params: GmmParams,
}

impl Sweep {
    #[allow(clippy::too_many_arguments)]
    fn parse(
        x: &Bound<'_, PyAny>,
        ks: Vec<Int>,
        n_folds: Int,
        covariance_type: &str,
        tol: f64,
        reg_covar: f64,
        max_iter: Int,
        n_init: Int,
        init_params: &str,
        kbins_column: Int,
        seed: u64,
    ) -> PyResult<Self> {
        Ok(Self {
            data: matrix(x, "X")?,
            ks: component_counts(ks)?,
            n_folds: count("n_folds", n_folds, 2)?,
            // The sweep sets each fit's K itself.
            params: gmm_params(
                Int(1),
                covariance_type,
                tol,
                reg_covar,
                max_iter,
                n_init,
                init_params,
                kbins_column,
                seed,
            )?,
        })
    }
}

/// The candidate component counts `ks`, each checked to be >= 1.
fn component_counts(ks: Vec<Int>) -> PyResult<Vec<usize>> {
    ks.into_iter().map(|k| count("ks", k, 1)).collect()
}

/// The sweep's result as Python sees it: (dict of k, bic, cv_loglik, chosen k).
fn selection_table<'py>(
    py: Python<'py>,
    sel: &gmm_core::selection::Selection,
) -> PyResult<(Bound<'py, PyDict>, usize)> {
    let table = PyDict::new(py);
    let col = |f: &dyn Fn(&gmm_core::selection::SelectionRow) -> f64| {
        sel.rows
            .iter()
            .map(f)
            .collect::<Vec<f64>>()
            .into_pyarray(py)
    };
    let k: Vec<i64> = sel.rows.iter().map(|r| r.k as i64).collect();
    table.set_item("k", k.into_pyarray(py))?;
    table.set_item("bic", col(&|r| r.bic))?;
    table.set_item("cv_loglik", col(&|r| r.cv_loglik))?;
    Ok((table, sel.chosen_k))
}

/// One task of the model-selection sweep (gmm-core's `selection_task`):
/// the arguments of `select_n_components`, then `k` and `fold` (None: the
/// BIC of the fit on all of x; f: fold f's held-out log-likelihood sum).
/// `gmrnav.scale.select_n_components(..., backend="ray")` runs one per task.
#[pyfunction]
#[pyo3(signature = (x, groups, ks, n_folds, covariance_type, tol, reg_covar, max_iter, n_init,
    init_params, kbins_column, seed, k, fold = None),
    text_signature = "(x, groups, ks, n_folds, covariance_type, tol, reg_covar, max_iter, n_init, init_params, kbins_column, seed, k, fold=None)")]
#[allow(clippy::too_many_arguments)]
pub fn selection_task(
    py: Python<'_>,
    x: &Bound<'_, PyAny>,
    groups: Vec<usize>,
    ks: Vec<Int>,
    n_folds: Int,
    covariance_type: &str,
    tol: f64,
    reg_covar: f64,
    max_iter: Int,
    n_init: Int,
    init_params: &str,
    kbins_column: Int,
    seed: Seed,
    k: Int,
    fold: Option<Int>,
) -> PyResult<f64> {
    let s = Sweep::parse(
        x,
        ks,
        n_folds,
        covariance_type,
        tol,
        reg_covar,
        max_iter,
        n_init,
        init_params,
        kbins_column,
        seed.0,
    )?;
    let k = count("k", k, 1)?;
    let fold = fold.map(|f| count("fold", f, 0)).transpose()?;
    py.detach(|| {
        guard(|| {
            let row_fold =
                gmm_core::selection::selection_folds(&s.data, &groups, &s.ks, s.n_folds, &s.params)
                    .py()?;
            gmm_core::selection::selection_task(&s.data, &row_fold, s.n_folds, &s.params, k, fold)
                .py()
        })
    })
}

/// The sweep's result from its tasks' values (gmm-core's
/// `selection_from_tasks`): for each k of `ks`, the BIC, then the
/// `n_folds` held-out sums, in that order; `n_rows` is x's row count.
#[pyfunction]
#[pyo3(text_signature = "(ks, n_folds, n_rows, values)")]
pub fn combine_selection<'py>(
    py: Python<'py>,
    ks: Vec<Int>,
    n_folds: Int,
    n_rows: Int,
    values: Vec<f64>,
) -> PyResult<(Bound<'py, PyDict>, usize)> {
    let ks = component_counts(ks)?;
    let n_folds = count("n_folds", n_folds, 2)?;
    let n_rows = count("n_rows", n_rows, 1)?;
    let sel = gmm_core::selection::selection_from_tasks(&ks, n_folds, n_rows, &values).py()?;
    selection_table(py, &sel)
}
