//! Properties of EM and the queries: responsibilities sum to 1, the
//! log-likelihood never decreases (reg_covar = 0), fit → save → load →
//! identical predictions, same seed → same model bit for bit, whatever
//! the number of threads; plus a BIC value checked by hand.

mod em_support;

use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::{CovarianceType, GaussianMixture, GmmError};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// Seeds per configuration of the log-likelihood grid (48 configurations).
const SEEDS: u64 = 8;
/// Percentage of the grid's fits that must succeed. 383 of the 384 do
/// (one component collapses onto a few points): requiring 95 % keeps
/// the monotonicity check about nearly every fit, fails if EM errors for a
/// whole covariance type or init (50 %) or for one grid dimension value
/// (a third or a quarter), and leaves room for other CPUs' SIMD paths, which
/// round differently, to collapse a few more fits.
const MIN_OK_PERCENT: usize = 95;

fn bits(m: &GaussianMixture) -> Vec<u64> {
    m.weights()
        .iter()
        .chain(m.means().iter().flat_map(|v| v.iter()))
        .chain(m.covariances().iter().flat_map(|v| v.iter()))
        .map(|v| v.to_bits())
        .collect()
}

fn cov_type(diag: bool) -> CovarianceType {
    if diag {
        CovarianceType::Diag
    } else {
        CovarianceType::Full
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn responsibilities_sum_to_one(seed in 0u64..1000, d in 1usize..5, k in 1usize..5, diag: bool) {
        let x = em_support::blobs(80, d, k, seed);
        let m = GmmParams::new(k).covariance_type(cov_type(diag)).max_iter(5).seed(seed).fit(&x).unwrap().into_model();
        let q = em_support::uniform(30, d, seed + 1) * 20.0;
        let p = m.predict_proba(&q).unwrap();
        prop_assert_eq!(p.shape(), (30, k));
        for r in p.row_iter() {
            prop_assert!(r.iter().all(|v| (0.0..=1.0).contains(v)));
            prop_assert!((r.sum() - 1.0).abs() < 1e-12, "row sums to {}", r.sum());
        }
        let labels = m.predict(&q).unwrap();
        for (i, l) in labels.iter().enumerate() {
            let row = p.row(i);
            prop_assert!(row.iter().all(|v| *v <= row[*l]));
        }
    }

    #[test]
    fn save_load_gives_identical_predictions(seed in 0u64..1000, d in 1usize..5, k in 1usize..4, diag: bool) {
        let x = em_support::blobs(60, d, k, seed);
        let m = GmmParams::new(k).covariance_type(cov_type(diag)).seed(seed).fit(&x).unwrap().into_model();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("model.json");
        m.save(&path).unwrap();
        let back = GaussianMixture::load(&path).unwrap();
        prop_assert_eq!(bits(&m), bits(&back));
        let q = em_support::uniform(20, d, seed) * 10.0;
        let (a, b) = (m.score_samples(&q).unwrap(), back.score_samples(&q).unwrap());
        prop_assert!(a.iter().zip(b.iter()).all(|(u, v)| u.to_bits() == v.to_bits()));
        prop_assert_eq!(m.predict(&q).unwrap(), back.predict(&q).unwrap());
    }
}

/// Every combination of dimension, component count, covariance type and
/// init, over several seeds: a grid rather than proptest samples, so that
/// the count of successful fits below is the same on every run.
#[test]
fn log_likelihood_never_decreases_without_reg_covar() {
    let (mut fits, mut ok) = (0usize, 0usize);
    let mut collapses = Vec::new();
    for seed in 0..SEEDS {
        for d in 1..=3 {
            for k in 1..=4 {
                for diag in [false, true] {
                    for init in [InitMethod::KMeansPlusPlus, InitMethod::Random] {
                        let case = format!("seed {seed}, d {d}, k {k}, diag {diag}, {init:?}");
                        let x = em_support::blobs(120, d, 2, seed);
                        let fit = GmmParams::new(k)
                            .covariance_type(cov_type(diag))
                            .reg_covar(0.0)
                            .tol(0.0)
                            .max_iter(25)
                            .init(init)
                            .seed(seed)
                            .fit(&x);
                        fits += 1;
                        match fit {
                            Ok(fit) => {
                                ok += 1;
                                let t = fit.log_likelihood_trace();
                                assert!(t.len() >= 2, "{case}: trace too short to check: {t:?}");
                                for w in t.windows(2) {
                                    assert!(
                                        w[1] >= w[0] - 1e-12 * w[0].abs().max(1.0),
                                        "{case}: log-likelihood decreased {} -> {}",
                                        w[0],
                                        w[1]
                                    );
                                }
                            }
                            // Without reg_covar a component may legitimately
                            // collapse onto a few points; that is reported,
                            // and any other error is a bug.
                            Err(
                                e @ (GmmError::NotPositiveDefinite { .. }
                                | GmmError::EmptyComponent { .. }),
                            ) => collapses.push(format!("{case}: {e}")),
                            Err(e) => panic!("{case}: unexpected error {e}"),
                        }
                    }
                }
            }
        }
    }
    // Without this count the check above would pass, vacuously, if every
    // fit errored.
    assert!(
        ok * 100 >= fits * MIN_OK_PERCENT,
        "only {ok} of {fits} fits succeeded (need {MIN_OK_PERCENT} %): {collapses:#?}"
    );
}

#[test]
fn same_seed_same_model_bit_for_bit_for_any_thread_count() {
    // Large enough for several parallel chunks.
    let x = em_support::blobs(9000, 3, 3, 11);
    for init in [
        InitMethod::KMeansPlusPlus,
        InitMethod::Random,
        InitMethod::KBins { column: 0 },
    ] {
        let p = GmmParams::new(3).init(init).n_init(2).seed(5).max_iter(8);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| p.fit(&x).unwrap())
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(bits(one.model()), bits(two.model()));
        assert_eq!(one.log_likelihood_trace(), two.log_likelihood_trace());
        assert_eq!(bits(run(2).model()), bits(two.model()));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let s1 = pool.install(|| one.model().score_samples(&x).unwrap());
        let s2 = one.model().score_samples(&x).unwrap();
        assert!(
            s1.iter()
                .zip(s2.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
    let a = GmmParams::new(3).seed(1).fit(&x).unwrap();
    let b = GmmParams::new(3).seed(1).fit(&x).unwrap();
    assert_eq!(bits(a.model()), bits(b.model()));
}

#[test]
fn fit_reports_convergence_iterations_and_trace() {
    let x = em_support::blobs(300, 2, 2, 3);
    let f = GmmParams::new(2).tol(1e-6).max_iter(200).fit(&x).unwrap();
    assert!(f.converged());
    assert_eq!(f.n_iter(), f.log_likelihood_trace().len());
    assert_eq!(f.lower_bound(), *f.log_likelihood_trace().last().unwrap());
    let t = f.log_likelihood_trace();
    if t.len() >= 2 {
        assert!((t[t.len() - 1] - t[t.len() - 2]).abs() < 1e-6);
    }
    let g = GmmParams::new(2).tol(0.0).max_iter(3).fit(&x).unwrap();
    assert!(!g.converged());
    assert_eq!(g.n_iter(), 3);
    // Two well separated blobs are found: the means are near 0 and 4 on axis 0.
    let mut m0: Vec<f64> = f.model().means().iter().map(|m| m[0]).collect();
    m0.sort_by(f64::total_cmp);
    assert!(
        (m0[0] - 0.0).abs() < 0.4 && (m0[1] - 4.0).abs() < 0.4,
        "{m0:?}"
    );
}

#[test]
fn kbins_starts_from_equal_slices_of_the_column() {
    // Column 0 is time 0..1; kbins with K = 4 puts one mean in each quarter.
    let n = 400;
    let x = DMatrix::from_fn(n, 2, |i, j| {
        let t = i as f64 / (n - 1) as f64;
        if j == 0 { t } else { (6.0 * t).sin() }
    });
    let f = GmmParams::new(4)
        .init(InitMethod::KBins { column: 0 })
        .max_iter(1)
        .fit(&x)
        .unwrap();
    let mut t: Vec<f64> = f.model().means().iter().map(|m| m[0]).collect();
    t.sort_by(f64::total_cmp);
    for (i, v) in t.iter().enumerate() {
        assert!((v - (0.125 + 0.25 * i as f64)).abs() < 0.05, "{t:?}");
    }
}

#[test]
fn bic_and_aic_by_hand_on_a_tiny_case() {
    // One 1-D standard normal component, data {−1, 0, 1}:
    // ln p(x) = −½ ln 2π − x²/2, total LL = −(3/2) ln 2π − 1.
    // p = (K−1) + K·D + K·D(D+1)/2 = 0 + 1 + 1 = 2.
    let m = GaussianMixture::from_params(
        DVector::from_vec(vec![1.0]),
        vec![DVector::zeros(1)],
        vec![DMatrix::identity(1, 1)],
        CovarianceType::Full,
    )
    .unwrap();
    let x = DMatrix::from_column_slice(3, 1, &[-1.0, 0.0, 1.0]);
    let ll = -1.5 * (2.0 * std::f64::consts::PI).ln() - 1.0;
    assert_eq!(m.n_parameters(), 2);
    // = 3·ln 2π + 2 + 2·ln 3 = 5.513631199 + 2 + 2.197224577 = 9.710855777
    let bic = -2.0 * ll + 2.0 * 3f64.ln();
    assert!((m.bic(&x).unwrap() - bic).abs() < 1e-12);
    assert!((m.bic(&x).unwrap() - 9.710_855_776_564_255).abs() < 1e-9);
    assert!((m.aic(&x).unwrap() - (-2.0 * ll + 4.0)).abs() < 1e-12);
    assert!((m.score(&x).unwrap() - ll / 3.0).abs() < 1e-12);
}

#[test]
fn samples_follow_the_model_and_repeat_with_the_seed() {
    let m = GaussianMixture::from_params(
        DVector::from_vec(vec![0.25, 0.75]),
        vec![
            DVector::from_vec(vec![-5.0, 0.0]),
            DVector::from_vec(vec![5.0, 1.0]),
        ],
        vec![
            DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 2.0]),
            DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 0.5]),
        ],
        CovarianceType::Full,
    )
    .unwrap();
    let (x, labels) = m.sample(20_000, 3);
    let (y, labels2) = m.sample(20_000, 3);
    assert_eq!(x, y);
    assert_eq!(labels, labels2);
    let frac1 = labels.iter().filter(|&&l| l == 1).count() as f64 / 20_000.0;
    assert!((frac1 - 0.75).abs() < 0.02, "{frac1}");
    let rows0: Vec<usize> = (0..20_000).filter(|&i| labels[i] == 0).collect();
    let n0 = rows0.len() as f64;
    let mean: Vec<f64> = (0..2)
        .map(|j| rows0.iter().map(|&i| x[(i, j)]).sum::<f64>() / n0)
        .collect();
    let cov01 = rows0
        .iter()
        .map(|&i| (x[(i, 0)] - mean[0]) * (x[(i, 1)] - mean[1]))
        .sum::<f64>()
        / n0;
    assert!(
        (mean[0] + 5.0).abs() < 0.1 && mean[1].abs() < 0.1,
        "{mean:?}"
    );
    assert!((cov01 - 0.5).abs() < 0.1, "{cov01}");
    assert_eq!(m.sample(0, 1).0.shape(), (0, 2));
}
