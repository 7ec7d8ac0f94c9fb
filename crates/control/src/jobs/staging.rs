//! Output folders replaced whole: a job writes into a fresh temporary folder
//! next to its destination and swaps it in only when everything is written,
//! so an interrupted or failed run leaves the previous output intact.
//!
//! For a destination `dir/name`, the temporary folder is
//! `dir/.name.tmp-<pid>` and the previous output is moved aside to
//! `dir/.name.old-<pid>` during the swap. The next [`fresh_tmp`] of the same
//! destination removes such leftovers of interrupted runs (one writer per
//! destination is assumed).

use std::path::{Path, PathBuf};

/// A staging step that failed: what it tried on which path, and why.
#[derive(Debug, thiserror::Error)]
#[error("{action} {}: {source}", path.display())]
pub struct StagingError {
    /// What was being done, e.g. `"cannot create the folder"`.
    pub action: &'static str,
    /// The path it was done to.
    pub path: PathBuf,
    /// The underlying failure.
    #[source]
    pub source: std::io::Error,
}

fn fail(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> StagingError {
    let path = path.to_path_buf();
    move |source| StagingError {
        action,
        path,
        source,
    }
}

/// The folder `dest` is in (`.` for a bare name) and its last component.
fn split(dest: &Path) -> Result<(&Path, String), StagingError> {
    let parent = dest
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = dest
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .ok_or_else(|| {
            fail("cannot stage", dest)(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a folder name",
            ))
        })?;
    Ok((parent, name))
}

/// Creates `dest`'s parent folder, removes leftovers `.<name>.*` of
/// interrupted runs there, and creates a fresh temporary folder for the
/// new contents of `dest`.
///
/// Leftovers are removed best-effort: one that cannot be removed does not
/// stop the run (the temporary folder's name carries the process id).
///
/// # Errors
/// `dest` has no folder name, or the parent or the temporary folder cannot
/// be created (the destination is not writable).
pub fn fresh_tmp(dest: &Path) -> Result<PathBuf, StagingError> {
    let (parent, name) = split(dest)?;
    std::fs::create_dir_all(parent).map_err(fail("cannot create the folder", parent))?;
    if let Ok(entries) = std::fs::read_dir(parent) {
        let prefix = format!(".{name}.");
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
    }
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    std::fs::create_dir(&tmp).map_err(fail("cannot create the folder", &tmp))?;
    Ok(tmp)
}

/// Replaces `dest` by `tmp` (from [`fresh_tmp`]), keeping the previous
/// `dest` aside until the new one is in place.
///
/// # Errors
/// A rename fails; `dest` then still holds the previous output, or (if
/// only the second rename failed) it is at `.<name>.old-<pid>` next to it.
pub fn swap_in(tmp: &Path, dest: &Path) -> Result<(), StagingError> {
    let (_, name) = split(dest)?;
    let old = dest.with_file_name(format!(".{name}.old-{}", std::process::id()));
    if dest.exists() {
        std::fs::rename(dest, &old).map_err(fail("cannot move aside", dest))?;
    }
    std::fs::rename(tmp, dest).map_err(fail("cannot move into place", dest))?;
    if old.exists() {
        // The new output is in place; a leftover is removed by the next run.
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swap_replaces_the_folder_and_leaves_no_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        std::fs::create_dir(&dest).unwrap();
        std::fs::write(dest.join("old.txt"), "old").unwrap();
        // A leftover of an interrupted run is removed.
        std::fs::create_dir(dir.path().join(".out.tmp-1")).unwrap();
        let tmp = fresh_tmp(&dest).unwrap();
        std::fs::write(tmp.join("new.txt"), "new").unwrap();
        // The previous output is untouched until the swap.
        assert!(dest.join("old.txt").exists());
        swap_in(&tmp, &dest).unwrap();
        assert!(dest.join("new.txt").exists());
        assert!(!dest.join("old.txt").exists());
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["out"]);
    }

    #[test]
    fn an_unwritable_destination_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, "").unwrap();
        let e = fresh_tmp(&file.join("out")).unwrap_err();
        assert_eq!(e.path, file);
        assert!(e.to_string().starts_with("cannot create the folder"), "{e}");
        let e = fresh_tmp(Path::new("/")).unwrap_err();
        assert!(e.to_string().contains("not a folder name"), "{e}");
    }
}
