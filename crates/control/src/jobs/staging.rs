//! Output folders replaced whole: a job writes into a fresh temporary folder
//! next to its destination and swaps it in only when everything is written,
//! so an interrupted or failed run leaves the previous output intact.
//!
//! [`Staged`] is that folder as a guard: [`Staged::new`] creates it,
//! [`Staged::commit`] swaps it in, and dropping it uncommitted (an error
//! returned with `?`, a panic) removes it.
//!
//! For a destination `dir/name`, the temporary folder is
//! `dir/.name.tmp-<pid>` and the previous output is moved aside to
//! `dir/.name.old-<pid>` during the swap. The next [`Staged::new`] of the
//! same destination removes such leftovers of interrupted (killed) runs
//! (one writer per destination is assumed), after putting back a previous
//! output a run killed mid-swap left moved aside.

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

/// A staged output folder: written in place of `dest`, swapped in by
/// [`Staged::commit`], removed when dropped without it.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl Staged {
    /// Creates `dest`'s parent folder, removes leftovers `.<name>.*` of
    /// interrupted runs there, and creates a fresh temporary folder for
    /// the new contents of `dest`.
    ///
    /// Leftovers are removed best-effort: one that cannot be removed does
    /// not stop the run (the temporary folder's name carries the process
    /// id).
    ///
    /// # Errors
    /// `dest` has no folder name, or the parent or the temporary folder
    /// cannot be created (the destination is not writable).
    pub fn new(dest: &Path) -> Result<Self, StagingError> {
        Ok(Self {
            tmp: fresh_tmp(dest)?,
            dest: dest.to_path_buf(),
            committed: false,
        })
    }

    /// The temporary folder to write into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Where the folder goes on [`Staged::commit`].
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Replaces the destination by the staged folder, keeping the previous
    /// destination aside until the new one is in place.
    ///
    /// # Errors
    /// A rename fails; the staged folder is then removed, and the
    /// destination still holds the previous output, or (if only the second
    /// rename failed) it is at `.<name>.old-<pid>` next to it.
    pub fn commit(mut self) -> Result<(), StagingError> {
        swap_in(&self.tmp, &self.dest)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    /// An uncommitted folder is a partial output: removed, best-effort (a
    /// leftover is removed by the next [`Staged::new`]).
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// The temporary folder of [`Staged::new`].
fn fresh_tmp(dest: &Path) -> Result<PathBuf, StagingError> {
    let (parent, name) = split(dest)?;
    std::fs::create_dir_all(parent).map_err(fail("cannot create the folder", parent))?;
    let prefix = format!(".{name}.");
    // A run killed between the two renames of its swap left the previous
    // output moved aside and no destination: that output is put back, not
    // removed with the leftovers.
    if !dest.exists()
        && let Ok(entries) = std::fs::read_dir(parent)
    {
        let old = format!("{prefix}old-");
        if let Some(e) = entries
            .flatten()
            .find(|e| e.file_name().to_string_lossy().starts_with(&old))
        {
            std::fs::rename(e.path(), dest).map_err(fail("cannot restore", &e.path()))?;
        }
    }
    if let Ok(entries) = std::fs::read_dir(parent) {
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

/// The swap of [`Staged::commit`].
fn swap_in(tmp: &Path, dest: &Path) -> Result<(), StagingError> {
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

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn commit_replaces_the_folder_and_leaves_no_leftovers() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        std::fs::create_dir(&dest).unwrap();
        std::fs::write(dest.join("old.txt"), "old").unwrap();
        // A leftover of an interrupted run is removed.
        std::fs::create_dir(dir.path().join(".out.tmp-1")).unwrap();
        let staged = Staged::new(&dest).unwrap();
        assert_eq!(staged.dest(), dest);
        std::fs::write(staged.path().join("new.txt"), "new").unwrap();
        // The previous output is untouched until the swap.
        assert!(dest.join("old.txt").exists());
        staged.commit().unwrap();
        assert_eq!(names(&dest), ["new.txt"]);
        assert_eq!(names(dir.path()), ["out"]);
    }

    #[test]
    fn commit_creates_a_missing_destination() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("a/b");
        let staged = Staged::new(&dest).unwrap();
        std::fs::write(staged.path().join("x"), "x").unwrap();
        staged.commit().unwrap();
        assert_eq!(names(&dest), ["x"]);
        assert_eq!(names(&dir.path().join("a")), ["b"]);
    }

    #[test]
    fn dropping_without_commit_keeps_the_previous_output_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        std::fs::create_dir(&dest).unwrap();
        std::fs::write(dest.join("old.txt"), "old").unwrap();
        let staged = Staged::new(&dest).unwrap();
        let tmp = staged.path().to_path_buf();
        std::fs::create_dir(tmp.join("sub")).unwrap();
        std::fs::write(tmp.join("sub/new.txt"), "new").unwrap();
        // As an error returned with `?` mid-job would.
        drop(staged);
        assert!(!tmp.exists());
        assert_eq!(names(dir.path()), ["out"]);
        assert_eq!(names(&dest), ["old.txt"]);
        assert_eq!(
            std::fs::read_to_string(dest.join("old.txt")).unwrap(),
            "old"
        );
    }

    #[test]
    fn a_swap_killed_between_its_renames_gets_the_previous_output_back() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        // What a kill between `rename(dest, old)` and `rename(tmp, dest)`
        // leaves: the previous output aside, a complete staged folder.
        std::fs::create_dir(dir.path().join(".out.old-7")).unwrap();
        std::fs::write(dir.path().join(".out.old-7/old.txt"), "old").unwrap();
        std::fs::create_dir(dir.path().join(".out.tmp-7")).unwrap();
        let staged = Staged::new(&dest).unwrap();
        assert_eq!(names(&dest), ["old.txt"]);
        assert_eq!(names(dir.path()).len(), 2, "{:?}", names(dir.path()));
        drop(staged);
        assert_eq!(names(dir.path()), ["out"]);
        assert_eq!(
            std::fs::read_to_string(dest.join("old.txt")).unwrap(),
            "old"
        );
    }

    #[test]
    fn an_unwritable_destination_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("file");
        std::fs::write(&file, "").unwrap();
        let e = Staged::new(&file.join("out")).unwrap_err();
        assert_eq!(e.path, file);
        assert!(e.to_string().starts_with("cannot create the folder"), "{e}");
        let e = Staged::new(Path::new("/")).unwrap_err();
        assert!(e.to_string().contains("not a folder name"), "{e}");
    }
}
