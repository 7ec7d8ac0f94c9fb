//! The TP-GMM policies (`tpgmm`, `tpgmm-map`): the covariance mechanism of
//! the product on recorded varied-goal demonstrations (issue 10, item 3,
//! second test), the policy's command on a tiny hand-made model, the
//! model file's sections, and bad input.

use control::controller::{Controller, RobotSpec, SensorController, SensorView};
use control::jobs::{demo, train};
use control::learn::policy_model::PolicyModel;
use control::learn::tpgmm_data::{TpFrames, TpGmmModel, frames_for};
use control::policy::kind::PolicyKind;
use control::policy::tpgmm::{TpGmmMapPolicy, TpGmmPolicy};
use control::policy::tracking::PolicyConfig;
use gmm_core::tpgmm::TpGmm;
use nalgebra::{DMatrix, DVector};
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Map, Odometry, Pose2};

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The covariance mechanism of the product, on demonstrations recorded here
/// by the `demo` job (the Demonstrator, `demo --vary-goal 1.0`: each run its
/// own goal; task1's start region, so the starts vary too) and fitted by the
/// `train` job (K forced to 6 to skip the cross-validation sweep and keep
/// the test quick; the bundle's `tpgmm` section is what the policy uses).
///
/// For a new start and a goal moved by (0.4, −0.3) m from the map's, at the
/// end of the motion (t = D̄) the goal frame's Gaussian is the tighter one
/// and the fused TP-GMR target x̂ lies within 5 cm of the moved goal; at the
/// start (t = 0) the start frame's is the tighter one.
///
/// Measured (8 demonstrations, seed 0, start (1.2, 2.6)): at t = D̄ tr Σ̃_start
/// 0.667, tr Σ̃_goal 0.0103 (65× tighter); at t = 0 tr Σ̃_start 0.0027, tr
/// Σ̃_goal 0.157; x̂(D̄) 0.041 m from the moved goal (the start frame's own
/// mean 1.02 m). Most of the 4 cm is the demonstrator's: it stops a few cm
/// short of its goal (its stop tolerance), so the runs end there in the goal
/// frame and so does the fused target.
#[test]
fn the_goal_frame_wins_at_the_end_and_the_fused_target_follows_a_moved_goal() {
    let dir = tempfile::tempdir().unwrap();
    let opts = demo::Options {
        n: 8,
        vary_goal: 1.0,
        ..demo::Options::paper("task1", dir.path())
    };
    demo::run(&opts, &mut ()).unwrap();
    let opts = train::Options {
        k: Some(6),
        state: false,
        ..train::Options::new(dir.path())
    };
    let out = train::run(&opts, &mut ()).unwrap();
    // The sections round-trip through model.json.
    let bundle = PolicyModel::load(&out.model_path).unwrap();
    let tp = bundle.tpgmm.as_ref().expect("train fits the tpgmm section");
    assert_eq!(tp.frames, TpFrames::StartGoal);
    assert_eq!(tp.chosen_k, 6);
    let tp_map = bundle.tpgmm_map.as_ref().expect("task1 has an obstacle");
    assert_eq!(
        tp_map.frames,
        TpFrames::StartGoalObstacles { n_obstacles: 1 }
    );

    let base = Map::builtin("task1").unwrap();
    let moved = [base.goal[0] + 0.4, base.goal[1] - 0.3];
    let start = [1.2, 2.6];
    let frames = frames_for(start, 0.0, moved, &[]).unwrap();
    let end = tp.model.predict(&[bundle.mean_duration], &frames).unwrap();
    let begin = tp.model.predict(&[0.0], &frames).unwrap();
    let (s_end, g_end) = (end.frame_covs[0].trace(), end.frame_covs[1].trace());
    let (s_begin, g_begin) = (begin.frame_covs[0].trace(), begin.frame_covs[1].trace());
    let x_hat = [end.mean[0], end.mean[1]];
    eprintln!(
        "t = D̄: tr Σ̃_start {s_end:.3e}, tr Σ̃_goal {g_end:.3e}; t = 0: tr Σ̃_start {s_begin:.3e}, \
         tr Σ̃_goal {g_begin:.3e}; fused x̂(D̄) = {x_hat:?}, {:.3} m from the moved goal {moved:?} \
         (the start frame's own mean {:.3} m)",
        distance(x_hat, moved),
        distance([end.frame_means[0][0], end.frame_means[0][1]], moved)
    );
    assert!(
        g_end < 0.1 * s_end,
        "the goal frame is not the tighter at the end"
    );
    assert!(
        s_begin < 0.1 * g_begin,
        "the start frame is not the tighter at the start"
    );
    assert!(
        distance(x_hat, moved) <= 0.05,
        "x̂(D̄) = {x_hat:?} is {:.3} m from the moved goal",
        distance(x_hat, moved)
    );
}

/// A one-component TP-GMM over [t, x, y] by hand: in the start frame the
/// position is (1, 0) with variance 0.04 per axis, in the goal frame (−0.5, 0)
/// with variance 0.01, both independent of t.
fn hand_model(frames: TpFrames) -> TpGmmModel {
    let p = frames.n_frames();
    let mut means = vec![
        vec![DVector::from_vec(vec![5.0, 1.0, 0.0])],
        vec![DVector::from_vec(vec![5.0, -0.5, 0.0])],
    ];
    let mut covs = vec![
        vec![DMatrix::from_diagonal(&DVector::from_vec(vec![
            4.0, 0.04, 0.04,
        ]))],
        vec![DMatrix::from_diagonal(&DVector::from_vec(vec![
            4.0, 0.01, 0.01,
        ]))],
    ];
    for _ in 2..p {
        // An obstacle frame that knows nothing: very wide.
        means.push(vec![DVector::from_vec(vec![5.0, 0.0, 0.0])]);
        covs.push(vec![DMatrix::from_diagonal(&DVector::from_vec(vec![
            4.0, 1e6, 1e6,
        ]))]);
    }
    let model = TpGmm::from_params(1, DVector::from_vec(vec![1.0]), means, covs).unwrap();
    TpGmmModel::from_model(model, frames).unwrap()
}

fn view<'a>(
    t: f64,
    pose: Pose2,
    goal: [f64; 2],
    scan: &'a LaserScan,
    spec: &'a RobotSpec,
) -> SensorView<'a> {
    SensorView {
        t,
        odom: Odometry {
            pose,
            ..Odometry::default()
        },
        scan,
        goal,
        spec,
    }
}

fn pose(x: f64, y: f64) -> Pose2 {
    Pose2 { x, y, theta: 0.0 }
}

#[test]
fn the_command_is_the_product_fed_to_the_paper_solve_and_conversion() {
    let world = WorldConfig::default();
    let spec = RobotSpec::from_world(&world);
    let scan = LaserScan::default();
    let cfg = PolicyConfig::for_world(&world);
    let mut policy = TpGmmPolicy::new(hand_model(TpFrames::StartGoal), 10.0, cfg).unwrap();
    assert_eq!(policy.name(), "tpgmm");
    // Start at the origin facing +x, goal (2, 0): both frames are
    // translations along +x, so the start frame says x = (1, 0) (variance
    // 0.04) and the goal frame x = (1.5, 0) (variance 0.01). The product:
    // (1/0.04 · 1 + 1/0.01 · 1.5) / (1/0.04 + 1/0.01) = 175/125 = 1.4.
    let goal = [2.0, 0.0];
    policy
        .reset(&view(0.0, pose(0.0, 0.0), goal, &scan, &spec))
        .unwrap();
    assert_eq!(policy.frames().len(), 2);
    // The robot has driven to (1.2, −0.02): ẋ* = (x̂ − x_k)/h with
    // h = 10 steps = 0.5 s, the heading target is the motion direction φ.
    let cmd = policy
        .command(&view(1.0, pose(1.2, -0.02), goal, &scan, &spec))
        .unwrap();
    let step = *policy.last_step().unwrap();
    assert!(distance(step.x_hat, [1.4, 0.0]) < 1e-12, "{:?}", step.x_hat);
    assert!((step.sigma[(0, 0)] - 0.008).abs() < 1e-12, "{}", step.sigma);
    assert_eq!(step.x_star, step.x_hat);
    let h = 0.5;
    assert!((step.x_dot[0] - 0.2 / h).abs() < 1e-9 && (step.x_dot[1] - 0.02 / h).abs() < 1e-9);
    let phi = (0.02f64).atan2(0.2);
    assert!((step.heading_target - phi).abs() < 1e-12);
    // v = u_x tapered by the heading error (1 − φ/(π/2)), ω = k_θ·φ (4 s⁻¹).
    let v = 0.4 * (1.0 - phi / std::f64::consts::FRAC_PI_2);
    assert!((cmd.v - v).abs() < 1e-9, "v {} vs {v}", cmd.v);
    assert!((cmd.omega - 4.0 * phi).abs() < 1e-9, "ω {}", cmd.omega);
    // Within 5 cm of the goal it stops, latched.
    let stop = policy
        .command(&view(2.0, pose(1.97, 0.0), goal, &scan, &spec))
        .unwrap();
    assert_eq!((stop.v, stop.omega), (0.0, 0.0));
    let still = policy
        .command(&view(2.1, pose(1.5, 0.0), goal, &scan, &spec))
        .unwrap();
    assert_eq!((still.v, still.omega), (0.0, 0.0));
}

#[test]
fn the_map_aware_variant_is_named_so_and_checks_the_map() {
    let world = WorldConfig::default();
    let cfg = PolicyConfig::for_world(&world);
    let frames = TpFrames::StartGoalObstacles { n_obstacles: 1 };
    let mut policy = TpGmmMapPolicy::new(hand_model(frames), 10.0, cfg).unwrap();
    assert_eq!(policy.name(), "tpgmm-map");
    assert!(matches!(
        policy.access(),
        control::controller::Access::MapAware(_)
    ));
    // A sensor-side policy cannot take a map-aware model, nor the reverse.
    let e = TpGmmPolicy::new(hand_model(frames), 10.0, cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("tpgmm-map"), "{e}");
    let e = TpGmmMapPolicy::new(hand_model(TpFrames::StartGoal), 10.0, cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("obstacle frames"), "{e}");
}

#[test]
fn a_model_without_the_tpgmm_sections_says_how_to_get_them() {
    let dir = tempfile::tempdir().unwrap();
    let opts = demo::Options {
        n: 3,
        ..demo::Options::paper("task1", dir.path())
    };
    demo::run(&opts, &mut ()).unwrap();
    let opts = train::Options {
        k: Some(2),
        state: false,
        tpgmm: false,
        ..train::Options::new(dir.path())
    };
    let bundle = train::run(&opts, &mut ()).unwrap().model;
    assert!(bundle.tpgmm.is_none() && bundle.tpgmm_map.is_none());
    let text = bundle.to_json();
    assert!(!text.contains("tpgmm"), "absent sections are not written");
    let world = WorldConfig::default();
    for kind in [PolicyKind::TpGmm, PolicyKind::TpGmmMap] {
        let e = kind.make(&bundle, &world).err().unwrap().to_string();
        assert!(
            e.contains("--policy") && e.contains("--no-tpgmm") && e.contains("retrain"),
            "{e}"
        );
    }
    // A version 2 file (no TP-GMM sections) is still read.
    let v2 = text.replacen("\"version\": 3", "\"version\": 2", 1);
    assert!(PolicyModel::from_json(&v2, "v2").unwrap().tpgmm.is_none());
    // A section of the wrong kind is refused, naming it.
    let mut with = bundle.clone().with_tpgmm(
        hand_model(TpFrames::StartGoalObstacles { n_obstacles: 1 }),
        None,
    );
    let e = PolicyModel::from_json(&with.to_json(), "bad")
        .unwrap_err()
        .to_string();
    assert!(e.contains("tpgmm.frames"), "{e}");
    // A good one round-trips.
    with = bundle.with_tpgmm(
        hand_model(TpFrames::StartGoal),
        Some(hand_model(TpFrames::StartGoalObstacles { n_obstacles: 1 })),
    );
    let back = PolicyModel::from_json(&with.to_json(), "good").unwrap();
    let tp = back.tpgmm.unwrap();
    assert_eq!(tp.chosen_k, 1);
    assert!(
        tp.log_likelihood.is_nan(),
        "a hand-made model has no EM record"
    );
    assert_eq!(
        back.tpgmm_map.unwrap().frames,
        TpFrames::StartGoalObstacles { n_obstacles: 1 }
    );
}

#[test]
fn bad_starts_and_maps_are_errors_that_name_the_fix() {
    let world = WorldConfig::default();
    let spec = RobotSpec::from_world(&world);
    let scan = LaserScan::default();
    let cfg = PolicyConfig::for_world(&world);
    let mut policy = TpGmmPolicy::new(hand_model(TpFrames::StartGoal), 10.0, cfg).unwrap();
    // Commanded before reset.
    let e = policy
        .command(&view(0.0, pose(0.0, 0.0), [2.0, 0.0], &scan, &spec))
        .unwrap_err()
        .to_string();
    assert!(e.contains("tpgmm"), "{e}");
    // A goal at the start has no start → goal heading.
    let e = policy
        .reset(&view(0.0, pose(1.0, 1.0), [1.0, 1.0], &scan, &spec))
        .unwrap_err()
        .to_string();
    assert!(e.contains("goal") && e.contains("equals the start"), "{e}");
    // A bad time axis.
    let e = TpGmmPolicy::new(hand_model(TpFrames::StartGoal), f64::NAN, cfg)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mean_duration"), "{e}");
    // A map with another number of obstacles than the model's frames.
    let frames = TpFrames::StartGoalObstacles { n_obstacles: 2 };
    let mut map_policy = TpGmmMapPolicy::new(hand_model(frames), 10.0, cfg).unwrap();
    let map = Map::builtin("task1").unwrap();
    let v = view(0.0, pose(1.0, 3.0), map.goal, &scan, &spec);
    let loc = control::controller::Localisation {
        pose: pose(1.0, 3.0),
    };
    let e = control::controller::MapAwareController::reset(&mut map_policy, &map, &v, &loc)
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 static obstacles") && e.contains("2"), "{e}");
}
