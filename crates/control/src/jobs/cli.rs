//! What the `demo`, `train` and `track` binaries share: the exit code of a
//! job, reading a `--map` argument, and the progress bar drawn from a job's
//! [`Event`]s.
//!
//! # Choices
//! A map file without a `name` is named after its file stem by
//! [`Map::load`], so the name reaches every output the same way (messages,
//! figure titles, the MCAP metadata, `index.json`, `report.json`, the
//! model's `map_name`, its map digest), whether the map was read by a job
//! or by the Python bindings.

use std::path::Path;
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use sim2d::Map;

use crate::jobs::{Event, JobError, Progress};

/// The exit status of a job's result: 0 on success, else
/// [`JobError::code`] (2 bad input, 1 anything else).
pub fn status<T>(result: &Result<T, JobError>) -> u8 {
    match result {
        Ok(_) => 0,
        Err(e) => e.code(),
    }
}

/// Prints a failed job's error as `<program>: error: …` on stderr and
/// returns the exit code of [`status`].
pub fn exit_code<T>(program: &str, result: &Result<T, JobError>) -> ExitCode {
    if let Err(e) = result {
        eprintln!("{program}: error: {e}");
    }
    ExitCode::from(status(result))
}

/// Loads `arg` as a builtin map name (`task1`, `task2`) or, when it looks
/// like a path (ends in `.json`, has a `/`, or is an existing file), a map file. A map
/// file without a `name` gets its file stem as name (module `# Choices`).
///
/// # Errors
/// [`JobError::BadInput`]: the map is unknown, unreadable or invalid; the
/// message starts with `--map <arg>`.
pub fn load_map(arg: &str) -> Result<Map, JobError> {
    let path = Path::new(arg);
    // A folder named like a builtin map (the README's `runs/task1` layout
    // run from `runs/`, say) is not a map file: only an existing *file*
    // shadows a builtin name.
    let looks_like_path = arg.ends_with(".json") || arg.contains('/') || path.is_file();
    let map = if looks_like_path {
        Map::load(path)
    } else {
        Map::builtin(arg)
    };
    map.map_err(|e| {
        JobError::bad(format!(
            "--map {arg}: {e} (use a builtin name ({}) or the path of a JSON map)",
            Map::BUILTIN.join(", ")
        ))
    })
}

/// A [`Progress`] that draws a job's events as a terminal progress bar on
/// stderr (hidden when stderr is not a terminal; notes are then printed
/// as lines).
#[derive(Debug)]
pub struct Bar {
    bar: ProgressBar,
    /// What a step is, shown after the count.
    unit: &'static str,
}

impl Bar {
    /// A bar that appears at the job's first [`Event::Begin`].
    pub fn new() -> Self {
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        Self { bar, unit: "" }
    }

    /// Removes the bar after a success; leaves it on screen, where it
    /// stopped, after a failure.
    pub fn finish<T>(&self, result: &Result<T, JobError>) {
        if result.is_ok() {
            self.bar.finish_and_clear();
        } else {
            self.bar.abandon();
        }
    }
}

/// Runs `job` with a [`Bar`] as its progress sink, and removes the bar
/// (success) or leaves it where it stopped (failure) before returning.
pub fn with_bar<T>(
    job: impl FnOnce(&mut dyn Progress) -> Result<T, JobError>,
) -> Result<T, JobError> {
    let mut bar = Bar::new();
    let result = job(&mut bar);
    bar.finish(&result);
    result
}

impl Default for Bar {
    fn default() -> Self {
        Self::new()
    }
}

impl Progress for Bar {
    fn event(&mut self, event: Event) {
        match event {
            Event::Begin { label, total, unit } => {
                self.bar.set_prefix(label);
                self.bar.set_length(total);
                self.bar.set_position(0);
                self.unit = unit;
                self.bar.set_message(unit);
            }
            Event::Doing(what) => self.bar.set_message(format!("{} {what}", self.unit)),
            Event::Step => self.bar.inc(1),
            // indicatif drops lines printed on a hidden bar.
            Event::Note(msg) if self.bar.is_hidden() => eprintln!("{msg}"),
            Event::Note(msg) => self.bar.println(msg),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_status_is_0_on_success_2_for_bad_input_1_otherwise() {
        assert_eq!(status::<()>(&Ok(())), 0);
        assert_eq!(status::<()>(&Err(JobError::bad("--n 0"))), 2);
        assert_eq!(status::<()>(&Err(JobError::failed("gave up"))), 1);
    }

    #[test]
    fn a_map_file_without_a_name_is_named_after_its_stem() {
        let dir = tempfile::tempdir().unwrap();
        let mut doc: serde_json::Value =
            serde_json::from_str(&Map::builtin("task1").unwrap().to_json()).unwrap();
        doc.as_object_mut().unwrap().remove("name");
        let path = dir.path().join("corridor.json");
        std::fs::write(&path, doc.to_string()).unwrap();
        let map = load_map(path.to_str().unwrap()).unwrap();
        assert_eq!(map.name, "corridor");
        // A name in the file is kept.
        doc["name"] = "mine".into();
        std::fs::write(&path, doc.to_string()).unwrap();
        assert_eq!(load_map(path.to_str().unwrap()).unwrap().name, "mine");
        assert_eq!(load_map("task2").unwrap().name, "task2");
        let e = load_map("task9").unwrap_err();
        assert_eq!(e.code(), 2);
        assert!(e.to_string().starts_with("--map task9: "), "{e}");
    }
}
