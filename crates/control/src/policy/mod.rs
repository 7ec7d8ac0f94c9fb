//! The learned controllers: the paper's GMR tracking policy ([`tracking`]),
//! the desired trajectories it can follow ([`mod@reference`]), the
//! time-free state policy ([`state`]), and how `track --policy` names and
//! builds them ([`kind`]).

pub mod kind;
pub mod reference;
pub mod state;
pub mod tracking;

pub use kind::{PolicyKind, PolicySelection};
pub use state::{StateConfig, StatePolicy};
pub use tracking::{PolicyConfig, TimeIndexing, TrackingPolicy};
