//! Recorded runs → the training set, the training, and the model bundle:
//! the numbers behind the arrays, selection, determinism, and bad input.

mod support;

use std::path::Path;
use std::sync::OnceLock;

use control::learn::dataset::{
    Filter, PreprocessConfig, Variable, build_dataset, load_dataset, read_runs,
};
use control::learn::demo_index::DemoIndex;
use control::learn::policy_model::{PolicyModel, map_digest};
use control::learn::training::{TrainConfig, format_table, train};
use sim2d::Map;

/// Four task1 demonstrations recorded once for the whole file.
fn demos_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        support::record_demos("task1", 4, dir.path());
        dir
    })
    .path()
}

#[test]
fn the_dataset_has_the_documented_shape_and_constraints() {
    let runs = read_runs(demos_dir()).unwrap();
    let cfg = PreprocessConfig {
        t_points: 50,
        ..PreprocessConfig::default()
    };
    let ds = build_dataset(&runs, &cfg).unwrap();
    assert_eq!(ds.n_demos(), 4);
    assert_eq!(ds.t.len(), 50);
    assert_eq!(ds.t[0], 0.0);
    assert!((ds.t[49] - ds.mean_duration).abs() < 1e-12);
    let mean: f64 = ds.demos.iter().map(|d| d.duration).sum::<f64>() / 4.0;
    assert!((mean - ds.mean_duration).abs() < 1e-12);
    assert!((ds.dt - 0.05).abs() < 1e-9, "dt {}", ds.dt);
    for var in Variable::ALL {
        let data = ds.data(var);
        assert_eq!(data.shape(), (200, 1 + var.dim()));
        assert!(data.iter().all(|v| v.is_finite()));
    }
    assert_eq!(ds.groups().len(), 200);
    assert_eq!(ds.groups()[49], 0);
    assert_eq!(ds.groups()[50], 1);
    for (demo, (_, run)) in ds.demos.iter().zip(&runs) {
        // d_rg + x = o exactly (computed from the filtered position).
        for i in 0..50 {
            for j in 0..2 {
                assert!((demo.d_rg[(i, j)] + demo.x[(i, j)] - ds.goal[j]).abs() < 1e-12);
            }
        }
        // The trimmed run starts where the robot starts and ends near the goal.
        let p0 = run.odom[0].pose;
        assert!((demo.x[(0, 0)] - p0.x).abs() < 0.02 && (demo.x[(0, 1)] - p0.y).abs() < 0.02);
        let end = [demo.x[(49, 0)], demo.x[(49, 1)]];
        assert!((end[0] - 6.0).hypot(end[1] - 3.0) < 0.12, "end {end:?}");
        // θ is continuous (unwrapped) and the run's own duration is shorter than the recording.
        assert!(demo.theta.windows(2).all(|w| (w[1] - w[0]).abs() < 1.0));
        assert!(demo.duration <= run.t[run.len() - 1] + 1e-9);
        // d_ro equals the recorded vector where something was seen (up to the filter).
        assert!(demo.seen.iter().filter(|s| **s).count() > 25);
    }
}

#[test]
fn without_filter_the_resampled_rows_are_the_recorded_ones() {
    let runs = read_runs(demos_dir()).unwrap();
    let cfg = PreprocessConfig {
        t_points: 2,
        filter: Filter::None,
        speed_threshold: 0.0,
        ..PreprocessConfig::default()
    };
    let ds = build_dataset(&runs, &cfg).unwrap();
    for (demo, (_, run)) in ds.demos.iter().zip(&runs) {
        // With no trimming (threshold 0 keeps every moving segment, and the
        // demonstrator moves from the first step) the end points are the
        // first and last recorded ones.
        let last = run.odom[run.len() - 1].pose;
        assert!((demo.x[(1, 0)] - last.x).abs() < 1e-12);
        assert!((demo.x[(1, 1)] - last.y).abs() < 1e-12);
    }
}

#[test]
fn training_selects_k_by_cross_validation_and_is_deterministic() {
    let cfg = PreprocessConfig {
        t_points: 60,
        ..PreprocessConfig::default()
    };
    let ds = load_dataset(demos_dir(), &cfg).unwrap();
    let tc = TrainConfig {
        ks: vec![1, 2, 3, 4],
        n_folds: 5, // capped at the 4 runs
        ..TrainConfig::default()
    };
    let fits = train(&ds, &tc, &mut |_| {}).unwrap();
    assert_eq!(fits.len(), 4);
    for vf in &fits {
        let f = &vf.fit;
        assert_eq!(f.selection.len(), 4);
        let best = f
            .selection
            .iter()
            .max_by(|a, b| a.cv_loglik.total_cmp(&b.cv_loglik))
            .unwrap();
        assert_eq!(f.chosen_k, best.k);
        assert_eq!(f.gmm.n_components(), f.chosen_k);
        let table = format_table(vf);
        assert!(table.contains(&format!("*   {}", f.chosen_k)), "{table}");
    }
    // x and d_rg = o − x are the same data up to a reflection and a shift:
    // identical likelihoods, so identical tables.
    for (a, b) in fits[0].fit.selection.iter().zip(&fits[3].fit.selection) {
        assert!((a.cv_loglik - b.cv_loglik).abs() < 1e-6 * a.cv_loglik.abs().max(1.0));
    }
    let model = PolicyModel::from_training(&ds, &tc, fits);
    assert_eq!(model.train.n_folds, 4);
    let again = PolicyModel::from_training(&ds, &tc, train(&ds, &tc, &mut |_| {}).unwrap());
    assert_eq!(model.to_json(), again.to_json(), "same seed, same bundle");
}

#[test]
fn the_bundle_round_trips_exactly_and_checks_the_map() {
    let ds = load_dataset(
        demos_dir(),
        &PreprocessConfig {
            t_points: 40,
            ..PreprocessConfig::default()
        },
    )
    .unwrap();
    let tc = TrainConfig {
        forced_k: Some(3),
        ..TrainConfig::default()
    };
    let model = PolicyModel::from_training(&ds, &tc, train(&ds, &tc, &mut |_| {}).unwrap());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.json");
    model.save(&path).unwrap();
    let back = PolicyModel::load(&path).unwrap();
    assert_eq!(back.to_json(), model.to_json());
    for v in Variable::ALL {
        let (a, b) = (&back.variable(v).gmm, &model.variable(v).gmm);
        assert_eq!(a.weights(), b.weights(), "bit-identical GMM");
        assert_eq!(a.means(), b.means());
        assert_eq!(a.covariances(), b.covariances());
    }
    let map = Map::builtin("task1").unwrap();
    assert_eq!(model.map_digest, map_digest(&map));
    model.check_map(&map).unwrap();
    let e = model
        .check_map(&Map::builtin("task2").unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("another map") && e.contains("task2"), "{e}");
    // No temporary file left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().collect();
    assert_eq!(names.len(), 1);
}

#[test]
fn bad_bundles_are_named_errors() {
    let ds = load_dataset(
        demos_dir(),
        &PreprocessConfig {
            t_points: 30,
            ..PreprocessConfig::default()
        },
    )
    .unwrap();
    let tc = TrainConfig {
        forced_k: Some(2),
        ..TrainConfig::default()
    };
    let good =
        PolicyModel::from_training(&ds, &tc, train(&ds, &tc, &mut |_| {}).unwrap()).to_json();
    let cases: Vec<(String, &str)> = vec![
        (good[..good.len() / 2].to_string(), "not valid JSON"),
        ("[1, 2]".into(), "format"),
        (
            good.replace("gmrnav-policy", "gmrnav-gmm"),
            "not a policy model",
        ),
        (
            good.replacen("\"version\": 3", "\"version\": 7", 1),
            "version 7",
        ),
        (
            good.replacen("\"name\": \"theta\"", "\"name\": \"phi\"", 1),
            "variables[1].name",
        ),
        (
            {
                let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
                v["dt_s"] = serde_json::json!(-1.0);
                v.to_string()
            },
            "dt_s",
        ),
        (
            good.replacen("\"chosen_k\": 2", "\"chosen_k\": 3", 1),
            "chosen_k",
        ),
    ];
    for (text, want) in cases {
        let e = PolicyModel::from_json(&text, "m.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(want) && e.contains("m.json"),
            "want {want:?} in: {e}"
        );
    }
    let e = PolicyModel::load(Path::new("/nonexistent/model.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot read") && e.contains("train"), "{e}");
}

#[test]
fn bad_runs_folders_are_named_errors() {
    let cfg = PreprocessConfig::default();
    let e = load_dataset(Path::new("/nonexistent/runs"), &cfg)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/nonexistent/runs") && e.contains("no such folder"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let e = load_dataset(dir.path(), &cfg).unwrap_err().to_string();
    assert!(e.contains("no demos/ folder"), "{e}");
    std::fs::create_dir(dir.path().join("demos")).unwrap();
    let e = load_dataset(dir.path(), &cfg).unwrap_err().to_string();
    assert!(e.contains("zero demonstrations"), "{e}");
    // A corrupt file is named.
    let good = std::fs::read(demos_dir().join("demos/demo_000.mcap")).unwrap();
    std::fs::write(dir.path().join("demos/demo_000.mcap"), &good).unwrap();
    std::fs::write(
        dir.path().join("demos/demo_001.mcap"),
        &good[..good.len() / 2],
    )
    .unwrap();
    let e = load_dataset(dir.path(), &cfg).unwrap_err().to_string();
    assert!(e.contains("demo_001.mcap") && e.contains("corrupt"), "{e}");
    // index.json decides which files are used.
    let mut index = DemoIndex::load(&demos_dir().join("demos/index.json")).unwrap();
    index.demos.truncate(1);
    assert_eq!(index.demos[0].file, "demo_000.mcap");
    let index_path = dir.path().join("demos/index.json");
    index.write(&index_path).unwrap();
    assert_eq!(load_dataset(dir.path(), &cfg).unwrap().n_demos(), 1);
    std::fs::write(&index_path, "{oops").unwrap();
    let e = load_dataset(dir.path(), &cfg).unwrap_err().to_string();
    assert!(
        e.contains("index.json") && e.contains("not valid JSON"),
        "{e}"
    );
    // An index without a header (or of another format) is refused, not guessed at.
    std::fs::write(&index_path, r#"{"demos": [{"file": "demo_000.mcap"}]}"#).unwrap();
    let e = load_dataset(dir.path(), &cfg).unwrap_err().to_string();
    assert!(e.contains("index.json") && e.contains("\"format\""), "{e}");
    index.demos.clear();
    index.write(&index_path).unwrap();
    let e = load_dataset(dir.path(), &cfg).unwrap_err().to_string();
    assert!(e.contains("zero demonstrations"), "{e}");
}

#[test]
fn bad_parameters_are_named_errors() {
    let runs = read_runs(demos_dir()).unwrap();
    let bad = [
        (
            PreprocessConfig {
                t_points: 1,
                ..PreprocessConfig::default()
            },
            "t_points",
        ),
        (
            PreprocessConfig {
                filter: Filter::SavitzkyGolay {
                    window: 8,
                    polyorder: 3,
                },
                ..PreprocessConfig::default()
            },
            "filter",
        ),
        (
            PreprocessConfig {
                filter: Filter::MovingAverage { window: 100_001 },
                ..PreprocessConfig::default()
            },
            "window",
        ),
    ];
    for (cfg, name) in bad {
        let e = build_dataset(&runs, &cfg).unwrap_err().to_string();
        assert!(e.contains(name), "want {name} in: {e}");
    }
    let e = build_dataset(&[], &PreprocessConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("zero demonstrations"), "{e}");
    let ds = build_dataset(&runs[..1], &PreprocessConfig::default()).unwrap();
    let e = train(&ds, &TrainConfig::default(), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("--k"), "one run cannot be cross-validated: {e}");
    for (tc, name) in [
        (
            TrainConfig {
                ks: vec![],
                ..TrainConfig::default()
            },
            "ks",
        ),
        (
            TrainConfig {
                ks: vec![0, 1],
                ..TrainConfig::default()
            },
            "K = 0",
        ),
        (
            TrainConfig {
                n_folds: 1,
                ..TrainConfig::default()
            },
            "n_folds",
        ),
    ] {
        let e = train(&ds, &tc, &mut |_| {}).unwrap_err().to_string();
        assert!(e.contains(name), "want {name} in: {e}");
    }
}

#[test]
fn varied_runs_train_against_their_own_goal_on_the_base_map() {
    use control::demonstrator::variation::BASE_MAP_KEY;
    let cfg = PreprocessConfig::default();
    let base = Map::builtin("task1").unwrap();
    let runs = read_runs(demos_dir()).unwrap();
    // Run 1 as a varied demonstration would record it: its own goal, and the
    // base map in its metadata.
    let mut varied = runs.clone();
    let own = [6.3, 2.6];
    varied[1].1.map.goal = own;
    varied[1].1.goal = own;
    varied[1]
        .1
        .metadata
        .insert(BASE_MAP_KEY.into(), base.to_json());
    let ds = build_dataset(&varied, &cfg).unwrap();
    assert_eq!(ds.map, base);
    assert_eq!(ds.goal, base.goal);
    assert_eq!(map_digest(&ds.map), map_digest(&base));
    assert_eq!(ds.demos[0].goal, base.goal);
    assert_eq!(ds.demos[1].goal, own);
    for (demo, goal) in [(&ds.demos[0], base.goal), (&ds.demos[1], own)] {
        for i in 0..ds.t.len() {
            for (j, g) in goal.iter().enumerate() {
                assert!((demo.d_rg[(i, j)] + demo.x[(i, j)] - g).abs() < 1e-12);
            }
        }
    }
    // The other runs are unchanged by it.
    let plain = build_dataset(&runs, &cfg).unwrap();
    assert_eq!(plain.demos[0], ds.demos[0]);
    // Without the base map a different goal is another map.
    let mut other = runs.clone();
    other[1].1.map.goal = own;
    other[1].1.goal = own;
    let e = build_dataset(&other, &cfg).unwrap_err().to_string();
    assert!(e.contains("train one map at a time"), "{e}");
    // A base map that is another map, or not a map, is an error naming the run.
    let mut task2 = varied.clone();
    task2[1].1.metadata.insert(
        BASE_MAP_KEY.into(),
        Map::builtin("task2").unwrap().to_json(),
    );
    let e = build_dataset(&task2, &cfg).unwrap_err().to_string();
    assert!(
        e.contains("task2") && e.contains("one map at a time"),
        "{e}"
    );
    let mut broken = varied;
    broken[1].1.metadata.insert(BASE_MAP_KEY.into(), "{".into());
    let e = build_dataset(&broken, &cfg).unwrap_err().to_string();
    assert!(e.contains(BASE_MAP_KEY) && e.contains(&broken[1].0), "{e}");
}
