//! Queries on a fitted mixture: log-densities, responsibilities, hard
//! labels, sampling, and the information criteria BIC and AIC.
//!
//! All of them run the same blocked, multi-threaded kernel as the EM
//! E-step and check that the data have the model's width and only finite
//! values.

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

use crate::checks;
use crate::error::{GmmError, Result};
use crate::kernel::exact::{BLOCK, Comps, Scratch, chunks, log_prob_block};
use crate::model::GaussianMixture;

/// Per-sample log-density and (if asked) responsibilities, in row order.
fn evaluate(
    model: &GaussianMixture,
    data: &DMatrix<f64>,
    want_resp: bool,
) -> Result<(Vec<f64>, Vec<f64>)> {
    checks::data(data, Some(model.n_features()))?;
    let comps = Comps::from_model(model);
    let (n, k) = (data.nrows(), model.n_components());
    let x = data.as_slice();
    let parts: Vec<(Vec<f64>, Vec<f64>)> = chunks(n)
        .into_par_iter()
        .map(|(lo, hi)| {
            let mut s = Scratch::new(model.n_features(), k);
            let mut ln = Vec::with_capacity(hi - lo);
            let mut resp = Vec::with_capacity(if want_resp { (hi - lo) * k } else { 0 });
            let mut start = lo;
            while start < hi {
                let len = BLOCK.min(hi - start);
                log_prob_block(&comps, x, n, start, len, &mut s);
                ln.extend_from_slice(&s.lnorm[..len]);
                if want_resp {
                    for b in 0..len {
                        resp.extend((0..k).map(|c| s.lp[c * BLOCK + b]));
                    }
                }
                start += len;
            }
            (ln, resp)
        })
        .collect();
    let mut ln = Vec::with_capacity(n);
    let mut resp = Vec::with_capacity(if want_resp { n * k } else { 0 });
    for (l, r) in parts {
        ln.extend(l);
        resp.extend(r);
    }
    Ok((ln, resp))
}

impl GaussianMixture {
    /// ln p(x_i) for every row of `data` (n_samples × n_features).
    /// A row far enough out for every density to underflow gives −∞, never NaN.
    pub fn score_samples(&self, data: &DMatrix<f64>) -> Result<DVector<f64>> {
        Ok(DVector::from_vec(evaluate(self, data, false)?.0))
    }

    /// Mean log-likelihood per sample of `data` (needs at least one row).
    pub fn score(&self, data: &DMatrix<f64>) -> Result<f64> {
        let ln = evaluate(self, data, false)?.0;
        Ok(ln.iter().sum::<f64>() / ln.len() as f64)
    }

    /// Responsibilities γ_ik (n_samples × n_components; rows sum to 1).
    pub fn predict_proba(&self, data: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let resp = evaluate(self, data, true)?.1;
        Ok(DMatrix::from_row_slice(
            data.nrows(),
            self.n_components(),
            &resp,
        ))
    }

    /// The most responsible component of each row (ties: the lowest index).
    pub fn predict(&self, data: &DMatrix<f64>) -> Result<Vec<usize>> {
        let k = self.n_components();
        let resp = evaluate(self, data, true)?.1;
        Ok(resp
            .chunks_exact(k)
            .map(|r| {
                let mut best = 0;
                for c in 1..k {
                    if r[c] > r[best] {
                        best = c;
                    }
                }
                best
            })
            .collect())
    }

    /// `n` samples (rows) drawn from the mixture, with the component each
    /// came from. The same seed gives the same samples.
    pub fn sample(&self, n: usize, seed: u64) -> (DMatrix<f64>, Vec<usize>) {
        let (k, d) = (self.n_components(), self.n_features());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = DMatrix::zeros(n, d);
        let mut labels = Vec::with_capacity(n);
        let mut z = vec![0.0; d];
        let last = (0..k)
            .rev()
            .find(|&c| self.weights()[c] > 0.0)
            .unwrap_or(k - 1);
        for i in 0..n {
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut c = last;
            for (j, w) in self.weights().iter().enumerate() {
                acc += w;
                if u < acc && *w > 0.0 {
                    c = j;
                    break;
                }
            }
            for v in z.iter_mut() {
                *v = rng.sample(StandardNormal);
            }
            let (l, m) = (&self.cholesky_lower()[c], &self.means()[c]);
            for a in 0..d {
                let mut s = m[a];
                for b in 0..=a {
                    s += l[(a, b)] * z[b];
                }
                out[(i, a)] = s;
            }
            labels.push(c);
        }
        (out, labels)
    }

    /// Bayesian information criterion −2 ln L + p ln N (lower is better),
    /// with ln L the total log-likelihood of `data` and p
    /// [`GaussianMixture::n_parameters`].
    pub fn bic(&self, data: &DMatrix<f64>) -> Result<f64> {
        let total = self.total_loglik(data)?;
        Ok(-2.0 * total + self.n_parameters() as f64 * (data.nrows() as f64).ln())
    }

    /// Akaike information criterion −2 ln L + 2p (lower is better).
    pub fn aic(&self, data: &DMatrix<f64>) -> Result<f64> {
        let total = self.total_loglik(data)?;
        Ok(-2.0 * total + 2.0 * self.n_parameters() as f64)
    }

    /// Total log-likelihood Σ_i ln p(x_i), as N times the mean (the order
    /// scikit-learn's `bic` uses).
    fn total_loglik(&self, data: &DMatrix<f64>) -> Result<f64> {
        let total = self.score(data)? * data.nrows() as f64;
        if total.is_nan() {
            return Err(GmmError::Numerical {
                reason: "the log-likelihood is NaN".into(),
            });
        }
        Ok(total)
    }
}
