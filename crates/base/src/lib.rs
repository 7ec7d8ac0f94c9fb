//! The few primitives every gmrnav crate shares, each with one owner:
//!
//! - [`angle`]: wrapping an angle to (−π, π];
//! - [`seed`]: the SplitMix64 mixer that derives per-run seeds;
//! - [`file`](mod@file): the versioned files' `format`/`version` check and the
//!   atomic write, with a typed error that names the path.
//!
//! A leaf crate (no workspace dependencies), so that the math
//! (`gmm-core`), the world (`sim2d`) and the controllers (`control`) can
//! all use it without knowing each other.

pub mod angle;
pub mod file;
pub mod seed;
