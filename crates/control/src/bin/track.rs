//! `track`: runs the learned GMR policy in closed loop (placeholder until the control crate lands).
fn main() {}
