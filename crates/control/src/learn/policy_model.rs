//! The policy's model bundle `model.json`: everything the tracking policy
//! needs, in one versioned JSON file.
//!
//! ```json
//! {"format": "gmrnav-policy", "version": 3,
//!  "map_name": "task1", "map_digest": "<sha256 of the map JSON>", "goal": [6, 3],
//!  "t_points": 200, "mean_duration_s": 14.8, "dt_s": 0.05, "n_demos": 10,
//!  "preprocess": {...}, "train": {"seed": 0, "n_folds": 5, ...},
//!  "variables": [{"name": "x", "input_dims": [0], "output_dims": [1, 2],
//!                 "chosen_k": 6, "forced_k": false, "reg_covar": 1e-6,
//!                 "selection": [{"k": 1, "cv_loglik": .., "bic": ..}, ..],
//!                 "gmm": {"format": "gmrnav-gmm", ...}}, ...],
//!  "state": {"columns": ["goal_distance_m", "goal_bearing_rad", "sector_0_min_range_m", ..,
//!                        "v_mps", "omega_radps"],
//!            "data": {"n_sectors": 3, "subsample": 1}, "n_rows": 3000, "chosen_k": 8, ...,
//!            "gmm": {"format": "gmrnav-gmm", ...}},
//!  "tpgmm": {"frames": {"kind": "start_goal"}, "frame_names": ["start", "goal"],
//!            "columns": ["t_s", "x_m", "y_m"], "chosen_k": 6, ..., "model": {"n_in": 1, ...}},
//!  "tpgmm_map": {"frames": {"kind": "start_goal_obstacles", "n_obstacles": 1}, ...}}
//! ```
//!
//! `state` (version 2) is the optional time-free state model
//! ([`crate::learn::state_data`]); it is absent when `train` did not fit
//! one. `tpgmm` and `tpgmm_map` (version 3) are the optional TP-GMMs of the
//! `tpgmm` and map-aware `tpgmm-map` policies ([`crate::learn::tpgmm_data`]);
//! absent when `train` did not fit them (`--no-tpgmm`; `tpgmm_map` also
//! when the map has no static obstacle). A version 1 file (without `state`)
//! and a version 2 file (without the TP-GMMs) are still read.
//!
//! The map digest is the SHA-256 of the map's JSON text
//! ([`Map::to_json`]), so a model trained on another map (or an edited one)
//! is detected by [`PolicyModel::check_map`]. Loading validates the format
//! tag, the version, every field, and each GMM (through gmm-core's model
//! file), and names the field at fault. Saving is atomic (a temporary file in
//! the same folder, renamed over the target), so an interrupted `train`
//! leaves the previous model intact.

use std::path::Path;

use base::file::{Header, write_atomic};
use gmm_core::GaussianMixture;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use sim2d::Map;

use crate::error::{ControlError, Result};
use crate::learn::dataset::{Dataset, PreprocessConfig, Variable};
use crate::learn::state_data::{StateDoc, StateModel};
use crate::learn::tpgmm_data::{TpFrames, TpGmmDoc, TpGmmModel};
use crate::learn::training::{TrainConfig, VariableFit};
use gmm_core::selection::SelectionRow;

/// The `format` tag.
pub const FORMAT: &str = "gmrnav-policy";
/// The version this code writes (and reads, with [`OLD_VERSION`] and
/// [`STATE_VERSION`]).
pub const VERSION: u32 = 3;
/// The first version, still read: the bundle without `state` and the TP-GMMs.
pub const OLD_VERSION: u32 = 1;
/// The version that added `state`, still read: the bundle without the TP-GMMs.
pub const STATE_VERSION: u32 = 2;

/// How a policy bundle's header is checked, and what a mismatch says.
/// The longest mean demonstration duration a bundle may declare (s): one
/// day. The tracking policy samples its reference curve over the duration
/// (one point per few control periods), so a corrupt, huge duration would
/// ask for an allocation of petabytes instead of failing (found by the
/// `policy_model` fuzz target, fuzz/README.md).
const MAX_MEAN_DURATION_S: f64 = 86_400.0;

const HEADER: Header<'static> = Header {
    format: FORMAT,
    version: VERSION,
    kind: "a policy model",
    wrong_format_hint: " (a bare GMM file? use the `train` output)",
    version_hint: "; retrain with this build",
};

/// One row of a selection table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectionEntry {
    /// K.
    pub k: usize,
    /// Mean held-out log-likelihood per sample.
    pub cv_loglik: f64,
    /// BIC of the fit on all data.
    pub bic: f64,
}

impl From<&SelectionRow> for SelectionEntry {
    fn from(r: &SelectionRow) -> Self {
        SelectionEntry {
            k: r.k,
            cv_loglik: r.cv_loglik,
            bic: r.bic,
        }
    }
}

/// The GMM of one variable and how it was chosen.
#[derive(Debug, Clone)]
pub struct VariableModel {
    /// The variable.
    pub variable: Variable,
    /// Input dimensions of the GMM (always `[0]`, t).
    pub input_dims: Vec<usize>,
    /// Output dimensions (`[1]` for θ, `[1, 2]` otherwise).
    pub output_dims: Vec<usize>,
    /// The chosen K.
    pub chosen_k: usize,
    /// Whether K was forced.
    pub forced_k: bool,
    /// reg_covar used (absolute).
    pub reg_covar: f64,
    /// The selection table (empty when forced).
    pub selection: Vec<SelectionEntry>,
    /// The mixture over [t, v].
    pub gmm: GaussianMixture,
}

/// Training parameters recorded in the bundle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainRecord {
    /// Seed of folds and EM.
    pub seed: u64,
    /// Folds used (capped at the number of runs).
    pub n_folds: usize,
    /// Candidate K.
    pub ks: Vec<usize>,
    /// Forced K, if any.
    pub forced_k: Option<usize>,
    /// reg_covar relative to the mean column variance.
    pub reg_covar_rel: f64,
    /// EM tolerance.
    pub tol: f64,
    /// EM iteration limit.
    pub max_iter: usize,
}

/// The whole bundle.
#[derive(Debug, Clone)]
pub struct PolicyModel {
    /// Name of the map it was trained on.
    pub map_name: String,
    /// SHA-256 (hex) of that map's JSON.
    pub map_digest: String,
    /// The goal of the demonstrations.
    pub goal: [f64; 2],
    /// T.
    pub t_points: usize,
    /// D̄: the time column spans [0, D̄] (s).
    pub mean_duration: f64,
    /// Control period of the demonstrations (s).
    pub dt: f64,
    /// Number of demonstrations.
    pub n_demos: usize,
    /// The preprocessing.
    pub preprocess: PreprocessConfig,
    /// The training parameters.
    pub train: TrainRecord,
    /// x, θ, d_ro, d_rg, in that order.
    pub variables: Vec<VariableModel>,
    /// The time-free state policy's model, when `train` fitted one.
    pub state: Option<StateModel>,
    /// The `tpgmm` policy's TP-GMM (start and goal frames), when `train`
    /// fitted one.
    pub tpgmm: Option<TpGmmModel>,
    /// The map-aware `tpgmm-map` policy's TP-GMM (start, goal and obstacle
    /// frames), when `train` fitted one (not for a map without obstacles).
    pub tpgmm_map: Option<TpGmmModel>,
}

/// The digest of a map: SHA-256 of [`Map::to_json`], lowercase hex.
pub fn map_digest(map: &Map) -> String {
    let d = Sha256::digest(map.to_json().as_bytes());
    d.iter().map(|b| format!("{b:02x}")).collect()
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct VarDoc {
    name: String,
    input_dims: Vec<usize>,
    output_dims: Vec<usize>,
    chosen_k: usize,
    forced_k: bool,
    reg_covar: f64,
    selection: Vec<SelectionEntry>,
    gmm: serde_json::Value,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    format: String,
    version: u32,
    map_name: String,
    map_digest: String,
    goal: [f64; 2],
    t_points: usize,
    mean_duration_s: f64,
    dt_s: f64,
    n_demos: usize,
    preprocess: PreprocessConfig,
    train: TrainRecord,
    variables: Vec<VarDoc>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    state: Option<StateDoc>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tpgmm: Option<TpGmmDoc>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tpgmm_map: Option<TpGmmDoc>,
}

fn model_err(source: &str, reason: impl Into<String>) -> ControlError {
    ControlError::Model {
        path: source.into(),
        reason: reason.into(),
    }
}

impl PolicyModel {
    /// The bundle of a training run.
    pub fn from_training(dataset: &Dataset, cfg: &TrainConfig, fits: Vec<VariableFit>) -> Self {
        let variables = fits
            .into_iter()
            .map(|f| VariableModel {
                variable: f.variable,
                input_dims: vec![0],
                output_dims: (1..=f.variable.dim()).collect(),
                chosen_k: f.fit.chosen_k,
                forced_k: f.fit.forced,
                reg_covar: f.fit.reg_covar,
                selection: f.fit.selection.iter().map(SelectionEntry::from).collect(),
                gmm: f.fit.gmm,
            })
            .collect();
        PolicyModel {
            map_name: dataset.map.name.clone(),
            map_digest: map_digest(&dataset.map),
            goal: dataset.goal,
            t_points: dataset.t.len(),
            mean_duration: dataset.mean_duration,
            dt: dataset.dt,
            n_demos: dataset.n_demos(),
            preprocess: dataset.config,
            train: TrainRecord {
                seed: cfg.seed,
                n_folds: cfg.n_folds.min(dataset.n_demos()),
                ks: cfg.ks.clone(),
                forced_k: cfg.forced_k,
                reg_covar_rel: cfg.reg_covar_rel,
                tol: cfg.tol,
                max_iter: cfg.max_iter,
            },
            variables,
            state: None,
            tpgmm: None,
            tpgmm_map: None,
        }
    }

    /// The same bundle with the time-free state model `state`.
    pub fn with_state(mut self, state: StateModel) -> Self {
        self.state = Some(state);
        self
    }

    /// The same bundle with the TP-GMMs of the `tpgmm` and (when given)
    /// the map-aware `tpgmm-map` policies.
    pub fn with_tpgmm(mut self, tpgmm: TpGmmModel, tpgmm_map: Option<TpGmmModel>) -> Self {
        self.tpgmm = Some(tpgmm);
        self.tpgmm_map = tpgmm_map;
        self
    }

    /// The model of one variable.
    pub fn variable(&self, v: Variable) -> &VariableModel {
        // `from_json` and `from_training` guarantee all four, in order.
        &self.variables[Variable::ALL.iter().position(|x| *x == v).unwrap_or(0)]
    }

    /// Errors when `map` is not the map the model was trained on (by digest),
    /// naming both.
    pub fn check_map(&self, map: &Map) -> Result<()> {
        let d = map_digest(map);
        if d == self.map_digest {
            return Ok(());
        }
        Err(model_err(
            &format!("(trained for map `{}`)", self.map_name),
            format!(
                "was trained for another map: map `{}` has digest {}…, the model's map `{}` has {}…; train on demonstrations of this map, or pass the map the model was trained for",
                map.name,
                &d[..12],
                self.map_name,
                &self.map_digest[..12.min(self.map_digest.len())]
            ),
        ))
    }

    /// The JSON text.
    pub fn to_json(&self) -> String {
        let doc = Doc {
            format: FORMAT.into(),
            version: VERSION,
            map_name: self.map_name.clone(),
            map_digest: self.map_digest.clone(),
            goal: self.goal,
            t_points: self.t_points,
            mean_duration_s: self.mean_duration,
            dt_s: self.dt,
            n_demos: self.n_demos,
            preprocess: self.preprocess,
            train: self.train.clone(),
            variables: self
                .variables
                .iter()
                .map(|v| VarDoc {
                    name: v.variable.name().into(),
                    input_dims: v.input_dims.clone(),
                    output_dims: v.output_dims.clone(),
                    chosen_k: v.chosen_k,
                    forced_k: v.forced_k,
                    reg_covar: v.reg_covar,
                    selection: v.selection.clone(),
                    // gmm-core's own file format, embedded as a value.
                    gmm: serde_json::from_str(&v.gmm.to_json())
                        .expect("gmm-core writes valid JSON"),
                })
                .collect(),
            state: self.state.as_ref().map(StateModel::to_doc),
            tpgmm: self.tpgmm.as_ref().map(TpGmmModel::to_doc),
            tpgmm_map: self.tpgmm_map.as_ref().map(TpGmmModel::to_doc),
        };
        serde_json::to_string_pretty(&doc).expect("a model always serialises")
    }

    /// Parses and validates the JSON text; `source` names it in errors.
    pub fn from_json(s: &str, source: &str) -> Result<Self> {
        let mut v: serde_json::Value = serde_json::from_str(s).map_err(|e| {
            model_err(
                source,
                format!("not valid JSON (truncated or corrupt?): {e}"),
            )
        })?;
        // Version 1 is version 3 without the optional `state` and TP-GMM
        // sections, version 2 without the TP-GMM sections.
        if v.get("format").and_then(|f| f.as_str()) == Some(FORMAT) {
            let version = v.get("version").and_then(|x| x.as_u64());
            let no_tpgmm = v.get("tpgmm").is_none() && v.get("tpgmm_map").is_none();
            let old = match version {
                Some(x) if x == u64::from(OLD_VERSION) => no_tpgmm && v.get("state").is_none(),
                Some(x) if x == u64::from(STATE_VERSION) => no_tpgmm,
                _ => false,
            };
            if old {
                v["version"] = VERSION.into();
            }
        }
        HEADER
            .check(&v)
            .map_err(|reason| model_err(source, reason.to_string()))?;
        let doc: Doc = serde_json::from_value(v).map_err(|e| model_err(source, e.to_string()))?;
        let pos = |name: &str, x: f64| -> Result<()> {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(model_err(
                    source,
                    format!("\"{name}\" is {x}; must be finite and > 0"),
                ))
            }
        };
        pos("mean_duration_s", doc.mean_duration_s)?;
        if doc.mean_duration_s > MAX_MEAN_DURATION_S {
            return Err(model_err(
                source,
                format!(
                    "\"mean_duration_s\" is {} s; no demonstration lasts more than {MAX_MEAN_DURATION_S} s \
                     (one day): the file is corrupt, train the model again",
                    doc.mean_duration_s
                ),
            ));
        }
        pos("dt_s", doc.dt_s)?;
        if !doc.goal.iter().all(|g| g.is_finite()) {
            return Err(model_err(source, "\"goal\" must be finite"));
        }
        if doc.t_points < 2 {
            return Err(model_err(source, "\"t_points\" must be >= 2"));
        }
        doc.preprocess
            .validate()
            .map_err(|e| model_err(source, format!("\"preprocess\": {e}")))?;
        if doc.variables.len() != Variable::ALL.len() {
            return Err(model_err(
                source,
                format!(
                    "\"variables\" has {} entries; expected 4 (x, theta, d_ro, d_rg)",
                    doc.variables.len()
                ),
            ));
        }
        let mut variables = Vec::with_capacity(4);
        for (i, (vd, var)) in doc.variables.into_iter().zip(Variable::ALL).enumerate() {
            let at = format!("variables[{i}]");
            if vd.name != var.name() {
                return Err(model_err(
                    source,
                    format!("{at}.name is \"{}\", expected \"{}\"", vd.name, var.name()),
                ));
            }
            let want_out: Vec<usize> = (1..=var.dim()).collect();
            if vd.input_dims != [0] || vd.output_dims != want_out {
                return Err(model_err(
                    source,
                    format!(
                        "{at}: input_dims {:?} / output_dims {:?}, expected [0] / {want_out:?}",
                        vd.input_dims, vd.output_dims
                    ),
                ));
            }
            let gmm =
                GaussianMixture::from_json(&vd.gmm.to_string(), format!("{source}: {at}.gmm"))
                    .map_err(|e| model_err(source, format!("{at}.gmm: {e}")))?;
            if gmm.n_features() != 1 + var.dim() {
                return Err(model_err(
                    source,
                    format!(
                        "{at}.gmm has {} features, expected {}",
                        gmm.n_features(),
                        1 + var.dim()
                    ),
                ));
            }
            if gmm.n_components() != vd.chosen_k {
                return Err(model_err(
                    source,
                    format!(
                        "{at}.gmm has {} components but chosen_k is {}",
                        gmm.n_components(),
                        vd.chosen_k
                    ),
                ));
            }
            variables.push(VariableModel {
                variable: var,
                input_dims: vd.input_dims,
                output_dims: vd.output_dims,
                chosen_k: vd.chosen_k,
                forced_k: vd.forced_k,
                reg_covar: vd.reg_covar,
                selection: vd.selection,
                gmm,
            });
        }
        let tp_section = |d: Option<TpGmmDoc>, at: &str, map_aware: bool| {
            let m = d.map(|d| TpGmmModel::from_doc(d, at)).transpose();
            match m.map_err(|e| model_err(source, e))? {
                Some(m) if matches!(m.frames, TpFrames::StartGoal) == map_aware => Err(model_err(
                    source,
                    format!(
                        "{at}.frames is {:?}: `tpgmm` has the start and goal frames, `tpgmm_map` the obstacles' too; retrain",
                        m.frames
                    ),
                )),
                m => Ok(m),
            }
        };
        let tpgmm = tp_section(doc.tpgmm, "tpgmm", false)?;
        let tpgmm_map = tp_section(doc.tpgmm_map, "tpgmm_map", true)?;
        Ok(PolicyModel {
            map_name: doc.map_name,
            map_digest: doc.map_digest,
            goal: doc.goal,
            t_points: doc.t_points,
            mean_duration: doc.mean_duration_s,
            dt: doc.dt_s,
            n_demos: doc.n_demos,
            preprocess: doc.preprocess,
            train: doc.train,
            variables,
            state: doc
                .state
                .map(|d| StateModel::from_doc(d, "state"))
                .transpose()
                .map_err(|e| model_err(source, e))?,
            tpgmm,
            tpgmm_map,
        })
    }

    /// Writes the bundle atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_atomic(path, format!("{}\n", self.to_json()).as_bytes())
            .map_err(|e| model_err(&path.display().to_string(), e.reason()))
    }

    /// Reads and validates a bundle.
    pub fn load(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let s = std::fs::read_to_string(path).map_err(|e| {
            model_err(
                &name,
                format!("cannot read: {e}; train one with `train --runs <folder>`"),
            )
        })?;
        Self::from_json(&s, &name)
    }
}
