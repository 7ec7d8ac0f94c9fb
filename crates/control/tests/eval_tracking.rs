//! The tracking experiment's metrics on cases with known answers.

use control::eval::tracking_experiment::{
    aligned_pairs, compare_series, distance_to_polyline, path_rmse,
};

#[test]
fn rmse_of_parallel_paths_is_their_offset() {
    let a: Vec<[f64; 2]> = (0..=100).map(|i| [i as f64 * 0.05, 1.0]).collect();
    let b: Vec<[f64; 2]> = (0..=37).map(|i| [i as f64 * 5.0 / 37.0, 1.03]).collect();
    assert!((path_rmse(&a, &b).unwrap() - 0.03).abs() < 1e-12);
    assert_eq!(path_rmse(&a, &a).unwrap(), 0.0);
}

#[test]
fn rmse_penalises_a_path_that_stops_half_way() {
    let full: Vec<[f64; 2]> = (0..=100).map(|i| [i as f64 * 0.04, 0.0]).collect();
    let half: Vec<[f64; 2]> = full[..=50].to_vec();
    let r = path_rmse(&full, &half).unwrap();
    // The expected points beyond x = 2 are 0..2 m from the actual end.
    let want = ((51..=100)
        .map(|i| (i as f64 * 0.04 - 2.0).powi(2))
        .sum::<f64>()
        / 152.0)
        .sqrt();
    assert!((r - want).abs() < 1e-12, "{r} vs {want}");
}

#[test]
fn distance_to_polyline_handles_segments_and_points() {
    let line = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    assert!((distance_to_polyline([0.5, 0.2], &line) - 0.2).abs() < 1e-15);
    assert!((distance_to_polyline([2.0, 0.5], &line) - 1.0).abs() < 1e-15);
    assert!((distance_to_polyline([-3.0, 4.0], &line) - 5.0).abs() < 1e-15);
    assert!((distance_to_polyline([3.0, 4.0], &[[0.0, 0.0]]) - 5.0).abs() < 1e-15);
}

#[test]
fn bad_paths_are_named() {
    let e = path_rmse(&[], &[[0.0, 0.0]]).unwrap_err().to_string();
    assert!(e.contains("expected path"), "{e}");
    let e = path_rmse(&[[0.0, 0.0]], &[[f64::NAN, 0.0]])
        .unwrap_err()
        .to_string();
    assert!(e.contains("actual path") && e.contains("point 0"), "{e}");
    assert!(compare_series(&[], &[1.0]).is_err());
}

#[test]
fn dtw_aligns_a_delayed_copy_exactly() {
    let rec: Vec<f64> = (0..200).map(|i| (i as f64 * 0.05).sin()).collect();
    let mut comp = vec![rec[0]; 15];
    comp.extend_from_slice(&rec);
    let c = compare_series(&comp, &rec).unwrap();
    assert!(c.dtw.abs() < 1e-12);
    assert!((c.corr.unwrap() - 1.0).abs() < 1e-12);
    let pairs = aligned_pairs(&comp, &rec, &c.path);
    assert!(pairs.iter().all(|p| p[0] == p[1]));
    // A scaled copy correlates perfectly but is a mean 0.5·|x| away.
    let half: Vec<f64> = rec.iter().map(|x| 0.5 * x).collect();
    let c = compare_series(&half, &rec).unwrap();
    assert!(c.dtw > 0.1);
    // A constant series has no correlation (None, not NaN).
    assert_eq!(compare_series(&[0.0; 10], &rec).unwrap().corr, None);
}
