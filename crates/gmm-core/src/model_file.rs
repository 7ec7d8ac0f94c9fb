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

use std::io::Write;
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{GmmError, Result};
use crate::model::{CovarianceType, GaussianMixture};

/// The `format` tag of a model file.
pub const FORMAT: &str = "gmrnav-gmm";
/// The file version this code writes and reads.
pub const VERSION: u64 = 1;

/// A model with free-form user metadata (e.g. the variable names, the
/// demonstrations it was fitted on).
#[derive(Debug, Clone)]
pub struct ModelFile {
    /// The mixture.
    pub model: GaussianMixture,
    /// Anything JSON; `null` when absent.
    pub metadata: serde_json::Value,
}

/// The `format` and `version` a versioned gmrnav JSON file declares at
/// its top level, and how to tell the user when a file declares others.
///
/// Shared by every versioned file of the workspace (this model file, the
/// control crate's policy bundle) so that they reject foreign or newer
/// files with the same wording.
#[derive(Debug, Clone, Copy)]
pub struct Header<'a> {
    /// The expected `format` tag.
    pub format: &'a str,
    /// The one `version` this build reads.
    pub version: u64,
    /// What such a file is, in messages: e.g. `"a gmrnav GMM file"`.
    pub kind: &'a str,
    /// Said right after a wrong `format` tag (may be empty), e.g.
    /// `" (a bare GMM file? use the `train` output)"`.
    pub wrong_format_hint: &'a str,
    /// Said right after an unsupported `version` (may be empty), e.g.
    /// `"; retrain with this build"`.
    pub version_hint: &'a str,
}

/// The header of a gmm-core model file.
const MODEL_HEADER: Header<'static> = Header {
    format: FORMAT,
    version: VERSION,
    kind: "a gmrnav GMM file",
    wrong_format_hint: "",
    version_hint: "",
};

/// Why a file's `format` and `version` are not the ones a [`Header`]
/// expects, in that header's words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HeaderError {
    /// The `format` tag names another kind of file.
    #[error("format is \"{found}\", expected \"{expected}\": not {kind}{hint}")]
    WrongFormat {
        /// The tag the file has.
        found: String,
        /// The tag expected.
        expected: String,
        /// What such a file is ([`Header::kind`]).
        kind: String,
        /// [`Header::wrong_format_hint`].
        hint: String,
    },
    /// There is no `format` string.
    #[error("no \"format\" string: not {kind} (expected \"{expected}\")")]
    NoFormat {
        /// The tag expected.
        expected: String,
        /// What such a file is ([`Header::kind`]).
        kind: String,
    },
    /// The `version` is not the one this build reads.
    #[error("version {found} is not supported (this build reads version {expected}){hint}")]
    Unsupported {
        /// The version the file declares.
        found: u64,
        /// The version this build reads.
        expected: u64,
        /// [`Header::version_hint`].
        hint: String,
    },
    /// There is no integer `version`.
    #[error("no integer \"version\" field")]
    NoVersion,
}

impl Header<'_> {
    /// Checks the `format` and `version` fields of a parsed file.
    ///
    /// # Errors
    /// A missing or other `format` tag, or a missing or unsupported
    /// `version`; the caller wraps it in its own error with the file's
    /// name.
    pub fn check(&self, doc: &serde_json::Value) -> std::result::Result<(), HeaderError> {
        match doc.get("format").and_then(|f| f.as_str()) {
            Some(f) if f == self.format => {}
            Some(other) => {
                return Err(HeaderError::WrongFormat {
                    found: other.to_string(),
                    expected: self.format.to_string(),
                    kind: self.kind.to_string(),
                    hint: self.wrong_format_hint.to_string(),
                });
            }
            None => {
                return Err(HeaderError::NoFormat {
                    expected: self.format.to_string(),
                    kind: self.kind.to_string(),
                });
            }
        }
        match doc.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v == self.version => Ok(()),
            Some(found) => Err(HeaderError::Unsupported {
                found,
                expected: self.version,
                hint: self.version_hint.to_string(),
            }),
            None => Err(HeaderError::NoVersion),
        }
    }
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same
/// folder, flushed to disk, then renamed over `path`, so a crash or a full
/// disk never leaves a half-written file where a good one was. The
/// temporary file is removed when anything fails.
///
/// # Errors
/// The I/O error, for the caller to wrap in its own error with the
/// file's name: `InvalidInput` when the path has no file name, else the
/// failed create, write, flush or rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path has no file name",
        )
    })?;
    // Hidden and tagged with the process id, so concurrent writers of the
    // same target never share a temporary file.
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc {
    format: String,
    version: u64,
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
            .map_err(|e| err(source, e.to_string()))?;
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
            .map_err(|e| err(path, format!("cannot write: {e}")))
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn header_check_names_the_mismatch_with_the_callers_hints() {
        let h = Header {
            format: "fmt",
            version: 3,
            kind: "a thing",
            wrong_format_hint: " (use X)",
            version_hint: "; redo it",
        };
        assert_eq!(h.check(&json!({"format": "fmt", "version": 3})), Ok(()));
        let e = h
            .check(&json!({"format": "other", "version": 3}))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "format is \"other\", expected \"fmt\": not a thing (use X)"
        );
        let e = h.check(&json!({"version": 3})).unwrap_err().to_string();
        assert_eq!(e, "no \"format\" string: not a thing (expected \"fmt\")");
        let e = h
            .check(&json!({"format": "fmt", "version": 4}))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "version 4 is not supported (this build reads version 3); redo it"
        );
        let e = h
            .check(&json!({"format": "fmt", "version": "3"}))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "no integer \"version\" field");
    }

    #[test]
    fn write_atomic_replaces_the_file_and_leaves_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.json");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn write_atomic_failures_say_why() {
        let e = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert_eq!(e.to_string(), "the path has no file name");
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no_such_folder").join("f.json");
        let e = write_atomic(&missing, b"x").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::NotFound, "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
