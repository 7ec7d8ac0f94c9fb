//! Conditional means only, for many queries at once, vectorised across
//! queries: what `gmr`'s `GMM.predict` computes.
//!
//! With one input dimension (time, the common case) the means come from
//! the fast batch path of `batch.rs` without its covariances: the
//! log-weights about each component's own mean need no bound there, and
//! it is faster. With more inputs they come from the quadratic features
//! below.
//!
//! The input marginal of every component is evaluated as in the fast EM
//! pass ([`crate::kernel::quadratic`]): about the centre c of the batch, ln
//! π_k N(ξ; μ_k^I, Σ_k^I) is linear in the quadratic features of ξ − c, so
//! one small matrix product gives all K log-densities of a block of 64
//! queries, and the weights h_k come from the same vectorised log-sum-exp.
//! The mean is then μ̂ = Σ_k h_k β_k + Σ_j (ξ − c)_j Σ_k h_k A_k,·j with
//! β_k = μ_k^O − A_k (μ_k^I − c): 1 + D_I more products of the same shape
//! (D_O × K coefficients times the K × 64 weights) on the same kernel.
//! When the expansion about c would cost precision (the same bound as in
//! EM), the batch is computed query by query by the exact path of
//! [`Gmr::predict_into`].

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::{Gmr, weights_underflow};
use crate::error::Result;
use crate::kernel::exact::{BLOCK, Comps, normalise_block, ranges};
use crate::kernel::lanes::row;
use crate::kernel::quadratic::{Basis, QuadForm, log_densities};

/// Queries per parallel task: small, so that a batch of a thousand
/// queries still spreads over the threads; fixed, so that the result does
/// not depend on their number.
const CHUNK: usize = 4 * BLOCK;

impl Gmr {
    /// The conditional means μ̂(ξ) for every row ξ of `x_in` (N × D_I),
    /// as an N × D_O matrix, without the covariances.
    ///
    /// Equal to the means of [`Gmr::predict_batch`] to rounding (tested to
    /// 1e−12 relative) and many times faster; the result does not depend
    /// on the thread count. Errors as [`Gmr::predict_batch`]: a wrong
    /// width, a non-finite value, or a query so far from every component
    /// that all weights underflow (the error names the row).
    pub fn predict_mean_batch(&self, x_in: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        self.check_batch(x_in)?;
        if self.input.len() == 1 {
            return self.lane_means(x_in);
        }
        let (n, di, d_o, k) = (
            x_in.nrows(),
            self.input.len(),
            self.output.len(),
            self.n_components,
        );
        if n == 0 {
            return Ok(DMatrix::zeros(0, d_o));
        }
        let comps = Comps::from_cholesky(&self.log_norm, &self.mu_in, &self.chol_in, di);
        let Some(q) = QuadForm::new(&comps, &Basis::new(x_in)) else {
            return Ok(self.predict_batch(x_in)?.0);
        };
        let c = q.center();
        // coef[j] (D_O × K, row-major): β for j = 0, column j − 1 of the A_k.
        let mut coef = vec![vec![0.0; d_o * k]; 1 + di];
        for kk in 0..k {
            let mu = &self.mu_in[kk * di..(kk + 1) * di];
            for o in 0..d_o {
                let a = &self.regression[(kk * d_o + o) * di..(kk * d_o + o + 1) * di];
                coef[0][o * k + kk] = self.mu_out[kk * d_o + o]
                    - a.iter()
                        .zip(mu)
                        .zip(c)
                        .map(|((a, m), c)| a * (m - c))
                        .sum::<f64>();
                for (j, aj) in a.iter().enumerate() {
                    coef[1 + j][o * k + kk] = *aj;
                }
            }
        }
        let x = x_in.as_slice();
        let parts: Vec<(usize, usize, Vec<f64>)> = ranges(n, CHUNK)
            .into_par_iter()
            .map(|(lo, hi)| {
                let rows = hi - lo;
                // Column-major within the chunk: out[o * rows + i].
                let mut out = vec![0.0; d_o * rows];
                let mut z = vec![0.0; q.n_features() * BLOCK];
                let mut lp = vec![0.0; k * BLOCK];
                let mut lnorm = vec![0.0; BLOCK];
                let mut g = vec![vec![0.0; d_o * BLOCK]; 1 + di];
                let mut start = lo;
                while start < hi {
                    let len = BLOCK.min(hi - start);
                    q.block_log_densities(x, n, (start, len), &mut z, &mut lp);
                    normalise_block(k, len, &mut lp, &mut lnorm);
                    if let Some(b) = lnorm[..len].iter().position(|v| !v.is_finite()) {
                        return Err(weights_underflow(Some(start + b)));
                    }
                    // g[j][o][b] = Σ_k coef[j][o][k] h_kb.
                    for (cj, gj) in coef.iter().zip(g.iter_mut()) {
                        log_densities(cj, k, d_o, &lp, gj);
                    }
                    for o in 0..d_o {
                        let at = o * rows + (start - lo);
                        let dst = &mut out[at..at + len];
                        dst.copy_from_slice(&row(&g[0], o)[..len]);
                        for j in 0..di {
                            let (gj, xj) = (row(&g[1 + j], o), row(&z, 1 + j));
                            for ((m, gv), xv) in dst.iter_mut().zip(gj).zip(xj) {
                                *m += xv * gv;
                            }
                        }
                    }
                    start += len;
                }
                Ok((lo, hi, out))
            })
            .collect::<Result<_>>()?;
        let mut means = DMatrix::zeros(n, d_o);
        for (lo, hi, out) in parts {
            for o in 0..d_o {
                means.column_mut(o).as_mut_slice()[lo..hi]
                    .copy_from_slice(&out[o * (hi - lo)..(o + 1) * (hi - lo)]);
            }
        }
        Ok(means)
    }
}
