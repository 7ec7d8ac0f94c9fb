//! Helpers shared by the fixture tests (`gmr_fixtures.rs`,
//! `trajectory_tools.rs`): reading JSON fixture values and comparing
//! results with them.

use serde_json::Value;

/// A JSON array of numbers as a vector (panics on anything else: the
/// fixture file is then broken).
pub fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Largest absolute entry-wise difference of two equally long slices.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
