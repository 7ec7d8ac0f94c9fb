//! The pieces the on-disk formats share: the `format`/`version` header
//! check and the atomic write.
//!
//! Every versioned gmrnav file (the GMM model file, the policy bundle,
//! `report.json`, the demonstrations' `index.json`, the MCAP run metadata)
//! declares a `format` tag and an integer `version` at its top level, and
//! rejects foreign or newer files with the same wording through
//! [`Header::check`]. JSON files are written with [`write_atomic`], so that
//! a crash or a full disk never leaves a half-written file where a good one
//! was.

use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// A file could not be written or read.
#[derive(Debug, Error)]
pub enum FileError {
    /// The path names no file (e.g. `/` or `..`).
    #[error("{}: the path has no file name", path.display())]
    NoFileName {
        /// The path given.
        path: PathBuf,
    },
    /// The operating system refused (missing folder, permissions, full disk).
    #[error("{}: cannot {action}: {source}", path.display())]
    Io {
        /// The file at fault.
        path: PathBuf,
        /// What was being done: `"write"`, `"read"`.
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl FileError {
    /// The file at fault.
    pub fn path(&self) -> &Path {
        match self {
            Self::NoFileName { path } | Self::Io { path, .. } => path,
        }
    }

    /// The message without the path, for an error type that names the file
    /// itself (e.g. `"cannot write: No space left on device (os error 28)"`).
    pub fn reason(&self) -> String {
        match self {
            Self::NoFileName { .. } => "the path has no file name".to_string(),
            Self::Io { action, source, .. } => format!("cannot {action}: {source}"),
        }
    }
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same
/// folder, flushed to disk, then renamed over `path`, so a crash or a full
/// disk never leaves a half-written file where a good one was. The
/// temporary file is removed when anything fails.
///
/// # Errors
/// [`FileError::NoFileName`] when the path has no file name,
/// [`FileError::Io`] (action `"write"`) when the write, flush or rename
/// failed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let name = path.file_name().ok_or_else(|| FileError::NoFileName {
        path: path.to_path_buf(),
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
    write().map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        FileError::Io {
            path: path.to_path_buf(),
            action: "write",
            source,
        }
    })
}

/// Removes the temporary files [`write_atomic`] of another process left
/// next to `path` when it was killed between creating and renaming one
/// (`.<name>.tmp<pid>`), and returns how many it removed. Best-effort: a
/// file that cannot be removed is left. For a caller that is the one writer
/// of `path` (a job's output), as [`write_atomic`] itself must not assume:
/// it would remove a concurrent writer's file.
pub fn remove_atomic_leftovers(path: &Path) -> usize {
    let (Some(name), Some(dir)) = (path.file_name(), path.parent()) else {
        return 0;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".tmp");
    let prefix = prefix.to_string_lossy().into_owned();
    let own = std::process::id().to_string();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.strip_prefix(&prefix).is_some_and(|pid| {
                !pid.is_empty() && pid != own && pid.bytes().all(|b| b.is_ascii_digit())
            })
        })
        .filter(|e| std::fs::remove_file(e.path()).is_ok())
        .count()
}

/// The `format` and `version` a versioned gmrnav file declares at its top
/// level, and how to tell the user when a file declares others.
#[derive(Debug, Clone, Copy)]
pub struct Header<'a> {
    /// The expected `format` tag.
    pub format: &'a str,
    /// The one `version` this build reads.
    pub version: u32,
    /// What such a file is, in messages: e.g. `"a gmrnav GMM file"`.
    pub kind: &'a str,
    /// Said right after a wrong `format` tag (may be empty), e.g.
    /// `" (a bare GMM file? use the `train` output)"`.
    pub wrong_format_hint: &'a str,
    /// Said right after an unsupported `version` (may be empty), e.g.
    /// `"; retrain with this build"`.
    pub version_hint: &'a str,
}

/// Why a file's header is not the expected one. The messages name the file
/// kind and the expected values, for the caller to wrap in its own error
/// with the file's name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum HeaderError {
    /// The `format` tag is another file's.
    #[error("format is \"{found}\", expected \"{expected}\": not {kind}{hint}")]
    WrongFormat {
        /// The tag found.
        found: String,
        /// The tag expected.
        expected: String,
        /// What the expected file is.
        kind: String,
        /// The header's `wrong_format_hint`.
        hint: String,
    },
    /// There is no `format` string.
    #[error("no \"format\" string: not {kind} (expected \"{expected}\")")]
    NoFormat {
        /// The tag expected.
        expected: String,
        /// What the expected file is.
        kind: String,
    },
    /// The `version` is not the one this build reads.
    #[error("version {found} is not supported (this build reads version {supported}){hint}")]
    UnsupportedVersion {
        /// The version found.
        found: u64,
        /// The version this build reads.
        supported: u32,
        /// The header's `version_hint`.
        hint: String,
    },
    /// There is no integer `version`.
    #[error("no integer \"version\" field")]
    NoVersion,
}

impl Header<'_> {
    /// Checks the `format` and `version` fields of a parsed JSON file.
    ///
    /// # Errors
    /// A missing or other `format` tag, or a missing or unsupported
    /// `version`.
    pub fn check(&self, doc: &serde_json::Value) -> Result<(), HeaderError> {
        self.check_fields(
            doc.get("format").and_then(|f| f.as_str()),
            doc.get("version").and_then(|v| v.as_u64()),
        )
    }

    /// Checks a `format` and `version` read from elsewhere than a JSON
    /// object (e.g. an MCAP metadata record, whose values are strings):
    /// `version` is `None` when absent or not an unsigned integer.
    ///
    /// # Errors
    /// As [`check`](Self::check).
    pub fn check_fields(
        &self,
        format: Option<&str>,
        version: Option<u64>,
    ) -> Result<(), HeaderError> {
        match format {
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
        match version {
            Some(v) if v == u64::from(self.version) => Ok(()),
            Some(found) => Err(HeaderError::UnsupportedVersion {
                found,
                supported: self.version,
                hint: self.version_hint.to_string(),
            }),
            None => Err(HeaderError::NoVersion),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn atomic_leftovers_of_other_processes_are_removed_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("model.json");
        write_atomic(&target, b"good").unwrap();
        let own = format!(".model.json.tmp{}", std::process::id());
        for n in [".model.json.tmp12", ".model.json.tmp999999", own.as_str()] {
            std::fs::write(dir.path().join(n), "half").unwrap();
        }
        // Not write_atomic's: a user's file, another target's leftover.
        for n in [".model.json.tmpx", ".other.json.tmp12", "model.json.tmp12"] {
            std::fs::write(dir.path().join(n), "keep").unwrap();
        }
        assert_eq!(remove_atomic_leftovers(&target), 2);
        let mut left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let mut want = vec![
            ".model.json.tmpx".to_string(),
            ".other.json.tmp12".into(),
            own,
            "model.json".into(),
            "model.json.tmp12".into(),
        ];
        want.sort();
        assert_eq!(left, want);
        assert_eq!(std::fs::read(&target).unwrap(), b"good");
        assert_eq!(remove_atomic_leftovers(Path::new("/")), 0);
    }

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
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "format is \"other\", expected \"fmt\": not a thing (use X)"
        );
        let e = h.check(&json!({"version": 3})).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no \"format\" string: not a thing (expected \"fmt\")"
        );
        let e = h
            .check(&json!({"format": "fmt", "version": 4}))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "version 4 is not supported (this build reads version 3); redo it"
        );
        let e = h
            .check(&json!({"format": "fmt", "version": 4_294_967_299_u64}))
            .unwrap_err();
        assert!(matches!(
            e,
            HeaderError::UnsupportedVersion {
                found: 4_294_967_299,
                ..
            }
        ));
        for doc in [
            json!({"format": "fmt", "version": "3"}),
            json!({"format": "fmt"}),
        ] {
            assert_eq!(h.check(&doc), Err(HeaderError::NoVersion));
            assert_eq!(
                h.check(&doc).unwrap_err().to_string(),
                "no integer \"version\" field"
            );
        }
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
    fn write_atomic_failures_name_the_path_and_say_why() {
        let e = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert!(matches!(e, FileError::NoFileName { .. }), "{e}");
        assert_eq!(e.reason(), "the path has no file name");
        assert_eq!(e.path(), Path::new("/"));
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no_such_folder").join("f.json");
        let e = write_atomic(&missing, b"x").unwrap_err();
        match &e {
            FileError::Io {
                path,
                action: "write",
                source,
            } => {
                assert_eq!(path, &missing);
                assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
            }
            other => panic!("not an Io error: {other:?}"),
        }
        assert!(e.reason().starts_with("cannot write: "), "{e}");
        assert!(
            e.to_string().starts_with(&missing.display().to_string()),
            "{e}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
