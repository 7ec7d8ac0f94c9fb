//! The model file: round trip with metadata, and every kind of broken
//! file gives an error that names the problem.

mod em_support;

use gmm_core::em::GmmParams;
use gmm_core::model_file::ModelFile;
use gmm_core::{GaussianMixture, GmmError};
use serde_json::{Value, json};

fn model() -> GaussianMixture {
    GmmParams::new(2)
        .fit(&em_support::blobs(60, 3, 2, 1))
        .unwrap()
        .into_model()
}

fn reason(r: gmm_core::error::Result<GaussianMixture>) -> String {
    match r {
        Err(GmmError::ModelFile { reason, .. }) => reason,
        other => panic!("expected a ModelFile error, got {other:?}"),
    }
}

fn edited(f: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(&model().to_json()).unwrap();
    f(&mut v);
    v.to_string()
}

#[test]
fn metadata_round_trips_and_the_file_is_tagged() {
    let mf = ModelFile {
        model: model(),
        metadata: json!({"variables": ["t", "x", "y"], "runs": 5}),
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.json");
    mf.save(&path).unwrap();
    // Atomic save leaves no temporary file behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let back = ModelFile::load(&path).unwrap();
    assert_eq!(back.metadata, mf.metadata);
    assert_eq!(back.model.to_json(), mf.model.to_json());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["format"], "gmrnav-gmm");
    assert_eq!(v["version"], 1);
}

#[test]
fn broken_files_name_the_problem() {
    let good = model().to_json();
    let truncated = &good[..good.len() / 2];
    assert!(reason(GaussianMixture::from_json(truncated, "t.json")).contains("not valid JSON"));
    assert!(reason(GaussianMixture::from_json("[1, 2]", "x")).contains("object"));
    let cases: Vec<(String, &str)> = vec![
        (
            edited(|v| v["format"] = json!("something-else")),
            "not a gmrnav GMM file",
        ),
        (
            edited(|v| {
                v.as_object_mut().unwrap().remove("format");
            }),
            "no \"format\"",
        ),
        (
            edited(|v| v["version"] = json!(2)),
            "version 2 is not supported",
        ),
        (
            edited(|v| v["weights"] = json!([1.0])),
            "\"weights\" has 1 entries",
        ),
        (edited(|v| v["weights"] = json!([0.7, 0.7])), "sum to"),
        (
            edited(|v| v["means"][1] = json!([0.0, 0.0])),
            "means[1] has 2 values",
        ),
        (
            edited(|v| v["covariances"][0][1] = json!([0.0])),
            "covariances[0] is not 3x3",
        ),
        (
            edited(|v| {
                v["covariances"][1] = json!([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            }),
            "not positive definite",
        ),
        (
            edited(|v| v["covariance_type"] = json!("spherical")),
            "unknown variant",
        ),
        (edited(|v| v["extra"] = json!(1)), "unknown field"),
        (edited(|v| v["means"][0][0] = json!(null)), "invalid type"),
    ];
    for (text, want) in cases {
        let r = reason(GaussianMixture::from_json(&text, "m.json"));
        assert!(r.contains(want), "expected {want:?} in {r:?}");
    }
    let e = GaussianMixture::load(std::path::Path::new("/nonexistent/m.json")).unwrap_err();
    assert!(
        e.to_string().contains("/nonexistent/m.json") && e.to_string().contains("cannot read"),
        "{e}"
    );
}
