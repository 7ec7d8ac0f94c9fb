//! Learning: recorded demonstrations (listed in [`demo_index`]) become a
//! dataset ([`dataset`]), EM fits one GMM per variable ([`training`]), and
//! the fits are bundled with what the policy needs into the versioned model
//! file ([`policy_model`]).

pub mod dataset;
pub mod demo_index;
pub mod policy_model;
pub mod training;
