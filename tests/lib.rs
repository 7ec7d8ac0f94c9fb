//! Shared helpers for the end-to-end tests in `tests/tests/`: the `demo` and
//! `train` jobs with the binaries' defaults.

use std::path::Path;

use control::jobs::{JobError, demo, train};
use control::learn::policy_model::PolicyModel;

/// Records `n` demonstrations of the map `map` (a builtin name or a map
/// file) into `runs/demos` with the `demo` job in the paper's setup (seed 0,
/// one goal, one layout: `demo::Options::paper`; the end-to-end tests were
/// written against it).
pub fn record_demos(map: &str, n: u32, runs: &Path) -> Result<demo::Output, JobError> {
    let opts = demo::Options {
        n,
        ..demo::Options::paper(map, runs)
    };
    demo::run(&opts, &mut ())
}

/// Trains on `runs/demos` with the `train` job (K chosen by
/// cross-validation over `ks`) and writes `runs/model.json`.
pub fn train_model(runs: &Path, ks: Vec<usize>) -> Result<PolicyModel, JobError> {
    let opts = train::Options {
        ks,
        ..train::Options::new(runs)
    };
    Ok(train::run(&opts, &mut ())?.model)
}
