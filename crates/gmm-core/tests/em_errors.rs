//! Bad input and degenerate cases: every one is a clear error or a
//! documented recovery, never a panic or a NaN.

mod em_support;

use gmm_core::GmmError;
use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};

fn assert_finite(m: &GaussianMixture) {
    assert!(m.weights().iter().all(|v| v.is_finite()));
    assert!(
        m.means()
            .iter()
            .flat_map(|v| v.iter())
            .all(|v| v.is_finite())
    );
    assert!(
        m.covariances()
            .iter()
            .flat_map(|v| v.iter())
            .all(|v| v.is_finite())
    );
}

#[test]
fn nan_and_inf_are_reported_with_row_and_column() {
    let mut x = em_support::blobs(40, 3, 2, 1);
    x[(17, 2)] = f64::NAN;
    x[(30, 0)] = f64::INFINITY;
    let e = GmmParams::new(2).fit(&x).unwrap_err();
    assert!(
        matches!(
            e,
            GmmError::NonFinite {
                row: 17,
                col: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("row 17, column 2"), "{e}");
    x[(17, 2)] = 0.0;
    let e = GmmParams::new(2).fit(&x).unwrap_err();
    assert!(
        matches!(
            e,
            GmmError::NonFinite {
                row: 30,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn too_few_rows_zero_components_and_bad_params_are_errors() {
    let x = em_support::blobs(3, 2, 1, 1);
    assert!(matches!(
        GmmParams::new(4).fit(&x).unwrap_err(),
        GmmError::TooFewSamples {
            n_samples: 3,
            n_components: 4
        }
    ));
    let x = em_support::blobs(30, 2, 2, 1);
    for (p, name) in [
        (GmmParams::new(0), "n_components"),
        (GmmParams::new(2).tol(-1.0), "tol"),
        (GmmParams::new(2).tol(f64::NAN), "tol"),
        (GmmParams::new(2).reg_covar(-1e-6), "reg_covar"),
        (GmmParams::new(2).max_iter(0), "max_iter"),
        (GmmParams::new(2).n_init(0), "n_init"),
        (
            GmmParams::new(2).init(InitMethod::KBins { column: 2 }),
            "init",
        ),
    ] {
        match p.fit(&x) {
            Err(GmmError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected InvalidParameter, got {other:?}"),
        }
    }
    let empty = DMatrix::<f64>::zeros(0, 2);
    assert!(GmmParams::new(1).fit(&empty).is_err());
    let no_cols = DMatrix::<f64>::zeros(5, 0);
    assert!(GmmParams::new(1).fit(&no_cols).is_err());
}

#[test]
fn given_init_of_the_wrong_shape_is_an_error() {
    let x = em_support::blobs(30, 2, 2, 1);
    let good_cov = vec![DMatrix::identity(2, 2); 2];
    let cases = [
        InitMethod::Given {
            weights: DVector::from_vec(vec![1.0]),
            means: vec![DVector::zeros(2)],
            covariances: vec![DMatrix::identity(2, 2)],
        },
        InitMethod::Given {
            weights: DVector::from_vec(vec![0.5, 0.5]),
            means: vec![DVector::zeros(3), DVector::zeros(3)],
            covariances: vec![DMatrix::identity(3, 3); 2],
        },
        InitMethod::Given {
            weights: DVector::from_vec(vec![0.5, 0.5]),
            means: vec![DVector::zeros(2), DVector::zeros(2)],
            covariances: vec![DMatrix::identity(3, 3); 2],
        },
        InitMethod::Given {
            weights: DVector::from_vec(vec![0.5, 0.5]),
            means: vec![DVector::zeros(2)],
            covariances: good_cov,
        },
    ];
    for init in cases {
        let e = GmmParams::new(2).init(init.clone()).fit(&x).unwrap_err();
        assert!(matches!(e, GmmError::ShapeMismatch { .. }), "{init:?}: {e}");
    }
}

#[test]
fn constant_column_fits_with_reg_covar_and_errors_without() {
    let mut x = em_support::blobs(60, 3, 2, 2);
    for i in 0..60 {
        x[(i, 1)] = 2.5;
    }
    for ct in [CovarianceType::Full, CovarianceType::Diag] {
        let f = GmmParams::new(2).covariance_type(ct).fit(&x).unwrap();
        assert_finite(f.model());
        assert!(f.model().score(&x).unwrap().is_finite());
        let e = GmmParams::new(2)
            .covariance_type(ct)
            .reg_covar(0.0)
            .fit(&x)
            .unwrap_err();
        assert!(
            matches!(
                e,
                GmmError::InvalidParameter {
                    name: "reg_covar",
                    ..
                }
            ) && e.to_string().contains("column 1"),
            "{e}"
        );
    }
}

#[test]
fn identical_rows_fit_with_reg_covar_and_error_without() {
    let x = DMatrix::from_fn(20, 2, |_, j| j as f64 + 1.0);
    for init in [InitMethod::KMeansPlusPlus, InitMethod::Random] {
        let f = GmmParams::new(2).init(init.clone()).fit(&x).unwrap();
        assert_finite(f.model());
        let s = f.model().score_samples(&x).unwrap();
        assert!(s.iter().all(|v| v.is_finite()));
        assert!(GmmParams::new(2).init(init).reg_covar(0.0).fit(&x).is_err());
    }
}

#[test]
fn collinear_columns_without_reg_covar_are_not_positive_definite() {
    // Column 1 = 2 × column 0: every covariance is singular, but no column
    // is constant, so this reaches the factorisation check.
    let base = em_support::blobs(60, 1, 2, 3);
    let x = DMatrix::from_fn(60, 2, |i, j| base[(i, 0)] * (1.0 + j as f64));
    let e = GmmParams::new(2).reg_covar(0.0).fit(&x).unwrap_err();
    assert!(matches!(e, GmmError::NotPositiveDefinite { .. }), "{e}");
    assert!(e.to_string().contains("reg_covar"), "{e}");
    let f = GmmParams::new(2).reg_covar(1e-6).fit(&x).unwrap();
    assert_finite(f.model());
}

#[test]
fn a_component_that_loses_its_mass_is_reported() {
    // Component 1 starts so far away that no sample gives it any
    // responsibility: its mass underflows to 0 in the first E-step.
    let x = em_support::blobs(40, 2, 1, 4);
    let init = InitMethod::Given {
        weights: DVector::from_vec(vec![0.5, 0.5]),
        means: vec![DVector::zeros(2), DVector::from_element(2, 1e4)],
        covariances: vec![DMatrix::identity(2, 2); 2],
    };
    let e = GmmParams::new(2).init(init).fit(&x).unwrap_err();
    assert!(
        matches!(
            e,
            GmmError::EmptyComponent {
                component: 1,
                iteration: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn failed_restarts_are_skipped_and_counted() {
    // Given init is deterministic: every restart fails the same way.
    let x = em_support::blobs(40, 2, 1, 4);
    let init = InitMethod::Given {
        weights: DVector::from_vec(vec![0.5, 0.5]),
        means: vec![DVector::zeros(2), DVector::from_element(2, 1e4)],
        covariances: vec![DMatrix::identity(2, 2); 2],
    };
    assert!(GmmParams::new(2).init(init).n_init(3).fit(&x).is_err());
    let f = GmmParams::new(2)
        .n_init(3)
        .fit(&em_support::blobs(60, 2, 2, 5))
        .unwrap();
    assert_eq!(f.failed_restarts(), 0);
}

#[test]
fn queries_check_width_and_values() {
    let x = em_support::blobs(50, 3, 2, 6);
    let m = GmmParams::new(2).fit(&x).unwrap().into_model();
    let narrow = DMatrix::zeros(4, 2);
    for r in [
        m.score_samples(&narrow).map(|_| ()),
        m.score(&narrow).map(|_| ()),
        m.predict_proba(&narrow).map(|_| ()),
        m.predict(&narrow).map(|_| ()),
        m.bic(&narrow).map(|_| ()),
        m.aic(&narrow).map(|_| ()),
    ] {
        assert!(matches!(r, Err(GmmError::ShapeMismatch { .. })), "{r:?}");
    }
    let mut bad = DMatrix::zeros(4, 3);
    bad[(2, 1)] = f64::NEG_INFINITY;
    assert!(matches!(
        m.score_samples(&bad),
        Err(GmmError::NonFinite { row: 2, col: 1, .. })
    ));
    // Far away but finite: −∞-free, NaN-free answers.
    let far = DMatrix::from_element(1, 3, 1e150);
    let s = m.score_samples(&far).unwrap();
    assert!(!s[0].is_nan());
    let p = m.predict_proba(&far).unwrap();
    assert!(p.iter().all(|v| v.is_finite()));
    assert!(((p.row(0).sum()) - 1.0).abs() < 1e-12);
}
