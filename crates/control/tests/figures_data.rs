//! The numbers behind the figures are the ones computed from the data; each
//! figure's description (panels, axis labels and ranges, series) says what
//! the data says; and the PNG itself has the drawn colours at the world
//! points the description maps to pixels.

use control::eval::tracking_experiment::{DemoReference, TrackingRun, compare_series};
use control::eval::{Case, SuiteConfig, run_case};
use control::figures::{
    Colour, Figure, Interval, Mark, OBSTACLE, Panel, Series, component_ellipses, demonstrations,
    ellipse_points, eval_overview, gmr_band, linspace, outcome_colour, thick_path, tracking_paths,
    variable_figure, velocities, velocity_series,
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

const WHITE: [u8; 3] = [255, 255, 255];

/// The decoded PNG of `fig`, after checking that its size is the one described.
fn image_of(fig: &Figure) -> image::RgbImage {
    let img = image::open(&fig.path)
        .unwrap_or_else(|e| panic!("{}: {e}", fig.path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), fig.size_px, "{}", fig.path.display());
    img
}

/// The colours of the 3×3 pixels around the one `panel` maps `(x, y)` to
/// (a one-pixel grid line or rounding may take the centre).
fn around(img: &image::RgbImage, panel: &Panel, (x, y): (f64, f64)) -> Vec<[u8; 3]> {
    let (cx, cy) = panel.pixel(x, y);
    let mut out = Vec::new();
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (px, py) = (cx + dx, cy + dy);
            assert!(
                px >= 0 && py >= 0 && (px as u32) < img.width() && (py as u32) < img.height(),
                "({x}, {y}) maps to ({cx}, {cy}), off the {}×{} image",
                img.width(),
                img.height()
            );
            out.push(img.get_pixel(px as u32, py as u32).0);
        }
    }
    out
}

/// Asserts that the pixel at world point `at` of `panel` is `want`, or for
/// `near` one of its 8 neighbours is.
fn assert_colour(
    img: &image::RgbImage,
    panel: &Panel,
    at: (f64, f64),
    want: [u8; 3],
    near: bool,
    what: &str,
) {
    let px = around(img, panel, at);
    let ok = if near {
        px.contains(&want)
    } else {
        px[4] == want
    };
    assert!(
        ok,
        "{what} at {at:?} (pixel {:?}): want {want:?}, found {:?}",
        panel.pixel(at.0, at.1),
        if near { &px[..] } else { &px[4..5] }
    );
}

/// `c` blended `k` times on white (a thin line repeats the pixels its
/// segments share).
fn blended(c: Colour, k: usize) -> [u8; 3] {
    (0..k).fold(WHITE, |under, _| c.over(under))
}

/// Every series' points lie within the panel's axis ranges.
fn assert_ranges_hold_the_data(panel: &Panel) {
    assert!(panel.x_range.lo < panel.x_range.hi && panel.y_range.lo < panel.y_range.hi);
    for s in &panel.series {
        let (Some(x), Some(y)) = (s.x_extent, s.y_extent) else {
            panic!("{}: series {} has no finite points", panel.title, s.label);
        };
        assert!(
            panel.x_range.covers(&x) && panel.y_range.covers(&y),
            "{}: series {} spans x {x:?}, y {y:?} outside the axes {:?} × {:?}",
            panel.title,
            s.label,
            panel.x_range,
            panel.y_range
        );
    }
}

/// The one series labelled exactly `label`.
fn series<'p>(panel: &'p Panel, label: &str) -> &'p Series {
    let found: Vec<&Series> = panel.series.iter().filter(|s| s.label == label).collect();
    assert_eq!(found.len(), 1, "{}: series {label}: {found:?}", panel.title);
    found[0]
}

/// A map figure's panel: axes "x (m)" × "y (m)" spanning exactly the map,
/// the map's obstacles, start region and goal drawn, obstacles filled grey.
fn assert_map_panel(img: &image::RgbImage, panel: &Panel, map: &Map) {
    assert_eq!(
        (panel.x_label.as_str(), panel.y_label.as_str()),
        ("x (m)", "y (m)")
    );
    assert_eq!(panel.x_range, Interval::new(0.0, map.size[0]));
    assert_eq!(panel.y_range, Interval::new(0.0, map.size[1]));
    assert_ranges_hold_the_data(panel);
    assert_eq!(
        panel.series_labelled("obstacle ").count(),
        map.obstacles.len()
    );
    for (i, o) in map.obstacles.iter().enumerate() {
        let s = series(panel, &format!("obstacle {i}"));
        assert_eq!((s.mark, s.colour), (Mark::Area, OBSTACLE));
        let sim2d::map::Shape::Box([x0, y0, x1, y1]) = o.shape else {
            panic!("the built-in maps' obstacles are boxes");
        };
        assert_eq!(s.x_extent, Some(Interval::new(x0, x1)));
        assert_eq!(s.y_extent, Some(Interval::new(y0, y1)));
        // A quarter into the box: clear of the paths the tests draw over
        // the boxes' middles.
        let inside = (x0 + 0.25 * (x1 - x0), y0 + 0.25 * (y1 - y0));
        assert_colour(
            img,
            panel,
            inside,
            OBSTACLE.rgb,
            false,
            &format!("obstacle {i}"),
        );
    }
    let start = series(panel, "start region");
    assert_eq!(
        start.x_extent,
        Some(Interval::new(map.start.x[0], map.start.x[1]))
    );
    assert_eq!(
        start.y_extent,
        Some(Interval::new(map.start.y[0], map.start.y[1]))
    );
    let goal = series(panel, "goal");
    assert_eq!(goal.n_points, 1);
    assert_eq!(goal.x_extent, Some(Interval::new(map.goal[0], map.goal[0])));
    // The goal is a dot of radius 6 px; the paths that end there cover
    // only part of its inner 4 px.
    let (gx, gy) = panel.pixel(map.goal[0], map.goal[1]);
    let red = (-4i32..=4)
        .flat_map(|dy| (-4i32..=4).map(move |dx| (dx, dy)))
        .filter(|(dx, dy)| dx * dx + dy * dy <= 16)
        .filter(|(dx, dy)| {
            let (x, y) = ((gx + dx) as u32, (gy + dy) as u32);
            x < img.width() && y < img.height() && img.get_pixel(x, y).0 == goal.colour.over_white()
        })
        .count();
    assert!(
        red >= 10,
        "{}: the goal at {:?} has {red} goal-coloured pixels",
        panel.title,
        map.goal
    );
    // The plot area's top-right corner is far from every map element.
    let corner = (map.size[0] - 0.3, map.size[1] - 0.3);
    assert_colour(img, panel, corner, WHITE, false, "background");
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
    let fig = velocities(&f, "test", "recorded (demonstration)", &run).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 20_000);
    assert_eq!((fig.path.as_path(), fig.size_px), (f.as_path(), (900, 780)));
    let img = image_of(&fig);
    let series_of = velocity_series(&run);
    let y_labels = ["u_x, v (m/s)", "u_y (m/s)", "ω (rad/s)"];
    assert_eq!(fig.panels.len(), 3);
    for ((panel, s), y_label) in fig.panels.iter().zip(&series_of).zip(y_labels) {
        assert_eq!(panel.x_label, "DTW alignment step");
        assert_eq!(panel.y_label, y_label);
        assert_eq!(panel.x_range, Interval::new(0.0, (s.len() - 1) as f64));
        assert_ranges_hold_the_data(panel);
        let labels: Vec<&str> = panel.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["computed (policy)", "recorded (demonstration)"]);
        for (k, ser) in panel.series.iter().enumerate() {
            assert!(ser.in_legend);
            assert_eq!(ser.n_points, s.len(), "{}", ser.label);
            let ys = s.iter().map(|p| p[k]);
            let lo = ys.clone().fold(f64::INFINITY, f64::min);
            let hi = ys.fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(ser.y_extent, Some(Interval::new(lo, hi)), "{}", ser.label);
        }
    }
    // u_y: the policy's constant 0.01 m/s over the recorded 0, both drawn
    // at their values in the middle of the alignment.
    let uy_panel = &fig.panels[1];
    let mid = (series_of[1].len() / 2) as f64;
    let [comp, rec] = [0, 1].map(|k| uy_panel.series[k].colour.over_white());
    assert_colour(&img, uy_panel, (mid, 0.01), comp, true, "computed u_y");
    assert_colour(&img, uy_panel, (mid, 0.0), rec, true, "recorded u_y");
    assert_colour(&img, uy_panel, (mid, -0.08), WHITE, true, "u_y background");
    assert!(!around(&img, uy_panel, (mid, 0.05)).contains(&comp));

    let map = Map::builtin("task1").unwrap();
    let f = dir.path().join("fig11.png");
    let fig = tracking_paths(&f, &map, "test", &run).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
    let img = image_of(&fig);
    assert_eq!(fig.panels.len(), 1);
    let panel = &fig.panels[0];
    assert_map_panel(&img, panel, &map);
    let exp = series(panel, "expected (desired trajectory)");
    let act = series(panel, "actual");
    assert!(exp.in_legend && act.in_legend);
    assert_eq!(exp.n_points, thick_path(&run.expected).len());
    assert_eq!(act.n_points, thick_path(&run.actual).len());
    // Expected (1, 3)–(6, 3); actual (1, 3.1)–(6, 3), about 10 px above at x = 2.
    assert_colour(
        &img,
        panel,
        (2.0, 3.0),
        exp.colour.over_white(),
        true,
        "expected",
    );
    assert_colour(
        &img,
        panel,
        (2.0, 3.08),
        act.colour.over_white(),
        true,
        "actual",
    );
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
    let fig = demonstrations(&f, &map, &paths).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
    let img = image_of(&fig);
    assert_eq!(fig.panels.len(), 1);
    let panel = &fig.panels[0];
    assert_map_panel(&img, panel, &map);
    assert_eq!(panel.series_labelled("demonstration").count(), paths.len());
    for (i, p) in paths.iter().enumerate() {
        let s = series(panel, &format!("demonstration {i}"));
        assert_eq!(s.n_points, thick_path(p).len());
        assert_eq!(s.mark, Mark::Line { width_px: 2 });
    }
    // On the first segment of each path, clear of the obstacles and the
    // start region's outline.
    for (i, at) in [(2.25, 1.75), (1.75, 3.05)].into_iter().enumerate() {
        let c = series(panel, &format!("demonstration {i}")).colour;
        assert_colour(
            &img,
            panel,
            at,
            c.over_white(),
            true,
            &format!("demonstration {i}"),
        );
    }

    let n = 300;
    let mut data = DMatrix::zeros(n, 2);
    for i in 0..n {
        let t = 10.0 * i as f64 / (n - 1) as f64;
        data[(i, 0)] = t;
        data[(i, 1)] = 1.0 + 0.25 * (t - 5.0) + 0.3 * ((i * 7919) % 13) as f64 / 13.0;
    }
    let f = dir.path().join("fig07.png");
    let gmm = one_component();
    let fig = variable_figure(&f, "v", &["v (m)"], &data, &gmm).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 20_000);
    let img = image_of(&fig);
    assert_eq!(fig.panels.len(), 2);
    for panel in &fig.panels {
        assert_eq!(
            (panel.x_label.as_str(), panel.y_label.as_str()),
            ("t (s)", "v (m)")
        );
        assert_eq!(panel.x_range, Interval::new(0.0, 10.0));
        assert_ranges_hold_the_data(panel);
        let d = series(panel, "data");
        assert_eq!((d.n_points, d.mark), (n, Mark::Dots { radius_px: 1 }));
    }
    let (ell, gmr) = (&fig.panels[0], &fig.panels[1]);
    assert_eq!(ell.series_labelled("ellipse").count(), 1);
    assert_eq!(series(ell, "ellipse 0").n_points, 65);
    let band = series(gmr, "GMR ±2σ band");
    let mean = series(gmr, "GMR mean");
    assert_eq!((band.n_points, mean.n_points), (400, 200));
    assert_eq!(mean.x_extent, Some(Interval::new(0.0, 10.0)));
    // The band is the conditional Gaussian: mean 1 + (t − 5)/4, sd √1.75.
    let sd = 1.75f64.sqrt();
    let m = |t: f64| 1.0 + 0.25 * (t - 5.0);
    let ext = band.y_extent.unwrap();
    assert!(
        (ext.lo - (m(0.0) - 2.0 * sd)).abs() < 1e-12
            && (ext.hi - (m(10.0) + 2.0 * sd)).abs() < 1e-12
    );
    // Inside the band below the data (which lies 0–0.3 above the mean), on
    // the mean line, and outside both.
    let at = (5.0, m(5.0) - 1.5 * sd);
    assert_colour(&img, gmr, at, band.colour.over_white(), true, "GMR band");
    assert_colour(
        &img,
        gmr,
        (2.5, m(2.5)),
        mean.colour.over_white(),
        true,
        "GMR mean",
    );
    assert_colour(&img, gmr, (9.5, -2.5), WHITE, true, "GMR background");
    assert_colour(&img, gmr, (0.5, 3.5), WHITE, true, "GMR background");
    // The ellipse's top (a = π/2: (5, 1 + 2·√1.75)), and the background.
    let e = &component_ellipses(&gmm, 1).unwrap()[0];
    let top = (e[16][0], e[16][1]);
    assert!((top.0 - 5.0).abs() < 1e-12 && (top.1 - m(5.0) - 2.0 * sd).abs() < 1e-12);
    let c = series(ell, "ellipse 0").colour.over_white();
    assert_colour(&img, ell, top, c, true, "ellipse");
    assert_colour(&img, ell, (9.5, -2.5), WHITE, true, "ellipse background");
    assert_colour(
        &img,
        ell,
        (5.0, m(5.0) - 1.5 * sd),
        WHITE,
        true,
        "inside the ellipse",
    );
    let err = variable_figure(&f, "v", &["a", "b"], &data, &one_component())
        .unwrap_err()
        .to_string();
    assert!(err.contains("columns"), "{err}");
}

#[test]
fn variable_figures_have_a_row_per_component() {
    // Two components over (t, x, y).
    let gmm = GaussianMixture::from_params(
        DVector::from_vec(vec![0.5, 0.5]),
        vec![
            DVector::from_vec(vec![2.0, 0.0, 1.0]),
            DVector::from_vec(vec![7.0, 3.0, -1.0]),
        ],
        vec![
            DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 0.5]),
            DMatrix::from_row_slice(3, 3, &[1.5, 0.0, -0.3, 0.0, 0.8, 0.0, -0.3, 0.0, 1.0]),
        ],
        CovarianceType::Full,
    )
    .unwrap();
    let n = 120;
    let data = DMatrix::from_fn(n, 3, |i, j| {
        let t = 9.0 * i as f64 / (n - 1) as f64;
        match j {
            0 => t,
            1 => 0.4 * t - 1.0,
            _ => 1.0 - 0.3 * t,
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("fig07.png");
    let comps = ["x (m)", "y (m)"];
    let fig = variable_figure(&f, "x", &comps, &data, &gmm).unwrap();
    assert_eq!(fig.size_px, (1100, 680));
    assert_eq!(fig.panels.len(), 2 * comps.len());
    let img = image_of(&fig);
    for (row, comp) in comps.iter().enumerate() {
        let (ell, gmr) = (&fig.panels[2 * row], &fig.panels[2 * row + 1]);
        let ellipses = component_ellipses(&gmm, row + 1).unwrap();
        for panel in [ell, gmr] {
            assert_eq!(
                (panel.x_label.as_str(), panel.y_label.as_str()),
                ("t (s)", *comp)
            );
            assert!(panel.title.ends_with(comp), "{}", panel.title);
            // From t = 0 (the data's start) or the first ellipse's left end
            // to the data's end or the last ellipse's right end.
            let left = ellipses[0].iter().map(|p| p[0]).fold(0.0, f64::min);
            let right = ellipses[1].iter().map(|p| p[0]).fold(9.0, f64::max);
            assert!(left < 0.0 && right > 9.0, "{left}, {right}");
            assert_eq!(panel.x_range, Interval::new(left, right));
            assert_ranges_hold_the_data(panel);
            assert_eq!(series(panel, "data").n_points, n);
        }
        assert_eq!(ell.series_labelled("ellipse").count(), gmm.n_components());
        for (k, e) in ellipses.iter().enumerate() {
            let s = series(ell, &format!("ellipse {k}"));
            assert_eq!(s.n_points, e.len());
            // The top of each ellipse is drawn in its colour.
            let top = e.iter().fold(e[0], |a, p| if p[1] > a[1] { *p } else { a });
            assert_colour(
                &img,
                ell,
                (top[0], top[1]),
                s.colour.over_white(),
                true,
                &s.label,
            );
        }
        let ts = linspace(0.0, 9.0, 200);
        let band = gmr_band(&gmm, row + 1, &ts).unwrap();
        assert_eq!(series(gmr, "GMR mean").n_points, band.len());
        assert_eq!(series(gmr, "GMR ±2σ band").n_points, 2 * band.len());
        assert_eq!(series(gmr, "GMR mean").y_extent, {
            let lo = band.iter().map(|b| b.mean).fold(f64::INFINITY, f64::min);
            let hi = band
                .iter()
                .map(|b| b.mean)
                .fold(f64::NEG_INFINITY, f64::max);
            Some(Interval::new(lo, hi))
        });
    }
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
    let cases = [("goal_moved".into(), a), ("obstacle_moved".into(), b)];
    let fig = eval_overview(&f, "test", &cases).unwrap();
    assert!(std::fs::metadata(&f).unwrap().len() > 10_000);
    assert_eq!(fig.title.as_deref(), Some("test"));
    let img = image_of(&fig);
    assert_eq!(fig.panels.len(), cases.len());
    for (panel, (name, runs)) in fig.panels.iter().zip(&cases) {
        assert!(panel.title.starts_with(name.as_str()), "{}", panel.title);
        assert_map_panel(&img, panel, &runs[0].setup.map);
        let paths: Vec<&Series> = panel
            .series
            .iter()
            .filter(|s| s.label.ends_with(" path"))
            .collect();
        assert_eq!(paths.len(), runs.len(), "{name}");
        for (i, r) in runs.iter().enumerate() {
            let s = series(panel, &format!("run {i} path"));
            assert_eq!(s.n_points, r.path.len());
            let o = outcome_colour(r);
            let want = Colour {
                rgb: [o.0, o.1, o.2],
                alpha: 0.7,
            };
            assert_eq!(s.colour, want, "{name} run {i}");
            let moved = r
                .setup
                .map
                .obstacles
                .iter()
                .zip(&runs[0].setup.map.obstacles);
            let n_moved = moved.filter(|(o, b)| o != b).count();
            let drawn = panel
                .series_labelled(&format!("run {i} moved obstacle "))
                .count();
            assert_eq!(drawn, n_moved, "{name} run {i}");
            let goal_moved = r.setup.map.goal != runs[0].setup.map.goal;
            assert_eq!(
                panel.series_labelled(&format!("run {i} goal")).count(),
                usize::from(goal_moved)
            );
            // A point of the path at least 0.1 m from every other run's path:
            // the run's colour, blended once or more (a thin line repeats
            // the pixels its segments share).
            // Past the start dot, which is drawn over the path's start.
            let clear = r.path.iter().skip(r.path.len() / 10).find(|p| {
                runs.iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .all(|(_, o)| {
                        o.path
                            .iter()
                            .all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 0.1)
                    })
            });
            let p = clear.unwrap_or_else(|| panic!("{name} run {i}: no point clear of the others"));
            let px = around(&img, panel, (p[0], p[1]));
            assert!(
                (1..=60).any(|k| px.contains(&blended(s.colour, k))),
                "{name} run {i} at {p:?}: {px:?}, not {:?}",
                s.colour
            );
        }
        assert!(paths.iter().any(|s| s.n_points > 10));
    }
    let moved: usize = fig
        .panels
        .iter()
        .map(|p| {
            p.series_labelled("run ")
                .filter(|s| s.label.contains("moved obstacle"))
                .count()
        })
        .sum();
    assert!(
        moved > 0,
        "the obstacle_moved case draws its moved obstacles"
    );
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
