//! Python bindings of gmrnav: conversions and errors only; every algorithm
//! lives in the Rust crates.
