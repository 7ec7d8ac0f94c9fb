//! Shared helpers for the criterion benchmarks in `benches/`.

pub mod gmr_model;
