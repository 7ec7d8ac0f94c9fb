//! Data generators shared by the EM integration tests.
#![allow(dead_code)]

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// `n` rows of `k` Gaussian blobs in `d` dimensions (row i in blob i % k),
/// centres 4 apart per axis, unit spread. Deterministic in `seed`.
pub fn blobs(n: usize, d: usize, k: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let centers: Vec<Vec<f64>> = (0..k)
        .map(|c| (0..d).map(|j| 4.0 * c as f64 + 0.3 * j as f64).collect())
        .collect();
    DMatrix::from_fn(n, d, |i, j| {
        let z: f64 = rng.sample(StandardNormal);
        centers[i % k][j] + z
    })
}

/// Uniform noise in [0, 1).
pub fn uniform(n: usize, d: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    DMatrix::from_fn(n, d, |_, _| rng.random::<f64>())
}
