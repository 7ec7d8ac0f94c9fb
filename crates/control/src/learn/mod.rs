//! Learning: recorded demonstrations (listed in [`demo_index`]) become a
//! dataset ([`dataset`]), EM fits one GMM per variable ([`training`]), and
//! the fits are bundled with what the policy needs into the versioned model
//! file ([`policy_model`]); the time-free state policy's rows and fit are
//! [`state_data`], the TP-GMM policies' frames and fit [`tpgmm_data`]; which way round the
//! obstacles each demonstration went, and the runs the time-indexed fits
//! keep, [`routes`].

pub mod dataset;
pub mod demo_index;
pub mod policy_model;
pub mod routes;
pub mod state_data;
pub mod tpgmm_data;
pub mod training;
