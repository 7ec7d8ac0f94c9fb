//! DTW against a hand example and a brute-force search over every monotone
//! alignment path.

use gmm_core::dtw::{dtw, dtw_multi};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// Minimum cost over all paths from (0,0) to (n−1,m−1) with steps (1,1),
/// (1,0), (0,1) that stay in the band, by exhaustive recursion.
fn brute_force(cost: &dyn Fn(usize, usize) -> f64, n: usize, m: usize, band: usize) -> f64 {
    fn go(
        cost: &dyn Fn(usize, usize) -> f64,
        i: usize,
        j: usize,
        n: usize,
        m: usize,
        band: usize,
    ) -> f64 {
        if i.abs_diff(j) > band {
            return f64::INFINITY;
        }
        let here = cost(i, j);
        if i == n - 1 && j == m - 1 {
            return here;
        }
        let mut best = f64::INFINITY;
        if i + 1 < n && j + 1 < m {
            best = best.min(go(cost, i + 1, j + 1, n, m, band));
        }
        if i + 1 < n {
            best = best.min(go(cost, i + 1, j, n, m, band));
        }
        if j + 1 < m {
            best = best.min(go(cost, i, j + 1, n, m, band));
        }
        here + best
    }
    go(cost, 0, 0, n, m, band)
}

fn check_path(path: &[(usize, usize)], n: usize, m: usize, band: usize) {
    assert_eq!(path[0], (0, 0));
    assert_eq!(*path.last().unwrap(), (n - 1, m - 1));
    for w in path.windows(2) {
        let (di, dj) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
        assert!(
            matches!((di, dj), (1, 1) | (1, 0) | (0, 1)),
            "bad step {w:?}"
        );
    }
    assert!(path.iter().all(|(i, j)| i.abs_diff(*j) <= band));
}

#[test]
fn hand_example() {
    // a = 0 3 4 4 1, b = 0 4 1: the unique best alignment matches 0–0,
    // (3,4,4)–4 and 1–1 with cost |3−4| = 1 (3–0 would cost 3).
    let r = dtw(&[0.0, 3.0, 4.0, 4.0, 1.0], &[0.0, 4.0, 1.0], None).unwrap();
    assert_eq!(r.distance, 1.0);
    assert_eq!(r.path, vec![(0, 0), (1, 1), (2, 1), (3, 1), (4, 2)]);
    // Aligned: a = 0 3 4 4 1, b = 0 4 4 4 1.
    let (a, b) = ([0.0, 3.0, 4.0, 4.0, 1.0], [0.0, 4.0, 4.0, 4.0, 1.0]);
    let (ma, mb) = (12.0 / 5.0, 13.0 / 5.0);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    let want = cov / (va * vb).sqrt();
    assert!((r.correlation.unwrap() - want).abs() < 1e-15);

    // Identical signals shifted in time align at zero cost, correlation 1.
    let r = dtw(&[0.0, 0.0, 1.0, 2.0, 1.0], &[0.0, 1.0, 2.0, 1.0, 1.0], None).unwrap();
    assert_eq!(r.distance, 0.0);
    assert!((r.correlation.unwrap() - 1.0).abs() < 1e-15);
    // A constant signal has no correlation.
    assert_eq!(
        dtw(&[1.0, 1.0], &[1.0, 2.0], None).unwrap().correlation,
        None
    );
}

#[test]
fn errors_for_bad_input() {
    assert!(
        dtw(&[], &[1.0], None)
            .unwrap_err()
            .to_string()
            .contains("empty")
    );
    assert!(dtw(&[1.0], &[], None).is_err());
    assert!(
        dtw(&[1.0, f64::NAN], &[1.0], None)
            .unwrap_err()
            .to_string()
            .contains("sample 1")
    );
    let err = dtw(&[1.0; 10], &[1.0; 4], Some(5)).unwrap_err().to_string();
    assert!(err.contains("band") && err.contains("6"), "{err}");
    assert!(dtw(&[1.0; 10], &[1.0; 4], Some(6)).is_ok());
    let a = DMatrix::zeros(3, 2);
    assert!(dtw_multi(&a, &DMatrix::zeros(3, 3), None).is_err());
    assert!(dtw_multi(&a, &DMatrix::zeros(0, 2), None).is_err());
    let mut bad = DMatrix::zeros(3, 2);
    bad[(2, 1)] = f64::NAN;
    assert!(matches!(
        dtw_multi(&a, &bad, None),
        Err(gmm_core::GmmError::NonFinite { row: 2, col: 1, .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn scalar_dtw_is_the_brute_force_minimum(
        a in prop::collection::vec(-3.0f64..3.0, 1..7),
        b in prop::collection::vec(-3.0f64..3.0, 1..7),
        extra in 0usize..4,
        banded in any::<bool>(),
    ) {
        let band = if banded { a.len().abs_diff(b.len()) + extra } else { usize::MAX };
        let r = dtw(&a, &b, banded.then_some(band)).unwrap();
        let cost = |i: usize, j: usize| (a[i] - b[j]).abs();
        let want = brute_force(&cost, a.len(), b.len(), band);
        prop_assert!((r.distance - want).abs() < 1e-12, "{} vs brute force {}", r.distance, want);
        check_path(&r.path, a.len(), b.len(), band);
        let along: f64 = r.path.iter().map(|&(i, j)| cost(i, j)).sum();
        prop_assert!((along - r.distance).abs() < 1e-12);
        if let Some(c) = r.correlation {
            prop_assert!((-1.0..=1.0).contains(&c));
        }
    }

    #[test]
    fn multivariate_dtw_is_the_brute_force_minimum(
        a in prop::collection::vec(-3.0f64..3.0, 2..13),
        b in prop::collection::vec(-3.0f64..3.0, 2..13),
    ) {
        // Rows of two columns; truncate odd lengths.
        let (n, m) = (a.len() / 2, b.len() / 2);
        let am = DMatrix::from_row_slice(n, 2, &a[..2 * n]);
        let bm = DMatrix::from_row_slice(m, 2, &b[..2 * m]);
        let r = dtw_multi(&am, &bm, None).unwrap();
        let cost = |i: usize, j: usize| (am.row(i) - bm.row(j)).norm();
        let want = brute_force(&cost, n, m, usize::MAX);
        prop_assert!((r.distance - want).abs() < 1e-12);
        check_path(&r.path, n, m, usize::MAX);
        prop_assert_eq!(r.correlations.len(), 2);
        // One column is the scalar DTW when the other is zero.
        let az = DMatrix::from_fn(n, 2, |i, c| if c == 0 { am[(i, 0)] } else { 0.0 });
        let bz = DMatrix::from_fn(m, 2, |j, c| if c == 0 { bm[(j, 0)] } else { 0.0 });
        let s = dtw(am.column(0).as_slice(), bm.column(0).as_slice(), None).unwrap();
        let mz = dtw_multi(&az, &bz, None).unwrap();
        prop_assert!((mz.distance - s.distance).abs() < 1e-12);
        prop_assert_eq!(mz.path, s.path);
    }
}
