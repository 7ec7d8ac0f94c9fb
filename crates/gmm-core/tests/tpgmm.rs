//! TP-GMM (docs/method.md §15): the product of Gaussians against its closed form,
//! frames that map back, one identity frame equal to the plain EM and
//! GMR, tensor EM that never decreases its log-likelihood, is
//! deterministic and refuses bad input, and the covariance mechanism
//! itself: on point-to-point demonstrations the frame in which the
//! demonstrations agree wins, and the fused target lands on a new goal.

use gmm_core::GmmError;
use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::gmr::Gmr;
use gmm_core::tpgmm::{Frame, TpGmm, TpGmmParams, product_of_gaussians};
use nalgebra::{DMatrix, DVector};

/// splitmix64: a tiny deterministic generator, so the synthetic data do
/// not depend on a crate's sampling algorithm.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Minimum-jerk time law σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵: zero velocity and
/// acceleration at both ends.
fn min_jerk(tau: f64) -> f64 {
    tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
}

/// A demonstration [t, x, y] of `n` samples, t ∈ [0, 1]: from `s` to
/// `g` along the straight line bent by a sideways bulge `bulge`·sin(πσ)
/// (metres, along the left normal of s → g), travelled with the
/// minimum-jerk law. Returns it with its start heading (the path's
/// tangent at the start).
fn demo(s: [f64; 2], g: [f64; 2], bulge: f64, n: usize) -> (DMatrix<f64>, f64) {
    let (dx, dy) = (g[0] - s[0], g[1] - s[1]);
    let len = dx.hypot(dy);
    let nrm = [-dy / len, dx / len];
    let x = DMatrix::from_fn(n, 3, |i, j| {
        let tau = i as f64 / (n - 1) as f64;
        let sg = min_jerk(tau);
        let b = bulge * (std::f64::consts::PI * sg).sin();
        match j {
            0 => tau,
            1 => s[0] + sg * dx + b * nrm[0],
            _ => s[1] + sg * dy + b * nrm[1],
        }
    });
    let h = std::f64::consts::PI * bulge;
    let heading = (dy + h * nrm[1]).atan2(dx + h * nrm[0]);
    (x, heading)
}

/// The two frames of a motion: start pose and goal (heading start → goal).
fn frames_of(s: [f64; 2], heading: f64, g: [f64; 2]) -> Vec<Frame> {
    vec![
        Frame::pose(1, s, heading).unwrap(),
        Frame::goal(1, s, g).unwrap(),
    ]
}

/// `count` demonstrations from starts uniform in [0, 0.5]² to goals drawn
/// by `goal_of`, with bulges in ±0.3 m.
fn demo_set(
    count: usize,
    seed: u64,
    mut goal_of: impl FnMut(&mut Rng) -> [f64; 2],
) -> (Vec<DMatrix<f64>>, Vec<Vec<Frame>>) {
    let mut rng = Rng(seed);
    let (mut demos, mut frames) = (Vec::new(), Vec::new());
    for _ in 0..count {
        let s = [rng.uniform(0.0, 0.5), rng.uniform(0.0, 0.5)];
        let g = goal_of(&mut rng);
        let (x, h) = demo(s, g, rng.uniform(-0.3, 0.3), 100);
        demos.push(x);
        frames.push(frames_of(s, h, g));
    }
    (demos, frames)
}

const NOMINAL_GOAL: [f64; 2] = [3.0, 2.0];

/// A goal uniform in the disc of radius 0.75 m around the nominal goal.
fn goal_in_disc(rng: &mut Rng) -> [f64; 2] {
    let r = 0.75 * rng.next().sqrt();
    let a = rng.uniform(0.0, 2.0 * std::f64::consts::PI);
    [NOMINAL_GOAL[0] + r * a.cos(), NOMINAL_GOAL[1] + r * a.sin()]
}

fn dist(a: &DVector<f64>, b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn largest_eig(s: &DMatrix<f64>) -> f64 {
    s.clone().symmetric_eigenvalues().max()
}

/// `a` equals `b` to `tol` relative (absolute below 1e-6, for entries that
/// are zero in exact arithmetic).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-6)
}

// ---------------------------------------------------------------- (1)

#[test]
fn product_of_two_gaussians_equals_the_closed_form() {
    // 1-D by hand: N(1, 4) · N(3, 1) ∝ N(2.6, 0.8).
    let (m, s) = product_of_gaussians(
        &[DVector::from_vec(vec![1.0]), DVector::from_vec(vec![3.0])],
        &[
            DMatrix::from_element(1, 1, 4.0),
            DMatrix::from_element(1, 1, 1.0),
        ],
    )
    .unwrap();
    assert!((m[0] - 2.6).abs() < 1e-14 && (s[(0, 0)] - 0.8).abs() < 1e-14);

    // 2-D, correlated: Σ = Σ1 (Σ1 + Σ2)⁻¹ Σ2,
    // μ = Σ2 (Σ1 + Σ2)⁻¹ μ1 + Σ1 (Σ1 + Σ2)⁻¹ μ2.
    let m1 = DVector::from_vec(vec![0.5, -1.0]);
    let m2 = DVector::from_vec(vec![2.0, 3.0]);
    let s1 = DMatrix::from_row_slice(2, 2, &[2.0, 0.6, 0.6, 0.5]);
    let s2 = DMatrix::from_row_slice(2, 2, &[0.3, -0.1, -0.1, 1.5]);
    let inv_sum = (&s1 + &s2).try_inverse().unwrap();
    let want_s = &s1 * &inv_sum * &s2;
    let want_m = &s2 * &inv_sum * &m1 + &s1 * &inv_sum * &m2;
    let (m, s) =
        product_of_gaussians(&[m1.clone(), m2.clone()], &[s1.clone(), s2.clone()]).unwrap();
    assert!((&m - &want_m).amax() < 1e-12, "{m} vs {want_m}");
    assert!((&s - &want_s).amax() < 1e-12, "{s} vs {want_s}");
    // The product is symmetric in its factors.
    let (m_rev, s_rev) = product_of_gaussians(&[m2, m1], &[s2, s1]).unwrap();
    assert!((&m - &m_rev).amax() < 1e-12 && (&s - &s_rev).amax() < 1e-12);
}

#[test]
fn projection_then_frame_map_is_the_identity() {
    let mut rng = Rng(7);
    let data = DMatrix::from_fn(40, 3, |_, _| rng.uniform(-3.0, 3.0));
    let general = Frame::new(
        1,
        DMatrix::from_row_slice(2, 2, &[1.5, 0.3, -0.2, 0.8]),
        DVector::from_vec(vec![-1.0, 2.5]),
    )
    .unwrap();
    let frames = [
        Frame::pose(1, [1.0, -2.0], 2.3).unwrap(),
        Frame::goal(1, [0.0, 0.0], [3.0, 4.0]).unwrap(),
        Frame::translation(1, &[0.7, 0.2]).unwrap(),
        general,
    ];
    for f in &frames {
        let local = f.project(&data).unwrap();
        // Time is not transformed.
        assert_eq!(local.column(0), data.column(0));
        let back = f.to_world(&local).unwrap();
        assert!((&back - &data).amax() < 1e-12);
        // The full (A, b) agree with the spatial block: ξ = A X + b.
        let (a, b) = (f.matrix(), f.offset());
        for r in 0..data.nrows() {
            let xi = &a * local.row(r).transpose() + &b;
            assert!((xi - data.row(r).transpose()).amax() < 1e-12);
        }
    }
    // Hand values: the goal frame of 0 → (3, 4) has its origin at the
    // goal and its x axis along (0.6, 0.8); the start is 5 m behind it.
    let p = DMatrix::from_row_slice(2, 3, &[0.25, 0.0, 0.0, 0.5, 3.6, 4.8]);
    let local = frames[1].project(&p).unwrap();
    let want = DMatrix::from_row_slice(2, 3, &[0.25, -5.0, 0.0, 0.5, 1.0, 0.0]);
    assert!((local - want).amax() < 1e-12);
    // A Gaussian in that frame, in the world: R = [0.6 −0.8; 0.8 0.6],
    // R diag(4, 1) Rᵀ = [2.08 1.44; 1.44 2.92].
    let (m, s) = frames[1]
        .gaussian_to_world(
            &DVector::from_vec(vec![1.0, 0.0]),
            &DMatrix::from_diagonal(&DVector::from_vec(vec![4.0, 1.0])),
        )
        .unwrap();
    assert!((m - DVector::from_vec(vec![3.6, 4.8])).amax() < 1e-12);
    assert!((s - DMatrix::from_row_slice(2, 2, &[2.08, 1.44, 1.44, 2.92])).amax() < 1e-12);
}

/// Stacked demonstrations of the varied-goal set, as one data matrix.
fn stacked(demos: &[DMatrix<f64>]) -> DMatrix<f64> {
    let n: usize = demos.iter().map(|d| d.nrows()).sum();
    let mut out = DMatrix::zeros(n, demos[0].ncols());
    let mut r = 0;
    for d in demos {
        out.rows_mut(r, d.nrows()).copy_from(d);
        r += d.nrows();
    }
    out
}

#[test]
fn one_identity_frame_is_the_plain_gmm_and_gmr() {
    let (demos, _) = demo_set(6, 11, goal_in_disc);
    let frames: Vec<Vec<Frame>> = demos
        .iter()
        .map(|_| vec![Frame::identity(1, 2).unwrap()])
        .collect();
    for k in [1, 3, 5] {
        let plain = GmmParams::new(k)
            .init(InitMethod::KBins { column: 0 })
            .tol(0.0)
            .max_iter(25)
            .fit(&stacked(&demos))
            .unwrap();
        let tp = TpGmmParams::new(k, 1)
            .tol(0.0)
            .max_iter(25)
            .fit(&demos, &frames)
            .unwrap();
        assert_eq!(tp.n_iter(), plain.n_iter());
        for (a, b) in tp
            .log_likelihood_trace()
            .iter()
            .zip(plain.log_likelihood_trace())
        {
            assert!(close(*a, *b, 1e-9), "k {k}: trace {a} vs {b}");
        }
        let (g, m) = (plain.model(), tp.model().frame_model(0).unwrap());
        for c in 0..k {
            assert!(close(m.weights()[c], g.weights()[c], 1e-9));
            for (a, b) in m.means()[c].iter().zip(g.means()[c].iter()) {
                assert!(close(*a, *b, 1e-9), "k {k}: mean {a} vs {b}");
            }
            for (a, b) in m.covariances()[c].iter().zip(g.covariances()[c].iter()) {
                assert!(close(*a, *b, 1e-9), "k {k}: cov {a} vs {b}");
            }
        }
        let gmr = Gmr::new(g, &[0], &[1, 2]).unwrap();
        for t in [0.0, 0.13, 0.5, 0.77, 1.0] {
            let want = gmr.predict(&[t]).unwrap();
            let got = tp.model().predict(&[t], &frames[0]).unwrap();
            for (a, b) in got.mean.iter().zip(want.mean.iter()) {
                assert!(close(*a, *b, 1e-9), "k {k}, t {t}: GMR mean {a} vs {b}");
            }
            for (a, b) in got.cov.iter().zip(want.cov.iter()) {
                assert!(close(*a, *b, 1e-9), "k {k}, t {t}: GMR cov {a} vs {b}");
            }
            assert!((&got.frame_means[0] - &got.mean).amax() < 1e-12);
        }
    }
}

// ---------------------------------------------------------------- (2)

/// Two-frame demonstrations with a little measurement noise, so that no
/// frame-local column is exactly degenerate and EM can run with
/// `reg_covar = 0` (where it is exact EM and cannot decrease).
fn noisy_set(seed: u64) -> (Vec<DMatrix<f64>>, Vec<Vec<Frame>>) {
    let (mut demos, frames) = demo_set(5, seed, goal_in_disc);
    let mut rng = Rng(seed ^ 0xABCD);
    for d in &mut demos {
        for r in 0..d.nrows() {
            for c in 1..3 {
                d[(r, c)] += rng.uniform(-0.01, 0.01);
            }
        }
    }
    (demos, frames)
}

#[test]
fn tensor_em_log_likelihood_never_decreases() {
    for seed in 0..6 {
        let (demos, frames) = noisy_set(seed);
        for k in [2, 4, 6] {
            let fit = TpGmmParams::new(k, 1)
                .reg_covar(0.0)
                .tol(0.0)
                .max_iter(40)
                .fit(&demos, &frames)
                .unwrap();
            let t = fit.log_likelihood_trace();
            assert_eq!(t.len(), 40);
            for w in t.windows(2) {
                assert!(
                    w[1] >= w[0] - 1e-12 * w[0].abs().max(1.0),
                    "seed {seed}, k {k}: decrease {} -> {}",
                    w[0],
                    w[1]
                );
            }
            // EM moved: the last bound is above the first.
            assert!(t[t.len() - 1] > t[0]);
            // The model's score of the training data is the bound after
            // the last M-step, so at least the last recorded bound.
            let score = fit.model().score(&demos, &frames).unwrap();
            assert!(score >= t[t.len() - 1] - 1e-12 * score.abs().max(1.0));
        }
    }
}

fn bits(m: &TpGmm) -> Vec<u64> {
    let mut out: Vec<u64> = m.weights().iter().map(|v| v.to_bits()).collect();
    for j in 0..m.n_frames() {
        let g = m.frame_model(j).unwrap();
        out.extend(g.means().iter().flat_map(|v| v.iter().map(|x| x.to_bits())));
        out.extend(
            g.covariances()
                .iter()
                .flat_map(|v| v.iter().map(|x| x.to_bits())),
        );
    }
    out
}

#[test]
fn tensor_em_is_deterministic_and_serialises_exactly() {
    let (demos, frames) = demo_set(8, 3, goal_in_disc);
    let fit = || TpGmmParams::new(5, 1).fit(&demos, &frames).unwrap();
    let (a, b) = (fit(), fit());
    assert_eq!(bits(a.model()), bits(b.model()));
    assert_eq!(
        a.log_likelihood_trace()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>(),
        b.log_likelihood_trace()
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    );
    // serde round trip: same numbers bit for bit, same predictions.
    let json = serde_json::to_string(a.model()).unwrap();
    let back: TpGmm = serde_json::from_str(&json).unwrap();
    assert_eq!(bits(&back), bits(a.model()));
    assert_eq!(back.n_in(), 1);
    let q = frames_of([0.2, 0.1], 0.4, [3.4, 1.8]);
    for t in [0.0, 0.5, 1.0] {
        assert_eq!(
            back.predict(&[t], &q).unwrap(),
            a.model().predict(&[t], &q).unwrap()
        );
    }
    // Deserialisation validates: weights that do not sum to 1 are refused.
    let mut doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    doc["weights"][0] = serde_json::json!(0.9);
    let err = serde_json::from_value::<TpGmm>(doc)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("weights") && err.contains("normalise"),
        "{err}"
    );
    // A non-square covariance is refused, naming frame and component.
    let mut doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    doc["covariances"][1][2][0] = serde_json::json!([1.0, 0.0]);
    let err = serde_json::from_value::<TpGmm>(doc)
        .unwrap_err()
        .to_string();
    assert!(err.contains("component 2 in frame 1"), "{err}");
}

/// The error of `r`, which must be one.
fn err_of<T: std::fmt::Debug>(r: Result<T, GmmError>) -> GmmError {
    r.expect_err("bad input must be refused")
}

#[test]
fn tensor_em_refuses_bad_input_with_a_message_that_says_what_to_do() {
    let (demos, frames) = demo_set(3, 5, goal_in_disc);
    let p = TpGmmParams::new(3, 1);
    // Parameters.
    for (bad, name) in [
        (TpGmmParams::new(0, 1), "n_components"),
        (TpGmmParams::new(3, 0), "n_in"),
        (TpGmmParams::new(3, 1).tol(-1.0), "tol"),
        (TpGmmParams::new(3, 1).reg_covar(f64::NAN), "reg_covar"),
        (TpGmmParams::new(3, 1).max_iter(0), "max_iter"),
    ] {
        match err_of(bad.fit(&demos, &frames)) {
            GmmError::InvalidParameter { name: n, .. } => assert_eq!(n, name),
            e => panic!("{name}: {e}"),
        }
    }
    // No demonstrations; frames lists of the wrong count and length.
    assert!(matches!(
        err_of(p.fit(&[], &[])),
        GmmError::InvalidParameter { name: "demos", .. }
    ));
    let e = err_of(p.fit(&demos, &frames[..2])).to_string();
    assert!(
        e.contains("one list of frames per demonstration") && e.contains("3 lists"),
        "{e}"
    );
    let mut short = frames.clone();
    short[2].pop();
    let e = err_of(p.fit(&demos, &short)).to_string();
    assert!(
        e.contains("frames of demonstration 2") && e.contains("2 frames"),
        "{e}"
    );
    // A frame of the wrong size (one spatial column, or two inputs).
    let mut wrong = frames.clone();
    wrong[1][0] = Frame::translation(1, &[0.0]).unwrap();
    let e = err_of(p.fit(&demos, &wrong)).to_string();
    assert!(e.contains("frame 0 of demonstration 1"), "{e}");
    // Demonstrations of different widths, and a non-finite value.
    let mut narrow = demos.clone();
    narrow[1] = narrow[1].columns(0, 2).into_owned();
    let e = err_of(p.fit(&narrow, &frames)).to_string();
    assert!(e.contains("columns of demonstration 1"), "{e}");
    let mut nan = demos.clone();
    nan[1][(3, 2)] = f64::NAN;
    let e = err_of(p.fit(&nan, &frames)).to_string();
    assert!(
        e.contains("demonstration 1") && e.contains("row 3, column 2") && e.contains("remove"),
        "{e}"
    );
    nan[1][(3, 2)] = f64::INFINITY;
    assert!(err_of(p.fit(&nan, &frames)).to_string().contains("inf"));
    // More components than samples; an empty time slice.
    let tiny: Vec<DMatrix<f64>> = demos.iter().map(|d| d.rows(0, 2).into_owned()).collect();
    assert!(matches!(
        err_of(TpGmmParams::new(7, 1).fit(&tiny, &frames)),
        GmmError::TooFewSamples {
            n_samples: 6,
            n_components: 7
        }
    ));
    let ends: Vec<DMatrix<f64>> = demos
        .iter()
        .map(|d| DMatrix::from_fn(2, 3, |r, c| d[(r * 99, c)]))
        .collect();
    let e = err_of(TpGmmParams::new(3, 1).fit(&ends, &frames)).to_string();
    assert!(
        e.contains("time slice 1 of 3") && e.contains("fewer components"),
        "{e}"
    );
    // reg_covar = 0 with a column that is constant in some frame.
    let mut flat = demos.clone();
    for d in &mut flat {
        d.column_mut(2).fill(1.5);
    }
    let id: Vec<Vec<Frame>> = demos
        .iter()
        .map(|_| vec![Frame::identity(1, 2).unwrap()])
        .collect();
    let e = err_of(p.clone().reg_covar(0.0).fit(&flat, &id)).to_string();
    assert!(
        e.contains("column 2") && e.contains("frame 0") && e.contains("reg_covar > 0"),
        "{e}"
    );
    // Degenerate covariance even with reg_covar: x = y at a scale where
    // 1e-6 is below the working precision of the covariance.
    let mut collinear = demos.clone();
    for d in &mut collinear {
        for r in 0..d.nrows() {
            d[(r, 1)] *= 1e8;
            d[(r, 2)] = d[(r, 1)];
        }
    }
    match err_of(p.fit(&collinear, &id)) {
        GmmError::NotPositiveDefinite { context, .. } => {
            assert!(context.contains("frame 0 at initialisation"), "{context}")
        }
        e => panic!("{e}"),
    }
    let e = err_of(p.fit(&collinear, &id)).to_string();
    assert!(e.contains("increase reg_covar"), "{e}");

    // Frames.
    assert!(matches!(
        err_of(Frame::new(
            1,
            DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]),
            DVector::zeros(2)
        )),
        GmmError::Singular { .. }
    ));
    assert!(matches!(
        err_of(Frame::goal(1, [1.0, 2.0], [1.0, 2.0])),
        GmmError::InvalidParameter { name: "goal", .. }
    ));
    assert!(matches!(
        err_of(Frame::pose(1, [0.0, 0.0], f64::NAN)),
        GmmError::InvalidParameter {
            name: "heading",
            ..
        }
    ));
    assert!(matches!(
        err_of(Frame::translation(1, &[0.0, f64::INFINITY])),
        GmmError::InvalidParameter { name: "frame", .. }
    ));
    assert!(matches!(
        err_of(Frame::translation(1, &[])),
        GmmError::InvalidParameter { name: "origin", .. }
    ));
    assert!(matches!(
        err_of(frames[0][0].project(&DMatrix::zeros(3, 4))),
        GmmError::ShapeMismatch { .. }
    ));
    let mut bad = DMatrix::zeros(3, 3);
    bad[(2, 1)] = f64::NAN;
    assert!(matches!(
        err_of(frames[0][0].to_world(&bad)),
        GmmError::NonFinite { row: 2, col: 1, .. }
    ));

    // Queries.
    let model = p.fit(&demos, &frames).unwrap().into_model();
    let e = err_of(model.predict(&[0.5], &frames[0][..1])).to_string();
    assert!(e.contains("2 frames, in the order of training"), "{e}");
    assert!(
        err_of(model.predict(&[0.5, 0.1], &frames[0]))
            .to_string()
            .contains("shape")
    );
    assert!(matches!(
        err_of(model.predict(&[f64::NAN], &frames[0])),
        GmmError::NonFinite { .. } | GmmError::InvalidParameter { .. }
    ));
    let not_pd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    assert!(matches!(
        err_of(product_of_gaussians(&[DVector::zeros(2)], &[not_pd])),
        GmmError::Singular { .. }
    ));
    assert!(matches!(
        err_of(product_of_gaussians(
            &[DVector::zeros(2), DVector::zeros(3)],
            &[DMatrix::identity(2, 2), DMatrix::identity(3, 3)]
        )),
        GmmError::ShapeMismatch { .. }
    ));
    assert!(matches!(
        err_of(product_of_gaussians(&[], &[])),
        GmmError::InvalidParameter { .. }
    ));
}

// ---------------------------------------------------------------- (3), (4)

/// What the fused target does at the two ends of a motion in a new
/// situation: (start-frame Σ̃ largest eigenvalue, goal-frame Σ̃ largest
/// eigenvalue, distance of the product mean to the point it should reach).
struct Ends {
    start: (f64, f64, f64),
    end: (f64, f64, f64),
}

fn ends_in_new_situation(model: &TpGmm, s: [f64; 2], g: [f64; 2]) -> Ends {
    let (dx, dy) = (g[0] - s[0], g[1] - s[1]);
    // A new start heading, turned as a demonstration with a bulge would.
    let heading = dy.atan2(dx) + 0.2;
    let q = frames_of(s, heading, g);
    let at = |t: f64, target: [f64; 2]| {
        let p = model.predict(&[t], &q).unwrap();
        (
            largest_eig(&p.frame_covs[0]),
            largest_eig(&p.frame_covs[1]),
            dist(&p.mean, target),
        )
    };
    let out = Ends {
        start: at(0.0, s),
        end: at(1.0, g),
    };
    eprintln!(
        "start {s:?} goal {g:?}: t=0 λmax start {:.3e} goal {:.3e} |μ−s| {:.4}; t=1 λmax start {:.3e} goal {:.3e} |μ−g| {:.4}",
        out.start.0, out.start.1, out.start.2, out.end.0, out.end.1, out.end.2
    );
    out
}

/// New situations, none in the training set: the start outside the
/// training box, the goal moved by up to 1 m from the nominal goal.
const NEW: [([f64; 2], [f64; 2]); 4] = [
    ([0.6, -0.2], [3.8, 1.4]),
    ([-0.3, 0.7], [2.2, 2.6]),
    ([0.25, 0.25], [3.0, 3.0]),
    ([0.7, 0.6], [3.5, 1.2]),
];

/// Issue 10's "second test": goals varied in a 0.75 m disc, new goals
/// 0.94–1.0 m from the nominal one (outside every training goal). The goal
/// frame is ~1100× tighter than the start frame at t = 1 (λ_max 1.7e-4 vs
/// 0.19 m²) and the product lands within 1 cm of the new goal; at t = 0 the
/// start frame is ~1000× tighter and the product within 0.4 cm of the new
/// start. The thresholds (100×, 5 cm) leave an order of magnitude.
#[test]
fn varied_goals_goal_frame_wins_at_the_end_and_start_frame_at_the_start() {
    let (demos, frames) = demo_set(8, 21, goal_in_disc);
    let model = TpGmmParams::new(6, 1)
        .fit(&demos, &frames)
        .unwrap()
        .into_model();
    for (s, g) in NEW {
        let e = ends_in_new_situation(&model, s, g);
        assert!(
            e.end.1 * 100.0 < e.end.0,
            "t=1: goal frame not much tighter"
        );
        assert!(
            e.end.2 < 0.05,
            "t=1: product mean {} m from the new goal",
            e.end.2
        );
        assert!(
            e.start.0 * 100.0 < e.start.1,
            "t=0: start frame not much tighter"
        );
        assert!(
            e.start.2 < 0.05,
            "t=0: product mean {} m from the new start",
            e.start.2
        );
    }
}

/// Does the goal frame win near the end even with one goal in all
/// demonstrations? It does. With one goal, every demonstration ends exactly at the
/// goal frame's origin, so that frame's Σ̃ at t = 1 is as tight as the
/// world frame's was (here λ_max ≈ 6e-5 m², the residual of the last
/// component's linear fit in t). The start frame sees the end at
/// R(θ₀)ᵀ(o − p₀), which varies with the start (a 0.5 m box) and its
/// heading (±0.3 m bulges turn it), so its Σ̃ is wide (λ_max ≈ 0.11 m²):
/// about 1700× wider, and the product lands within about 1.5 cm of a goal
/// moved by up to 1 m. At t = 0 the roles swap, by less (≈ 130×): the goal
/// frame's spread there is only the spread of the start–goal distance
/// (≈ 0.1 m), since the start always lies on its −x axis. What makes the
/// goal frame win is the variation of the *starts*; without it the frames
/// tie (next test).
#[test]
fn one_shared_goal_goal_frame_still_wins_at_the_end() {
    let (demos, frames) = demo_set(8, 21, |_| NOMINAL_GOAL);
    let model = TpGmmParams::new(6, 1)
        .fit(&demos, &frames)
        .unwrap()
        .into_model();
    for (s, g) in NEW {
        let e = ends_in_new_situation(&model, s, g);
        assert!(
            e.end.1 * 500.0 < e.end.0,
            "t=1: goal frame not much tighter"
        );
        assert!(
            e.end.2 < 0.05,
            "t=1: product mean {} m from the new goal",
            e.end.2
        );
        assert!(
            e.start.0 * 50.0 < e.start.1,
            "t=0: start frame not much tighter"
        );
        assert!(
            e.start.2 < 0.05,
            "t=0: product mean {} m from the new start",
            e.start.2
        );
    }
}

/// The contrast: one start pose and one goal for every demonstration (the
/// demonstrations differ only by their bulge). Then the start and goal
/// frames see every demonstration through the same rigid motion, tensor EM
/// fits the same Gaussians up to that motion, and the frames tie exactly
/// (equal Σ̃ eigenvalues at every t, in any new situation). With the goal
/// moved by 1 m the product is then a compromise that misses the goal by
/// about half the shift — the TP-GMM form of the paper policy's Δo/2
/// (docs/method.md §14.2). The frames learn relevance only from variation.
#[test]
fn one_start_and_one_goal_leave_the_frames_tied() {
    let mut rng = Rng(5);
    let s = [0.25, 0.25];
    let (mut demos, mut frames) = (Vec::new(), Vec::new());
    for _ in 0..8 {
        let (x, _) = demo(s, NOMINAL_GOAL, rng.uniform(-0.3, 0.3), 100);
        demos.push(x);
        // One start heading for all, so the two frames differ by the same
        // rigid motion in every demonstration.
        frames.push(frames_of(s, 0.6, NOMINAL_GOAL));
    }
    let model = TpGmmParams::new(6, 1)
        .fit(&demos, &frames)
        .unwrap()
        .into_model();
    // The goal moved by (0.6, 0.8): 1.0 m.
    let g = [NOMINAL_GOAL[0] + 0.6, NOMINAL_GOAL[1] + 0.8];
    let q = frames_of(s, 0.6, g);
    for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let p = model.predict(&[t], &q).unwrap();
        let (a, b) = (largest_eig(&p.frame_covs[0]), largest_eig(&p.frame_covs[1]));
        assert!(
            (a - b).abs() < 1e-6 * a,
            "t {t}: λmax start {a} vs goal {b}: not tied"
        );
    }
    let miss = dist(&model.predict(&[1.0], &q).unwrap().mean, g);
    assert!(
        (0.4..0.6).contains(&miss),
        "t=1: product mean {miss} m from the moved goal"
    );
    let miss = dist(&model.predict(&[0.0], &q).unwrap().mean, s);
    assert!(
        (0.4..0.6).contains(&miss),
        "t=0: product mean {miss} m from the start"
    );
}

// ---------------------------------------------------------------- oracle

fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn mat_of(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(vec_of).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

fn frames_of_json(v: &serde_json::Value) -> Vec<Frame> {
    v.as_array()
        .expect("frames")
        .iter()
        .map(|f| {
            Frame::new(
                1,
                mat_of(&f["rotation"]),
                DVector::from_vec(vec_of(&f["origin"])),
            )
            .unwrap()
        })
        .collect()
}

fn assert_close(
    got: impl IntoIterator<Item = f64>,
    want: impl IntoIterator<Item = f64>,
    what: &str,
) {
    let (got, want): (Vec<f64>, Vec<f64>) = (got.into_iter().collect(), want.into_iter().collect());
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (a, b) in got.iter().zip(&want) {
        assert!(close(*a, *b, 1e-9), "{what}: {a} vs {b}");
    }
}

/// Tensor EM and TP-GMR against the independent numpy reference of
/// `fixtures/gen_tpgmm_fixtures.py` (three frames: start pose, goal,
/// obstacle translation; 15 iterations from the time slices): every
/// bound, the fitted parameters and the retrieval in a new situation
/// agree to 1e-9 relative.
#[test]
fn tensor_em_and_tp_gmr_match_the_numpy_reference() {
    let fx: serde_json::Value =
        serde_json::from_str(include_str!("../fixtures/tpgmm_fixtures.json")).unwrap();
    let demos: Vec<DMatrix<f64>> = fx["demos"].as_array().unwrap().iter().map(mat_of).collect();
    let frames: Vec<Vec<Frame>> = fx["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(frames_of_json)
        .collect();
    let k = fx["n_components"].as_u64().unwrap() as usize;
    let fit = TpGmmParams::new(k, 1)
        .reg_covar(fx["reg_covar"].as_f64().unwrap())
        .tol(0.0)
        .max_iter(fx["max_iter"].as_u64().unwrap() as usize)
        .fit(&demos, &frames)
        .unwrap();
    assert_close(
        fit.log_likelihood_trace().iter().copied(),
        vec_of(&fx["trace"]),
        "trace",
    );
    let m = fit.model();
    assert_eq!(m.n_frames(), 3);
    assert_close(
        m.weights().iter().copied(),
        vec_of(&fx["weights"]),
        "weights",
    );
    for j in 0..3 {
        let g = m.frame_model(j).unwrap();
        for c in 0..k {
            let what = format!("frame {j} component {c}");
            assert_close(
                g.means()[c].iter().copied(),
                vec_of(&fx["means"][j][c]),
                &what,
            );
            let want = mat_of(&fx["covariances"][j][c]);
            assert_close(
                g.covariances()[c].iter().copied(),
                want.iter().copied(),
                &what,
            );
        }
    }
    let new = frames_of_json(&fx["new_frames"]);
    for q in fx["queries"].as_array().unwrap() {
        let t = q["t"].as_f64().unwrap();
        let p = m.predict(&[t], &new).unwrap();
        let what = format!("t = {t}");
        assert_close(p.mean.iter().copied(), vec_of(&q["mean"]), &what);
        assert_close(
            p.cov.iter().copied(),
            mat_of(&q["cov"]).iter().copied(),
            &what,
        );
        for j in 0..3 {
            assert_close(
                p.frame_means[j].iter().copied(),
                vec_of(&q["frame_means"][j]),
                &what,
            );
            let want = mat_of(&q["frame_covs"][j]);
            assert_close(p.frame_covs[j].iter().copied(), want.iter().copied(), &what);
        }
    }
}
