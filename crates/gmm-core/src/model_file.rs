//! The model file: a versioned JSON document of a fitted mixture.
//!
//! ```json
//! {"format": "gmrnav-gmm", "version": 1, "covariance_type": "full",
//!  "n_components": 2, "n_features": 3,
//!  "weights": [..K], "means": [[..D] ×K], "covariances": [[[..D] ×D] ×K],
//!  "metadata": {...}}
//! ```
//!
//! Floats are written in the shortest form that reads back to the same
//! bits, and read back exactly, so a saved and loaded model predicts
//! bit-identically. Loading checks the format tag, the version, the
//! declared shapes, then everything [`GaussianMixture::from_params`]
//! checks (weights summing to 1, covariances symmetric positive
//! definite), and names what is wrong. Saving is atomic: a temporary file
//! in the same folder, renamed over the target.

use std::path::Path;

use base::file::{Header, write_atomic};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{GmmError, Result};
use crate::model::{CovarianceType, GaussianMixture};

/// The `format` tag of a model file.
pub const FORMAT: &str = "gmrnav-gmm";
/// The file version this code writes and reads.
pub const VERSION: u32 = 1;

/// A model with free-form user metadata (e.g. the variable names, the
/// demonstrations it was fitted on).
#[derive(Debug, Clone)]
pub struct ModelFile {
    /// The mixture.
    pub model: GaussianMixture,
    /// Anything JSON; `null` when absent.
    pub metadata: serde_json::Value,
}

/// The header of a gmm-core model file.
const MODEL_HEADER: Header<'static> = Header {
    format: FORMAT,
    version: VERSION,
    kind: "a gmrnav GMM file",
    wrong_format_hint: "",
    version_hint: "",
};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    format: String,
    version: u32,
    covariance_type: CovarianceType,
    n_components: usize,
    n_features: usize,
    weights: Vec<f64>,
    means: Vec<Vec<f64>>,
    covariances: Vec<Vec<Vec<f64>>>,
    #[serde(default)]
    metadata: serde_json::Value,
}

fn err(source: &Path, reason: impl Into<String>) -> GmmError {
    GmmError::ModelFile {
        path: source.to_path_buf(),
        reason: reason.into(),
    }
}

impl ModelFile {
    /// The JSON text of the file.
    pub fn to_json(&self) -> String {
        let m = &self.model;
        let d = m.n_features();
        let doc = Doc {
            format: FORMAT.into(),
            version: VERSION,
            covariance_type: m.covariance_type(),
            n_components: m.n_components(),
            n_features: d,
            weights: m.weights().iter().copied().collect(),
            means: m
                .means()
                .iter()
                .map(|v| v.iter().copied().collect())
                .collect(),
            covariances: m
                .covariances()
                .iter()
                .map(|s| (0..d).map(|i| s.row(i).iter().copied().collect()).collect())
                .collect(),
            metadata: self.metadata.clone(),
        };
        serde_json::to_string_pretty(&doc).expect("a model always serialises")
    }

    /// Parses and validates a model file; `source` names it in errors
    /// (a path, or e.g. `"<string>"`).
    pub fn from_json(s: &str, source: impl AsRef<Path>) -> Result<Self> {
        let source = source.as_ref();
        let v: serde_json::Value = serde_json::from_str(s).map_err(|e| {
            err(
                source,
                format!("not valid JSON (truncated or corrupted?): {e}"),
            )
        })?;
        if !v.is_object() {
            return Err(err(source, "the top level must be a JSON object"));
        }
        MODEL_HEADER
            .check(&v)
            .map_err(|reason| err(source, reason.to_string()))?;
        let doc: Doc = serde_json::from_value(v).map_err(|e| err(source, e.to_string()))?;
        let (k, d) = (doc.n_components, doc.n_features);
        if doc.weights.len() != k {
            return Err(err(
                source,
                format!(
                    "\"weights\" has {} entries but n_components is {k}",
                    doc.weights.len()
                ),
            ));
        }
        if doc.means.len() != k {
            return Err(err(
                source,
                format!(
                    "\"means\" has {} entries but n_components is {k}",
                    doc.means.len()
                ),
            ));
        }
        if doc.covariances.len() != k {
            return Err(err(
                source,
                format!(
                    "\"covariances\" has {} entries but n_components is {k}",
                    doc.covariances.len()
                ),
            ));
        }
        for (c, m) in doc.means.iter().enumerate() {
            if m.len() != d {
                return Err(err(
                    source,
                    format!("means[{c}] has {} values but n_features is {d}", m.len()),
                ));
            }
        }
        for (c, s) in doc.covariances.iter().enumerate() {
            if s.len() != d || s.iter().any(|r| r.len() != d) {
                return Err(err(source, format!("covariances[{c}] is not {d}x{d}")));
            }
        }
        let model = GaussianMixture::from_params(
            DVector::from_vec(doc.weights),
            doc.means.into_iter().map(DVector::from_vec).collect(),
            doc.covariances
                .iter()
                .map(|s| DMatrix::from_fn(d, d, |i, j| s[i][j]))
                .collect(),
            doc.covariance_type,
        )
        .map_err(|e| err(source, format!("invalid model: {e}")))?;
        Ok(Self {
            model,
            metadata: doc.metadata,
        })
    }

    /// Writes the file atomically (temporary file in the same folder, then
    /// rename), so a crash never leaves a half-written model behind.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_atomic(path, format!("{}\n", self.to_json()).as_bytes())
            .map_err(|e| err(path, e.reason()))
    }

    /// Reads and validates a model file.
    pub fn load(path: &Path) -> Result<Self> {
        let s =
            std::fs::read_to_string(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
        Self::from_json(&s, path)
    }
}

impl GaussianMixture {
    /// The model file's JSON text (no metadata).
    pub fn to_json(&self) -> String {
        ModelFile {
            model: self.clone(),
            metadata: serde_json::Value::Null,
        }
        .to_json()
    }

    /// Parses and validates a model file's text; `source` names it in errors.
    pub fn from_json(s: &str, source: impl AsRef<Path>) -> Result<Self> {
        Ok(ModelFile::from_json(s, source)?.model)
    }

    /// Saves the model file atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        ModelFile {
            model: self.clone(),
            metadata: serde_json::Value::Null,
        }
        .save(path)
    }

    /// Loads and validates a model file.
    pub fn load(path: &Path) -> Result<Self> {
        Ok(ModelFile::load(path)?.model)
    }
}
