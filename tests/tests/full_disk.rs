//! The jobs on a full disk: each of `demo`, `train` and `track` runs once on
//! a small tmpfs, then again with the disk filled; the second run fails with
//! an I/O error that names the path and the cause, and the first run's
//! outputs are intact, with no partial output left.
//!
//! Mounting a tmpfs needs root (`mount -t tmpfs`): elsewhere the test says
//! why it is skipped and passes.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use control::jobs::{JobError, demo, track, train};

/// A tmpfs mounted on a temporary folder, unmounted when dropped.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// Mounts a tmpfs of `size` (e.g. `"16m"`), or says why it cannot.
    fn mount(size: &str) -> Result<Self, String> {
        let uid = Command::new("id")
            .arg("-u")
            .output()
            .map_err(|e| format!("cannot run `id -u`: {e}"))?;
        let uid = String::from_utf8_lossy(&uid.stdout).trim().to_string();
        if uid != "0" {
            return Err(format!("not root (uid {uid}): cannot mount a tmpfs"));
        }
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .output()
            .map_err(|e| format!("cannot run `mount`: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "`mount -t tmpfs` failed (no CAP_SYS_ADMIN in this container?): {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        Ok(Self { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

/// Fills the disk of `dir` with a file, then frees `keep` bytes of it.
fn fill(dir: &Path, keep: u64) -> PathBuf {
    let path = dir.join("filler");
    let mut f = std::fs::File::create(&path).unwrap();
    let chunk = vec![0u8; 64 * 1024];
    let mut len = 0u64;
    loop {
        match f.write(&chunk) {
            Ok(0) | Err(_) => break,
            Ok(n) => len += n as u64,
        }
    }
    f.set_len(len.saturating_sub(keep)).unwrap();
    f.sync_all().unwrap();
    path
}

/// Every file under `dir` but the filler, with its bytes (hidden leftovers
/// included: there must be none).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if p.file_name().is_some_and(|n| n != "filler") {
                out.insert(
                    p.strip_prefix(root).unwrap().into(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The failure of a job on the full disk: an I/O error naming a path on
/// that disk and the cause.
fn assert_disk_full(job: &str, r: Result<(), JobError>, disk: &Path) {
    let e = r.expect_err(&format!("{job} succeeded on a full disk"));
    let msg = e.to_string();
    eprintln!("{job} on a full disk: exit code {}: {msg}", e.code());
    assert!(
        msg.contains("No space left on device") || msg.contains("os error 28"),
        "{job}: the message does not say the disk is full: {msg}"
    );
    assert!(
        msg.contains(&disk.display().to_string()),
        "{job}: the message does not name the path: {msg}"
    );
}

#[test]
fn a_full_disk_is_an_io_error_naming_the_path_and_loses_nothing() {
    let disk = match Tmpfs::mount("16m") {
        Ok(d) => d,
        Err(why) => {
            eprintln!("SKIPPED full-disk test: {why}");
            return;
        }
    };
    let runs = disk.path().join("task1");
    let demo_opts = demo::Options {
        n: 2,
        ..demo::Options::new("task1", &runs)
    };
    let train_opts = train::Options {
        ks: vec![1, 2],
        ..train::Options::new(&runs)
    };
    let track_opts = track::Options {
        n: Some(1),
        max_time: 5.0,
        ..track::Options::new(runs.join("model.json"), "task1")
    };
    demo::run(&demo_opts, &mut ()).unwrap();
    train::run(&train_opts, &mut ()).unwrap();
    track::run(&track_opts, &mut ()).unwrap();
    let before = snapshot(disk.path());
    // The demo job needs 1.4 MB for its first recording; the others fail at
    // their first write.
    for (job, keep) in [("demo", 256 * 1024), ("train", 0), ("track", 0)] {
        let filler = fill(disk.path(), keep);
        let r = match job {
            "demo" => demo::run(&demo_opts, &mut ()).map(drop),
            "train" => train::run(&train_opts, &mut ()).map(drop),
            _ => track::run(&track_opts, &mut ()).map(drop),
        };
        assert_disk_full(job, r, disk.path());
        assert_eq!(
            snapshot(disk.path()),
            before,
            "{job} on a full disk changed or left files"
        );
        std::fs::remove_file(filler).unwrap();
    }
}
