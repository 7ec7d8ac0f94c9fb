//! What the `demo`, `train` and `track` binaries share: the error that is
//! the user's to fix (exit code 2), the exit code of a run, and reading a
//! `--map` argument.

use std::path::Path;
use std::process::ExitCode;

use sim2d::Map;

/// An error that is the user's to fix (bad arguments, missing or unusable
/// input files): exit code 2. Its message names the argument.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Prints a failed run's error chain as `<program>: error: ...` and returns
/// the exit code: 0 on success, 2 when the error is a [`BadInput`], 1
/// otherwise.
pub fn exit_code(program: &str, result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{program}: error: {e:#}");
            if e.downcast_ref::<BadInput>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// Loads `arg` as a builtin map name (`task1`, `task2`) or, when it looks
/// like a path (ends in `.json`, has a `/`, or exists), a map file.
///
/// # Errors
/// The map is unknown, unreadable or invalid; the message starts with
/// `--map <arg>`.
pub fn load_map(arg: &str) -> Result<Map, BadInput> {
    let path = Path::new(arg);
    let looks_like_path = arg.ends_with(".json") || arg.contains('/') || path.exists();
    let map = if looks_like_path {
        Map::load(path)
    } else {
        Map::builtin(arg)
    };
    map.map_err(|e| {
        BadInput(format!(
            "--map {arg}: {e} (use a builtin name, task1 or task2, or the path of a JSON map)"
        ))
    })
}
