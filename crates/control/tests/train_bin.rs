//! The `train` binary: demo → train on a small run, the printed tables, the
//! model file, and the exit code 2 of bad input (previous model intact).

use std::path::Path;
use std::process::{Command, Output};

use control::learn::policy_model::PolicyModel;

fn train(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_train"))
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn record(out: &Path, n: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_demo"))
        .args(["--map", "task1", "--n", n, "--seed", "3", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "demo failed: {}", text(&o));
}

#[test]
fn train_writes_the_model_and_prints_the_selection_tables() {
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("runs");
    record(&runs, "3");
    let runs_s = runs.to_str().unwrap();
    let o = train(&["--runs", runs_s, "--ks", "1..=3", "--t-points", "60"]);
    let out = text(&o);
    assert!(o.status.success(), "{out}");
    for v in ["x (2 dims", "theta (1 dims", "d_ro (2 dims", "d_rg (2 dims"] {
        assert!(out.contains(v), "{v} missing in:\n{out}");
    }
    assert!(
        out.contains("cv loglik/sample") && out.contains("BIC"),
        "{out}"
    );
    assert!(
        out.contains("state (5 inputs"),
        "state table missing in:\n{out}"
    );
    assert_eq!(
        out.matches("  * ").count(),
        5,
        "one chosen K per table (4 variables and the state model):\n{out}"
    );
    let model = PolicyModel::load(&runs.join("model.json")).unwrap();
    assert_eq!(model.n_demos, 3);
    assert_eq!(model.t_points, 60);
    assert_eq!(model.map_name, "task1");
    assert_eq!(model.train.n_folds, 3);
    for v in &model.variables {
        assert_eq!(v.selection.len(), 3);
        assert!(out.contains(&format!("K = {}", v.chosen_k)));
    }
    let state = model.state.as_ref().expect("train fits the state model");
    assert_eq!(state.selection.len(), 3);

    // --k forces K, --out elsewhere.
    let other = dir.path().join("forced.json");
    let o = train(&[
        "--runs",
        runs_s,
        "--k",
        "2",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let forced = PolicyModel::load(&other).unwrap();
    assert!(
        forced
            .variables
            .iter()
            .all(|v| v.chosen_k == 2 && v.forced_k)
    );
    assert!(text(&o).contains("(forced)"));

    // A corrupt demonstration: exit 2, the file named, the old model intact.
    let before = std::fs::read(runs.join("model.json")).unwrap();
    let f = runs.join("demos/demo_001.mcap");
    let bytes = std::fs::read(&f).unwrap();
    std::fs::write(&f, &bytes[..bytes.len() / 3]).unwrap();
    let o = train(&["--runs", runs_s, "--ks", "1..=2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("demo_001.mcap"), "{}", text(&o));
    assert_eq!(std::fs::read(runs.join("model.json")).unwrap(), before);
}

#[test]
fn bad_input_exits_with_code_2_and_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope");
    let o = train(&["--runs", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("no such folder"), "{}", text(&o));

    std::fs::create_dir_all(dir.path().join("empty/demos")).unwrap();
    let o = train(&["--runs", dir.path().join("empty").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("zero demonstrations"), "{}", text(&o));

    for bad in [
        ["--ks", "0..=3"],
        ["--ks", "abc"],
        ["--folds", "1"],
        ["--t-points", "1"],
        ["--filter-window", "8"],
    ] {
        let o = train(&[&["--runs", dir.path().to_str().unwrap()][..], &bad[..]].concat());
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o));
        assert!(text(&o).contains("error"), "{bad:?}: {}", text(&o));
    }
    let o = train(&["--help"]);
    assert!(o.status.success());
    assert!(text(&o).contains("--runs") && text(&o).contains("--ks"));
    // Both helps open with what the binary does, not the crate's description.
    for o in [o, train(&["-h"])] {
        assert!(
            text(&o).starts_with("Fit the GMR policy model from recorded demonstrations"),
            "{}",
            text(&o)
        );
    }
}
