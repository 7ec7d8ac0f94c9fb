//! Times GMR queries on the benchmark model (D = 9, K = 10, 1 input) and
//! prints one JSON object: the model, the queries, our predicted means and
//! the timings. `benches/compare/gmr_vs_gmr.py` feeds the same model and
//! queries to the Python `gmr` package and prints both side by side.
//!
//! Run: `cargo run --release -p gmrnav-benches --example gmr_time`

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use gmm_core::gmr::Gmr;
use gmrnav_benches::gmr_model::{D, model, queries};

const N_QUERIES: usize = 1000;
const SINGLE_ROUNDS: usize = 300;
const BATCH_ROUNDS: usize = 60;

/// (min, median) of per-query nanoseconds over rounds.
fn summarise(mut per_query_ns: Vec<f64>) -> (f64, f64) {
    per_query_ns.sort_by(f64::total_cmp);
    (per_query_ns[0], per_query_ns[per_query_ns.len() / 2])
}

/// CPU time of the calling thread in ns (Linux `schedstat`), which, unlike
/// wall time, excludes the time the thread waits for a core on a loaded
/// machine. `None` where unavailable.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// CPU ns per query of `rounds` calls of `f` (each N_QUERIES queries) on
/// this thread.
fn cpu_per_query(rounds: usize, mut f: impl FnMut()) -> Option<f64> {
    let start = thread_cpu_ns()?;
    for _ in 0..rounds {
        f();
    }
    let end = thread_cpu_ns()?;
    Some((end - start) as f64 / (rounds * N_QUERIES) as f64)
}

fn json_opt(v: Option<f64>) -> String {
    v.map_or("null".into(), |x| format!("{x:.1}"))
}

fn time_rounds(rounds: usize, mut f: impl FnMut()) -> (f64, f64) {
    f(); // warm-up
    let per_query = (0..rounds)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_nanos() as f64 / N_QUERIES as f64
        })
        .collect();
    summarise(per_query)
}

fn json_vec(v: impl Iterator<Item = f64>) -> String {
    let items: Vec<String> = v.map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(","))
}

fn main() {
    let gmm = model(7);
    let output: Vec<usize> = (1..D).collect();
    let gmr = Gmr::new(&gmm, &[0], &output).expect("GMR of the benchmark model");
    let xs = queries(N_QUERIES, 11);
    let times: Vec<f64> = xs.iter().copied().collect();

    let mut out = gmr.new_prediction();
    let single = time_rounds(SINGLE_ROUNDS, || {
        for t in &times {
            gmr.predict_into(black_box(std::slice::from_ref(t)), &mut out)
                .expect("query");
            black_box(out.cov[(0, 0)]);
        }
    });
    let single_cpu = cpu_per_query(SINGLE_ROUNDS, || {
        for t in &times {
            gmr.predict_into(black_box(std::slice::from_ref(t)), &mut out)
                .expect("query");
            black_box(out.cov[(0, 0)]);
        }
    });
    let mut out_d = gmr.new_prediction_with_derivative();
    let single_d = time_rounds(SINGLE_ROUNDS, || {
        for t in &times {
            gmr.predict_into(black_box(std::slice::from_ref(t)), &mut out_d)
                .expect("query");
            black_box(out_d.cov[(0, 0)]);
        }
    });
    let batch = time_rounds(BATCH_ROUNDS, || {
        black_box(gmr.predict_batch(black_box(&xs)).expect("batch"));
    });
    let mean_batch = time_rounds(BATCH_ROUNDS, || {
        black_box(gmr.predict_mean_batch(black_box(&xs)).expect("mean batch"));
    });
    let d_o = output.len();
    let mut fast_means = nalgebra::DMatrix::zeros(N_QUERIES, d_o);
    let mut fast_covs = vec![0.0; N_QUERIES * d_o * d_o];
    let fast = time_rounds(BATCH_ROUNDS, || {
        gmr.predict_batch_into(black_box(&xs), &mut fast_means, Some(&mut fast_covs))
            .expect("fast batch");
        black_box(fast_covs[0]);
    });
    let fast_mean = time_rounds(BATCH_ROUNDS, || {
        gmr.predict_batch_into(black_box(&xs), &mut fast_means, None)
            .expect("fast mean batch");
        black_box(fast_means[(0, 0)]);
    });
    // One thread: the cost per query without the parallel split.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let fast_one = one.install(|| {
        time_rounds(BATCH_ROUNDS, || {
            gmr.predict_batch_into(black_box(&xs), &mut fast_means, Some(&mut fast_covs))
                .expect("fast batch");
            black_box(fast_covs[0]);
        })
    });
    let fast_mean_one = one.install(|| {
        time_rounds(BATCH_ROUNDS, || {
            gmr.predict_batch_into(black_box(&xs), &mut fast_means, None)
                .expect("fast mean batch");
            black_box(fast_means[(0, 0)]);
        })
    });
    gmr.predict_batch_into(&xs, &mut fast_means, Some(&mut fast_covs))
        .expect("fast batch");
    let (means, covs) = gmr.predict_batch(&xs).expect("batch");
    let means_only = gmr.predict_mean_batch(&xs).expect("mean batch");

    let mut s = String::new();
    write!(
        s,
        "{{\"d\":{D},\"k\":{},\"input\":[0],\"output\":{output:?},",
        gmm.n_components()
    )
    .unwrap();
    write!(
        s,
        "\"weights\":{},",
        json_vec(gmm.weights().iter().copied())
    )
    .unwrap();
    let m: Vec<String> = gmm
        .means()
        .iter()
        .map(|m| json_vec(m.iter().copied()))
        .collect();
    write!(s, "\"means\":[{}],", m.join(",")).unwrap();
    let c: Vec<String> = gmm
        .covariances()
        .iter()
        .map(|c| {
            let rows: Vec<String> = (0..D).map(|r| json_vec(c.row(r).iter().copied())).collect();
            format!("[{}]", rows.join(","))
        })
        .collect();
    write!(s, "\"covariances\":[{}],", c.join(",")).unwrap();
    write!(s, "\"queries\":{},", json_vec(times.iter().copied())).unwrap();
    let pm: Vec<String> = (0..N_QUERIES)
        .map(|r| json_vec(means.row(r).iter().copied()))
        .collect();
    write!(s, "\"pred_means\":[{}],", pm.join(",")).unwrap();
    let pmo: Vec<String> = (0..N_QUERIES)
        .map(|r| json_vec(means_only.row(r).iter().copied()))
        .collect();
    write!(s, "\"pred_means_only\":[{}],", pmo.join(",")).unwrap();
    write!(
        s,
        "\"pred_cov_first\":{},",
        json_vec(covs[0].iter().copied())
    )
    .unwrap();
    let pmf: Vec<String> = (0..N_QUERIES)
        .map(|r| json_vec(fast_means.row(r).iter().copied()))
        .collect();
    write!(s, "\"pred_means_fast\":[{}],", pmf.join(",")).unwrap();
    write!(
        s,
        "\"pred_cov_first_fast\":{},",
        json_vec(fast_covs[..d_o * d_o].iter().copied())
    )
    .unwrap();
    let pair = |(a, b): (f64, f64)| format!("{{\"min\":{a:.1},\"median\":{b:.1}}}");
    write!(
        s,
        "\"fast_ns_per_query\":{{\"batch_with_cov\":{},\"batch_mean_only\":{},\
         \"batch_with_cov_1thread\":{},\"batch_mean_only_1thread\":{}}},",
        pair(fast),
        pair(fast_mean),
        pair(fast_one),
        pair(fast_mean_one)
    )
    .unwrap();
    write!(
        s,
        "\"threads\":{},\"ns_per_query\":{{\"single_with_cov\":{{\"min\":{:.1},\"median\":{:.1}}},\
         \"single_with_cov_and_derivative\":{{\"min\":{:.1},\"median\":{:.1}}},\
         \"batch_with_cov\":{{\"min\":{:.1},\"median\":{:.1}}},\
         \"batch_mean_only\":{{\"min\":{:.1},\"median\":{:.1}}}}},\
         \"cpu_ns_per_query\":{{\"single_with_cov\":{}}}}}",
        rayon::current_num_threads(),
        single.0,
        single.1,
        single_d.0,
        single_d.1,
        batch.0,
        batch.1,
        mean_batch.0,
        mean_batch.1,
        json_opt(single_cpu)
    )
    .unwrap();
    println!("{s}");
}
