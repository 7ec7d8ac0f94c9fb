//! The jobs behind the binaries, as library functions: `track` ([`track`]),
//! with what the binaries share: exit codes and `--map` parsing ([`cli`]) and
//! output folders replaced whole ([`staging`]).

pub mod cli;
pub mod staging;
pub mod track;
