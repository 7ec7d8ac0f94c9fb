//! The numbers behind the figures are the ones computed from the data, and
//! the figure files are written and non-trivial.

use control::eval::tracking_experiment::{DemoReference, TrackingRun, compare_series};
use control::eval::{Case, SuiteConfig, run_case};
use control::figures::{
    component_ellipses, demonstrations, ellipse_points, eval_overview, gmr_band, linspace,
    tracking_paths, variable_figure, velocities, velocity_series,
};
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use sim2d::{Map, Pose2};

fn one_component() -> GaussianMixture {
    GaussianMixture::from_params(
        DVector::from_vec(vec![1.0]),
        vec![DVector::from_vec(vec![5.0, 1.0])],
        vec![DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 2.0])],
        CovarianceType::Full,
    )
    .unwrap()
}

#[test]
fn gmr_band_is_the_conditional_gaussian() {
    let g = one_component();
    let ts = linspace(0.0, 10.0, 11);
    let band = gmr_band(&g, 1, &ts).unwrap();
    for b in band {
        assert!((b.mean - (1.0 + 0.25 * (b.t - 5.0))).abs() < 1e-12);
        assert!((b.sd - 1.75f64.sqrt()).abs() < 1e-12);
    }
    assert!(gmr_band(&g, 2, &ts).is_err());
    assert!(component_ellipses(&g, 0).is_err());
}

#[test]
fn ellipses_lie_at_two_sigma() {
    let mean = [5.0, 1.0];
    let cov = [[4.0, 1.0], [1.0, 2.0]];
    let det = 4.0 * 2.0 - 1.0;
    let pts = ellipse_points(mean, cov, 2.0, 64);
    assert_eq!(pts.len(), 65);
    for p in &pts {
        let (dx, dy) = (p[0] - mean[0], p[1] - mean[1]);
        // Mahalanobis² with the inverse [[2, -1], [-1, 4]] / det.
        let m2 = (2.0 * dx * dx - 2.0 * dx * dy + 4.0 * dy * dy) / det;
        assert!((m2 - 4.0).abs() < 1e-9, "{m2}");
    }
    let e = component_ellipses(&one_component(), 1).unwrap();
    assert_eq!(e.len(), 1);
    assert_eq!(e[0], pts);
}

#[test]
fn velocity_series_pairs_along_the_dtw_path() {
    let rec_v: Vec<f64> = (0..50).map(|i| (i as f64 * 0.1).sin().abs()).collect();
    let rec_w: Vec<f64> = (0..50).map(|i| (i as f64 * 0.2).cos()).collect();
    let computed: Vec<[f64; 3]> = (0..60)
        .map(|i| [rec_v[i.min(49)], 0.01, rec_w[i.min(49)]])
        .collect();
    let cv = compare_series(&computed.iter().map(|c| c[0]).collect::<Vec<_>>(), &rec_v).unwrap();
    let cw = compare_series(&computed.iter().map(|c| c[2]).collect::<Vec<_>>(), &rec_w).unwrap();
    let reference = DemoReference {
        name: "demo_001.mcap".into(),
        start: Pose2::default(),
        seed: 0,
        recorded: rec_v.iter().zip(&rec_w).map(|(v, w)| [*v, *w]).collect(),
        path: vec![[1.0, 3.0], [6.0, 3.0]],
    };
    let run = TrackingRun::evaluate(
        &reference,
        "test",
        vec![[1.0, 3.0], [6.0, 3.0]],
        vec![[1.0, 3.1], [6.0, 3.0]],
        computed,
        true,
        0,
    )
    .unwrap();
    // The run's metrics and alignments are those of u_x against v and ω
    // against ω.
    assert_eq!((run.metrics.dtw_v, run.metrics.corr_v), (cv.dtw, cv.corr));
    assert_eq!(
        (run.metrics.dtw_omega, run.metrics.corr_omega),
        (cw.dtw, cw.corr)
    );
    assert_eq!((&run.align_v, &run.align_omega), (&cv.path, &cw.path));
    assert_eq!(run.metrics.max_abs_u_y, 0.01);
    assert_eq!(run.metrics.steps, 60);
    // Symmetric RMSE: 0.1 m from the first actual point to the expected
    // line, 0.5 / √25.01 m from the first expected point to the actual one.
    let rmse = ((0.01 + 0.25 / 25.01) / 4.0_f64).sqrt();
    assert!(
        (run.metrics.path_rmse_m - rmse).abs() < 1e-12,
        "{}",
        run.metrics.path_rmse_m
    );
    let [v, uy, w] = velocity_series(&run);
    assert_eq!(v.len(), cv.path.len());
    assert_eq!(w.len(), cw.path.len());
    for (p, &(i, j)) in v.iter().zip(&cv.path) {
        assert_eq!(*p, [run.computed[i][0], rec_v[j]]);
    }
    assert!(uy.iter().all(|p| *p == [0.01, 0.0]));
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("fig12.png");
    velocities(&f, "test", &run).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 20_000);
    let map = Map::builtin("task1").unwrap();
    let f = dir.path().join("fig11.png");
    tracking_paths(&f, &map, &run).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
}

#[test]
fn map_and_variable_figures_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let map = Map::builtin("task2").unwrap();
    let paths = vec![
        vec![[1.0, 2.5], [3.5, 1.0], [6.0, 2.0]],
        vec![[1.5, 3.0], [4.0, 3.5], [6.0, 2.0]],
    ];
    let f = dir.path().join("sub/fig06.png");
    demonstrations(&f, &map, &paths).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 10_000);

    let n = 300;
    let mut data = DMatrix::zeros(n, 2);
    for i in 0..n {
        let t = 10.0 * i as f64 / (n - 1) as f64;
        data[(i, 0)] = t;
        data[(i, 1)] = 1.0 + 0.25 * (t - 5.0) + 0.3 * ((i * 7919) % 13) as f64 / 13.0;
    }
    let f = dir.path().join("fig07.png");
    variable_figure(&f, "v", &["v (m)"], &data, &one_component()).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 20_000);
    let err = variable_figure(&f, "v", &["a", "b"], &data, &one_component())
        .unwrap_err()
        .to_string();
    assert!(err.contains("columns"), "{err}");
}

#[test]
fn eval_overview_is_written() {
    let map = Map::builtin("task1").unwrap();
    let make = || -> control::Result<Box<dyn control::episode::Controller>> {
        Ok(Box::new(control::demonstrator::Demonstrator::new(
            Default::default(),
        )?))
    };
    let cfg = SuiteConfig {
        runs: 2,
        ..SuiteConfig::default()
    };
    let wc = sim2d::world::WorldConfig::default();
    let a = run_case(&map, Case::GoalMoved05, &cfg, &make, &wc, None, &|| {}).unwrap();
    let b = run_case(&map, Case::ObstacleMoved02, &cfg, &make, &wc, None, &|| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("overview.png");
    eval_overview(
        &f,
        "test",
        &[("goal_moved".into(), a), ("obstacle_moved".into(), b)],
    )
    .unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
    assert!(eval_overview(&f, "test", &[]).is_err());
}

#[test]
fn thick_paths_drop_repeats_and_reversals() {
    use control::figures::thick_path;
    let pts = [
        [0.0, 0.0],
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 0.0],
        [0.5, 0.0],
        [0.5, 1.0],
    ];
    let out = thick_path(&pts);
    // The repeat goes; the 180° turn at (1, 0) is cut so no mitre shoots off.
    assert_eq!(out, vec![(0.0, 0.0), (0.5, 0.0), (0.5, 1.0)]);
    let straight = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.5]];
    assert_eq!(thick_path(&straight).len(), 3);
}
