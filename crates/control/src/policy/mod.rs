//! The learned controllers: the paper's GMR tracking policy ([`tracking`])
//! and the desired trajectories it can follow ([`mod@reference`]).

pub mod kind;
pub mod reference;
pub mod tracking;

pub use kind::{PolicyKind, PolicySelection};
pub use tracking::{PolicyConfig, TimeIndexing, TrackingPolicy};
