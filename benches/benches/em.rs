//! One EM iteration (E-step + M-step) from a given initialisation at three
//! sizes (N, D, K): a small and a wide model on 2000 samples,
//! (2000, 3, 6) and (2000, 9, 10), and a large data set, (100000, 8, 10).
//!
//! `cargo bench -p gmrnav-benches --bench em`

use criterion::Criterion;
use gmm_core::em::GmmParams;
use std::hint::black_box;

#[path = "../em_data.rs"]
mod em_data;

fn em_iteration(c: &mut Criterion) {
    let mut g = c.benchmark_group("em_iteration");
    for &(n, d, k) in &[(2000, 3, 6), (2000, 9, 10), (100_000, 8, 10)] {
        let (data, init) = em_data::synthetic(n, d, k, 7);
        let params = GmmParams::new(k).init(init).max_iter(1).tol(0.0);
        if n >= 100_000 {
            g.sample_size(20);
        }
        g.bench_function(format!("n{n}_d{d}_k{k}"), |b| {
            b.iter(|| black_box(params.fit(black_box(&data)).expect("fit")))
        });
    }
    g.finish();
}

gmrnav_benches::bench_main!(em_iteration);
