//! The numeric core of gmm-core: the per-sample passes over a data set
//! that EM, the model queries and GMR's batch of means all run.
//!
//! - [`exact`]: component log-densities from the inverse Cholesky factors
//!   about each mean, in blocks of [`exact::BLOCK`] samples, the
//!   log-sum-exp, the M-step statistics fused into the same pass, and the
//!   fixed chunks that make every reduction independent of the thread
//!   count.
//! - [`exact_simd`]: [`exact`]'s chunk pass on 512-bit registers where
//!   the CPU has AVX-512F, bit for bit the two-lane body's result (every
//!   fitted model is the same on either).
//! - [`zmm`]: the AVX-512 loads, stores and masks both 512-bit bodies use.
//! - [`quadratic`]: the fast pass for well-conditioned mixtures, every
//!   component's log-density as a linear function of shared quadratic
//!   features, with the precision bound that decides when it may run.
//! - [`lanes`]: dot-product micro-kernels on explicit two-lane vectors.
//!   Its AVX-512 body (`quadratic::simd`) runs the whole chunk pass on
//!   512-bit registers where the CPU has AVX-512F.
//! - [`fast_exp`]: e^x for x ≤ 0 on two lanes, for the log-sum-exp.
//! - [`exp_x8`]: the same e^x on the eight lanes of an AVX-512 register,
//!   bit for bit (EM's AVX-512 body: its log-sum-exp then equals the
//!   other bodies').
//! - [`exp_lanes`]: e^x for x ≤ 0 on eight lanes without a table, written
//!   as plain loops the compiler vectorises for whichever body
//!   `multiversion` picks (GMR's batch). Three kernels for one function,
//!   kept apart by the precision contracts: [`exp_x8`] must give
//!   [`fast_exp`]'s bits inside hand-written AVX-512 code (EM is
//!   bit-identical across its bodies); [`exp_lanes`] must compile for
//!   every body without `unsafe`. Moving EM to [`exp_lanes`] would change
//!   the bits of every fitted model; moving GMR to the table would change
//!   GMR's batch results and, as measured there, cost more per vector
//!   than the longer polynomial saves.
//! - [`linalg`]: a Cholesky factorisation that refuses matrices singular
//!   to working precision, and the inverse of its lower factor.
//!
//! # Rules
//! Everything here is crate-private (but `quadratic::Body`, re-exported
//! by `em::bench`) and trusts its inputs: the callers
//! (`em`, `queries`, `gmr`) check shapes and finiteness first, through
//! [`crate::checks`].

pub(crate) mod exact;
#[cfg(target_arch = "x86_64")]
pub(crate) mod exact_simd;
pub(crate) mod exp_lanes;
pub(crate) mod exp_x8;
pub(crate) mod fast_exp;
pub(crate) mod lanes;
pub(crate) mod linalg;
pub(crate) mod quadratic;
#[cfg(target_arch = "x86_64")]
pub(crate) mod zmm;
