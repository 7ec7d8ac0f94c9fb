//! `train`: fits the model (placeholder until the control crate lands).
fn main() {}
