//! `Gmr::predict_into` and `TrackingSolve::solve` allocate nothing: a
//! counting global allocator sees zero allocations across many queries.
//!
//! The count is per thread: the test harness's main thread may allocate
//! while the test runs (the first time it blocks waiting for the result,
//! the channel sets up its waiting context), which made a global count
//! fail now and then under load.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::assert_no_allocations_in;
use gmm_core::gmr::Gmr;
use gmm_core::tracking::{TrackingSolve, TrackingState, TrackingTargets};
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector, Matrix2};

#[test]
fn queries_do_not_allocate() {
    let (d, k) = (9, 10);
    let weights = DVector::from_element(k, 1.0 / k as f64);
    let means = (0..k)
        .map(|c| DVector::from_fn(d, |i, _| (c * 7 + i * 3) as f64 % 5.0 - 2.0))
        .collect();
    let covs = (0..k)
        .map(|c| {
            let a = DMatrix::from_fn(d, d, |i, j| ((i * 5 + j * 3 + c) % 7) as f64 / 7.0 - 0.4);
            let s = &a * a.transpose() + DMatrix::identity(d, d) * 0.2;
            (&s + s.transpose()) * 0.5
        })
        .collect();
    let gmm = GaussianMixture::from_params(weights, means, covs, CovarianceType::Full).unwrap();
    let output: Vec<usize> = (1..d).collect();
    let gmr = Gmr::new(&gmm, &[0], &output).unwrap();
    let mut out = gmr.new_prediction();
    let mut out_d = gmr.new_prediction_with_derivative();
    let solve = TrackingSolve::new(0.05).unwrap();
    let state = TrackingState {
        x_k: [1.0, 2.0],
        theta_k: 0.1,
        goal: [6.0, 3.0],
        obstacle_point: Some([3.0, 1.0]),
    };
    let targets = TrackingTargets {
        x_hat: [1.1, 2.0],
        w_x: Matrix2::identity(),
        theta_hat: 0.2,
        d_rg_hat: [4.9, 1.0],
        w_rg: Matrix2::identity(),
        d_ro_hat: [2.0, -1.0],
        w_ro: Matrix2::identity(),
    };

    let mut checksum = 0.0;
    assert_no_allocations_in(|| {
        for q in 0..1000 {
            let x = [q as f64 * 0.01 - 3.0];
            gmr.predict_into(&x, &mut out).unwrap();
            gmr.predict_into(&x, &mut out_d).unwrap();
            checksum += out.cov[(0, 0)] + out_d.dmean.as_ref().unwrap()[(0, 0)];
            checksum += solve.solve(&state, &targets).unwrap().x_dot[0];
        }
    });
    assert!(checksum.is_finite());
}
