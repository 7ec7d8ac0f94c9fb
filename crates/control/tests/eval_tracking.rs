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

#[test]
fn band_width_is_a_tenth_or_the_length_difference() {
    use control::eval::tracking_experiment::band_width;
    assert_eq!(band_width(200, 200), 20);
    assert_eq!(band_width(201, 195), 21);
    assert_eq!(band_width(100, 60), 40);
    assert_eq!(band_width(1, 1), 1);
}

/// A copy delayed by 15 samples: unconstrained and banded DTW (band 22 ≥ 15)
/// both undo the delay; on the same clock the correlation is lower. A copy
/// delayed by far more than the band can be undone only by the unbanded warp.
#[test]
fn banded_and_same_clock_correlations_see_the_delay() {
    let rec: Vec<f64> = (0..200).map(|i| (i as f64 * 0.05).sin()).collect();
    let mut comp = vec![rec[0]; 15];
    comp.extend_from_slice(&rec);
    let c = compare_series(&comp, &rec).unwrap();
    assert!((c.banded_corr.unwrap() - 1.0).abs() < 1e-12);
    // Same clock: sin(0.05 i) against sin(0.05 (i − 15)) over 200 samples.
    let same = c.same_clock_corr.unwrap();
    assert!(same < 0.8 && same > 0.5, "same-clock corr {same}");
    // The same series on both sides: every correlation is 1.
    let c = compare_series(&rec, &rec).unwrap();
    assert_eq!(c.same_clock_corr, c.banded_corr);
    assert!((c.same_clock_corr.unwrap() - 1.0).abs() < 1e-12);
    // A copy delayed by 60 samples of a 300-sample series (band 30 < 60 of
    // shift but ≥ the length difference): the banded warp cannot undo it all.
    let long: Vec<f64> = (0..300).map(|i| (i as f64 * 0.03).sin()).collect();
    let mut late = vec![long[0]; 60];
    late.extend_from_slice(&long[..240]);
    let c = compare_series(&late, &long).unwrap();
    assert!(c.corr.unwrap() > 0.99, "unbanded {:?}", c.corr);
    assert!(
        c.banded_corr.unwrap() < c.corr.unwrap() - 0.01,
        "banded {:?} vs unbanded {:?}",
        c.banded_corr,
        c.corr
    );
}

#[test]
fn mean_commands_are_the_advance_along_the_heading_and_the_turn_rate() {
    use control::eval::tracking_experiment::mean_commands;
    // 0.1 m per 0.05 s along x facing +x: v = 2 m/s, ω = 0; then facing
    // +y while moving along x: no advance along the heading; a turn of
    // 0.1 rad in 0.05 s is ω = 2 rad/s.
    let path = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]];
    let c = mean_commands(&path, &[0.0, 0.0, 0.0], 0.05).unwrap();
    assert_eq!(c.len(), 2);
    assert!((c[0][0] - 2.0).abs() < 1e-12 && c[0][1] == 0.0, "{c:?}");
    let c = mean_commands(
        &path,
        &[
            std::f64::consts::FRAC_PI_2,
            1.670_796_326_794_896_6,
            1.670_796_326_794_896_6,
        ],
        0.05,
    )
    .unwrap();
    assert!(c[0][0].abs() < 1e-12, "{c:?}");
    assert!((c[0][1] - 2.0).abs() < 1e-9, "{c:?}");
    // Wrapped across ±π: a small turn, not a full one.
    let c = mean_commands(&path[..2], &[3.1, -3.1], 0.05).unwrap();
    assert!(
        (c[0][1] - (2.0 * std::f64::consts::PI - 6.2) / 0.05).abs() < 1e-9,
        "{c:?}"
    );
    // Bad input is named.
    let e = mean_commands(&path, &[0.0], 0.05).unwrap_err().to_string();
    assert!(e.contains("mean path") && e.contains("headings"), "{e}");
    let e = mean_commands(&path, &[0.0; 3], 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dt"), "{e}");
}
