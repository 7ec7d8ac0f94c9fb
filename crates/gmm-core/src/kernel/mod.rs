//! The numeric core of gmm-core: the per-sample passes over a data set
//! that EM, the model queries and GMR's batch of means all run.
//!
//! - [`exact`]: component log-densities from the inverse Cholesky factors
//!   about each mean, in blocks of [`exact::BLOCK`] samples, the
//!   log-sum-exp, the M-step statistics fused into the same pass, and the
//!   fixed chunks that make every reduction independent of the thread
//!   count.
//! - [`quadratic`]: the fast pass for well-conditioned mixtures, every
//!   component's log-density as a linear function of shared quadratic
//!   features, with the precision bound that decides when it may run.
//! - [`lanes`]: dot-product micro-kernels on explicit two-lane vectors.
//! - [`fast_exp`]: e^x for x ≤ 0 on two lanes, for the log-sum-exp.
//! - [`exp_lanes`]: e^x for x ≤ 0 on eight lanes without a table, for
//!   GMR's batch (and any kernel written on eight-lane arrays).
//! - [`linalg`]: a Cholesky factorisation that refuses matrices singular
//!   to working precision, and the inverse of its lower factor.
//!
//! # Rules
//! Everything here is crate-private and trusts its inputs: the callers
//! (`em`, `queries`, `gmr`) check shapes and finiteness first, through
//! [`crate::checks`].

pub(crate) mod exact;
pub(crate) mod exp_lanes;
pub(crate) mod fast_exp;
pub(crate) mod lanes;
pub(crate) mod linalg;
pub(crate) mod quadratic;
