//! The learned controllers: the paper's GMR tracking policy ([`tracking`]),
//! the desired trajectories it can follow ([`mod@reference`]), the
//! time-free state policy ([`state`]), the TP-GMM policies ([`tpgmm`]), and how `track --policy` names and
//! builds them ([`kind`]).

pub mod kind;
pub mod reference;
pub mod state;
pub mod tpgmm;
pub mod tracking;

pub use kind::{PolicyKind, PolicySelection};
pub use state::{StateConfig, StatePolicy};
pub use tpgmm::{TpGmmMapPolicy, TpGmmPolicy};
pub use tracking::{PolicyConfig, TimeIndexing, TrackingPolicy};
