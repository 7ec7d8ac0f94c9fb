//! Property tests of GMR: a single Gaussian gives its analytic conditional,
//! the weights sum to 1, and the mean's derivative matches finite
//! differences.

use gmm_core::gmr::Gmr;
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

/// A random mixture: D in 2..=6, K in 1..=5, SPD covariances A Aᵀ/D + 0.3 I.
fn mixture() -> impl Strategy<Value = GaussianMixture> {
    (2usize..=6, 1usize..=5).prop_flat_map(|(d, k)| {
        (
            prop::collection::vec(0.1f64..1.0, k),
            prop::collection::vec(-2.0f64..2.0, k * d),
            prop::collection::vec(-1.0f64..1.0, k * d * d),
        )
            .prop_map(move |(w, m, a)| {
                let sum: f64 = w.iter().sum();
                let weights = DVector::from_iterator(k, w.iter().map(|x| x / sum));
                let means = (0..k)
                    .map(|c| DVector::from_column_slice(&m[c * d..(c + 1) * d]))
                    .collect();
                let covs = (0..k)
                    .map(|c| {
                        let a = DMatrix::from_column_slice(d, d, &a[c * d * d..(c + 1) * d * d]);
                        let s = &a * a.transpose() / d as f64 + DMatrix::identity(d, d) * 0.3;
                        (&s + s.transpose()) * 0.5
                    })
                    .collect();
                GaussianMixture::from_params(weights, means, covs, CovarianceType::Full).unwrap()
            })
    })
}

/// Splits 0..d into a non-empty input set (from `mask` bits) and the rest.
fn split(d: usize, mask: u32) -> (Vec<usize>, Vec<usize>) {
    let mut input: Vec<usize> = (0..d).filter(|i| mask & (1 << i) != 0).collect();
    if input.is_empty() {
        input.push(0);
    }
    if input.len() == d {
        input.pop();
    }
    let output = (0..d).filter(|i| !input.contains(i)).collect();
    (input, output)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn single_gaussian_gives_analytic_conditional(
        g in mixture(), mask in any::<u32>(), xs in prop::collection::vec(-3.0f64..3.0, 6)
    ) {
        let d = g.n_features();
        let single = GaussianMixture::from_params(
            DVector::from_element(1, 1.0),
            vec![g.means()[0].clone()],
            vec![g.covariances()[0].clone()],
            CovarianceType::Full,
        ).unwrap();
        let (input, output) = split(d, mask);
        let x = &xs[..input.len()];
        let p = Gmr::new(&single, &input, &output).unwrap().predict(x).unwrap();
        // Textbook formula with an explicit inverse, independent of the
        // Cholesky path the implementation takes.
        let s = &single.covariances()[0];
        let mu = &single.means()[0];
        let s_ii = s.select_rows(&input).select_columns(&input);
        let s_oi = s.select_rows(&output).select_columns(&input);
        let s_oo = s.select_rows(&output).select_columns(&output);
        let inv = s_ii.try_inverse().unwrap();
        let dx = DVector::from_iterator(input.len(), input.iter().zip(x).map(|(&i, v)| v - mu[i]));
        let mean = DVector::from_iterator(output.len(), output.iter().map(|&o| mu[o])) + &s_oi * &inv * dx;
        let cov = &s_oo - &s_oi * &inv * s_oi.transpose();
        for i in 0..output.len() {
            prop_assert!(close(p.mean[i], mean[i], 1e-10), "mean {} vs {}", p.mean[i], mean[i]);
            for j in 0..output.len() {
                prop_assert!(close(p.cov[(i, j)], cov[(i, j)], 1e-10));
            }
        }
        prop_assert_eq!(p.weights[0], 1.0);
    }

    #[test]
    fn weights_sum_to_one_and_covariance_is_psd(
        g in mixture(), mask in any::<u32>(), xs in prop::collection::vec(-6.0f64..6.0, 6)
    ) {
        let (input, output) = split(g.n_features(), mask);
        let p = Gmr::new(&g, &input, &output).unwrap().predict(&xs[..input.len()]).unwrap();
        prop_assert!((p.weights.sum() - 1.0).abs() < 1e-12);
        prop_assert!(p.weights.iter().all(|h| (0.0..=1.0).contains(h)));
        prop_assert!(p.cov.clone().cholesky().is_some(), "covariance not PD: {}", p.cov);
        prop_assert_eq!(&p.cov, &p.cov.transpose());
    }

    #[test]
    fn derivative_matches_central_differences(
        g in mixture(), mask in any::<u32>(), xs in prop::collection::vec(-2.0f64..2.0, 6)
    ) {
        let (input, output) = split(g.n_features(), mask);
        let gmr = Gmr::new(&g, &input, &output).unwrap();
        let x = xs[..input.len()].to_vec();
        let p = gmr.predict_with_derivative(&x).unwrap();
        let dm = p.dmean.as_ref().unwrap();
        prop_assert_eq!(dm.shape(), (output.len(), input.len()));
        let h = 1e-5;
        for i in 0..input.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[i] += h;
            xm[i] -= h;
            let fp = gmr.predict(&xp).unwrap().mean;
            let fm = gmr.predict(&xm).unwrap().mean;
            for o in 0..output.len() {
                let fd = (fp[o] - fm[o]) / (2.0 * h);
                prop_assert!(
                    (dm[(o, i)] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "d mean[{}]/d x[{}]: analytic {} vs finite difference {}", o, i, dm[(o, i)], fd
                );
            }
        }
        // The derivative does not change the other outputs.
        let plain = gmr.predict(&x).unwrap();
        prop_assert_eq!(&plain.mean, &p.mean);
        prop_assert_eq!(&plain.cov, &p.cov);
    }
}
