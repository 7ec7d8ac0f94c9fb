//! Synthetic EM benchmark data for `benches/em.rs` (included with
//! `#[path]`, so it stays out of the shared library of the benches crate).

use gmm_core::em::InitMethod;
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` samples of a `k`-component mixture in `d` dimensions, and an
/// initial mixture near it (perturbed means, unit covariances, equal
/// weights). Deterministic in `seed`.
pub fn synthetic(n: usize, d: usize, k: usize, seed: u64) -> (DMatrix<f64>, InitMethod) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = move || {
        // Box–Muller keeps this file free of rand_distr.
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let centers: Vec<Vec<f64>> = (0..k)
        .map(|_| (0..d).map(|_| 3.0 * normal()).collect())
        .collect();
    let data = DMatrix::from_fn(n, d, |i, j| centers[i % k][j] + normal());
    let init = InitMethod::Given {
        weights: DVector::from_element(k, 1.0 / k as f64),
        means: centers
            .iter()
            .map(|c| DVector::from_iterator(d, c.iter().map(|v| v + 0.5 * normal())))
            .collect(),
        covariances: vec![DMatrix::identity(d, d); k],
    };
    (data, init)
}

/// [`synthetic`]'s data and its initial mixture as a model (full
/// covariances): the mixture whose E-step the kernel benches time.
pub fn synthetic_model(
    n: usize,
    d: usize,
    k: usize,
    seed: u64,
) -> (DMatrix<f64>, gmm_core::GaussianMixture) {
    let (data, init) = synthetic(n, d, k, seed);
    let InitMethod::Given {
        weights,
        means,
        covariances,
    } = init
    else {
        unreachable!("synthetic gives a Given init")
    };
    let model = gmm_core::GaussianMixture::from_params(
        weights,
        means,
        covariances,
        gmm_core::CovarianceType::Full,
    )
    .expect("valid initial mixture");
    (data, model)
}
