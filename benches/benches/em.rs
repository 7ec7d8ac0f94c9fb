//! One EM iteration (E-step + M-step) from a given initialisation at three
//! sizes (N, D, K): a small and a wide model on 2000 samples,
//! (2000, 3, 6) and (2000, 9, 10), and a large data set, (100000, 8, 10).
//! Then, at (100000, 8, 10), the fast pass on each body this CPU runs
//! (forced), each step of the AVX-512 body on one block of 64 samples, and
//! the AVX-512 FMA peak of one core to compare them with.
//!
//! `cargo bench -p gmrnav-benches --bench em`

use criterion::{Criterion, Throughput};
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

#[cfg(target_arch = "x86_64")]
fn em_kernels(c: &mut Criterion) {
    use gmm_core::em::bench::{self, BlockSteps, Body, FastPass, Step};

    let (data, model) = em_data::synthetic_model(100_000, 8, 10, 7);
    let pass = FastPass::new(&model, data).expect("the benchmark mixture takes the fast pass");

    let mut g = c.benchmark_group("em_fast_pass_n100000_d8_k10");
    g.sample_size(20);
    for body in [Body::Sse2, Body::Avx2Fma, Body::Avx512] {
        if bench::available(body) {
            g.bench_function(format!("{body:?}"), |b| {
                b.iter(|| black_box(pass.e_step(body)))
            });
        }
    }
    g.finish();

    // The exact pass at a sweep's size: a few thousand rows of [t, v], a
    // mixture too tight for the fast pass (train's K sweep runs this).
    let (n2, d2, k2) = (4_000, 2, 7);
    let (data2, model2) = em_data::synthetic_model(n2, d2, k2, 7);
    let exact = bench::ExactPass::new(&model2, data2).expect("widths agree");
    let mut g = c.benchmark_group(format!("em_exact_pass_n{n2}_d{d2}_k{k2}"));
    for body in [Body::Sse2, Body::Avx512] {
        if bench::available(body) {
            g.bench_function(format!("{body:?}"), |b| {
                b.iter(|| black_box(exact.e_step(body)))
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("em_avx512_step_per_block");
    g.throughput(Throughput::Elements(BlockSteps::BLOCK as u64));
    if let Some(mut steps) = pass.avx512_block(4096) {
        for step in Step::ALL {
            g.bench_function(format!("{step:?}"), |b| {
                b.iter(|| black_box(steps.run(step)))
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("avx512_fma_peak");
    const ROUNDS: u64 = 100_000;
    // 16 chains × 8 lanes × 2 flop per round.
    g.throughput(Throughput::Elements(ROUNDS * 16 * 8 * 2));
    if bench::avx512_fma_peak(1).is_some() {
        g.bench_function("flop", |b| {
            b.iter(|| black_box(bench::avx512_fma_peak(black_box(ROUNDS))))
        });
    }
    g.finish();
}

#[cfg(not(target_arch = "x86_64"))]
fn em_kernels(_: &mut Criterion) {}

gmrnav_benches::bench_main!(em_iteration, em_kernels);
