//! The learned controllers: the paper's GMR tracking policy ([`tracking`]),
//! the desired trajectories it can follow ([`mod@reference`]), and the
//! time-free state policy ([`state`]).

pub mod reference;
pub mod state;
pub mod tracking;

pub use state::{StateConfig, StatePolicy};
pub use tracking::{PolicyConfig, TimeIndexing, TrackingPolicy};
