//! `report.json` of the `track` binary: per case and per controller, the
//! statistics of its runs, and the paper's tracking experiment. Every field
//! is documented in the root README ("report.json fields").
//!
//! Means are over runs; a mean that has no run to average (e.g. the path
//! length of successful runs when none succeeded) is `null`, never NaN.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::episode::Outcome;
use crate::error::{ControlError, Result};
use crate::eval::cases::CaseParams;
use crate::eval::tracking_experiment::TrackingMetrics;
use crate::eval::{Case, RunMetrics, RunResult, SuiteConfig};

/// Format tag of `report.json`.
pub const FORMAT: &str = "gmrnav-track-report";
/// Version of `report.json`.
pub const VERSION: u32 = 1;

/// Statistics of one controller on one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerStats {
    /// The controller ("paper", "demonstrator").
    pub controller: String,
    /// Number of runs.
    pub runs: usize,
    /// Runs that succeeded.
    pub successes: usize,
    /// successes / runs.
    pub success_rate: f64,
    /// The 95 % Wilson interval [lo, hi] of `success_rate` ([`wilson_ci95`]).
    pub success_ci95: [f64; 2],
    /// Runs with at least one contact.
    pub collisions: usize,
    /// Contacts over all runs.
    pub contacts: u64,
    /// Runs that neither reached the goal nor collided within the time limit.
    pub timeouts: usize,
    /// Runs the controller refused (no path / blocked start).
    pub refused: usize,
    /// Mean over runs of the run's minimum surface clearance (m).
    pub min_clearance_m: Option<f64>,
    /// The smallest clearance of any run (m).
    pub worst_clearance_m: Option<f64>,
    /// Mean path length of the successful runs (m).
    pub path_length_m: Option<f64>,
    /// Mean duration of the successful runs (s).
    pub time_s: Option<f64>,
    /// Mean distance from the goal at the end, over all runs (m).
    pub final_goal_distance_m: Option<f64>,
}

/// The 95 % Wilson score interval of `successes` out of `runs` (docs/method.md §11
/// "Reporting"): (p̂ + z²/2n ± z·√(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n) with
/// z = 1.96. Unlike p̂ ± z·√(p̂(1−p̂)/n) it stays inside [0, 1] and is not
/// empty at p̂ = 0 or 1. No runs: [0, 1] (nothing is known).
pub fn wilson_ci95(successes: usize, runs: usize) -> [f64; 2] {
    if runs == 0 {
        return [0.0, 1.0];
    }
    const Z: f64 = 1.96;
    let n = runs as f64;
    let p = successes.min(runs) as f64 / n;
    let z2 = Z * Z;
    let centre = p + z2 / (2.0 * n);
    let half = Z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    let d = 1.0 + z2 / n;
    [
        ((centre - half) / d).clamp(0.0, 1.0),
        ((centre + half) / d).clamp(0.0, 1.0),
    ]
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in xs {
        s += x;
        n += 1;
    }
    (n > 0).then(|| s / n as f64).filter(|m| m.is_finite())
}

impl ControllerStats {
    /// Aggregates the runs of one controller.
    pub fn from_runs(controller: &str, runs: &[RunResult]) -> Self {
        let entries: Vec<RunEntry> = runs.iter().map(RunEntry::from_run).collect();
        Self::from_entries(controller, &entries)
    }

    /// Aggregates the report entries of one controller's runs: the same
    /// statistics as [`ControllerStats::from_runs`] of the runs they came
    /// from (an entry keeps everything the statistics read), for runs that
    /// came back from other processes as entries.
    pub fn from_entries(controller: &str, runs: &[RunEntry]) -> Self {
        let ran: Vec<&RunEntry> = runs.iter().filter(|r| r.outcome().is_some()).collect();
        let ok: Vec<&RunEntry> = runs.iter().filter(|r| r.metrics.success).collect();
        let successes = ok.len();
        Self {
            controller: controller.to_string(),
            runs: runs.len(),
            successes,
            success_rate: if runs.is_empty() {
                0.0
            } else {
                successes as f64 / runs.len() as f64
            },
            success_ci95: wilson_ci95(successes, runs.len()),
            collisions: runs.iter().filter(|r| r.metrics.collisions > 0).count(),
            contacts: runs.iter().map(|r| r.metrics.collisions).sum(),
            timeouts: runs
                .iter()
                .filter(|r| r.outcome() == Some(Outcome::TimedOut))
                .count(),
            refused: runs.len() - ran.len(),
            min_clearance_m: mean(ran.iter().map(|r| r.metrics.min_clearance_m)),
            worst_clearance_m: ran
                .iter()
                .map(|r| r.metrics.min_clearance_m)
                .filter(|c| c.is_finite())
                .reduce(f64::min),
            path_length_m: mean(ok.iter().map(|r| r.metrics.path_length_m)),
            time_s: mean(ok.iter().map(|r| r.metrics.time_s)),
            final_goal_distance_m: mean(ran.iter().map(|r| r.metrics.final_goal_distance_m)),
        }
    }
}

/// One run in the report (no trajectories: those are in the MCAP files).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    /// Run index.
    pub run: usize,
    /// The run's seed.
    pub seed: u64,
    /// Start [x, y, θ].
    pub start: [f64; 3],
    /// The goal of the run's map.
    pub goal: [f64; 2],
    /// "reached", "collided", "timed_out" or "refused".
    pub outcome: String,
    /// What the run measured (flattened: `success`, `collisions`,
    /// `min_clearance_m`, `path_length_m`, `time_s`, `final_goal_distance_m`).
    #[serde(flatten)]
    pub metrics: RunMetrics,
    /// MCAP file, relative to the track folder.
    pub file: Option<String>,
    /// Why the run was refused.
    pub error: Option<String>,
}

impl RunEntry {
    /// The entry of one run.
    pub fn from_run(r: &RunResult) -> Self {
        let s = r.setup.start;
        Self {
            run: r.setup.index,
            seed: r.setup.seed,
            start: [s.x, s.y, s.theta],
            goal: r.setup.map.goal,
            outcome: outcome_name(r).to_string(),
            metrics: r.metrics,
            file: r.file.clone(),
            error: r.error.clone(),
        }
    }

    /// The run's outcome ([`outcome_name`] read back); `None` for a
    /// refused run, and for a word that is none of the four (an entry
    /// not written by [`RunEntry::from_run`]).
    pub fn outcome(&self) -> Option<Outcome> {
        match self.outcome.as_str() {
            "reached" => Some(Outcome::Reached),
            "collided" => Some(Outcome::Collided),
            "timed_out" => Some(Outcome::TimedOut),
            _ => None,
        }
    }
}

/// The outcome of a run as a word.
pub fn outcome_name(r: &RunResult) -> &'static str {
    match r.outcome {
        Some(Outcome::Reached) => "reached",
        Some(Outcome::Collided) => "collided",
        Some(Outcome::TimedOut) => "timed_out",
        None => "refused",
    }
}

/// One controller on one case: its statistics and its runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerReport {
    /// The statistics.
    #[serde(flatten)]
    pub stats: ControllerStats,
    /// Every run, in run order.
    pub run_list: Vec<RunEntry>,
}

/// One case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseReport {
    /// The case's name.
    pub case: Case,
    /// What it changes.
    pub description: String,
    /// One entry per controller, the policy first.
    pub controllers: Vec<ControllerReport>,
}

impl CaseReport {
    /// The report of `case` from each controller's runs.
    pub fn new(case: Case, cfg: &SuiteConfig, per_controller: &[(String, Vec<RunResult>)]) -> Self {
        let entries: Vec<(String, Vec<RunEntry>)> = per_controller
            .iter()
            .map(|(name, runs)| (name.clone(), runs.iter().map(RunEntry::from_run).collect()))
            .collect();
        Self::from_entries(case, cfg, &entries)
    }

    /// The report of `case` from each controller's run entries, in run
    /// order: what [`CaseReport::new`] gives for the runs they came from.
    pub fn from_entries(
        case: Case,
        cfg: &SuiteConfig,
        per_controller: &[(String, Vec<RunEntry>)],
    ) -> Self {
        Self {
            case,
            description: case.description(cfg),
            controllers: per_controller
                .iter()
                .map(|(name, runs)| ControllerReport {
                    stats: ControllerStats::from_entries(name, runs),
                    run_list: runs.clone(),
                })
                .collect(),
        }
    }

    /// The statistics of `controller`, if it ran.
    pub fn stats(&self, controller: &str) -> Option<&ControllerStats> {
        self.controllers
            .iter()
            .map(|c| &c.stats)
            .find(|s| s.controller == controller)
    }
}

/// `report.json`'s `suite` section: the suite's parameters (seed, runs,
/// noise, slip, limits, …) and every case's own ones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SuiteSection {
    /// The suite's parameters.
    #[serde(flatten)]
    pub config: SuiteConfig,
    /// Each case's parameters (radii), whether it ran or not.
    pub cases: Vec<CaseParams>,
}

impl SuiteSection {
    /// The section of `config`.
    pub fn new(config: SuiteConfig) -> Self {
        Self {
            cases: config.case_params(),
            config,
        }
    }
}

/// The whole `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// "gmrnav-track-report".
    pub format: &'static str,
    /// 1.
    pub version: u32,
    /// The map's name.
    pub map: String,
    /// The model file used.
    pub model: String,
    /// Whether the whole suite ran (`--eval`) or only the in-region case.
    pub eval: bool,
    /// The suite's parameters (seed, runs, noise, slip, limits, the cases' radii).
    pub suite: SuiteSection,
    /// The cases.
    pub cases: Vec<CaseReport>,
    /// The paper's tracking experiment, per controller.
    pub tracking: Vec<TrackingMetrics>,
}

impl Report {
    /// The case `case`, if it ran.
    pub fn case(&self, case: Case) -> Option<&CaseReport> {
        self.cases.iter().find(|c| c.case == case)
    }

    /// Pretty JSON (no NaN or infinity can occur: every float is finite or `null`).
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map(|s| s + "\n")
            .map_err(|e| ControlError::InvalidArgument {
                name: "report",
                reason: format!("cannot serialise: {e}"),
            })
    }

    /// Writes the report to `path` atomically (a crash never leaves half a report).
    pub fn write(&self, path: &Path) -> Result<()> {
        Ok(base::file::write_atomic(path, self.to_json()?.as_bytes())?)
    }

    /// The console summary: one row per case and controller, then the tracking experiment.
    pub fn table(&self) -> String {
        let f =
            |x: Option<f64>, p: usize| x.map_or_else(|| "-".to_string(), |v| format!("{v:.p$}"));
        let mut s = String::new();
        s.push_str(&format!(
            "{:<20} {:<18} {:>5} {:>8} {:>15} {:>6} {:>6} {:>7} {:>10} {:>8} {:>7}\n",
            "case",
            "controller",
            "runs",
            "success",
            "95 % CI",
            "coll.",
            "t-out",
            "refused",
            "clear. m",
            "path m",
            "time s"
        ));
        for c in &self.cases {
            for r in &c.controllers {
                let st = &r.stats;
                s.push_str(&format!(
                    "{:<20} {:<18} {:>5} {:>7.1}% {:>15} {:>6} {:>6} {:>7} {:>10} {:>8} {:>7}\n",
                    c.case.name(),
                    st.controller,
                    st.runs,
                    100.0 * st.success_rate,
                    format!(
                        "[{:.1}, {:.1}]",
                        100.0 * st.success_ci95[0],
                        100.0 * st.success_ci95[1]
                    ),
                    st.collisions,
                    st.timeouts,
                    st.refused,
                    f(st.min_clearance_m, 3),
                    f(st.path_length_m, 2),
                    f(st.time_s, 1),
                ));
            }
        }
        if !self.tracking.is_empty() {
            s.push_str(&format!(
                "\ntracking experiment, the model's own (the policy following its GMR mean from x̂(0); corr. of v, ω with the mean's own profile):\n{:<13} {:>11} {:>15} {:>17} {:>15}   from demo start: {:>11} {:>15}\n",
                "controller", "path RMSE m", "banded 10 %", "same clock", "unbanded DTW", "path RMSE m", "banded 10 %"
            ));
            let pair = |a: Option<f64>, b: Option<f64>| format!("{}/{}", f(a, 3), f(b, 3));
            for t in self
                .tracking
                .iter()
                .filter(|t| t.model_path_rmse_m.is_some())
            {
                s.push_str(&format!(
                    "{:<13} {:>11} {:>15} {:>17} {:>15}                    {:>11} {:>15}\n",
                    t.controller,
                    f(t.model_path_rmse_m, 4),
                    pair(t.model_banded_corr_v, t.model_banded_corr_omega),
                    pair(t.model_same_clock_corr_v, t.model_same_clock_corr_omega),
                    pair(t.model_corr_v, t.model_corr_omega),
                    f(t.model_from_demo_start_path_rmse_m, 4),
                    pair(
                        t.model_from_demo_start_banded_corr_v,
                        t.model_from_demo_start_banded_corr_omega
                    ),
                ));
            }
            s.push_str(&format!(
                "\nreplay check (following {}'s own rows: a check of the controller, not of the model):\n{:<13} {:>11} {:>11} {:>8} {:>10} {:>15} {:>15} {:>15}\n",
                self.tracking[0].demo,
                "controller",
                "path RMSE m",
                "vs demo m",
                "dtw_v",
                "dtw_omega",
                "unbanded DTW",
                "banded 10 %",
                "same clock"
            ));
            for t in &self.tracking {
                s.push_str(&format!(
                    "{:<13} {:>11.4} {:>11.4} {:>8.4} {:>10.4} {:>15} {:>15} {:>15}\n",
                    t.controller,
                    t.path_rmse_m,
                    t.demo_path_rmse_m,
                    t.dtw_v,
                    t.dtw_omega,
                    pair(t.corr_v, t.corr_omega),
                    pair(t.banded_corr_v, t.banded_corr_omega),
                    pair(t.same_clock_corr_v, t.same_clock_corr_omega),
                ));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::{RunEntry, wilson_ci95};
    use crate::episode::Outcome;
    use crate::eval::RunMetrics;

    /// An entry read back from its JSON is the entry (what
    /// `gmrnav.scale` relies on to assemble a report from batches that
    /// ran in other processes), and its outcome word reads back.
    #[test]
    fn run_entry_round_trips_through_json() {
        for (word, outcome) in [
            ("reached", Some(Outcome::Reached)),
            ("collided", Some(Outcome::Collided)),
            ("timed_out", Some(Outcome::TimedOut)),
            ("refused", None),
        ] {
            let e = RunEntry {
                run: 7,
                seed: u64::MAX - 3,
                start: [0.1, 0.2 + f64::EPSILON, -3.0],
                goal: [4.0, 1.0 / 3.0],
                outcome: word.into(),
                metrics: RunMetrics {
                    success: outcome == Some(Outcome::Reached),
                    collisions: 2,
                    min_clearance_m: 0.123_456_789_012_345_67,
                    path_length_m: 5.5,
                    time_s: 17.25,
                    final_goal_distance_m: 1e-300,
                },
                file: None,
                error: (word == "refused").then(|| "no path".to_string()),
            };
            let back: RunEntry =
                serde_json::from_str(&serde_json::to_string(&e).expect("serialises"))
                    .expect("reads back");
            assert_eq!(back, e);
            assert_eq!(back.outcome(), outcome);
        }
    }

    fn close(a: [f64; 2], b: [f64; 2]) {
        assert!(
            (a[0] - b[0]).abs() < 5e-5 && (a[1] - b[1]).abs() < 5e-5,
            "{a:?} vs {b:?}"
        );
    }

    /// Hand-computed from the formula with z = 1.96.
    #[test]
    fn wilson_matches_hand_computed_values() {
        // 47/50: p̂ = 0.94, centre 0.978416/1.076832, half 0.0726156/1.076832.
        close(wilson_ci95(47, 50), [0.8378, 0.9794]);
        // 50/50: [n/(n + z²), 1].
        close(wilson_ci95(50, 50), [0.92865, 1.0]);
        // 0/50: [0, z²/(n + z²)].
        close(wilson_ci95(0, 50), [0.0, 0.07135]);
        // 190/200 = 95 %.
        close(wilson_ci95(190, 200), [0.91040, 0.97262]);
        // 200/200: the ≥ 98 % targets need about this many runs to be told apart.
        close(wilson_ci95(200, 200), [0.98115, 1.0]);
        assert_eq!(wilson_ci95(0, 0), [0.0, 1.0]);
    }
}
