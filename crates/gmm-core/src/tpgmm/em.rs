//! Tensor EM: one mixture fitted jointly to the demonstrations seen from
//! every frame, with shared weights and responsibilities.
//!
//! # Rules
//! - One iteration is one E-step then one M-step, as [`crate::em`]: the
//!   trace holds the mean log-likelihood computed in each E-step (of the
//!   parameters before its M-step), and the fit converges when it changes
//!   by less than `tol`.
//! - Samples are visited in a fixed order and reduced sequentially, so the
//!   same input gives the same model bit for bit.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};

use super::{Frame, TpGmm, cholesky_checked};
use crate::em::MIN_COMPONENT_MASS;
use crate::error::{GmmError, Result};
use crate::model::GaussianMixture;

/// Parameters of a TP-GMM fit: a consuming builder, checked in
/// [`TpGmmParams::fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct TpGmmParams {
    n_components: usize,
    n_in: usize,
    tol: f64,
    reg_covar: f64,
    max_iter: usize,
}

impl TpGmmParams {
    /// `k` components, the first `n_in` columns the inputs (time); the
    /// defaults of [`crate::em::GmmParams`]: `tol = 1e-3`,
    /// `reg_covar = 1e-6`, `max_iter = 100`.
    pub fn new(k: usize, n_in: usize) -> Self {
        Self {
            n_components: k,
            n_in,
            tol: 1e-3,
            reg_covar: 1e-6,
            max_iter: 100,
        }
    }
    /// Stop when the mean log-likelihood changes by less than this (≥ 0).
    pub fn tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self
    }
    /// Added to every covariance diagonal of every frame in the M-step
    /// (≥ 0), in the frame's units.
    pub fn reg_covar(mut self, r: f64) -> Self {
        self.reg_covar = r;
        self
    }
    /// Maximum number of iterations (≥ 1).
    pub fn max_iter(mut self, m: usize) -> Self {
        self.max_iter = m;
        self
    }
    /// The number of components K.
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// The number of input columns.
    pub fn n_in(&self) -> usize {
        self.n_in
    }

    fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(GmmError::InvalidParameter { name, reason });
        if self.n_components == 0 {
            return bad("n_components", "must be at least 1".into());
        }
        if self.n_in == 0 {
            return bad(
                "n_in",
                "must be at least 1: the first n_in columns are the inputs (time) the \
                 frames leave untransformed"
                    .into(),
            );
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return bad("tol", format!("is {}; must be finite and ≥ 0", self.tol));
        }
        if !(self.reg_covar.is_finite() && self.reg_covar >= 0.0) {
            return bad(
                "reg_covar",
                format!("is {}; must be finite and ≥ 0 (e.g. 1e-6)", self.reg_covar),
            );
        }
        if self.max_iter == 0 {
            return bad("max_iter", "must be at least 1".into());
        }
        Ok(())
    }

    /// Fits a TP-GMM to `demos` (one matrix per demonstration, one sample
    /// per row, D columns with the inputs first) seen from their `frames`
    /// (`frames[m][j]`: frame j of demonstration m; the same number of
    /// frames P for every demonstration).
    ///
    /// Errors: bad parameters; no demonstrations; a frames list per
    /// demonstration missing or of another length; demonstrations of
    /// different widths, empty or with a non-finite value (naming
    /// demonstration, row and column); a frame of the wrong size; fewer
    /// samples than components; an empty time slice at initialisation; a
    /// constant column in some frame with `reg_covar = 0`; a component
    /// that loses its mass or a covariance that is not positive definite
    /// even with `reg_covar`.
    pub fn fit(&self, demos: &[DMatrix<f64>], frames: &[Vec<Frame>]) -> Result<FittedTpGmm> {
        self.validate()?;
        let data = project_all(demos, frames, None, self.n_in)?;
        let (n, k) = (data.n, self.n_components);
        if n < k {
            return Err(GmmError::TooFewSamples {
                n_samples: n,
                n_components: k,
            });
        }
        let floors: Vec<Vec<f64>> = data.x.iter().map(|x| noise_floor(x, n, data.d)).collect();
        if self.reg_covar == 0.0 {
            for (j, x) in data.x.iter().enumerate() {
                if let Some(c) = (0..data.d).find(|&c| (0..n).all(|r| x[r * data.d + c] == x[c])) {
                    return Err(GmmError::InvalidParameter {
                        name: "reg_covar",
                        reason: format!(
                            "is 0 but column {c} of the data seen from frame {j} is constant, so \
                             every covariance in that frame would be singular: set reg_covar > 0 \
                             (e.g. 1e-6) or drop the column"
                        ),
                    });
                }
            }
        }
        let labels = time_slices(&data, k)?;
        let mut resp = vec![0.0; n * k];
        for (r, &l) in labels.iter().enumerate() {
            resp[r * k + l] = 1.0;
        }
        let mut params = m_step(&data, &resp, k, self.reg_covar, 0)?;
        let mut factors = Factors::new(&params, &data, &floors, " at initialisation")?;
        let mut trace = Vec::new();
        let mut prev = f64::NEG_INFINITY;
        let mut converged = false;
        for it in 1..=self.max_iter {
            let ll = e_step(&factors, &data, Some(&mut resp));
            if !ll.is_finite() {
                return Err(GmmError::Numerical {
                    reason: format!(
                        "the log-likelihood is {ll} in EM iteration {it}: some samples are too far \
                         from every component for f64; rescale the data"
                    ),
                });
            }
            trace.push(ll);
            params = m_step(&data, &resp, k, self.reg_covar, it)?;
            factors = Factors::new(
                &params,
                &data,
                &floors,
                &format!(" after EM iteration {it}"),
            )?;
            let change = ll - prev;
            prev = ll;
            if change.abs() < self.tol {
                converged = true;
                break;
            }
        }
        let model = params.into_model(self.n_in, data.d)?;
        Ok(FittedTpGmm {
            model,
            converged,
            n_iter: trace.len(),
            lower_bound: *trace.last().expect("max_iter ≥ 1"),
            trace,
        })
    }
}

/// The result of [`TpGmmParams::fit`]: the model and how EM went.
#[derive(Debug, Clone)]
pub struct FittedTpGmm {
    model: TpGmm,
    converged: bool,
    n_iter: usize,
    trace: Vec<f64>,
    lower_bound: f64,
}

impl FittedTpGmm {
    /// The fitted TP-GMM.
    pub fn model(&self) -> &TpGmm {
        &self.model
    }
    /// The fitted TP-GMM, by value.
    pub fn into_model(self) -> TpGmm {
        self.model
    }
    /// Whether the lower bound changed by less than `tol` before `max_iter`.
    pub fn converged(&self) -> bool {
        self.converged
    }
    /// Iterations (E-step + M-step) run.
    pub fn n_iter(&self) -> usize {
        self.n_iter
    }
    /// Mean log-likelihood of each iteration's E-step, in order.
    pub fn log_likelihood_trace(&self) -> &[f64] {
        &self.trace
    }
    /// The last entry of the trace (the parameters before the final
    /// M-step), as [`crate::em::FittedGmm::lower_bound`].
    pub fn lower_bound(&self) -> f64 {
        self.lower_bound
    }
}

/// All demonstrations seen from every frame: `x[j]` is the N×D
/// frame-local data of frame j, row-major, demonstrations stacked in order.
pub(super) struct Projected {
    pub n: usize,
    pub d: usize,
    pub x: Vec<Vec<f64>>,
}

/// Checks `demos` and `frames` and projects them. `expect` is the
/// (P, D) a fitted model requires, `None` when fitting.
pub(super) fn project_all(
    demos: &[DMatrix<f64>],
    frames: &[Vec<Frame>],
    expect: Option<(usize, usize)>,
    n_in: usize,
) -> Result<Projected> {
    if demos.is_empty() {
        return Err(GmmError::InvalidParameter {
            name: "demos",
            reason: "no demonstrations were given; give at least one".into(),
        });
    }
    if frames.len() != demos.len() {
        return Err(GmmError::ShapeMismatch {
            what: "frames (one list of frames per demonstration)".into(),
            expected: format!("{} lists, as demonstrations", demos.len()),
            got: format!("{} lists", frames.len()),
        });
    }
    let (p, d) = expect.unwrap_or((frames[0].len(), demos[0].ncols()));
    if p == 0 {
        return Err(GmmError::InvalidParameter {
            name: "frames",
            reason: "demonstration 0 has no frames; give at least one frame per demonstration"
                .into(),
        });
    }
    if n_in >= d {
        return Err(GmmError::InvalidParameter {
            name: "n_in",
            reason: format!(
                "is {n_in} but the data have {d} columns; the inputs are the first n_in \
                 columns and at least one spatial column must follow"
            ),
        });
    }
    let mut n = 0;
    for (m, (x, fr)) in demos.iter().zip(frames).enumerate() {
        if x.ncols() != d {
            return Err(GmmError::ShapeMismatch {
                what: format!("columns of demonstration {m}"),
                expected: format!(
                    "{d} columns, as {}",
                    if expect.is_some() {
                        "the model"
                    } else {
                        "demonstration 0"
                    }
                ),
                got: format!("{} columns", x.ncols()),
            });
        }
        if x.nrows() == 0 {
            return Err(GmmError::InvalidParameter {
                name: "demos",
                reason: format!("demonstration {m} has no rows; drop it or give its samples"),
            });
        }
        if let Some((r, c)) = (0..x.nrows())
            .flat_map(|r| (0..d).map(move |c| (r, c)))
            .find(|&(r, c)| !x[(r, c)].is_finite())
        {
            return Err(GmmError::InvalidParameter {
                name: "demos",
                reason: format!(
                    "demonstration {m} contains a non-finite value ({}) at row {r}, column {c}: \
                     remove or impute it",
                    x[(r, c)]
                ),
            });
        }
        if fr.len() != p {
            return Err(GmmError::ShapeMismatch {
                what: format!("frames of demonstration {m}"),
                expected: format!(
                    "{p} frames, as {}",
                    if expect.is_some() {
                        "the model"
                    } else {
                        "demonstration 0"
                    }
                ),
                got: format!("{} frames", fr.len()),
            });
        }
        for (j, f) in fr.iter().enumerate() {
            if f.n_in() != n_in || f.n_features() != d {
                return Err(GmmError::ShapeMismatch {
                    what: format!("frame {j} of demonstration {m}"),
                    expected: format!("{n_in} inputs and {} spatial columns", d - n_in),
                    got: format!(
                        "{} inputs and {} spatial columns",
                        f.n_in(),
                        f.n_features() - f.n_in()
                    ),
                });
            }
        }
        n += x.nrows();
    }
    let mut out = vec![Vec::with_capacity(n * d); p];
    for (x, fr) in demos.iter().zip(frames) {
        for (j, f) in fr.iter().enumerate() {
            let local = f.project(x)?;
            for r in 0..local.nrows() {
                out[j].extend(local.row(r).iter());
            }
        }
    }
    Ok(Projected { n, d, x: out })
}

/// Per-column variance floor of row-major N×D data: (64 ε)² (mean² +
/// variance), the size of the rounding noise in a variance computed from
/// the column (as the plain EM's).
fn noise_floor(x: &[f64], n: usize, d: usize) -> Vec<f64> {
    (0..d)
        .map(|c| {
            let m = (0..n).map(|r| x[r * d + c]).sum::<f64>() / n as f64;
            let v = (0..n).map(|r| (x[r * d + c] - m).powi(2)).sum::<f64>() / n as f64;
            (64.0 * f64::EPSILON).powi(2) * (m * m + v)
        })
        .collect()
}

/// K equal-width slices of the first input column (the same in every
/// frame), between its minimum and maximum over all demonstrations, as
/// the plain EM's `InitMethod::KBins { column: 0 }`. Every slice must hold
/// a sample.
fn time_slices(data: &Projected, k: usize) -> Result<Vec<usize>> {
    let d = data.d;
    let col: Vec<f64> = (0..data.n).map(|r| data.x[0][r * d]).collect();
    let lo = col.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = (hi - lo) / k as f64;
    let labels: Vec<usize> = col
        .iter()
        .map(|v| {
            if width > 0.0 {
                (((v - lo) / width) as usize).min(k - 1)
            } else {
                0
            }
        })
        .collect();
    let mut counts = vec![0usize; k];
    for &l in &labels {
        counts[l] += 1;
    }
    if let Some(empty) = counts.iter().position(|&c| c == 0) {
        return Err(GmmError::InvalidParameter {
            name: "n_components",
            reason: format!(
                "time slice {empty} of {k} equal slices of column 0 (range {lo}..{hi}) holds no \
                 sample, so it cannot start a component; use fewer components or \
                 demonstrations that cover the time range"
            ),
        });
    }
    Ok(labels)
}

/// Parameters during EM: shared weights, then per frame j and component
/// i a mean and a row-major covariance.
struct Params {
    weights: Vec<f64>,
    means: Vec<Vec<Vec<f64>>>,
    covs: Vec<Vec<Vec<f64>>>,
}

impl Params {
    fn into_model(self, n_in: usize, d: usize) -> Result<TpGmm> {
        TpGmm::from_params(
            n_in,
            DVector::from_vec(self.weights),
            self.means
                .into_iter()
                .map(|f| f.into_iter().map(DVector::from_vec).collect())
                .collect(),
            self.covs
                .into_iter()
                .map(|f| {
                    f.into_iter()
                        .map(|c| DMatrix::from_row_slice(d, d, &c))
                        .collect()
                })
                .collect(),
        )
    }
}

/// The M-step from responsibilities (N×K row-major): the two-pass
/// formulas of scikit-learn's `_estimate_gaussian_parameters` in every
/// frame, with the shared n_i (+10ε) and `reg` on each diagonal.
/// `iteration` is 0 at initialisation.
fn m_step(data: &Projected, resp: &[f64], k: usize, reg: f64, iteration: usize) -> Result<Params> {
    let (n, d) = (data.n, data.d);
    let mut raw = vec![0.0; k];
    for r in 0..n {
        for (i, s) in raw.iter_mut().enumerate() {
            *s += resp[r * k + i];
        }
    }
    if let Some(i) = raw
        .iter()
        .position(|m| m.is_nan() || *m < MIN_COMPONENT_MASS)
    {
        return Err(GmmError::EmptyComponent {
            component: i,
            iteration: iteration.max(1),
            mass: raw[i],
        });
    }
    // As scikit-learn: 10ε keeps the division finite.
    let nk: Vec<f64> = raw.iter().map(|m| m + 10.0 * f64::EPSILON).collect();
    let total: f64 = nk.iter().sum();
    let weights = nk.iter().map(|m| m / total).collect();
    let mut means = Vec::with_capacity(data.x.len());
    let mut covs = Vec::with_capacity(data.x.len());
    for x in &data.x {
        let mut fm = Vec::with_capacity(k);
        let mut fc = Vec::with_capacity(k);
        for i in 0..k {
            let mut mean = vec![0.0; d];
            for r in 0..n {
                let g = resp[r * k + i];
                for (c, m) in mean.iter_mut().enumerate() {
                    *m += g * x[r * d + c];
                }
            }
            for m in &mut mean {
                *m /= nk[i];
            }
            let mut cov = vec![0.0; d * d];
            let mut dev = vec![0.0; d];
            for r in 0..n {
                let g = resp[r * k + i];
                for c in 0..d {
                    dev[c] = x[r * d + c] - mean[c];
                }
                for a in 0..d {
                    for b in a..d {
                        cov[a * d + b] += g * dev[a] * dev[b];
                    }
                }
            }
            for a in 0..d {
                for b in a..d {
                    let v = cov[a * d + b] / nk[i];
                    cov[a * d + b] = v;
                    cov[b * d + a] = v;
                }
                cov[a * d + a] += reg;
            }
            fm.push(mean);
            fc.push(cov);
        }
        means.push(fm);
        covs.push(fc);
    }
    Ok(Params {
        weights,
        means,
        covs,
    })
}

/// What the E-step needs of each component in each frame: its mean, the
/// lower Cholesky factor of its covariance, and ln π_i once plus
/// −½ (D ln 2π + ln det Σ_i⁽ʲ⁾) per frame.
pub(super) struct Factors {
    k: usize,
    /// `[frame][component]` means.
    means: Vec<Vec<Vec<f64>>>,
    /// `[frame][component]` row-major lower factors.
    chol: Vec<Vec<Vec<f64>>>,
    /// ln π_i + Σ_j −½ (D ln 2π + ln det Σ_i⁽ʲ⁾), per component.
    log_const: Vec<f64>,
}

impl Factors {
    fn new(p: &Params, data: &Projected, floors: &[Vec<f64>], context: &str) -> Result<Self> {
        let (d, k) = (data.d, p.weights.len());
        let mut log_const: Vec<f64> = p.weights.iter().map(|w| w.ln()).collect();
        let mut chol = Vec::with_capacity(p.covs.len());
        for (j, fc) in p.covs.iter().enumerate() {
            let mut fl = Vec::with_capacity(k);
            for (i, s) in fc.iter().enumerate() {
                let l = cholesky_checked(s, d, &floors[j]).ok_or_else(|| {
                    GmmError::NotPositiveDefinite {
                        component: i,
                        context: format!(" in frame {j}{context}"),
                    }
                })?;
                let log_det = 2.0 * (0..d).map(|a| l[a * d + a].ln()).sum::<f64>();
                log_const[i] -= 0.5 * (d as f64 * (2.0 * PI).ln() + log_det);
                fl.push(l);
            }
            chol.push(fl);
        }
        if let Some(i) = log_const.iter().position(|v| !v.is_finite()) {
            return Err(GmmError::NotPositiveDefinite {
                component: i,
                context: format!(" (its determinant under- or overflows){context}"),
            });
        }
        Ok(Self {
            k,
            means: p.means.clone(),
            chol,
            log_const,
        })
    }

    /// From validated per-frame models (their Cholesky factors are trusted).
    fn from_models(models: &[GaussianMixture]) -> Self {
        let k = models[0].n_components();
        let d = models[0].n_features();
        let mut log_const: Vec<f64> = models[0].weights().iter().map(|w| w.ln()).collect();
        let mut means = Vec::with_capacity(models.len());
        let mut chol = Vec::with_capacity(models.len());
        for g in models {
            means.push(
                g.means()
                    .iter()
                    .map(|m| m.iter().copied().collect())
                    .collect(),
            );
            chol.push(
                g.cholesky_lower()
                    .iter()
                    .map(|l| l.transpose().iter().copied().collect())
                    .collect(),
            );
            for (i, ld) in g.log_determinants().iter().enumerate() {
                log_const[i] -= 0.5 * (d as f64 * (2.0 * PI).ln() + ld);
            }
        }
        Self {
            k,
            means,
            chol,
            log_const,
        }
    }
}

/// The E-step: returns the mean log-likelihood per sample and, when
/// `resp` is given, writes the responsibilities (N×K row-major) into it.
/// Log domain throughout: ln γ_{t,i} = ln π_i + Σ_j ln N(X_t⁽ʲ⁾ | ·) −
/// log-sum-exp over i.
fn e_step(f: &Factors, data: &Projected, mut resp: Option<&mut Vec<f64>>) -> f64 {
    let (n, d, k) = (data.n, data.d, f.k);
    let mut lp = vec![0.0; k];
    let mut z = vec![0.0; d];
    let mut total = 0.0;
    for r in 0..n {
        lp.copy_from_slice(&f.log_const);
        for (j, x) in data.x.iter().enumerate() {
            let row = &x[r * d..(r + 1) * d];
            for ((lpi, m), l) in lp.iter_mut().zip(&f.means[j]).zip(&f.chol[j]) {
                // Forward substitution L z = x − μ; ‖z‖² is the squared
                // Mahalanobis distance.
                let mut q = 0.0;
                for a in 0..d {
                    let mut s = row[a] - m[a];
                    for b in 0..a {
                        s -= l[a * d + b] * z[b];
                    }
                    z[a] = s / l[a * d + a];
                    q += z[a] * z[a];
                }
                *lpi -= 0.5 * q;
            }
        }
        let max = lp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lse = if max.is_finite() {
            max + lp.iter().map(|v| (v - max).exp()).sum::<f64>().ln()
        } else {
            max
        };
        total += lse;
        if let Some(g) = resp.as_deref_mut() {
            for i in 0..k {
                g[r * k + i] = (lp[i] - lse).exp();
            }
        }
    }
    total / n as f64
}

/// Mean log-likelihood of projected data under validated per-frame models.
pub(super) fn score(models: &[GaussianMixture], data: &Projected) -> Result<f64> {
    let ll = e_step(&Factors::from_models(models), data, None);
    if !ll.is_finite() {
        return Err(GmmError::Numerical {
            reason: format!(
                "the log-likelihood is {ll}: some samples are too far from every component for \
                 f64; check the units of the data and frames"
            ),
        });
    }
    Ok(ll)
}
