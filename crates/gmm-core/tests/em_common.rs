//! (shared helpers are in `em_support/mod.rs`; this file only checks that
//! the helpers themselves generate what they claim)

mod em_support;

#[test]
fn blobs_are_deterministic_and_shaped() {
    let a = em_support::blobs(50, 3, 2, 9);
    let b = em_support::blobs(50, 3, 2, 9);
    assert_eq!(a.shape(), (50, 3));
    assert_eq!(a, b);
    assert_ne!(a, em_support::blobs(50, 3, 2, 10));
}
