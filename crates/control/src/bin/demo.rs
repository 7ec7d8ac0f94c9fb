//! `demo`: records demonstrations (placeholder until the control crate lands).
fn main() {}
