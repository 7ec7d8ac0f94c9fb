//! Evaluation: the generalisation suite's cases ([`cases`]), running them
//! ([`run`]), the paper's tracking experiment ([`tracking_experiment`]) and
//! `report.json` ([`report`]).

pub mod cases;
pub mod report;
pub mod run;
pub mod tracking_experiment;

pub use cases::{Case, RunSetup, SuiteConfig, run_seed, setup_run};
pub use run::{RecordTo, RunMetrics, RunResult, run_case, run_case_range, run_one};
