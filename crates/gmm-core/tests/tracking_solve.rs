//! The closed-form tracking solve against a numerical constrained
//! optimisation of the metric P, and its error cases.
//!
//! The reference keeps every variable (x, d_rg, d_ro, or x and the v_i) as
//! an unknown, writes the constraints as M z = e, and minimises −P by
//! solving the full KKT system with a pivoted LU. That method never forms
//! the closed form.

use gmm_core::GmmError;
use gmm_core::tracking::{
    AffineTerm, ConstrainedFusion, GaussianEstimate, TrackingSolve, TrackingState, TrackingTargets,
    fuse,
};
use nalgebra::{DMatrix, DVector, Matrix2};
use proptest::prelude::*;

/// Minimises Σ_i (z_{S_i} − t_i)ᵀ W_i (z_{S_i} − t_i) subject to M z = e,
/// with block i occupying z[offset_i .. offset_i + len_i], by solving the
/// whole KKT system [H Mᵀ; M 0]·(z, λ) = (W t, e) with a pivoted LU.
///
/// The system keeps every unknown and every constraint, so it shares none of
/// the closed form's algebra. (It was conjugate gradients projected onto
/// M z = e. On the case kept in tracking_solve.proptest-regressions, where
/// A has condition number 54, CG stopped 4e-6 short of the optimum.)
fn constrained_minimum(
    n: usize,
    blocks: &[(usize, DMatrix<f64>, DVector<f64>)],
    m: &DMatrix<f64>,
    e: &DVector<f64>,
) -> DVector<f64> {
    let c = m.nrows();
    let mut kkt = DMatrix::zeros(n + c, n + c);
    let mut rhs = DVector::zeros(n + c);
    for (off, w, t) in blocks {
        let k = t.len();
        kkt.view_mut((*off, *off), (k, k)).copy_from(w);
        rhs.rows_mut(*off, k).copy_from(&(w * t));
    }
    kkt.view_mut((0, n), (n, c)).copy_from(&m.transpose());
    kkt.view_mut((n, 0), (c, n)).copy_from(m);
    rhs.rows_mut(n, c).copy_from(e);
    let sol = kkt.lu().solve(&rhs).expect("the KKT system is regular");
    let z = sol.rows(0, n).into_owned();
    let viol = (m * &z - e).amax();
    let scale = 1.0 + m.amax() * z.amax() + e.amax();
    assert!(
        viol < 1e-12 * scale,
        "reference left the feasible set: {viol:e} (scale {scale:e})"
    );
    z
}

fn spd2(a: &[f64]) -> Matrix2<f64> {
    let l = Matrix2::new(a[0], 0.0, a[1], a[2]);
    l * l.transpose() + Matrix2::identity() * 0.1
}

fn dm2(m: &Matrix2<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(2, 2, m.as_slice())
}

fn dv(a: [f64; 2]) -> DVector<f64> {
    DVector::from_column_slice(&a)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-8 * (1.0 + b.abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn paper_solve_matches_numerical_constrained_optimum(
        pts in prop::collection::vec(-5.0f64..5.0, 10),
        ws in prop::collection::vec(-1.5f64..1.5, 9),
        with_obstacle in any::<bool>(),
        thetas in (-10.0f64..10.0, -10.0f64..10.0),
    ) {
        let state = TrackingState {
            x_k: [pts[0], pts[1]],
            theta_k: thetas.0,
            goal: [pts[2], pts[3]],
            obstacle_point: with_obstacle.then_some([pts[4], pts[5]]),
        };
        let t = TrackingTargets {
            x_hat: [pts[6], pts[7]],
            w_x: spd2(&ws[0..3]),
            theta_hat: thetas.1,
            d_rg_hat: [pts[8], pts[9]],
            w_rg: spd2(&ws[3..6]),
            d_ro_hat: [pts[9] * 0.3, pts[8] * 0.2],
            w_ro: spd2(&ws[6..9]),
        };
        let dt = 0.05;
        let sol = TrackingSolve::new(dt).unwrap().solve(&state, &t).unwrap();

        // z = (x, d_rg[, d_ro]); x + d_rg = o, x + d_ro = p.
        let n = if with_obstacle { 6 } else { 4 };
        let mut blocks = vec![
            (0, dm2(&t.w_x), dv(t.x_hat)),
            (2, dm2(&t.w_rg), dv(t.d_rg_hat)),
        ];
        let mut m = DMatrix::zeros(n - 2, n);
        let mut e = DVector::zeros(n - 2);
        for i in 0..2 {
            m[(i, i)] = 1.0;
            m[(i, 2 + i)] = 1.0;
            e[i] = state.goal[i];
        }
        if let Some(p) = state.obstacle_point {
            blocks.push((4, dm2(&t.w_ro), dv(t.d_ro_hat)));
            for i in 0..2 {
                m[(2 + i, i)] = 1.0;
                m[(2 + i, 4 + i)] = 1.0;
                e[2 + i] = p[i];
            }
        }
        let z = constrained_minimum(n, &blocks, &m, &e);
        for i in 0..2 {
            prop_assert!(close(sol.x_star[i], z[i]), "x*[{}]: closed form {} vs numerical {}", i, sol.x_star[i], z[i]);
            prop_assert!(close(sol.x_dot[i], (z[i] - state.x_k[i]) / dt));
        }
        // θ̇* = wrap(θ̂ − θ_k)/Δt: the shortest turn, at most π per step.
        let turn = sol.theta_dot * dt;
        prop_assert!(turn > -std::f64::consts::PI - 1e-12 && turn <= std::f64::consts::PI + 1e-12);
        let k = ((t.theta_hat - state.theta_k - turn) / (2.0 * std::f64::consts::PI)).round();
        prop_assert!((t.theta_hat - state.theta_k - turn - k * 2.0 * std::f64::consts::PI).abs() < 1e-9);
    }

    #[test]
    fn generic_fusion_matches_numerical_constrained_optimum(
        vals in prop::collection::vec(-2.0f64..2.0, 3 * (9 + 9 + 3 + 3)),
    ) {
        // Three estimates of 3-vectors v_i tied to x ∈ R³ by x = A_i v_i + b_i.
        let n = 3;
        let chunk = 9 + 9 + 3 + 3;
        let mut terms = Vec::new();
        for i in 0..3 {
            let c = &vals[i * chunk..(i + 1) * chunk];
            let a = DMatrix::from_column_slice(3, 3, &c[0..9]) + DMatrix::identity(3, 3) * 3.0;
            let l = DMatrix::from_column_slice(3, 3, &c[9..18]);
            let w = &l * l.transpose() + DMatrix::identity(3, 3) * 0.2;
            let w = (&w + w.transpose()) * 0.5;
            let est = GaussianEstimate::new(DVector::from_column_slice(&c[18..21]), w).unwrap();
            terms.push(AffineTerm { estimate: est, a, b: DVector::from_column_slice(&c[21..24]) });
        }
        let fused = fuse(&terms).unwrap();
        // z = (x, v_1, v_2, v_3); x − A_i v_i = b_i.
        let total = n * 4;
        let mut m = DMatrix::zeros(3 * n, total);
        let mut e = DVector::zeros(3 * n);
        let mut blocks = Vec::new();
        for (i, t) in terms.iter().enumerate() {
            let off = n * (i + 1);
            m.view_mut((n * i, 0), (n, n)).copy_from(&DMatrix::identity(n, n));
            m.view_mut((n * i, off), (n, n)).copy_from(&(-&t.a));
            e.rows_mut(n * i, n).copy_from(&t.b);
            blocks.push((off, t.estimate.precision.clone(), t.estimate.mean.clone()));
        }
        let z = constrained_minimum(total, &blocks, &m, &e);
        for i in 0..n {
            prop_assert!(close(fused.mean[i], z[i]), "x*[{}]: {} vs {}", i, fused.mean[i], z[i]);
        }
    }
}

fn targets() -> TrackingTargets {
    TrackingTargets {
        x_hat: [1.0, 2.0],
        w_x: Matrix2::identity(),
        theta_hat: 0.0,
        d_rg_hat: [5.0, 1.0],
        w_rg: Matrix2::identity() * 2.0,
        d_ro_hat: [0.5, 0.0],
        w_ro: Matrix2::identity(),
    }
}

fn state() -> TrackingState {
    TrackingState {
        x_k: [1.0, 2.0],
        theta_k: 0.0,
        goal: [6.0, 3.0],
        obstacle_point: None,
    }
}

#[test]
fn obstacle_term_is_dropped_without_an_obstacle() {
    let s = TrackingSolve::new(0.05).unwrap();
    let mut t = targets();
    let base = s.solve(&state(), &t).unwrap();
    // Without an obstacle its targets are never read, even if garbage.
    t.d_ro_hat = [f64::NAN, 0.0];
    t.w_ro = Matrix2::new(-1.0, 5.0, 0.0, f64::INFINITY);
    assert_eq!(s.solve(&state(), &t).unwrap(), base);
    assert_eq!(base.total_weight, Matrix2::identity() * 3.0);
}

#[test]
fn singular_total_weight_is_a_clear_error() {
    let s = TrackingSolve::new(0.05).unwrap();
    let mut t = targets();
    t.w_x = Matrix2::zeros();
    t.w_rg = Matrix2::new(1.0, 0.0, 0.0, 0.0); // nothing constrains y
    let err = s.solve(&state(), &t).unwrap_err();
    assert!(matches!(err, GmmError::Singular { .. }), "{err}");
    assert!(err.to_string().contains("total weight"), "{err}");

    let mut f = ConstrainedFusion::new(2).unwrap();
    f.add_direct(
        &GaussianEstimate::new(
            DVector::zeros(2),
            DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]),
        )
        .unwrap(),
    )
    .unwrap();
    assert!(matches!(f.solve(), Err(GmmError::Singular { .. })));
}

#[test]
fn bad_inputs_name_the_argument() {
    let s = TrackingSolve::new(0.05).unwrap();
    let mut st = state();
    st.x_k[1] = f64::NAN;
    assert!(
        s.solve(&st, &targets())
            .unwrap_err()
            .to_string()
            .contains("x_k")
    );
    let mut st = state();
    st.obstacle_point = Some([f64::INFINITY, 0.0]);
    assert!(
        s.solve(&st, &targets())
            .unwrap_err()
            .to_string()
            .contains("obstacle_point")
    );
    let mut t = targets();
    t.w_rg = Matrix2::new(1.0, 0.5, 0.0, 1.0);
    assert!(
        s.solve(&state(), &t)
            .unwrap_err()
            .to_string()
            .contains("w_rg")
    );
    let mut t = targets();
    t.w_x = Matrix2::new(1.0, 2.0, 2.0, 1.0); // indefinite
    assert!(
        s.solve(&state(), &t)
            .unwrap_err()
            .to_string()
            .contains("w_x")
    );
    for dt in [0.0, -1.0, f64::NAN] {
        assert!(
            TrackingSolve::new(dt)
                .unwrap_err()
                .to_string()
                .contains("dt")
        );
    }

    assert!(fuse(&[]).is_err());
    assert!(GaussianEstimate::new(DVector::zeros(2), DMatrix::identity(3, 3)).is_err());
    assert!(
        GaussianEstimate::new(DVector::zeros(2), -DMatrix::identity(2, 2))
            .unwrap_err()
            .to_string()
            .contains("negative eigenvalue")
    );
    assert!(GaussianEstimate::from_covariance(DVector::zeros(2), &DMatrix::zeros(2, 2)).is_err());
    let est = GaussianEstimate::new(DVector::zeros(2), DMatrix::identity(2, 2)).unwrap();
    let mut f = ConstrainedFusion::new(2).unwrap();
    let err = f
        .add_affine(&est, &DMatrix::zeros(2, 2), &DVector::zeros(2))
        .unwrap_err();
    assert!(matches!(err, GmmError::Singular { .. }));
    assert!(
        f.add_observation(&est, &DMatrix::identity(3, 2), &DVector::zeros(2))
            .is_err()
    );
    assert!(ConstrainedFusion::new(0).is_err());
}

#[test]
fn partial_observations_combine() {
    // Two scalar observations of different coordinates pin a 2-vector.
    let mut f = ConstrainedFusion::new(2).unwrap();
    let ex = GaussianEstimate::new(DVector::from_element(1, 3.0), DMatrix::identity(1, 1)).unwrap();
    let ey = GaussianEstimate::new(
        DVector::from_element(1, -1.0),
        DMatrix::identity(1, 1) * 4.0,
    )
    .unwrap();
    f.add_observation(
        &ex,
        &DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        &DVector::zeros(1),
    )
    .unwrap()
    .add_observation(
        &ey,
        &DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
        &DVector::from_element(1, 1.0),
    )
    .unwrap();
    let r = f.solve().unwrap();
    assert!((r.mean[0] - 3.0).abs() < 1e-15 && (r.mean[1] + 2.0).abs() < 1e-15);
    assert_eq!(
        r.precision,
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 4.0])
    );
    assert_eq!(f.n_terms(), 2);
}
