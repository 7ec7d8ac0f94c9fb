//! `demos/index.json`: the list of the demonstrations the `demo` job saved
//! (and of the runs it did not save, with why), written by
//! [`crate::jobs::demo`] and read by [`crate::learn::dataset::demo_files`],
//! so that training uses exactly the saved runs.
//!
//! ```json
//! {"format": "gmrnav-demos", "version": 2, "map": "task1", "goal": [4.5, 3.0],
//!  "seed": 0, "n": 10, "controller": "demonstrator",
//!  "demos": [{"file": "demo_000.mcap", "attempt": 0, "run_seed": …,
//!             "start": [x, y, θ], "outcome": "reached", "time_s": …,
//!             "path_length_m": …, "min_clearance_m": …,
//!             "final_goal_distance_m": …, "frames": …}, …],
//!  "failed": [{"attempt": 3, "run_seed": …, "start": [x, y, θ],
//!              "outcome": "timed_out", "detail": "timed_out after 60.0 s, …"}]}
//! ```
//!
//! A set recorded with `--vary-goal` / `--vary-obstacle`
//! ([`crate::demonstrator::variation`]) also has `"variation": {"goal_radius_m":
//! …, "obstacle_radius_m": …, "min_clearance_m": …}` and, per demonstration,
//! `"layout": {"variation_seed": …, "goal": [x, y], "obstacles": [{"box": …}, …]}`;
//! an unvaried set has neither, so its index is the same as before they existed.
//!
//! # Rules
//! - The header is checked like the other versioned files (the shared
//!   `Header` of `gmm_core::model_file`); unknown fields are rejected.
//! - Outcomes are snake_case, as in `report.json`: `reached`, `collided`,
//!   `timed_out`, and `planning_failed` for a run whose path could not be
//!   planned. Version 1 spelled the outcomes of failed runs in CamelCase
//!   (`TimedOut`); version 2 is the first with one spelling.

use std::path::Path;

use base::file::Header;
use serde::{Deserialize, Serialize};

use crate::demonstrator::variation::{DemoLayout, DemoVariation};
use crate::episode::Outcome;
use crate::error::{ControlError, Result};

/// The `format` tag of an index.
pub const FORMAT: &str = "gmrnav-demos";
/// The version this code writes and reads.
pub const VERSION: u32 = 2;

/// How an index's header is checked, and what a mismatch says.
const HEADER: Header<'static> = Header {
    format: FORMAT,
    version: VERSION,
    kind: "a demonstrations index",
    wrong_format_hint: "; re-record with `demo`, or delete index.json to use every .mcap",
    version_hint: "; re-record with `demo` of this build, or delete index.json to use every .mcap",
};

/// How a recorded run ended, as the index spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// Reached the goal without touching anything (the only saved outcome).
    Reached,
    /// Touched something.
    Collided,
    /// Neither reached the goal nor collided within the time limit.
    TimedOut,
    /// The demonstrator found no path from the start (blocked start, no gap).
    PlanningFailed,
}

impl RunOutcome {
    /// The outcome as the index spells it (`"timed_out"`).
    pub fn name(self) -> &'static str {
        match self {
            RunOutcome::Reached => "reached",
            RunOutcome::Collided => "collided",
            RunOutcome::TimedOut => "timed_out",
            RunOutcome::PlanningFailed => "planning_failed",
        }
    }
}

impl From<Outcome> for RunOutcome {
    fn from(o: Outcome) -> Self {
        match o {
            Outcome::Reached => RunOutcome::Reached,
            Outcome::Collided => RunOutcome::Collided,
            Outcome::TimedOut => RunOutcome::TimedOut,
        }
    }
}

/// A saved demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoEntry {
    /// The MCAP file, relative to the index's folder (`demo_000.mcap`).
    pub file: String,
    /// The run's attempt number k (its run seed is derived from it).
    pub attempt: u32,
    /// The seed of the start and of the world's noise.
    pub run_seed: u64,
    /// The start pose [x, y, θ] (m, m, rad).
    pub start: [f64; 3],
    /// How it ended (always [`RunOutcome::Reached`] for a saved run).
    pub outcome: RunOutcome,
    /// Duration (simulated s).
    pub time_s: f64,
    /// Distance driven (m).
    pub path_length_m: f64,
    /// Smallest clearance to obstacles over the run (m).
    pub min_clearance_m: f64,
    /// Distance to the goal at the end (m).
    pub final_goal_distance_m: f64,
    /// Frames recorded.
    pub frames: usize,
    /// The run's own goal and obstacles, when the set is varied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<DemoLayout>,
}

/// A run that was not saved, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailedRun {
    /// The run's attempt number.
    pub attempt: u32,
    /// Its run seed.
    pub run_seed: u64,
    /// Its start pose [x, y, θ].
    pub start: [f64; 3],
    /// How it ended.
    pub outcome: RunOutcome,
    /// What happened, for a reader (e.g. `"timed_out after 60.0 s, 0
    /// contacts, 1.234 m from the goal"`).
    pub detail: String,
}

/// The contents of `demos/index.json` (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoIndex {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// The map's name.
    pub map: String,
    /// The map's goal (m).
    pub goal: [f64; 2],
    /// The base seed of the runs.
    pub seed: u64,
    /// The number of demonstrations asked for.
    pub n: u32,
    /// The controller that drove them.
    pub controller: String,
    /// How each run's goal and obstacles were drawn, when the set is varied.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variation: Option<DemoVariation>,
    /// The saved demonstrations, in file order.
    pub demos: Vec<DemoEntry>,
    /// The runs not saved, in attempt order.
    pub failed: Vec<FailedRun>,
}

fn index_err(path: &Path, reason: impl Into<String>) -> ControlError {
    ControlError::Dataset {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

impl DemoIndex {
    /// An index of this format and version with no runs yet.
    pub fn new(map: &str, goal: [f64; 2], seed: u64, n: u32, controller: &str) -> Self {
        Self {
            format: FORMAT.to_string(),
            version: VERSION,
            map: map.to_string(),
            goal,
            seed,
            n,
            controller: controller.to_string(),
            variation: None,
            demos: Vec::new(),
            failed: Vec::new(),
        }
    }

    /// The index as pretty JSON with a final newline (what [`DemoIndex::write`] writes).
    pub fn to_json(&self) -> String {
        // Plain numbers, strings and arrays: serialising cannot fail.
        serde_json::to_string_pretty(self).expect("an index serialises") + "\n"
    }

    /// Parses an index; `source` (its path) is named in errors.
    ///
    /// # Errors
    /// [`ControlError::Dataset`] naming `source`: not JSON, another format
    /// or version, or a field missing, unknown or of the wrong type (e.g.
    /// an outcome spelled `"TimedOut"`).
    pub fn from_json(text: &str, source: &Path) -> Result<Self> {
        let doc: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| index_err(source, format!("not valid JSON (corrupt?): {e}")))?;
        HEADER
            .check(&doc)
            .map_err(|e| index_err(source, e.to_string()))?;
        serde_json::from_value(doc).map_err(|e| {
            index_err(
                source,
                format!("{e}; re-record with `demo`, or delete index.json to use every .mcap"),
            )
        })
    }

    /// Reads and parses `path`.
    ///
    /// # Errors
    /// [`ControlError::Dataset`] naming `path`: unreadable, or what
    /// [`DemoIndex::from_json`] rejects.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| index_err(path, format!("cannot read: {e}")))?;
        Self::from_json(&text, path)
    }

    /// Writes the index to `path`.
    ///
    /// # Errors
    /// [`ControlError::Dataset`] naming `path` when the write fails.
    pub fn write(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_json())
            .map_err(|e| index_err(path, format!("cannot write: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> DemoIndex {
        let mut index = DemoIndex::new("task1", [4.5, 3.0], 7, 1, "demonstrator");
        index.demos.push(DemoEntry {
            file: "demo_000.mcap".into(),
            attempt: 1,
            run_seed: 42,
            start: [0.5, 0.5, 0.1],
            outcome: RunOutcome::Reached,
            time_s: 12.5,
            path_length_m: 5.25,
            min_clearance_m: 0.3,
            final_goal_distance_m: 0.05,
            frames: 250,
            layout: None,
        });
        index.failed.push(FailedRun {
            attempt: 0,
            run_seed: 41,
            start: [0.4, 0.6, 0.0],
            outcome: Outcome::TimedOut.into(),
            detail: "timed_out after 60.0 s".into(),
        });
        index
    }

    fn reason(text: &str) -> String {
        DemoIndex::from_json(text, Path::new("demos/index.json"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn an_index_reads_back_as_written_with_snake_case_outcomes() {
        let index = sample();
        let text = index.to_json();
        assert!(text.contains("\"outcome\": \"reached\""), "{text}");
        assert!(text.contains("\"outcome\": \"timed_out\""), "{text}");
        assert!(!text.contains("TimedOut"), "{text}");
        let back = DemoIndex::from_json(&text, Path::new("index.json")).unwrap();
        assert_eq!(back, index);
        for (o, name) in [
            (RunOutcome::Reached, "reached"),
            (RunOutcome::Collided, "collided"),
            (RunOutcome::TimedOut, "timed_out"),
            (RunOutcome::PlanningFailed, "planning_failed"),
        ] {
            assert_eq!(o.name(), name);
            assert_eq!(serde_json::to_value(o).unwrap(), name);
        }
    }

    #[test]
    fn another_format_or_version_is_named() {
        let mut doc: serde_json::Value = serde_json::from_str(&sample().to_json()).unwrap();
        doc["format"] = "gmrnav-policy".into();
        let e = reason(&doc.to_string());
        assert!(
            e.contains("demos/index.json")
                && e.contains("\"gmrnav-policy\"")
                && e.contains("gmrnav-demos"),
            "{e}"
        );
        doc["format"] = FORMAT.into();
        doc["version"] = 1.into();
        let e = reason(&doc.to_string());
        assert!(
            e.contains("version 1 is not supported") && e.contains("re-record"),
            "{e}"
        );
        doc.as_object_mut().unwrap().remove("version");
        assert!(reason(&doc.to_string()).contains("\"version\""));
        let e = reason(r#"{"demos": [{"file": "demo_000.mcap"}]}"#);
        assert!(e.contains("no \"format\""), "{e}");
        assert!(reason("{oops").contains("not valid JSON"));
    }

    #[test]
    fn an_outcome_in_another_spelling_is_rejected() {
        let text = sample().to_json().replace("\"timed_out\"", "\"TimedOut\"");
        let e = reason(&text);
        assert!(
            e.contains("TimedOut") && e.contains("demos/index.json"),
            "{e}"
        );
        let text = sample().to_json().replace("\"reached\"", "\"Reached\"");
        assert!(reason(&text).contains("Reached"));
    }
}
