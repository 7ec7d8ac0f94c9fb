//! Trajectory preprocessing: hand cases, error cases, and Savitzky–Golay /
//! unwrap against scipy / numpy (fixtures from
//! `fixtures/gen_gmr_fixtures.py`).

use gmm_core::GmmError;
use gmm_core::trajectory::{
    moving_average, moving_average_columns, resample_uniform, savitzky_golay,
    savitzky_golay_columns, trim_still, unwrap_angles,
};
use nalgebra::DMatrix;
use serde_json::Value;

#[path = "support/fixture.rs"]
mod fixture;
use fixture::{max_abs_diff, vec_of};

fn fixtures() -> Value {
    serde_json::from_str(include_str!("../fixtures/trajectory_fixtures.json")).unwrap()
}

#[test]
fn savitzky_golay_matches_scipy_interp_mode() {
    let fx = fixtures();
    let cases = fx["savgol"].as_array().unwrap();
    assert!(cases.len() >= 6);
    for (i, c) in cases.iter().enumerate() {
        let x = vec_of(&c["x"]);
        let window = c["window"].as_u64().unwrap() as usize;
        let order = c["polyorder"].as_u64().unwrap() as usize;
        let y = savitzky_golay(&x, window, order).unwrap();
        let want = vec_of(&c["expected"]);
        let err = max_abs_diff(&y, &want);
        assert!(
            err < 1e-11,
            "case {i} (window {window}, order {order}): {err:e}"
        );
    }
}

#[test]
fn unwrap_matches_numpy() {
    let fx = fixtures();
    for (i, c) in fx["unwrap"].as_array().unwrap().iter().enumerate() {
        let got = unwrap_angles(&vec_of(&c["x"])).unwrap();
        let want = vec_of(&c["expected"]);
        // Same operations in the same order as numpy; the tolerance only
        // absorbs serde_json's last-bit rounding when it parses the fixture.
        let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let err = max_abs_diff(&got, &want);
        assert!(err <= 4.0 * f64::EPSILON * scale, "case {i}: {err:e}");
    }
}

#[test]
fn savitzky_golay_reproduces_polynomials_and_validates() {
    // A cubic is reproduced exactly by any order ≥ 3, edges included.
    let x: Vec<f64> = (0..30)
        .map(|i| {
            let t = i as f64 * 0.1;
            1.0 - 2.0 * t + 0.5 * t * t - 0.1 * t * t * t
        })
        .collect();
    let y = savitzky_golay(&x, 9, 3).unwrap();
    assert!(max_abs_diff(&x, &y) < 1e-12);
    assert!(
        savitzky_golay(&x, 8, 3)
            .unwrap_err()
            .to_string()
            .contains("window")
    );
    assert!(
        savitzky_golay(&x, 5, 5)
            .unwrap_err()
            .to_string()
            .contains("polyorder")
    );
    assert!(
        savitzky_golay(&x, 31, 2)
            .unwrap_err()
            .to_string()
            .contains("window")
    );
    assert!(savitzky_golay(&[], 1, 0).is_err());
    assert!(
        savitzky_golay(&[1.0, f64::NAN, 2.0], 3, 1)
            .unwrap_err()
            .to_string()
            .contains("sample 1")
    );
    let m = DMatrix::from_fn(30, 2, |r, c| x[r] * (c + 1) as f64);
    let ym = savitzky_golay_columns(&m, 9, 3).unwrap();
    assert!((ym.column(1) - m.column(1)).amax() < 1e-12);
}

#[test]
fn moving_average_hand_values_and_edges() {
    let x = [1.0, 2.0, 6.0, 4.0, 5.0];
    let y = moving_average(&x, 3).unwrap();
    assert_eq!(y, vec![1.0, 3.0, 4.0, 5.0, 5.0]);
    let y = moving_average(&x, 5).unwrap();
    // Symmetric shrinking: ends kept, second sample uses a 3-window.
    assert_eq!(y, vec![1.0, 3.0, 18.0 / 5.0, 5.0, 5.0]);
    assert_eq!(moving_average(&x, 1).unwrap(), x.to_vec());
    // A linear ramp is unchanged.
    let ramp: Vec<f64> = (0..20).map(|i| 0.5 * i as f64 - 3.0).collect();
    assert!(max_abs_diff(&moving_average(&ramp, 7).unwrap(), &ramp) < 1e-12);
    for w in [0, 2, 7] {
        let err = moving_average(&x, w).unwrap_err();
        assert!(
            matches!(err, GmmError::InvalidParameter { name: "window", .. }),
            "{err}"
        );
    }
    assert!(moving_average(&[], 1).is_err());
    assert!(moving_average(&[0.0, f64::INFINITY], 1).is_err());
    let m = DMatrix::from_row_slice(5, 1, &x);
    assert_eq!(
        moving_average_columns(&m, 3).unwrap().as_slice(),
        &[1.0, 3.0, 4.0, 5.0, 5.0]
    );
}

#[test]
fn trim_cuts_still_head_and_tail() {
    let t: Vec<f64> = (0..8).map(|i| i as f64 * 0.5).collect();
    // Still, still, moving ×3, still in the middle, moving, still tail.
    let x = [0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 3.0, 3.0];
    let p = DMatrix::from_fn(8, 2, |r, c| if c == 0 { x[r] } else { 0.5 * x[r] });
    let r = trim_still(&t, &p, 0.1).unwrap();
    assert_eq!(r, 2..7);
    // A threshold nothing reaches is an error that says so.
    let err = trim_still(&t, &p, 100.0).unwrap_err();
    assert!(err.to_string().contains("no segment"), "{err}");
    assert!(trim_still(&t, &p, -1.0).is_err());
    assert!(trim_still(&t[..7], &p, 0.1).is_err());
    assert!(trim_still(&[0.0], &DMatrix::zeros(1, 2), 0.1).is_err());
    let mut bad_t = t.clone();
    bad_t[3] = bad_t[2];
    assert!(
        trim_still(&bad_t, &p, 0.1)
            .unwrap_err()
            .to_string()
            .contains("increase")
    );
    let mut bad_p = p.clone();
    bad_p[(4, 1)] = f64::NAN;
    assert!(matches!(
        trim_still(&t, &bad_p, 0.1),
        Err(GmmError::NonFinite { row: 4, col: 1, .. })
    ));
}

#[test]
fn resample_interpolates_linearly_over_own_duration() {
    let t = [1.0, 2.0, 4.0];
    let v = DMatrix::from_row_slice(3, 2, &[0.0, 10.0, 1.0, 20.0, 3.0, 0.0]);
    let (tt, r) = resample_uniform(&t, &v, 4).unwrap();
    assert_eq!(tt, vec![1.0, 2.0, 3.0, 4.0]);
    assert_eq!(r.column(0).as_slice(), &[0.0, 1.0, 2.0, 3.0]);
    assert_eq!(r.column(1).as_slice(), &[10.0, 20.0, 10.0, 0.0]);
    let (tt, r) = resample_uniform(&t, &v, 200).unwrap();
    assert_eq!((tt.len(), r.nrows()), (200, 200));
    assert_eq!((tt[0], tt[199]), (1.0, 4.0));
    assert_eq!(r.row(199), v.row(2));
    assert!(tt.windows(2).all(|w| w[1] > w[0]));
    assert!(resample_uniform(&t, &v, 1).is_err());
    assert!(resample_uniform(&t[..2], &v, 5).is_err());
    assert!(resample_uniform(&[0.0, 0.0, 1.0], &v, 5).is_err());
    assert!(resample_uniform(&[0.0], &DMatrix::zeros(1, 1), 5).is_err());
}
