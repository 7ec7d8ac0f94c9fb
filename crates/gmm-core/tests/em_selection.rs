//! Choosing K: BIC and group-wise cross-validation.

mod em_support;

use gmm_core::GmmError;
use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::selection::select_n_components;
use nalgebra::{DMatrix, DVector};

/// Six "demonstrations" of 60 rows each, drawn from 3 blobs.
fn data() -> (DMatrix<f64>, Vec<usize>) {
    let x = em_support::blobs(360, 2, 3, 8);
    let groups = (0..360).map(|i| i / 60).collect();
    (x, groups)
}

#[test]
fn sweep_reports_bic_and_cv_and_picks_the_true_k() {
    let (x, g) = data();
    let p = GmmParams::new(1).seed(3);
    let s = select_n_components(&x, &g, &[1, 2, 3, 5], 3, &p).unwrap();
    assert_eq!(
        s.rows.iter().map(|r| r.k).collect::<Vec<_>>(),
        vec![1, 2, 3, 5]
    );
    assert_eq!(s.chosen_k, 3, "{s:?}");
    // BIC is that of the fit on all data.
    let full = p.clone().with_n_components(3).fit(&x).unwrap();
    assert_eq!(s.rows[2].bic, full.model().bic(&x).unwrap());
    let best_bic = s
        .rows
        .iter()
        .min_by(|a, b| a.bic.total_cmp(&b.bic))
        .unwrap()
        .k;
    assert_eq!(best_bic, 3);
    assert!(s.rows.iter().all(|r| r.cv_loglik.is_finite()));
    // Deterministic in the seed.
    assert_eq!(
        s,
        select_n_components(&x, &g, &[1, 2, 3, 5], 3, &p).unwrap()
    );
}

#[test]
fn folds_hold_out_whole_groups() {
    // With one fold per group the held-out log-likelihood must equal a
    // manual leave-one-group-out computation: no row of a held-out group
    // is ever in its training set.
    let (x, g) = data();
    let p = GmmParams::new(2).seed(4);
    let s = select_n_components(&x, &g, &[2], 6, &p).unwrap();
    let mut total = 0.0;
    for grp in 0..6 {
        let train: Vec<usize> = (0..360).filter(|&i| g[i] != grp).collect();
        let test: Vec<usize> = (0..360).filter(|&i| g[i] == grp).collect();
        let xt = DMatrix::from_fn(train.len(), 2, |i, j| x[(train[i], j)]);
        let xh = DMatrix::from_fn(test.len(), 2, |i, j| x[(test[i], j)]);
        total += p
            .fit(&xt)
            .unwrap()
            .model()
            .score_samples(&xh)
            .unwrap()
            .sum();
    }
    assert!((s.rows[0].cv_loglik - total / 360.0).abs() < 1e-12);
}

#[test]
fn bad_arguments_are_errors() {
    let (x, g) = data();
    let p = GmmParams::new(1);
    let name = |r: gmm_core::error::Result<_>| match r {
        Err(GmmError::InvalidParameter { name, .. }) => name,
        Err(GmmError::ShapeMismatch { .. }) => "shape",
        other => panic!("{other:?}"),
    };
    assert_eq!(name(select_n_components(&x, &g, &[2], 1, &p)), "n_folds");
    assert_eq!(name(select_n_components(&x, &g, &[2], 7, &p)), "n_folds");
    assert_eq!(
        name(select_n_components(&x, &g[..10], &[2], 2, &p)),
        "shape"
    );
    assert_eq!(name(select_n_components(&x, &g, &[], 2, &p)), "ks");
    let given = p.clone().init(InitMethod::Given {
        weights: DVector::from_vec(vec![1.0]),
        means: vec![DVector::zeros(2)],
        covariances: vec![DMatrix::identity(2, 2)],
    });
    assert_eq!(name(select_n_components(&x, &g, &[1], 2, &given)), "params");
    let e = select_n_components(&x, &g, &[0], 2, &p).unwrap_err();
    assert!(matches!(e, GmmError::Selection { k: 0, .. }), "{e}");
    let e = select_n_components(&x, &g, &[300], 2, &p).unwrap_err();
    assert!(e.to_string().contains("k = 300"), "{e}");
}

/// The sweep cut into its tasks (run here in reverse order, as a cluster
/// might finish them) and put back together is the sweep, bit for bit.
#[test]
fn the_sweep_as_tasks_is_the_sweep() {
    use gmm_core::selection::{selection_folds, selection_from_tasks, selection_task};
    let (x, g) = data();
    let p = GmmParams::new(1).seed(5);
    let ks = [1, 2, 3];
    let want = select_n_components(&x, &g, &ks, 3, &p).unwrap();
    let row_fold = selection_folds(&x, &g, &ks, 3, &p).unwrap();
    let jobs: Vec<(usize, Option<usize>)> = ks
        .iter()
        .flat_map(|&k| [None, Some(0), Some(1), Some(2)].map(|f| (k, f)))
        .collect();
    let mut values = vec![0.0; jobs.len()];
    for (i, &(k, f)) in jobs.iter().enumerate().rev() {
        values[i] = selection_task(&x, &row_fold, 3, &p, k, f).unwrap();
    }
    assert_eq!(
        selection_from_tasks(&ks, 3, x.nrows(), &values).unwrap(),
        want
    );
    // A fold that is not one, and a value count that does not fit, are errors.
    assert!(matches!(
        selection_task(&x, &row_fold, 3, &p, 2, Some(3)),
        Err(GmmError::InvalidParameter { name: "fold", .. })
    ));
    assert!(selection_from_tasks(&ks, 3, x.nrows(), &values[1..]).is_err());
}

/// The sweep's fits run in parallel: on a one-thread and a two-thread pool
/// the selection is the same, bit for bit (and so is the error reported
/// first when a candidate cannot be fitted).
#[test]
fn the_sweep_is_the_same_on_any_thread_count() {
    let (x, g) = data();
    let p = GmmParams::new(1).seed(3);
    let on = |threads: usize, ks: &[usize]| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| select_n_components(&x, &g, ks, 3, &p))
    };
    let ks = [1, 2, 3, 5];
    assert_eq!(on(1, &ks).unwrap(), on(2, &ks).unwrap());
    let bad = [2, 300, 400];
    assert_eq!(
        on(1, &bad).unwrap_err().to_string(),
        on(2, &bad).unwrap_err().to_string()
    );
    assert!(on(2, &bad).unwrap_err().to_string().contains("k = 300"));
}
