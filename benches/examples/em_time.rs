//! Times EM iterations for the side-by-side comparison with scikit-learn
//! (`benches/compare/em_vs_sklearn.py`) and prints one JSON line.
//!
//! ```text
//! cargo run --release -p gmrnav-benches --example em_time -- DATA.bin INIT.json ITERS REPEATS
//! ```
//! DATA.bin: N×D little-endian f64, row-major (numpy `tofile`); INIT.json:
//! a gmrnav model file with the initial mixture. Per-iteration time is
//! (t(1 + ITERS iterations) − t(1 iteration)) / ITERS with `tol = 0`, the
//! best of REPEATS, so setup and validation cancel out.

use std::time::Instant;

use gmm_core::GaussianMixture;
use gmm_core::em::{GmmParams, InitMethod};
use nalgebra::DMatrix;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        return Err("usage: em_time DATA.bin INIT.json ITERS REPEATS".into());
    }
    let init = GaussianMixture::load(std::path::Path::new(&args[2]))?;
    let iters: usize = args[3].parse()?;
    let repeats: usize = args[4].parse()?;
    let d = init.n_features();
    let bytes = std::fs::read(&args[1])?;
    if bytes.len() % (8 * d) != 0 {
        return Err(format!("{}: size is not a multiple of 8·D = {}", args[1], 8 * d).into());
    }
    let vals: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let n = vals.len() / d;
    let data = DMatrix::from_row_slice(n, d, &vals);
    let params = GmmParams::new(init.n_components())
        .covariance_type(init.covariance_type())
        .tol(0.0)
        .init(InitMethod::Given {
            weights: init.weights().clone(),
            means: init.means().to_vec(),
            covariances: init.covariances().to_vec(),
        });
    let time = |m: usize| -> Result<f64, gmm_core::GmmError> {
        let p = params.clone().max_iter(m);
        let mut best = f64::INFINITY;
        for _ in 0..repeats {
            let t = Instant::now();
            std::hint::black_box(p.fit(&data)?);
            best = best.min(t.elapsed().as_secs_f64());
        }
        Ok(best)
    };
    let t1 = time(1)?;
    let tn = time(1 + iters)?;
    let fit = params.clone().max_iter(1 + iters).fit(&data)?;
    println!(
        "{{\"impl\":\"gmrnav\",\"n\":{n},\"d\":{d},\"k\":{},\"iters\":{iters},\"threads\":{},\"fit_1_iter_s\":{t1},\"per_iter_s\":{},\"lower_bound\":{}}}",
        init.n_components(),
        rayon::current_num_threads(),
        (tn - t1) / iters as f64,
        fit.lower_bound()
    );
    Ok(())
}
