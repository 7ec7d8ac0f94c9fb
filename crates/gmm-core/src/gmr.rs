//! Gaussian mixture regression (docs/method.md §8, paper eqs. 11–15).
//!
//! [`Gmr::new`] splits every component into an input block I and an output
//! block O and precomputes everything that does not depend on the query:
//! the Cholesky factor of Σ_k^I, the regression matrix
//! A_k = Σ_k^OI (Σ_k^I)⁻¹, the conditional covariance
//! Σ̂_k = Σ_k^O − Σ_k^OI (Σ_k^I)⁻¹ Σ_k^IO and the log normaliser of the
//! input marginal. A query then costs O(K·(D_I² + D_O·D_I + D_O²)) and
//! [`Gmr::predict_into`] allocates nothing: its scratch lives in the
//! [`GmrPrediction`] the caller reuses.
//!
//! Over many queries, [`Gmr::predict_batch`] runs [`Gmr::predict_into`] in
//! parallel; [`Gmr::predict_batch_into`] is the fast batch path, the same
//! arithmetic on vector lanes across queries, written into the caller's
//! buffers (`gmr/batch.rs`); [`Gmr::predict_mean_batch`] computes the
//! means alone (what `gmr`'s `GMM.predict` returns).
//!
//! The covariance is the exact law of total covariance (eq. 15), evaluated
//! in the centred form Σ̂ = Σ_k h_k Σ̂_k + Σ_k h_k (μ̂_k − μ̂)(μ̂_k − μ̂)ᵀ, which
//! equals Σ_k h_k (Σ̂_k + μ̂_k μ̂_kᵀ) − μ̂ μ̂ᵀ but does not cancel large terms
//! when the means are far from the origin.
//!
//! ```
//! use gmm_core::{gmr::Gmr, CovarianceType, GaussianMixture};
//! use nalgebra::{DMatrix, DVector};
//!
//! let gmm = GaussianMixture::from_params(
//!     DVector::from_vec(vec![0.5, 0.5]),
//!     vec![DVector::from_vec(vec![0.0, 1.0]), DVector::from_vec(vec![1.0, 2.0])],
//!     vec![DMatrix::identity(2, 2), DMatrix::identity(2, 2)],
//!     CovarianceType::Full,
//! )?;
//! let gmr = Gmr::new(&gmm, &[0], &[1])?;
//! let p = gmr.predict(&[0.0])?;
//! assert!((p.mean[0] - 1.37754067).abs() < 1e-8);
//! # Ok::<(), gmm_core::GmmError>(())
//! ```

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::checks;
use crate::error::{GmmError, Result};
use crate::kernel::exact::ranges;
use crate::model::GaussianMixture;

mod batch;
mod mean_batch;
mod query_lanes;

/// Queries per parallel task in [`Gmr::predict_batch`].
const BATCH_CHUNK: usize = 128;

/// The error for a query (row `row` of a batch, when known) whose every
/// GMR weight underflows.
fn weights_underflow(row: Option<usize>) -> GmmError {
    let query = match row {
        Some(r) => format!("row {r}"),
        None => "the query".to_string(),
    };
    GmmError::InvalidParameter {
        name: "x_in",
        reason: format!(
            "{query} is so far from every component that all GMR weights underflow; \
             check the input units or query inside the data range"
        ),
    }
}

/// A GMR model: a Gaussian mixture prepared for conditioning the `output`
/// dimensions on the `input` dimensions.
///
/// Dimensions listed in neither set are marginalised out.
#[derive(Debug, Clone)]
pub struct Gmr {
    input: Vec<usize>,
    output: Vec<usize>,
    n_components: usize,
    /// ln π_k − ½ D_I ln 2π − ½ ln det Σ_k^I (−∞ for a zero weight).
    log_norm: Vec<f64>,
    /// μ_k^I, K blocks of D_I.
    mu_in: Vec<f64>,
    /// μ_k^O, K blocks of D_O.
    mu_out: Vec<f64>,
    /// Lower Cholesky factor of Σ_k^I, K blocks of D_I×D_I, row-major.
    chol_in: Vec<f64>,
    /// A_k = Σ_k^OI (Σ_k^I)⁻¹, K blocks of D_O×D_I, row-major.
    regression: Vec<f64>,
    /// Σ̂_k, K blocks of D_O×D_O (symmetric, so the layout does not matter).
    cond_cov: Vec<f64>,
    /// The same data in the layout of the fast batch kernels.
    lanes: batch::BatchLayout,
}

/// The result of one GMR query, and the scratch space that makes
/// [`Gmr::predict_into`] allocation-free.
///
/// Make one with [`Gmr::new_prediction`] (or
/// [`Gmr::new_prediction_with_derivative`]) and reuse it for every query.
#[derive(Debug, Clone, PartialEq)]
pub struct GmrPrediction {
    /// Conditional mean μ̂ (length D_O).
    pub mean: DVector<f64>,
    /// Conditional covariance Σ̂ (D_O×D_O), eq. 15.
    pub cov: DMatrix<f64>,
    /// Component weights h_k(ξ_I) (length K, summing to 1), eq. 14.
    pub weights: DVector<f64>,
    /// ∂μ̂/∂ξ_I (D_O×D_I), exact including the ∂h_k/∂ξ_I terms; computed
    /// only when the prediction was made with
    /// [`Gmr::new_prediction_with_derivative`].
    pub dmean: Option<DMatrix<f64>>,
    /// Per-component log joint ln π_k N(ξ_I; μ_k^I, Σ_k^I) (K).
    log_p: Vec<f64>,
    /// Per-component whitened input offset L_k⁻¹ (ξ_I − μ_k^I) (K·D_I);
    /// overwritten by the gradient of ln N_k when the derivative is asked.
    white: Vec<f64>,
    /// Input offset ξ_I − μ_k^I of the current component (D_I).
    diff: Vec<f64>,
    /// Per-component conditional means μ̂_k (K·D_O).
    comp_mean: Vec<f64>,
    /// Per-component deviations μ̂_k − μ̂ (K·D_O).
    dev: Vec<f64>,
}

impl Gmr {
    /// Prepares `model` for regressing the `output` dimensions on the
    /// `input` dimensions.
    ///
    /// Errors when either set is empty, an index is not below
    /// `model.n_features()`, an index repeats, the sets overlap, or a
    /// component's input block is not numerically positive definite.
    pub fn new(model: &GaussianMixture, input: &[usize], output: &[usize]) -> Result<Self> {
        check_indices(model.n_features(), input, output)?;
        let (di, d_o, k) = (input.len(), output.len(), model.n_components());
        let mut g = Gmr {
            input: input.to_vec(),
            output: output.to_vec(),
            n_components: k,
            log_norm: Vec::with_capacity(k),
            mu_in: Vec::with_capacity(k * di),
            mu_out: Vec::with_capacity(k * d_o),
            chol_in: Vec::with_capacity(k * di * di),
            regression: Vec::with_capacity(k * d_o * di),
            cond_cov: Vec::with_capacity(k * d_o * d_o),
            lanes: batch::BatchLayout::default(),
        };
        for c in 0..k {
            let blocks = ComponentBlocks::new(model, c, input, output)?;
            g.log_norm.push(if model.weights()[c] > 0.0 {
                model.weights()[c].ln() - 0.5 * (di as f64) * (2.0 * PI).ln() - 0.5 * blocks.log_det
            } else {
                f64::NEG_INFINITY
            });
            g.mu_in.extend(input.iter().map(|&i| model.means()[c][i]));
            g.mu_out.extend(output.iter().map(|&o| model.means()[c][o]));
            for r in 0..di {
                for s in 0..di {
                    g.chol_in.push(blocks.chol[(r, s)]);
                }
            }
            for r in 0..d_o {
                for s in 0..di {
                    g.regression.push(blocks.regression[(r, s)]);
                }
            }
            g.cond_cov.extend(blocks.cond_cov.iter());
        }
        g.lanes = batch::BatchLayout::new(&g);
        Ok(g)
    }

    /// Input dimensions, in the order the query values are given.
    pub fn input(&self) -> &[usize] {
        &self.input
    }

    /// Output dimensions, in the order of the predicted mean.
    pub fn output(&self) -> &[usize] {
        &self.output
    }

    /// Number of mixture components K.
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    /// A zeroed prediction (and scratch) sized for this model, without the
    /// mean's derivative.
    pub fn new_prediction(&self) -> GmrPrediction {
        let (di, d_o, k) = (self.input.len(), self.output.len(), self.n_components);
        GmrPrediction {
            mean: DVector::zeros(d_o),
            cov: DMatrix::zeros(d_o, d_o),
            weights: DVector::zeros(k),
            dmean: None,
            log_p: vec![0.0; k],
            white: vec![0.0; k * di],
            diff: vec![0.0; di],
            comp_mean: vec![0.0; k * d_o],
            dev: vec![0.0; k * d_o],
        }
    }

    /// Like [`Gmr::new_prediction`], but [`Gmr::predict_into`] also fills
    /// [`GmrPrediction::dmean`] = ∂μ̂/∂ξ_I (the controller's feed-forward
    /// when the input is time).
    pub fn new_prediction_with_derivative(&self) -> GmrPrediction {
        let mut p = self.new_prediction();
        p.dmean = Some(DMatrix::zeros(self.output.len(), self.input.len()));
        p
    }

    /// Conditional mean, covariance and weights at `x_in` (values of the
    /// input dimensions, in [`Gmr::input`] order).
    pub fn predict(&self, x_in: &[f64]) -> Result<GmrPrediction> {
        let mut out = self.new_prediction();
        self.predict_into(x_in, &mut out)?;
        Ok(out)
    }

    /// Like [`Gmr::predict`], also returning ∂μ̂/∂ξ_I in `dmean`.
    pub fn predict_with_derivative(&self, x_in: &[f64]) -> Result<GmrPrediction> {
        let mut out = self.new_prediction_with_derivative();
        self.predict_into(x_in, &mut out)?;
        Ok(out)
    }

    /// Writes the prediction at `x_in` into `out` without allocating.
    ///
    /// `out` must come from this model's [`Gmr::new_prediction`] (or
    /// `new_prediction_with_derivative`); the derivative is computed when
    /// `out.dmean` is `Some`. Errors on a query of the wrong width, a
    /// non-finite value, or a query so far from every component that all
    /// weights underflow.
    pub fn predict_into(&self, x_in: &[f64], out: &mut GmrPrediction) -> Result<()> {
        self.check_query(x_in)?;
        self.check_prediction(out)?;
        self.components_at(x_in, out)?;
        self.mix(out);
        if out.dmean.is_some() {
            self.derivative(out);
        }
        Ok(())
    }

    /// Predicts every row of `x_in` (N×D_I): returns the means (N×D_O) and
    /// one covariance per row. Queries run in parallel; each is computed
    /// exactly as by [`Gmr::predict`], so the result does not depend on the
    /// thread count.
    pub fn predict_batch(&self, x_in: &DMatrix<f64>) -> Result<(DMatrix<f64>, Vec<DMatrix<f64>>)> {
        self.check_batch(x_in)?;
        let di = self.input.len();
        let n = x_in.nrows();
        let d_o = self.output.len();
        // Fixed chunks of queries, each run sequentially with one scratch
        // buffer: few tasks (cheap when the cores are shared) and results that do
        // not depend on the thread count.
        let parts: Vec<(Vec<f64>, Vec<DMatrix<f64>>)> = ranges(n, BATCH_CHUNK)
            .into_par_iter()
            .map(|(lo, hi)| {
                let rows = lo..hi;
                let mut pred = self.new_prediction();
                let mut buf = vec![0.0; di];
                let mut means = Vec::with_capacity(rows.len() * d_o);
                let mut covs = Vec::with_capacity(rows.len());
                for r in rows {
                    for (j, b) in buf.iter_mut().enumerate() {
                        *b = x_in[(r, j)];
                    }
                    self.predict_into(&buf, &mut pred)?;
                    means.extend_from_slice(pred.mean.as_slice());
                    covs.push(pred.cov.clone());
                }
                Ok((means, covs))
            })
            .collect::<Result<_>>()?;
        let mut means = DMatrix::zeros(n, d_o);
        let mut covs = Vec::with_capacity(n);
        let mut r = 0;
        for (m, c) in parts {
            for row in m.chunks_exact(d_o) {
                for (o, v) in row.iter().enumerate() {
                    means[(r, o)] = *v;
                }
                r += 1;
            }
            covs.extend(c);
        }
        Ok((means, covs))
    }

    /// A batch must have one column per input dimension and finite values.
    fn check_batch(&self, x_in: &DMatrix<f64>) -> Result<()> {
        checks::count(
            "x_in columns (one per GMR input dimension)",
            x_in.ncols(),
            self.input.len(),
        )?;
        checks::matrix("x_in", x_in)
    }

    /// A query is one row of a batch: the same checks, the same errors.
    fn check_query(&self, x_in: &[f64]) -> Result<()> {
        checks::len(
            "x_in (one value per GMR input dimension)",
            x_in.len(),
            self.input.len(),
        )?;
        checks::finite("x_in", x_in)
    }

    fn check_prediction(&self, out: &GmrPrediction) -> Result<()> {
        let (di, d_o, k) = (self.input.len(), self.output.len(), self.n_components);
        let dmean_ok = out
            .dmean
            .as_ref()
            .is_none_or(|d| d.nrows() == d_o && d.ncols() == di);
        if out.mean.len() != d_o
            || out.cov.nrows() != d_o
            || out.cov.ncols() != d_o
            || out.weights.len() != k
            || out.log_p.len() != k
            || out.white.len() != k * di
            || out.diff.len() != di
            || out.comp_mean.len() != k * d_o
            || out.dev.len() != k * d_o
            || !dmean_ok
        {
            return Err(GmmError::ShapeMismatch {
                what: "prediction buffer `out`".into(),
                expected: format!(
                    "one made by this model's new_prediction() (K={k}, {di} inputs, {d_o} outputs)"
                ),
                got: format!("K={}, {} outputs", out.weights.len(), out.mean.len()),
            });
        }
        Ok(())
    }

    /// Fills log_p, white, comp_mean and the weights h_k.
    fn components_at(&self, x_in: &[f64], out: &mut GmrPrediction) -> Result<()> {
        let (di, d_o) = (self.input.len(), self.output.len());
        let mut max = f64::NEG_INFINITY;
        for c in 0..self.n_components {
            let mu_in = &self.mu_in[c * di..(c + 1) * di];
            for ((d, x), m) in out.diff.iter_mut().zip(x_in).zip(mu_in) {
                *d = x - m;
            }
            // Forward substitution L z = diff.
            let l = &self.chol_in[c * di * di..(c + 1) * di * di];
            let z = &mut out.white[c * di..(c + 1) * di];
            let mut sq = 0.0;
            for r in 0..di {
                let mut s = out.diff[r];
                for j in 0..r {
                    s -= l[r * di + j] * z[j];
                }
                z[r] = s / l[r * di + r];
                sq += z[r] * z[r];
            }
            let lp = self.log_norm[c] - 0.5 * sq;
            out.log_p[c] = lp;
            if lp > max {
                max = lp;
            }
            let a = &self.regression[c * d_o * di..(c + 1) * d_o * di];
            let mu_out = &self.mu_out[c * d_o..(c + 1) * d_o];
            let m = &mut out.comp_mean[c * d_o..(c + 1) * d_o];
            for o in 0..d_o {
                let row = &a[o * di..(o + 1) * di];
                let mut s = mu_out[o];
                for (aij, d) in row.iter().zip(&out.diff) {
                    s += aij * d;
                }
                m[o] = s;
            }
        }
        if !max.is_finite() {
            return Err(weights_underflow(None));
        }
        let mut sum = 0.0;
        for (h, lp) in out.weights.iter_mut().zip(&out.log_p) {
            *h = (lp - max).exp();
            sum += *h;
        }
        // sum ≥ 1 because the largest term is exp(0).
        for h in out.weights.iter_mut() {
            *h /= sum;
        }
        Ok(())
    }

    /// Mixes the components into the mean and the covariance (eq. 15).
    fn mix(&self, out: &mut GmrPrediction) {
        let d_o = self.output.len();
        let mean = out.mean.as_mut_slice();
        mean.fill(0.0);
        for (c, h) in out.weights.iter().enumerate() {
            for (m, mc) in mean.iter_mut().zip(&out.comp_mean[c * d_o..(c + 1) * d_o]) {
                *m += h * mc;
            }
        }
        for c in 0..self.n_components {
            let mc = &out.comp_mean[c * d_o..(c + 1) * d_o];
            let dev = &mut out.dev[c * d_o..(c + 1) * d_o];
            for ((d, m), mm) in dev.iter_mut().zip(mc).zip(mean.iter()) {
                *d = m - mm;
            }
        }
        let cov = out.cov.as_mut_slice();
        cov.fill(0.0);
        // Whole columns vectorise better than the upper triangle alone
        // (measured); the upper triangle is mirrored at the end so the
        // result is exactly symmetric for downstream Cholesky factorisations.
        for (c, &h) in out.weights.iter().enumerate() {
            if h == 0.0 {
                continue;
            }
            let sc = &self.cond_cov[c * d_o * d_o..(c + 1) * d_o * d_o];
            let dev = &out.dev[c * d_o..(c + 1) * d_o];
            for j in 0..d_o {
                let dj = h * dev[j];
                let col = &mut cov[j * d_o..(j + 1) * d_o];
                let scol = &sc[j * d_o..(j + 1) * d_o];
                for ((v, s), d) in col.iter_mut().zip(scol).zip(dev) {
                    *v += h * s + d * dj;
                }
            }
        }
        for j in 0..d_o {
            for i in 0..j {
                cov[i * d_o + j] = cov[j * d_o + i];
            }
        }
    }

    /// ∂μ̂/∂ξ_I = Σ_k h_k A_k + Σ_k h_k (μ̂_k − μ̂) g_kᵀ with
    /// g_k = ∂ ln N_k/∂ξ_I = −(Σ_k^I)⁻¹ (ξ_I − μ_k^I). The −ḡ term of
    /// ∂h_k/∂ξ_I = h_k (g_k − Σ_j h_j g_j) drops out because
    /// Σ_k h_k (μ̂_k − μ̂) = 0.
    fn derivative(&self, out: &mut GmrPrediction) {
        let (di, d_o) = (self.input.len(), self.output.len());
        let Some(dm) = out.dmean.as_mut() else {
            return;
        };
        let dm = dm.as_mut_slice();
        dm.fill(0.0);
        for (c, &h) in out.weights.iter().enumerate() {
            if h == 0.0 {
                continue;
            }
            // Back substitution Lᵀ y = z gives y = Σ⁻¹ diff; g = −y.
            let l = &self.chol_in[c * di * di..(c + 1) * di * di];
            let z = &mut out.white[c * di..(c + 1) * di];
            for r in (0..di).rev() {
                let mut s = z[r];
                for j in r + 1..di {
                    s -= l[j * di + r] * z[j];
                }
                z[r] = s / l[r * di + r];
            }
            let a = &self.regression[c * d_o * di..(c + 1) * d_o * di];
            let dev = &out.dev[c * d_o..(c + 1) * d_o];
            for i in 0..di {
                let col = &mut dm[i * d_o..(i + 1) * d_o];
                let g = -z[i];
                for o in 0..d_o {
                    col[o] += h * (a[o * di + i] + dev[o] * g);
                }
            }
        }
    }
}

/// The blocks of one component that GMR needs.
struct ComponentBlocks {
    /// Lower Cholesky factor of Σ^I.
    chol: DMatrix<f64>,
    /// ln det Σ^I.
    log_det: f64,
    /// Σ^OI (Σ^I)⁻¹.
    regression: DMatrix<f64>,
    /// Σ^O − Σ^OI (Σ^I)⁻¹ Σ^IO, symmetrised.
    cond_cov: DMatrix<f64>,
}

impl ComponentBlocks {
    fn new(model: &GaussianMixture, c: usize, input: &[usize], output: &[usize]) -> Result<Self> {
        let s = &model.covariances()[c];
        let s_ii = s.select_rows(input).select_columns(input);
        let s_io = s.select_rows(input).select_columns(output);
        let s_oo = s.select_rows(output).select_columns(output);
        let chol = s_ii
            .cholesky()
            .ok_or_else(|| GmmError::NotPositiveDefinite {
                component: c,
                context: " in its GMR input block".into(),
            })?;
        let l = chol.l();
        let log_det = 2.0 * l.diagonal().iter().map(|v| v.ln()).sum::<f64>();
        // B = L⁻¹ Σ^IO, so Σ^OI (Σ^I)⁻¹ Σ^IO = BᵀB (symmetric by construction).
        let b = l
            .solve_lower_triangular(&s_io)
            .ok_or_else(|| GmmError::NotPositiveDefinite {
                component: c,
                context: " in its GMR input block".into(),
            })?;
        let regression = chol.solve(&s_io).transpose();
        let mut cond_cov = s_oo - b.tr_mul(&b);
        let n = cond_cov.nrows();
        for j in 0..n {
            for i in 0..j {
                let v = 0.5 * (cond_cov[(i, j)] + cond_cov[(j, i)]);
                cond_cov[(i, j)] = v;
                cond_cov[(j, i)] = v;
            }
        }
        Ok(Self {
            chol: l,
            log_det,
            regression,
            cond_cov,
        })
    }
}

fn check_indices(d: usize, input: &[usize], output: &[usize]) -> Result<()> {
    for (name, set) in [("input", input), ("output", output)] {
        if set.is_empty() {
            return Err(GmmError::InvalidParameter {
                name,
                reason: "GMR needs at least one index in each of input and output".into(),
            });
        }
        let mut seen = vec![false; d];
        for &i in set {
            if i >= d {
                return Err(GmmError::InvalidParameter {
                    name,
                    reason: format!(
                        "index {i} is out of range: the model has {d} features (0..{d})"
                    ),
                });
            }
            if seen[i] {
                return Err(GmmError::InvalidParameter {
                    name,
                    reason: format!("index {i} appears twice"),
                });
            }
            seen[i] = true;
        }
    }
    if let Some(i) = input.iter().find(|i| output.contains(i)) {
        return Err(GmmError::InvalidParameter {
            name: "output",
            reason: format!("index {i} is in both input and output; the sets must be disjoint"),
        });
    }
    Ok(())
}

impl GaussianMixture {
    /// The conditional mixture p(ξ_O | ξ_I = `x_in`) over the remaining
    /// dimensions O (every feature not in `input`, ascending): weights h_k,
    /// means μ̂_k and covariances Σ̂_k of docs/method.md §8, eqs. 12 and 14.
    ///
    /// Errors like [`Gmr::new`] and [`Gmr::predict`] (bad indices, `input`
    /// covering every feature, wrong query width, non-finite query).
    pub fn condition(&self, input: &[usize], x_in: &[f64]) -> Result<GaussianMixture> {
        let output: Vec<usize> = (0..self.n_features())
            .filter(|i| !input.contains(i))
            .collect();
        let gmr = Gmr::new(self, input, &output)?;
        let p = gmr.predict(x_in)?;
        let d_o = output.len();
        let means = (0..gmr.n_components)
            .map(|c| DVector::from_column_slice(&p.comp_mean[c * d_o..(c + 1) * d_o]))
            .collect();
        let covariances = (0..gmr.n_components)
            .map(|c| {
                DMatrix::from_column_slice(
                    d_o,
                    d_o,
                    &gmr.cond_cov[c * d_o * d_o..(c + 1) * d_o * d_o],
                )
            })
            .collect();
        GaussianMixture::from_params(p.weights, means, covariances, self.covariance_type())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::CovarianceType;

    fn two_bumps() -> GaussianMixture {
        GaussianMixture::from_params(
            DVector::from_vec(vec![0.5, 0.5]),
            vec![
                DVector::from_vec(vec![0.0, 1.0]),
                DVector::from_vec(vec![1.0, 2.0]),
            ],
            vec![DMatrix::identity(2, 2), DMatrix::identity(2, 2)],
            CovarianceType::Full,
        )
        .unwrap()
    }

    #[test]
    fn two_bumps_at_zero_gives_hand_value() {
        // h = (1, e^{-1/2}) / (1 + e^{-1/2}); mean = 1·h_0 + 2·h_1.
        let p = Gmr::new(&two_bumps(), &[0], &[1])
            .unwrap()
            .predict(&[0.0])
            .unwrap();
        assert!((p.mean[0] - 1.37754067).abs() < 1e-8, "{}", p.mean[0]);
        let h1 = (-0.5f64).exp() / (1.0 + (-0.5f64).exp());
        assert!((p.weights[1] - h1).abs() < 1e-15);
        // Law of total covariance: 1 + h_0 h_1 (2 − 1)².
        assert!((p.cov[(0, 0)] - (1.0 + h1 * (1.0 - h1))).abs() < 1e-14);
    }

    #[test]
    fn single_gaussian_conditional_hand_value() {
        let gmm = GaussianMixture::from_params(
            DVector::from_vec(vec![1.0]),
            vec![DVector::from_vec(vec![0.0, 1.0])],
            vec![DMatrix::from_row_slice(2, 2, &[0.5, -1.0, -1.0, 5.0])],
            CovarianceType::Full,
        )
        .unwrap();
        let cond = gmm.condition(&[1], &[1.0]).unwrap();
        assert_eq!(cond.n_features(), 1);
        assert!(cond.means()[0][0].abs() < 1e-15);
        assert!((cond.covariances()[0][(0, 0)] - 0.3).abs() < 1e-15);
        let p = Gmr::new(&gmm, &[1], &[0]).unwrap().predict(&[1.0]).unwrap();
        assert!(p.mean[0].abs() < 1e-15);
        assert!((p.cov[(0, 0)] - 0.3).abs() < 1e-15);
    }

    #[test]
    fn bad_indices_are_rejected_with_the_argument_named() {
        let g = two_bumps();
        let cases: [(&[usize], &[usize], &str); 5] = [
            (&[], &[1], "input"),
            (&[0], &[], "output"),
            (&[0], &[2], "out of range"),
            (&[0, 0], &[1], "twice"),
            (&[0], &[0, 1], "both input and output"),
        ];
        for (i, o, want) in cases {
            let err = Gmr::new(&g, i, o).unwrap_err().to_string();
            assert!(err.contains(want), "{i:?} {o:?}: {err}");
        }
        assert!(g.condition(&[0, 1], &[0.0, 0.0]).is_err());
    }

    #[test]
    fn bad_queries_are_errors() {
        let gmr = Gmr::new(&two_bumps(), &[0], &[1]).unwrap();
        assert!(matches!(
            gmr.predict(&[0.0, 1.0]),
            Err(GmmError::ShapeMismatch { .. })
        ));
        assert!(
            gmr.predict(&[f64::NAN])
                .unwrap_err()
                .to_string()
                .contains("x_in")
        );
        assert!(
            gmr.predict(&[1e300])
                .unwrap_err()
                .to_string()
                .contains("underflow")
        );
        let other = Gmr::new(
            &GaussianMixture::from_params(
                DVector::from_vec(vec![1.0]),
                vec![DVector::zeros(3)],
                vec![DMatrix::identity(3, 3)],
                CovarianceType::Full,
            )
            .unwrap(),
            &[0],
            &[1, 2],
        )
        .unwrap();
        let mut wrong = other.new_prediction();
        assert!(gmr.predict_into(&[0.0], &mut wrong).is_err());
        let batch = DMatrix::from_row_slice(2, 1, &[0.0, f64::INFINITY]);
        assert!(matches!(
            gmr.predict_batch(&batch),
            Err(GmmError::NonFinite { row: 1, col: 0, .. })
        ));
        assert!(gmr.predict_batch(&DMatrix::zeros(2, 2)).is_err());
    }

    #[test]
    fn a_non_finite_query_is_one_error_single_or_batched() {
        let gmm = GaussianMixture::from_params(
            DVector::from_vec(vec![1.0]),
            vec![DVector::zeros(3)],
            vec![DMatrix::identity(3, 3)],
            CovarianceType::Full,
        )
        .unwrap();
        let gmr = Gmr::new(&gmm, &[0, 1], &[2]).unwrap();
        let query = [0.5, f64::NAN];
        let single = gmr.predict(&query).unwrap_err();
        let mut out = gmr.new_prediction_with_derivative();
        let into = gmr.predict_into(&query, &mut out).unwrap_err();
        let batch = gmr
            .predict_batch(&DMatrix::from_row_slice(1, 2, &query))
            .unwrap_err();
        let means = gmr
            .predict_mean_batch(&DMatrix::from_row_slice(1, 2, &query))
            .unwrap_err();
        assert!(
            matches!(
                into,
                GmmError::NonFinite {
                    what: "x_in",
                    row: 0,
                    col: 1,
                    ..
                }
            ),
            "{into}"
        );
        // NaN ≠ NaN, so compare the messages, which carry every field.
        for e in [&single, &batch, &means] {
            assert_eq!(e.to_string(), into.to_string());
        }
        assert_eq!(
            into.to_string(),
            "x_in contains NaN at row 0, column 1: remove or impute non-finite values"
        );
    }

    #[test]
    fn batch_equals_single_queries_bitwise() {
        let gmr = Gmr::new(&two_bumps(), &[0], &[1]).unwrap();
        let xs = DMatrix::from_fn(300, 1, |r, _| -2.0 + 0.013 * r as f64);
        let (means, covs) = gmr.predict_batch(&xs).unwrap();
        for r in 0..xs.nrows() {
            let p = gmr.predict(&[xs[(r, 0)]]).unwrap();
            assert_eq!(means[(r, 0)].to_bits(), p.mean[0].to_bits());
            assert_eq!(covs[r], p.cov);
        }
    }
}
