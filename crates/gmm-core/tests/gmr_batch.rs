//! `Gmr::predict_batch_into` (the fast batch path, mean and covariance in
//! the caller's buffers) against the exact per-query path on random models
//! (D up to 17, K up to 12, one to three inputs), against the `gmr`
//! package's fixtures, on queries far from every component, across thread
//! counts, and on bad buffers.

use gmm_core::gmr::Gmr;
use gmm_core::{CovarianceType, GaussianMixture, GmmError};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;

#[path = "support/fixture.rs"]
mod fixture;
#[path = "support/gmr_models.rs"]
mod gmr_models;
use fixture::{max_abs_diff, vec_of};
use gmr_models::{model, queries};

/// Agreement required with the exact path, relative to the largest entry
/// of the quantity (the arithmetic is the same but for its order and the
/// exponential: the errors seen are about 1e−15).
const TOL: f64 = 1e-12;

/// The fast path's means and covariances.
fn fast(gmr: &Gmr, xs: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let d_o = gmr.output().len();
    let mut means = DMatrix::from_element(xs.nrows(), d_o, f64::NAN);
    let mut covs = vec![f64::NAN; xs.nrows() * d_o * d_o];
    gmr.predict_batch_into(xs, &mut means, Some(&mut covs))
        .unwrap();
    (means, covs)
}

fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
    max_abs_diff(got, want) / scale
}

/// Every row of the fast path against `predict` on that row: means to
/// `TOL` of the largest mean, each covariance to `TOL` of its largest
/// entry, and exactly symmetric.
fn assert_matches_exact(gmr: &Gmr, xs: &DMatrix<f64>, what: &str) -> f64 {
    let d_o = gmr.output().len();
    let (means, covs) = fast(gmr, xs);
    let (exact_means, exact_covs) = gmr.predict_batch(xs).unwrap();
    let e_mean = rel_err(means.as_slice(), exact_means.as_slice());
    assert!(e_mean < TOL, "{what}: means off by {e_mean:e}");
    let mut worst = e_mean;
    for (r, want) in exact_covs.iter().enumerate() {
        let got = &covs[r * d_o * d_o..(r + 1) * d_o * d_o];
        let e = rel_err(got, want.as_slice());
        assert!(e < TOL, "{what}: row {r} covariance off by {e:e}");
        for i in 0..d_o {
            for j in 0..i {
                assert_eq!(got[i * d_o + j].to_bits(), got[j * d_o + i].to_bits());
            }
        }
        worst = worst.max(e);
    }
    worst
}

#[test]
fn equals_the_exact_path_on_random_models() {
    // 1 100 queries: four parallel chunks, the last partial, and a partial
    // lane block. D_O from 1 to 16: one and two padded vectors per row.
    let cases: [(usize, usize, &[usize]); 7] = [
        (9, 10, &[0]),
        (3, 2, &[2]),
        (2, 1, &[1]),
        (17, 3, &[0]),
        (12, 5, &[3]),
        (10, 12, &[0, 4]),
        (6, 7, &[1, 2, 5]),
    ];
    let mut worst = 0.0f64;
    for (i, &(d, k, input)) in cases.iter().enumerate() {
        let gmm = model(d, k, 4.0, 1.0, i as u64);
        let output: Vec<usize> = (0..d).filter(|j| !input.contains(j)).collect();
        let gmr = Gmr::new(&gmm, input, &output).unwrap();
        let xs = queries(&gmm, input, 1_100, 1.0, 100 + i as u64);
        worst = worst.max(assert_matches_exact(&gmr, &xs, &format!("case {i}")));
        // The mean-only batch gives the same means.
        let (means, _) = fast(&gmr, &xs);
        let only = gmr.predict_mean_batch(&xs).unwrap();
        if input.len() == 1 {
            assert_eq!(only, means, "case {i}: mean-only batch");
        }
    }
    eprintln!("worst relative error against the exact path: {worst:e}");
}

#[test]
fn far_queries_whose_weights_underflow_stay_finite_and_exact() {
    // 1e4 standard deviations out, every ln π_k N_k is about −1e8: e^lp
    // underflows for every component, and only the normalisation by the
    // largest log-weight keeps the answer (the nearest component's).
    let gmm = model(9, 10, 4.0, 1.0, 5);
    let output: Vec<usize> = (1..9).collect();
    let gmr = Gmr::new(&gmm, &[0], &output).unwrap();
    let mut xs = queries(&gmm, &[0], 40, 1.0, 6);
    for r in (0..40).step_by(3) {
        xs[(r, 0)] = if r % 2 == 0 { 1e4 } else { -3e4 } + r as f64;
    }
    assert_matches_exact(&gmr, &xs, "far queries");
    let (means, covs) = fast(&gmr, &xs);
    assert!(means.iter().chain(&covs).all(|v| v.is_finite()));
    // The far query's weight sits on one component, as in the exact path.
    let p = gmr.predict(&[xs[(0, 0)]]).unwrap();
    assert!(p.weights.max() > 1.0 - 1e-12);
}

#[test]
fn a_zero_weight_component_is_ignored_like_the_exact_path() {
    let base = model(5, 4, 3.0, 1.0, 8);
    let mut w = base.weights().clone();
    w[0] = 0.0;
    w /= w.sum();
    let gmm = GaussianMixture::from_params(
        w,
        base.means().to_vec(),
        base.covariances().to_vec(),
        CovarianceType::Full,
    )
    .unwrap();
    let gmr = Gmr::new(&gmm, &[1], &[0, 2, 3, 4]).unwrap();
    let xs = queries(&gmm, &[1], 300, 2.0, 9);
    assert_matches_exact(&gmr, &xs, "zero weight");
}

#[test]
fn overflowing_queries_are_the_exact_paths_error_with_the_row() {
    let gmm = model(3, 2, 4.0, 1.0, 4);
    let gmr = Gmr::new(&gmm, &[0], &[1, 2]).unwrap();
    let mut xs = DMatrix::zeros(300, 1);
    xs[(266, 0)] = 1e200;
    xs[(280, 0)] = -1e200;
    let mut means = DMatrix::zeros(300, 2);
    let mut covs = vec![0.0; 300 * 4];
    let err = gmr
        .predict_batch_into(&xs, &mut means, Some(&mut covs))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("row 266") && err.contains("underflow"),
        "{err}"
    );
    assert!(gmr.predict_batch(&xs).is_err());
}

#[test]
fn matches_the_gmr_package_fixtures() {
    let fx: Value =
        serde_json::from_str(include_str!("../fixtures/gmr_fixtures.json")).expect("fixtures");
    let idx = |v: &Value| -> Vec<usize> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as usize)
            .collect()
    };
    let mat = |v: &Value| -> DMatrix<f64> {
        let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vec_of).collect();
        DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
    };
    for (ci, case) in fx["cases"].as_array().unwrap().iter().enumerate() {
        let covs = case["covariances"]
            .as_array()
            .unwrap()
            .iter()
            .map(mat)
            .collect();
        let means = case["means"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| DVector::from_vec(vec_of(m)))
            .collect();
        let gmm = GaussianMixture::from_params(
            DVector::from_vec(vec_of(&case["weights"])),
            means,
            covs,
            CovarianceType::Full,
        )
        .unwrap();
        let (input, output) = (idx(&case["input"]), idx(&case["output"]));
        let gmr = Gmr::new(&gmm, &input, &output).unwrap();
        let qs = case["queries"].as_array().unwrap();
        let xs = DMatrix::from_fn(qs.len(), input.len(), |r, c| vec_of(&qs[r]["x"])[c]);
        let (means, covs) = fast(&gmr, &xs);
        let d_o = output.len();
        for (r, q) in qs.iter().enumerate() {
            let row: Vec<f64> = means.row(r).iter().copied().collect();
            let e = rel_err(&row, &vec_of(&q["mean"]));
            assert!(e < 1e-9, "case {ci} query {r}: mean {e:e}");
            let want = mat(&q["cov"]);
            let e = rel_err(&covs[r * d_o * d_o..(r + 1) * d_o * d_o], want.as_slice());
            assert!(e < 1e-9, "case {ci} query {r}: covariance {e:e}");
        }
    }
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let gmm = model(9, 10, 4.0, 1.0, 1);
    let output: Vec<usize> = (1..9).collect();
    let gmr = Gmr::new(&gmm, &[0], &output).unwrap();
    let xs = queries(&gmm, &[0], 3_000, 1.0, 2);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| fast(&gmr, &xs))
    };
    let ((m1, c1), (m2, c2)) = (run(1), run(2));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(m1.as_slice()), bits(m2.as_slice()));
    assert_eq!(bits(&c1), bits(&c2));
}

#[test]
fn bad_buffers_and_batches_are_errors_that_name_the_problem() {
    let gmm = model(3, 2, 4.0, 1.0, 4);
    let gmr = Gmr::new(&gmm, &[0], &[1, 2]).unwrap();
    let xs = DMatrix::zeros(10, 1);
    let mut means = DMatrix::zeros(10, 2);
    let err = gmr
        .predict_batch_into(&xs, &mut DMatrix::zeros(10, 3), None)
        .unwrap_err();
    assert!(matches!(err, GmmError::ShapeMismatch { .. }), "{err}");
    assert!(err.to_string().contains("means buffer"), "{err}");
    let err = gmr
        .predict_batch_into(&xs, &mut means, Some(&mut [0.0; 39]))
        .unwrap_err();
    assert!(err.to_string().contains("covariance buffer"), "{err}");
    assert!(matches!(
        gmr.predict_batch_into(&DMatrix::zeros(10, 2), &mut means, None),
        Err(GmmError::ShapeMismatch { .. })
    ));
    let mut bad = xs.clone();
    bad[(7, 0)] = f64::NAN;
    assert!(matches!(
        gmr.predict_batch_into(&bad, &mut means, None),
        Err(GmmError::NonFinite { row: 7, col: 0, .. })
    ));
    let mut empty = DMatrix::zeros(0, 2);
    gmr.predict_batch_into(&DMatrix::zeros(0, 1), &mut empty, Some(&mut []))
        .unwrap();
}
