//! demo → train → `track --policy tpgmm` and `--policy tpgmm-map` on task1
//! with small n, through the library entry points the binaries use: the
//! report names each TP-GMM policy (the map-aware one as such), records its
//! runs, and a model trained without the sections is bad input naming
//! `--policy`.

use control::eval::Case;
use control::jobs::track::{Options, run};
use control::jobs::{JobError, train};
use control::policy::kind::{PolicyKind, PolicySelection};
use gmrnav_tests::record_demos;

#[test]
fn track_runs_the_tpgmm_policies_through_the_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("task1");
    record_demos("task1", 6, &runs).unwrap();
    // K forced: the cross-validation sweep is the paper model's and is
    // tested elsewhere; the TP-GMMs take the x variable's K.
    let trained = train::run(
        &train::Options {
            k: Some(5),
            state: false,
            ..train::Options::new(&runs)
        },
        &mut (),
    )
    .unwrap();
    assert!(trained.tables.iter().any(|t| t.starts_with("tpgmm (")));
    assert!(trained.tables.iter().any(|t| t.starts_with("tpgmm-map (")));
    let model = runs.join("model.json");

    for (kind, n) in [(PolicyKind::TpGmm, 4), (PolicyKind::TpGmmMap, 4)] {
        let out = run(
            &Options {
                n: Some(n),
                figures: false,
                noise: false,
                policy: PolicySelection::One(kind),
                out: Some(dir.path().join(kind.name())),
                ..Options::new(&model, "task1")
            },
            &mut (),
        )
        .unwrap();
        let case = out.report.case(Case::InRegion).unwrap();
        let stats = case.stats(kind.name()).unwrap();
        eprintln!(
            "{} in_region, {n} noise-free runs: {:.0} %, {} collisions",
            kind.name(),
            100.0 * stats.success_rate,
            stats.collisions
        );
        assert_eq!(stats.runs, n);
        assert!(case.stats("demonstrator").is_some());
        let text = std::fs::read_to_string(&out.report_path).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let ctrls = v["cases"][0]["controllers"].as_array().unwrap();
        assert_eq!(ctrls[0]["controller"], kind.name());
        for k in 0..n {
            let f = out
                .out_dir
                .join(format!("in_region/{}_{k:03}.mcap", kind.name()));
            assert!(f.exists(), "{}", f.display());
        }
        // The map-aware variant, with its obstacle frame, drives around
        // the box: measured 4/4 here, 10/10 noise-free on 20 varied
        // demonstrations (docs/method.md §18).
        if kind == PolicyKind::TpGmmMap {
            assert_eq!(stats.collisions, 0, "{stats:?}");
            assert!(stats.success_rate >= 0.75, "{stats:?}");
        }
    }

    // Without the sections: bad input (exit 2) naming --policy, before any run.
    train::run(
        &train::Options {
            k: Some(5),
            state: false,
            tpgmm: false,
            ..train::Options::new(&runs)
        },
        &mut (),
    )
    .unwrap();
    let e = run(
        &Options {
            n: Some(1),
            figures: false,
            policy: PolicySelection::One(PolicyKind::TpGmm),
            out: Some(dir.path().join("none")),
            ..Options::new(&model, "task1")
        },
        &mut (),
    );
    match e {
        Err(JobError::BadInput(m)) => assert!(m.contains("--policy"), "{m}"),
        Err(e) => panic!("expected bad input, got {e}"),
        Ok(_) => panic!("expected bad input, got success"),
    }
}
