//! Cost of the tracking solve (docs/method.md §9): the paper's 2-D solve with and
//! without an obstacle term, and the generic fusion of three 2-D estimates.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gmm_core::tracking::{
    AffineTerm, GaussianEstimate, TrackingSolve, TrackingState, TrackingTargets, fuse,
};
use nalgebra::{DMatrix, DVector, Matrix2};

fn bench(c: &mut Criterion) {
    let solve = TrackingSolve::new(0.05).unwrap();
    let state = TrackingState {
        x_k: [1.0, 2.5],
        theta_k: 0.3,
        goal: [6.0, 3.0],
        obstacle_point: Some([3.5, 1.2]),
    };
    let targets = TrackingTargets {
        x_hat: [1.05, 2.48],
        w_x: Matrix2::new(40.0, 5.0, 5.0, 30.0),
        theta_hat: 0.25,
        d_rg_hat: [4.9, 0.55],
        w_rg: Matrix2::new(20.0, -3.0, -3.0, 25.0),
        d_ro_hat: [2.4, -1.3],
        w_ro: Matrix2::new(5.0, 1.0, 1.0, 8.0),
    };
    let mut g = c.benchmark_group("tracking");
    g.bench_function("solve_with_obstacle", |b| {
        b.iter(|| black_box(solve.solve(black_box(&state), black_box(&targets)).unwrap()))
    });
    let free = TrackingState {
        obstacle_point: None,
        ..state
    };
    g.bench_function("solve_without_obstacle", |b| {
        b.iter(|| black_box(solve.solve(black_box(&free), black_box(&targets)).unwrap()))
    });
    let w = |m: Matrix2<f64>| DMatrix::from_column_slice(2, 2, m.as_slice());
    let v = |a: [f64; 2]| DVector::from_column_slice(&a);
    let terms = vec![
        AffineTerm {
            estimate: GaussianEstimate::new(v(targets.x_hat), w(targets.w_x)).unwrap(),
            a: DMatrix::identity(2, 2),
            b: DVector::zeros(2),
        },
        AffineTerm {
            estimate: GaussianEstimate::new(v(targets.d_rg_hat), w(targets.w_rg)).unwrap(),
            a: -DMatrix::identity(2, 2),
            b: v(state.goal),
        },
        AffineTerm {
            estimate: GaussianEstimate::new(v(targets.d_ro_hat), w(targets.w_ro)).unwrap(),
            a: -DMatrix::identity(2, 2),
            b: v([3.5, 1.2]),
        },
    ];
    g.bench_function("generic_fuse_3x2d", |b| {
        b.iter(|| black_box(fuse(black_box(&terms)).unwrap()))
    });
    g.finish();
}

// Plots are off: criterion's plotters backend needs system fonts that CI
// machines may lack, and the numbers are what we compare.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
