//! GMR query cost at (D, K, inputs) = (9, 10, 1): one query with the
//! covariance (allocation-free `predict_into`), one with the mean's
//! derivative too, a batch of 1000 queries, and the same batch for the
//! means only.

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
    g.finish();
}

gmrnav_benches::bench_main!(bench);
