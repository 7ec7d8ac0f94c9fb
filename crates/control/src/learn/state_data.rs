//! The time-free state policy's training rows and fit
//! ([`crate::policy::state`] has the features and the controller).
//!
//! - **Rows**: every recorded frame of every demonstration (or every
//!   `subsample`-th), after the still head and tail are trimmed exactly as
//!   for the time-indexed dataset ([`moving_frames`]): the features of the
//!   frame (goal distance and bearing from the recorded odometry pose and the
//!   run's own goal, the scan's sector minima) followed by the command the
//!   demonstrator gave at that frame, (v, ω). No filtering and no
//!   resampling: there is no time axis to align, and the commands are what
//!   the policy must reproduce, unsmoothed.
//! - **Fit**: one full-covariance GMM on [features, v, ω], K chosen by the
//!   same cross-validation over whole demonstrations as the time-indexed
//!   fits ([`fit_data`]), EM started from K equal bins of the goal distance
//!   (column 0): distance orders the motion as time did.
//! - **File**: the fitted [`StateModel`] is the optional `state` section of
//!   the policy bundle ([`crate::learn::policy_model`]).

use gmm_core::GaussianMixture;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use sim2d::read::RecordedRun;

use crate::error::{ControlError, Result};
use crate::learn::dataset::{PreprocessConfig, moving_frames};
use crate::learn::policy_model::SelectionEntry;
use crate::learn::training::{TrainConfig, fit_data};
use crate::perception::{Perception, PerceptionConfig};
use crate::policy::state::{GOAL_FEATURES, SIDE_FEATURES, features_into, half_fov, side_minima};

/// How the rows are made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateDataConfig {
    /// Scan sectors S (default 3; see [`crate::policy::state`] for why).
    pub n_sectors: usize,
    /// Keep every `subsample`-th moving frame (default 1: all).
    pub subsample: usize,
    /// Sector ranges are capped at this distance (m; see
    /// [`crate::policy::state`]).
    pub range_cap_m: f64,
    /// Two more inputs: the nearest remembered return right and left of the
    /// fan ([`crate::policy::state::side_minima`]; `train
    /// --state-side-memory`). Off by default: measured in docs/method.md
    /// §21, they remove task2's corner collisions but make task1's runs
    /// stall at the box's face. A model file without the field is off, and
    /// off is not written, so models without them are byte-identical to
    /// those from before the field.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub side_memory: bool,
}

impl Default for StateDataConfig {
    fn default() -> Self {
        Self {
            n_sectors: 3,
            subsample: 1,
            range_cap_m: 1.5,
            side_memory: false,
        }
    }
}

impl StateDataConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: String| Err(ControlError::InvalidArgument { name, reason });
        if !(1..=16).contains(&self.n_sectors) {
            return bad(
                "StateDataConfig.n_sectors",
                format!(
                    "is {}; use 1 to 16 scan sectors (default 3)",
                    self.n_sectors
                ),
            );
        }
        if !(self.range_cap_m.is_finite() && self.range_cap_m > 0.0) {
            return bad(
                "StateDataConfig.range_cap_m",
                format!(
                    "is {}; must be finite and > 0 m (default 1.5)",
                    self.range_cap_m
                ),
            );
        }
        if self.subsample == 0 {
            return bad(
                "StateDataConfig.subsample",
                "is 0; use 1 to keep every frame".into(),
            );
        }
        Ok(())
    }

    /// Number of input columns, 2 + S (+ 2 with `side_memory`).
    pub fn n_inputs(&self) -> usize {
        GOAL_FEATURES + self.n_sectors + if self.side_memory { SIDE_FEATURES } else { 0 }
    }

    /// The names of the columns: the inputs, then `v_mps`, `omega_radps`.
    pub fn column_names(&self) -> Vec<String> {
        let mut names = vec!["goal_distance_m".to_string(), "goal_bearing_rad".into()];
        names.extend((0..self.n_sectors).map(|j| format!("sector_{j}_min_range_m")));
        if self.side_memory {
            names.extend([
                "side_right_min_range_m".to_string(),
                "side_left_min_range_m".into(),
            ]);
        }
        names.extend(["v_mps".to_string(), "omega_radps".into()]);
        names
    }
}

/// The rows of the state model: N×(2 + S + 2), grouped by demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct StateDataset {
    /// The rows [features, v, ω], run by run.
    pub data: DMatrix<f64>,
    /// The demonstration index of every row.
    pub groups: Vec<usize>,
    /// Number of demonstrations.
    pub n_demos: usize,
    /// How the rows were made.
    pub config: StateDataConfig,
}

fn data_err(source: &str, reason: String) -> ControlError {
    ControlError::Dataset {
        path: source.into(),
        reason,
    }
}

/// The rows of `runs` (module docs); `pre` gives the trimming.
///
/// # Errors
/// A bad `cfg`, zero runs, a run whose scans or commands are not one per
/// frame, a run the trimming rejects (each naming the file).
pub fn build_state_dataset(
    runs: &[(String, RecordedRun)],
    pre: &PreprocessConfig,
    cfg: &StateDataConfig,
) -> Result<StateDataset> {
    cfg.validate()?;
    if runs.is_empty() {
        return Err(data_err(
            "<runs>",
            "zero demonstrations; record some with `demo --n 10`".into(),
        ));
    }
    let width = cfg.n_inputs() + 2;
    let mut values = Vec::new();
    let mut groups = Vec::new();
    let mut row = vec![0.0; width];
    for (g, (src, run)) in runs.iter().enumerate() {
        let n = run.len();
        for (what, len) in [
            ("odometry", run.odom.len()),
            ("scans", run.scans.len()),
            ("commands", run.cmd.len()),
        ] {
            if len != n {
                return Err(data_err(
                    src,
                    format!(
                        "has {n} frames but {len} {what}; the recording is inconsistent, re-record it"
                    ),
                ));
            }
        }
        let keep = moving_frames(src, run, pre)?;
        let n_fan = GOAL_FEATURES + cfg.n_sectors;
        // The side features' memory, replayed over every frame from the
        // first (the still head too: the robot saw the walls from there).
        let mut memory = if cfg.side_memory {
            Some(Perception::new(PerceptionConfig::default())?)
        } else {
            None
        };
        let offset = run
            .metadata
            .get("sensor_offset")
            .and_then(|s| s.parse::<f64>().ok())
            .unwrap_or(0.0);
        let mut sides = [0.0; SIDE_FEATURES];
        for i in 0..keep.end {
            if let Some(m) = memory.as_mut() {
                let pose = run.odom[i].pose;
                m.update_parts(run.t[i], pose, &run.scans[i], offset)
                    .map_err(|e| data_err(src, format!("frame {i}: {e}; re-record it")))?;
                side_minima(
                    m.memory().points().iter().map(|p| p.p),
                    &pose,
                    half_fov(&run.scans[i]),
                    cfg.range_cap_m,
                    &mut sides,
                );
            }
            if i < keep.start || (i - keep.start) % cfg.subsample != 0 {
                continue;
            }
            features_into(
                &run.odom[i].pose,
                run.goal,
                &run.scans[i],
                cfg.range_cap_m,
                &mut row[..n_fan],
            );
            if cfg.side_memory {
                row[n_fan..n_fan + SIDE_FEATURES].copy_from_slice(&sides);
            }
            row[width - 2] = run.cmd[i].v;
            row[width - 1] = run.cmd[i].omega;
            if let Some(bad) = row.iter().position(|v| !v.is_finite()) {
                return Err(data_err(
                    src,
                    format!(
                        "frame {i}: {} is not finite; the recording is corrupt, re-record it",
                        cfg.column_names()[bad]
                    ),
                ));
            }
            values.extend_from_slice(&row);
            groups.push(g);
        }
    }
    let data = DMatrix::from_row_slice(groups.len(), width, &values);
    Ok(StateDataset {
        data,
        groups,
        n_demos: runs.len(),
        config: *cfg,
    })
}

/// The fitted state model: what [`crate::policy::state::StatePolicy`] needs.
#[derive(Debug, Clone)]
pub struct StateModel {
    /// How the training rows were made (S, the subsampling).
    pub config: StateDataConfig,
    /// Training rows N.
    pub n_rows: usize,
    /// The chosen K.
    pub chosen_k: usize,
    /// Whether K was forced.
    pub forced_k: bool,
    /// reg_covar used (absolute).
    pub reg_covar: f64,
    /// The selection table (empty when forced).
    pub selection: Vec<SelectionEntry>,
    /// Whether the final EM fit converged.
    pub converged: bool,
    /// Iterations of the final EM fit.
    pub n_iter: usize,
    /// The mixture over [features, v, ω].
    pub gmm: GaussianMixture,
}

impl StateModel {
    /// A state model from a mixture made elsewhere (by hand, or fitted
    /// outside `train`) over `n_rows` rows made as `config` says: its K
    /// counts as forced, with no selection sweep behind it.
    pub fn from_gmm(gmm: GaussianMixture, config: StateDataConfig, n_rows: usize) -> Self {
        StateModel {
            config,
            n_rows,
            chosen_k: gmm.n_components(),
            forced_k: true,
            reg_covar: 0.0,
            selection: vec![],
            converged: true,
            n_iter: 1,
            gmm,
        }
    }

    /// Number of input columns, 2 + S.
    pub fn n_inputs(&self) -> usize {
        self.config.n_inputs()
    }

    /// The selection table as text, like the time-indexed variables'
    /// ([`crate::learn::training::format_table`]).
    pub fn format_table(&self) -> String {
        let mut s = format!(
            "state ({} inputs → v, ω; N = {}): K = {}{}\n",
            self.n_inputs(),
            self.n_rows,
            self.chosen_k,
            if self.forced_k { " (forced)" } else { "" }
        );
        if !self.selection.is_empty() {
            s.push_str("     K   cv loglik/sample           BIC\n");
            for r in &self.selection {
                s.push_str(&format!(
                    "  {} {:>3}   {:>16.4}  {:>12.1}\n",
                    if r.k == self.chosen_k { '*' } else { ' ' },
                    r.k,
                    r.cv_loglik,
                    r.bic
                ));
            }
        }
        if !self.converged {
            s += &format!(
                "  note: EM stopped at max_iter ({} iterations) without converging\n",
                self.n_iter
            );
        }
        s
    }
}

/// Fits the state model on `ds` (module docs). `on_candidate(k, is_final)`
/// is called when each candidate K's fits are done and once K is chosen.
pub fn fit_state(
    ds: &StateDataset,
    cfg: &TrainConfig,
    on_candidate: &mut (dyn FnMut(usize, bool) + Send),
) -> Result<StateModel> {
    let fit = fit_data(&ds.data, &ds.groups, ds.n_demos, 0, cfg, on_candidate)?;
    Ok(StateModel {
        config: ds.config,
        n_rows: ds.data.nrows(),
        chosen_k: fit.chosen_k,
        forced_k: fit.forced,
        reg_covar: fit.reg_covar,
        selection: fit.selection.iter().map(SelectionEntry::from).collect(),
        converged: fit.converged,
        n_iter: fit.n_iter,
        gmm: fit.gmm,
    })
}

/// The `state` section of `model.json`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StateDoc {
    columns: Vec<String>,
    data: StateDataConfig,
    n_rows: usize,
    chosen_k: usize,
    forced_k: bool,
    reg_covar: f64,
    converged: bool,
    n_iter: usize,
    selection: Vec<SelectionEntry>,
    gmm: serde_json::Value,
}

impl StateModel {
    pub(crate) fn to_doc(&self) -> StateDoc {
        StateDoc {
            columns: self.config.column_names(),
            data: self.config,
            n_rows: self.n_rows,
            chosen_k: self.chosen_k,
            forced_k: self.forced_k,
            reg_covar: self.reg_covar,
            converged: self.converged,
            n_iter: self.n_iter,
            selection: self.selection.clone(),
            gmm: serde_json::from_str(&self.gmm.to_json()).expect("gmm-core writes valid JSON"),
        }
    }

    /// Validates the section; errors name the field (`at` is its path).
    pub(crate) fn from_doc(doc: StateDoc, at: &str) -> std::result::Result<Self, String> {
        doc.data.validate().map_err(|e| format!("{at}.data: {e}"))?;
        let want = doc.data.column_names();
        if doc.columns != want {
            return Err(format!(
                "{at}.columns is {:?}, expected {want:?} for {} sectors",
                doc.columns, doc.data.n_sectors
            ));
        }
        let gmm = GaussianMixture::from_json(&doc.gmm.to_string(), format!("{at}.gmm"))
            .map_err(|e| format!("{at}.gmm: {e}"))?;
        if gmm.n_features() != want.len() {
            return Err(format!(
                "{at}.gmm has {} features, expected {} (the columns)",
                gmm.n_features(),
                want.len()
            ));
        }
        if gmm.n_components() != doc.chosen_k {
            return Err(format!(
                "{at}.gmm has {} components but chosen_k is {}",
                gmm.n_components(),
                doc.chosen_k
            ));
        }
        Ok(StateModel {
            config: doc.data,
            n_rows: doc.n_rows,
            chosen_k: doc.chosen_k,
            forced_k: doc.forced_k,
            reg_covar: doc.reg_covar,
            selection: doc.selection,
            converged: doc.converged,
            n_iter: doc.n_iter,
            gmm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_from_before_the_side_features_reads_as_without_them() {
        let old: StateDataConfig =
            serde_json::from_str(r#"{"n_sectors": 3, "subsample": 1, "range_cap_m": 1.5}"#)
                .unwrap();
        assert!(!old.side_memory);
        assert_eq!(old, StateDataConfig::default());
        assert_eq!(old.n_inputs(), 5);
        assert_eq!(old.column_names().len(), 7);
        // `train --state-side-memory`: the two side columns after the sectors.
        let new = StateDataConfig {
            side_memory: true,
            ..StateDataConfig::default()
        };
        assert_eq!(new.n_inputs(), 7);
        let names = new.column_names();
        assert_eq!(names[5], "side_right_min_range_m");
        assert_eq!(names[6], "side_left_min_range_m");
        assert!(!serde_json::to_string(&old).unwrap().contains("side_memory"));
        let back: StateDataConfig =
            serde_json::from_str(&serde_json::to_string(&new).unwrap()).unwrap();
        assert_eq!(back, new);
    }
}
