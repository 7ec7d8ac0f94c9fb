//! `Gmr::predict_mean_batch` (the vectorised mean-only batch) against the
//! exact per-query path, on random models with D up to 10 and K up to 12,
//! on badly conditioned ones (where it must fall back to the exact path),
//! across thread counts, and on bad input.

use gmm_core::GmmError;
use gmm_core::gmr::Gmr;
use nalgebra::DMatrix;

#[path = "support/gmr_models.rs"]
mod gmr_models;
use gmr_models::{model, queries};

fn assert_close(got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64, what: &str) {
    assert_eq!(got.shape(), want.shape());
    let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    for (i, (a, b)) in got.iter().zip(want.iter()).enumerate() {
        assert!(
            (a - b).abs() <= tol * scale,
            "{what}: entry {i}: {a} vs {b}"
        );
    }
}

#[test]
fn equals_the_exact_batch_on_random_models() {
    // 5 000 queries: two parallel chunks, a partial chunk and a partial block.
    let cases: [(usize, usize, &[usize]); 5] = [
        (9, 10, &[0]),
        (3, 2, &[2]),
        (10, 12, &[0, 4]),
        (6, 7, &[1, 2, 5]),
        (2, 1, &[1]),
    ];
    for (i, &(d, k, input)) in cases.iter().enumerate() {
        let gmm = model(d, k, 4.0, 1.0, i as u64);
        let output: Vec<usize> = (0..d).filter(|j| !input.contains(j)).collect();
        let gmr = Gmr::new(&gmm, input, &output).unwrap();
        let xs = queries(&gmm, input, 5_000, 1.0, 100 + i as u64);
        let fast = gmr.predict_mean_batch(&xs).unwrap();
        let (exact, _) = gmr.predict_batch(&xs).unwrap();
        assert_close(&fast, &exact, 1e-12, &format!("case {i}"));
    }
}

#[test]
fn badly_conditioned_models_give_the_exact_means() {
    // Tight components far from the batch centre: the expansion about the
    // centre would lose digits, so the exact path must be taken.
    let gmm = model(3, 4, 1e5, 1e-3, 9);
    let gmr = Gmr::new(&gmm, &[0], &[1, 2]).unwrap();
    let xs = queries(&gmm, &[0], 1_000, 1.0, 3);
    let fast = gmr.predict_mean_batch(&xs).unwrap();
    let (exact, _) = gmr.predict_batch(&xs).unwrap();
    assert_close(&fast, &exact, 1e-13, "far, tight components");
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let gmm = model(9, 10, 4.0, 1.0, 1);
    let output: Vec<usize> = (1..9).collect();
    let gmr = Gmr::new(&gmm, &[0], &output).unwrap();
    let xs = queries(&gmm, &[0], 9_000, 1.0, 2);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| gmr.predict_mean_batch(&xs).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert!(
        one.iter()
            .zip(two.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
}

#[test]
fn bad_batches_are_errors_that_name_the_problem() {
    let gmm = model(3, 2, 4.0, 1.0, 4);
    let gmr = Gmr::new(&gmm, &[0], &[1, 2]).unwrap();
    let wide = DMatrix::zeros(4, 2);
    assert!(matches!(
        gmr.predict_mean_batch(&wide),
        Err(GmmError::ShapeMismatch { .. })
    ));
    let mut xs = DMatrix::zeros(70, 1);
    xs[(65, 0)] = f64::NAN;
    assert!(matches!(
        gmr.predict_mean_batch(&xs),
        Err(GmmError::NonFinite {
            row: 65,
            col: 0,
            ..
        })
    ));
    xs[(65, 0)] = 0.0;
    xs[(66, 0)] = 1e200;
    let err = gmr.predict_mean_batch(&xs).unwrap_err().to_string();
    assert!(err.contains("underflow"), "{err}");
    let empty = gmr.predict_mean_batch(&DMatrix::zeros(0, 1)).unwrap();
    assert_eq!(empty.shape(), (0, 2));
}
