//! GMR query cost at (D, K, inputs) = (9, 10, 1): one query with the
//! covariance (allocation-free `predict_into`), one with the mean's
//! derivative too, a batch of 1000 queries by the exact path, the same
//! batch by the fast path into the caller's buffers (mean and covariance,
//! and means only), and `predict_mean_batch`.

use std::hint::black_box;

use criterion::{Criterion, Throughput};
use gmm_core::gmr::Gmr;
use gmrnav_benches::gmr_model::{D, model, queries};

fn bench(c: &mut Criterion) {
    let gmm = model(7);
    let output: Vec<usize> = (1..D).collect();
    let gmr = Gmr::new(&gmm, &[0], &output).unwrap();
    let xs = queries(1000, 11);
    let times: Vec<f64> = xs.iter().copied().collect();

    let mut g = c.benchmark_group("gmr_d9_k10_in1");
    let mut out = gmr.new_prediction();
    let mut i = 0;
    g.bench_function("predict_into_with_cov", |b| {
        b.iter(|| {
            i = (i + 1) % times.len();
            gmr.predict_into(black_box(&times[i..i + 1]), &mut out)
                .unwrap();
            black_box(out.cov[(0, 0)])
        })
    });
    let mut out_d = gmr.new_prediction_with_derivative();
    g.bench_function("predict_into_with_cov_and_derivative", |b| {
        b.iter(|| {
            i = (i + 1) % times.len();
            gmr.predict_into(black_box(&times[i..i + 1]), &mut out_d)
                .unwrap();
            black_box(out_d.cov[(0, 0)])
        })
    });
    g.throughput(Throughput::Elements(xs.nrows() as u64));
    g.bench_function("predict_batch_1000", |b| {
        b.iter(|| black_box(gmr.predict_batch(black_box(&xs)).unwrap()))
    });
    g.bench_function("predict_mean_batch_1000", |b| {
        b.iter(|| black_box(gmr.predict_mean_batch(black_box(&xs)).unwrap()))
    });
    let (n, d_o) = (xs.nrows(), output.len());
    let mut means = nalgebra::DMatrix::zeros(n, d_o);
    let mut covs = vec![0.0; n * d_o * d_o];
    g.bench_function("predict_batch_into_1000_with_cov", |b| {
        b.iter(|| {
            gmr.predict_batch_into(black_box(&xs), &mut means, Some(&mut covs))
                .unwrap();
            black_box(covs[0])
        })
    });
    g.bench_function("predict_batch_into_1000_means_only", |b| {
        b.iter(|| {
            gmr.predict_batch_into(black_box(&xs), &mut means, None)
                .unwrap();
            black_box(means[(0, 0)])
        })
    });
    g.finish();
}

gmrnav_benches::bench_main!(bench);
