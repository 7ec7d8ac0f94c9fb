//! GMR against the `gmr` Python package (fixtures from
//! `fixtures/gen_gmr_fixtures.py`): mean from `GMM.predict`, covariance and
//! weights from `GMM.condition(...).to_mvn()`, random models with D up to 10
//! and K up to 12.

use gmm_core::gmr::Gmr;
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;

#[path = "support/fixture.rs"]
mod fixture;
use fixture::{max_abs_diff, vec_of};

/// Agreement required with the `gmr` package: 1e-9 relative. Each entry is compared
/// relative to the largest magnitude of the quantity it belongs to (a
/// near-zero off-diagonal covariance has no meaningful relative error of its
/// own).
const REL_TOL: f64 = 1e-9;

fn fixtures() -> Value {
    let text = include_str!("../fixtures/gmr_fixtures.json");
    serde_json::from_str(text).expect("gmr_fixtures.json parses")
}

fn matrix_of(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vec_of).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

fn indices_of(v: &Value) -> Vec<usize> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect()
}

fn model_of(case: &Value) -> GaussianMixture {
    let weights = DVector::from_vec(vec_of(&case["weights"]));
    let means = case["means"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| DVector::from_vec(vec_of(m)))
        .collect();
    let covs = case["covariances"]
        .as_array()
        .unwrap()
        .iter()
        .map(matrix_of)
        .collect();
    GaussianMixture::from_params(weights, means, covs, CovarianceType::Full).unwrap()
}

/// Largest error relative to the quantity's largest entry.
fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    // Dividing by the positive scale after taking the maximum gives the
    // same value as dividing each entry: rounding is monotone.
    max_abs_diff(got, want) / scale
}

#[test]
fn gmr_matches_python_gmr_package() {
    let fx = fixtures();
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    let (mut max_d, mut max_k, mut worst, mut worst_mean_batch) = (0, 0, 0.0f64, 0.0f64);
    for (ci, case) in cases.iter().enumerate() {
        let model = model_of(case);
        let input = indices_of(&case["input"]);
        let output = indices_of(&case["output"]);
        max_d = max_d.max(model.n_features());
        max_k = max_k.max(model.n_components());
        let gmr = Gmr::new(&model, &input, &output).unwrap();
        let mut pred = gmr.new_prediction();
        for (qi, q) in case["queries"].as_array().unwrap().iter().enumerate() {
            let x = vec_of(&q["x"]);
            gmr.predict_into(&x, &mut pred).unwrap();
            let want_cov = matrix_of(&q["cov"]);
            let errs = [
                rel_err(pred.mean.as_slice(), &vec_of(&q["mean"])),
                rel_err(pred.mean.as_slice(), &vec_of(&q["cond_mean"])),
                rel_err(pred.cov.as_slice(), want_cov.as_slice()),
                rel_err(pred.weights.as_slice(), &vec_of(&q["weights"])),
            ];
            for (name, e) in ["mean", "cond_mean", "cov", "weights"].iter().zip(errs) {
                assert!(
                    e < REL_TOL,
                    "case {ci} query {qi}: {name} relative error {e:e}"
                );
                worst = worst.max(e);
            }
            // The conditional mixture collapses to the same Gaussian.
            let cond = model.condition(&input, &x).unwrap();
            let w = cond.weights();
            let mean: DVector<f64> = cond.means().iter().zip(w.iter()).map(|(m, h)| m * *h).sum();
            // condition() orders outputs ascending, as the fixture does.
            assert!(rel_err(mean.as_slice(), &vec_of(&q["cond_mean"])) < REL_TOL);
            assert!(rel_err(w.as_slice(), &vec_of(&q["weights"])) < REL_TOL);
        }
        // Batched queries agree with the single ones.
        let qs = case["queries"].as_array().unwrap();
        let xs = DMatrix::from_fn(qs.len(), input.len(), |r, c| vec_of(&qs[r]["x"])[c]);
        let (means, covs) = gmr.predict_batch(&xs).unwrap();
        for (r, q) in qs.iter().enumerate() {
            let row: Vec<f64> = means.row(r).iter().copied().collect();
            assert!(rel_err(&row, &vec_of(&q["mean"])) < REL_TOL);
            assert!(rel_err(covs[r].as_slice(), matrix_of(&q["cov"]).as_slice()) < REL_TOL);
        }
        // The mean-only batch agrees with gmr's `GMM.predict` too.
        let means = gmr.predict_mean_batch(&xs).unwrap();
        for (r, q) in qs.iter().enumerate() {
            let row: Vec<f64> = means.row(r).iter().copied().collect();
            let e = rel_err(&row, &vec_of(&q["mean"]));
            assert!(
                e < REL_TOL,
                "case {ci} query {r}: mean-only batch error {e:e}"
            );
            worst_mean_batch = worst_mean_batch.max(e);
        }
    }
    assert_eq!(
        (max_d, max_k),
        (10, 12),
        "fixtures must cover D=10 and K=12"
    );
    eprintln!("worst relative error vs gmr: {worst:e}, mean-only batch {worst_mean_batch:e}");
}
