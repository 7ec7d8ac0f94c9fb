//! The random models and queries shared by the GMR batch tests
//! (`gmr_batch.rs`, `gmr_mean_batch.rs`), included with
//! `#[path = "support/gmr_models.rs"] mod gmr_models;`.

use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random full-covariance model: means spread `spread` apart,
/// covariances of scale `scale`, weights 1 : 2 : 3 repeating.
pub fn model(d: usize, k: usize, spread: f64, scale: f64, seed: u64) -> GaussianMixture {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = move || rng.random::<f64>() - 0.5;
    let weights: Vec<f64> = (0..k).map(|c| 1.0 + (c % 3) as f64).collect();
    let total: f64 = weights.iter().sum();
    let means = (0..k)
        .map(|_| DVector::from_fn(d, |_, _| spread * u()))
        .collect();
    let covs = (0..k)
        .map(|_| {
            let a = DMatrix::from_fn(d, d, |_, _| u());
            let s = (&a * a.transpose() + DMatrix::identity(d, d) * 0.3) * (scale * scale);
            (&s + s.transpose()) * 0.5
        })
        .collect();
    GaussianMixture::from_params(
        DVector::from_vec(weights.iter().map(|w| w / total).collect()),
        means,
        covs,
        CovarianceType::Full,
    )
    .unwrap()
}

/// `n` queries around the model's input means (row r about component
/// r mod K), `reach` standard deviations either side.
pub fn queries(
    m: &GaussianMixture,
    input: &[usize],
    n: usize,
    reach: f64,
    seed: u64,
) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = m.n_components();
    DMatrix::from_fn(n, input.len(), |r, c| {
        let mu = m.means()[r % k][input[c]];
        let s = m.covariances()[r % k][(input[c], input[c])].sqrt();
        mu + 2.0 * reach * s * (rng.random::<f64>() - 0.5)
    })
}
