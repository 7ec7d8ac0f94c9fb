//! Replays every committed fuzz corpus (`fuzz/corpus/<target>/`) through the
//! same target bodies the AFL++ binaries run (`fuzz/src/lib.rs`, included
//! below), so a crash the fuzzer found, once fixed, stays fixed, and CI
//! needs no AFL++. It replays; it does not fuzz (see fuzz/README.md).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

#[path = "../../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod harness;

fn corpus_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus")
}

/// Runs every file of `fuzz/corpus/<name>/` through the target `name` and
/// fails with the list of files that panicked.
fn replay(name: &str) {
    let target = harness::TARGETS
        .iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no fuzz target named {name}"));
    let dir = corpus_root().join(name);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}; commit the target's corpus", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} holds no corpus file", dir.display());
    let mut panicked = Vec::new();
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        if catch_unwind(AssertUnwindSafe(|| (target.run)(&bytes))).is_err() {
            panicked.push(f.display().to_string());
        }
    }
    assert!(
        panicked.is_empty(),
        "{name}: {} of {} corpus files panicked: {panicked:?}",
        panicked.len(),
        files.len()
    );
}

#[test]
fn every_corpus_folder_is_a_target_and_every_target_has_one() {
    let mut dirs: Vec<String> = std::fs::read_dir(corpus_root())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    dirs.sort();
    let mut names: Vec<String> = harness::TARGETS
        .iter()
        .map(|t| t.name.to_string())
        .collect();
    names.sort();
    assert_eq!(dirs, names);
}

#[test]
fn map_json_corpus_replays() {
    replay("map_json");
}

#[test]
fn gmm_model_corpus_replays() {
    replay("gmm_model");
}

#[test]
fn policy_model_corpus_replays() {
    replay("policy_model");
}

#[test]
fn demo_index_corpus_replays() {
    replay("demo_index");
}

#[test]
fn mcap_run_corpus_replays() {
    replay("mcap_run");
}

#[test]
fn py_arrays_corpus_replays() {
    replay("py_arrays");
}

/// A corpus file's text (a crash reproducer kept under its `crash-` name).
fn corpus_text(target: &str, file: &str) -> String {
    let path = corpus_root().join(target).join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Found by `policy_model`: a bundle whose `mean_duration_s` is 2e12 loaded,
/// and building the tracking policy then asked for a 3.8 PB allocation for
/// its reference curve (an abort, not an error).
#[test]
fn policy_bundle_with_huge_mean_duration_is_refused() {
    use control::learn::policy_model::PolicyModel;
    let text = corpus_text("policy_model", "crash-huge_mean_duration.json");
    let e = PolicyModel::from_json(&text, "m.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mean_duration_s") && e.contains("m.json") && e.contains("train"),
        "{e}"
    );
    // The same bundle with a duration of an ordinary run still loads.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["mean_duration_s"] = serde_json::json!(20.5);
    PolicyModel::from_json(&v.to_string(), "m.json").unwrap();
}
