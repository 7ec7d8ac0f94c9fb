//! The GMR benchmark model (D = 9, K = 10, input = dimension 0, a time-like
//! variable), shared by the criterion bench and the `gmr_time` example so
//! both time the same thing the comparison script feeds to `gmr`.

use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Feature count of the benchmark model.
pub const D: usize = 9;
/// Component count of the benchmark model.
pub const K: usize = 10;
/// Duration covered by the time-like input dimension 0.
pub const T_END: f64 = 10.0;

/// A random time-indexed mixture: component c is centred at time
/// c·T_END/(K−1), with random means, SPD covariances and weights.
pub fn model(seed: u64) -> GaussianMixture {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let w: Vec<f64> = (0..K).map(|_| rng.random_range(0.5..1.5)).collect();
    let sum: f64 = w.iter().sum();
    let weights = DVector::from_iterator(K, w.iter().map(|x| x / sum));
    let means = (0..K)
        .map(|c| {
            DVector::from_fn(D, |i, _| {
                if i == 0 {
                    c as f64 * T_END / (K - 1) as f64
                } else {
                    rng.random_range(-2.0..2.0)
                }
            })
        })
        .collect();
    let covariances = (0..K)
        .map(|_| {
            let a = DMatrix::from_fn(D, D, |_, _| rng.random_range(-1.0..1.0));
            let s = &a * a.transpose() / D as f64 + DMatrix::identity(D, D) * 0.1;
            (&s + s.transpose()) * 0.5
        })
        .collect();
    GaussianMixture::from_params(weights, means, covariances, CovarianceType::Full)
        .expect("benchmark model is valid")
}

/// `n` query times uniformly random over [0, T_END] (an n×1 matrix).
pub fn queries(n: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    DMatrix::from_fn(n, 1, |_, _| rng.random_range(0.0..T_END))
}
