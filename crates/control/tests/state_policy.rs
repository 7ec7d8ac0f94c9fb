//! The time-free state policy: its features by hand, its fallback outside
//! the training support, the model file's `state` section, and the policy in
//! closed loop (trained by the `train` job on demonstrations recorded by the
//! `demo` job) from unseen in-region starts and with a moved goal.
//!
//! `GMRNAV_STATE_RUNS` sets the closed-loop runs per case (default 10).

mod support;

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use control::controller::{RobotSpec, SensorController, SensorView};
use control::episode::{Episode, EpisodeLimits, Outcome, run_episode};
use control::eval::cases::{Case, SuiteConfig, setup_run};
use control::jobs::train;
use control::learn::policy_model::PolicyModel;
use control::learn::state_data::{StateDataConfig, StateModel};
use control::policy::state::{
    Fallback, StateConfig, StatePolicy, clamp_range, features_into, goal_polar, half_fov,
    sector_minima, side_minima,
};
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim2d::world::{World, WorldConfig};
use sim2d::{LaserScan, Map, Odometry, Pose2, Twist};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

fn scan(ranges: Vec<f64>) -> LaserScan {
    LaserScan {
        angle_min: -0.5,
        angle_increment: 1.0 / (ranges.len() as f64 - 1.0),
        range_min: 0.45,
        range_max: 4.0,
        ranges,
        ..LaserScan::default()
    }
}

#[test]
fn goal_distance_and_bearing_are_in_the_body_frame() {
    // Goal 3 m ahead and 4 m to the left of a robot facing +x: 5 m at atan2(4, 3).
    let p = Pose2 {
        x: 1.0,
        y: 2.0,
        theta: 0.0,
    };
    let [d, b] = goal_polar(&p, [4.0, 6.0]);
    assert!(close(d, 5.0) && close(b, (4.0f64).atan2(3.0)), "{d} {b}");
    // The same robot facing +y sees it 90° further right.
    let [d2, b2] = goal_polar(
        &Pose2 {
            theta: FRAC_PI_2,
            ..p
        },
        [4.0, 6.0],
    );
    assert!(close(d2, 5.0) && close(b2, (4.0f64).atan2(3.0) - FRAC_PI_2));
    // Behind and slightly right of a robot facing +x → close to −π, wrapped.
    let [_, b3] = goal_polar(&p, [0.0, 2.0 - 1e-3]);
    assert!((-PI..-PI + 0.01).contains(&b3), "{b3}");
    // Facing 350°: a goal at 10° is 20° to the left, not −340°.
    let q = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: -10f64.to_radians(),
    };
    let g = [10f64.to_radians().cos(), 10f64.to_radians().sin()];
    assert!((goal_polar(&q, g)[1] - 20f64.to_radians()).abs() < 1e-12);
    // At the goal the bearing is 0, not NaN.
    assert_eq!(goal_polar(&p, [1.0, 2.0]), [0.0, 0.0]);
}

#[test]
fn sector_minima_are_finite_whatever_the_beams_report() {
    assert_eq!(clamp_range(f64::INFINITY, 0.45, 4.0), 4.0);
    assert_eq!(clamp_range(f64::NEG_INFINITY, 0.45, 4.0), 0.45);
    assert_eq!(clamp_range(f64::NAN, 0.45, 4.0), 4.0);
    assert_eq!(clamp_range(2.5, 0.45, 4.0), 2.5);
    // 6 beams, 3 sectors of 2 beams, right to left.
    let s = scan(vec![
        f64::INFINITY,
        3.0,
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1.5,
    ]);
    let mut out = [0.0; 3];
    sector_minima(&s, 4.0, &mut out);
    assert_eq!(out, [3.0, 4.0, 0.45]);
    // More sectors than beams: the empty ones read range_max.
    let mut many = [0.0; 8];
    sector_minima(&s, 4.0, &mut many);
    assert!(
        many.iter()
            .all(|v| v.is_finite() && (0.45..=4.0).contains(v))
    );
    assert_eq!(many.iter().filter(|&&v| v == 4.0).count(), 5);
    // The whole vector: goal first, then sectors.
    let mut f = [0.0; 5];
    features_into(
        &Pose2 {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        },
        [0.0, 2.0],
        &s,
        4.0,
        &mut f,
    );
    assert!(close(f[0], 2.0) && close(f[1], FRAC_PI_2));
    assert_eq!(&f[2..], &[3.0, 4.0, 0.45]);
}

/// The features of the models built by hand here: the fan's, without the
/// side memory.
fn fan_only() -> StateDataConfig {
    StateDataConfig {
        side_memory: false,
        ..StateDataConfig::default()
    }
}

/// A one-component state model centred on "goal 3 m ahead, nothing within
/// the 1.5 m cap, drive at 0.3 m/s".
fn toy_model() -> StateModel {
    let mean = DVector::from_vec(vec![3.0, 0.0, 1.5, 1.5, 1.5, 0.3, 0.0]);
    let mut cov = DMatrix::identity(7, 7) * 0.01;
    cov[(0, 5)] = 0.005; // v grows with the distance
    cov[(5, 0)] = 0.005;
    let gmm = GaussianMixture::from_params(
        DVector::from_vec(vec![1.0]),
        vec![mean],
        vec![cov],
        CovarianceType::Full,
    )
    .unwrap();
    StateModel::from_gmm(gmm, fan_only(), 100)
}

/// A fan-only state model of one component at `mean` (features then v, ω),
/// covariance 0.01·I.
fn one_component_model(mean: [f64; 7]) -> StateModel {
    let gmm = GaussianMixture::from_params(
        DVector::from_vec(vec![1.0]),
        vec![DVector::from_column_slice(&mean)],
        vec![DMatrix::identity(7, 7) * 0.01],
        CovarianceType::Full,
    )
    .unwrap();
    StateModel::from_gmm(gmm, fan_only(), 100)
}

fn command_at(policy: &mut StatePolicy, pose: Pose2, goal: [f64; 2], s: &LaserScan) -> Twist {
    let spec = RobotSpec::from_world(&WorldConfig::default());
    let view = SensorView {
        t: 0.0,
        odom: Odometry {
            pose,
            ..Odometry::default()
        },
        scan: s,
        goal,
        spec: &spec,
    };
    policy.reset(&view).unwrap();
    policy.command(&view).unwrap()
}

#[test]
fn inside_the_support_the_command_is_the_gmr_mean_and_outside_a_safe_turn() {
    let cfg = StateConfig::for_world(&WorldConfig::default());
    let mut policy = StatePolicy::new(toy_model(), cfg).unwrap();
    let free = scan(vec![f64::INFINITY; 11]);
    let origin = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };
    // At the component's mean: v = 0.3, ω = 0.
    let c = command_at(&mut policy, origin, [3.0, 0.0], &free);
    assert!(close(c.v, 0.3) && close(c.omega, 0.0), "{c:?}");
    assert_eq!(policy.last_step().unwrap().fallback, None);
    // 0.1 m further: the regression v = 0.3 + 0.5·0.1.
    let c = command_at(&mut policy, origin, [3.1, 0.0], &free);
    assert!((c.v - 0.35).abs() < 1e-9, "{c:?}");
    // Goal 90° to the left: far outside the support (bearing σ = 0.1 rad).
    let c = command_at(&mut policy, origin, [0.0, 3.0], &free);
    let step = policy.last_step().unwrap();
    assert_eq!(step.fallback, Some(Fallback::OutsideSupport), "{step:?}");
    assert_eq!(c.v, 0.0, "beyond 45° off the goal the fallback only turns");
    assert!(close(
        c.omega,
        (cfg.fallback_gain * FRAC_PI_2).min(cfg.max_omega)
    ));
    // Slightly off the goal, outside the support by distance: creeps toward it.
    let c = command_at(&mut policy, origin, [30.0, 3.0], &free);
    assert_eq!(
        policy.last_step().unwrap().fallback,
        Some(Fallback::OutsideSupport)
    );
    let b = (3.0f64).atan2(30.0);
    assert!(close(c.v, cfg.fallback_v * (2.0 * b).cos()) && close(c.omega, b));
    // ... but not with something close ahead.
    let blocked = scan(vec![0.5; 11]);
    let c = command_at(&mut policy, origin, [30.0, 3.0], &blocked);
    assert_eq!(c.v, 0.0);
    // A goal so far that every GMR weight would underflow: still a finite command.
    let c = command_at(&mut policy, origin, [1e200, 1e200], &free);
    assert!(
        c.v.is_finite() && c.omega.is_finite() && c.v >= 0.0,
        "{c:?}"
    );
    assert!(policy.last_step().unwrap().fallback.is_some());
    assert!(policy.fallback_steps() >= 1);
    // At the goal: stop.
    let c = command_at(&mut policy, origin, [0.01, 0.0], &free);
    assert_eq!((c.v, c.omega), (0.0, 0.0));
    // The fallback's limits: facing 45° off is the last angle with v > 0... and 0 beyond.
    let c = command_at(
        &mut policy,
        origin,
        [30.0, 30.0 * (FRAC_PI_4 + 0.01).tan()],
        &free,
    );
    assert_eq!(c.v, 0.0);
}

/// The command for `pose` at time `t` (s) without a reset in between (the
/// policy's state carries over, as in an episode).
fn step_at(policy: &mut StatePolicy, t: f64, pose: Pose2, goal: [f64; 2], s: &LaserScan) -> Twist {
    let spec = RobotSpec::from_world(&WorldConfig::default());
    let view = SensorView {
        t,
        odom: Odometry {
            pose,
            ..Odometry::default()
        },
        scan: s,
        goal,
        spec: &spec,
    };
    policy.command(&view).unwrap()
}

#[test]
fn a_blocked_fallback_turns_to_the_freer_side_then_drives_on_before_turning_to_the_goal() {
    let wc = WorldConfig::default();
    let cfg = StateConfig::for_world(&wc);
    let mut policy = StatePolicy::new(toy_model(), cfg).unwrap();
    let origin = Pose2::default();
    // The goal 30 m ahead and a little left, outside the support (distance).
    let goal = [30.0, 3.0];
    let b = (3.0f64).atan2(30.0);
    // Beams right to left: the right third blocked, the left free.
    let mut r = vec![0.5; 4];
    r.extend(vec![f64::INFINITY; 8]);
    let right_blocked = scan(r.clone());
    let c = command_at(&mut policy, origin, goal, &right_blocked);
    let turn = cfg.fallback_gain * FRAC_PI_4;
    assert!(c.v == 0.0 && close(c.omega, turn), "turns left: {c:?}");
    r.reverse();
    let c = command_at(&mut policy, origin, goal, &scan(r));
    assert!(c.v == 0.0 && close(c.omega, -turn), "turns right: {c:?}");
    // Once clear: straight on for detour_s (2 s = 40 control steps) ...
    let free = scan(vec![f64::INFINITY; 12]);
    let steps = (cfg.detour_s * wc.control_hz).round() as usize;
    for k in 0..steps {
        let c = step_at(&mut policy, 0.0, origin, goal, &free);
        assert!(
            close(c.v, cfg.fallback_v) && c.omega == 0.0,
            "step {k}: {c:?}"
        );
    }
    // ... then toward the goal again, as before.
    let c = step_at(&mut policy, 0.0, origin, goal, &free);
    assert!(close(c.v, cfg.fallback_v * (2.0 * b).cos()) && close(c.omega, b));
}

#[test]
fn a_blockage_just_after_a_gmr_turn_is_turned_round_the_way_gmr_turned() {
    // One component: "goal 2 m ahead, nothing within the cap: drive at
    // 0.3 m/s turning right at 0.5 rad/s".
    let model = one_component_model([2.0, 0.0, 1.5, 1.5, 1.5, 0.3, -0.5]);
    let cfg = StateConfig::for_world(&WorldConfig::default());
    let origin = Pose2::default();
    let goal = [2.0, 0.0];
    let turn = cfg.fallback_gain * FRAC_PI_4;
    // Beams right to left: the centre blocked, the left edge a little freer
    // than the right (1.0 m against 0.9 m).
    let mut r = vec![0.9; 4];
    r.extend(vec![0.5; 4]);
    r.extend(vec![1.0; 4]);
    let blocked = scan(r);
    let free = scan(vec![f64::INFINITY; 12]);

    let mut policy = StatePolicy::new(model.clone(), cfg).unwrap();
    let c = command_at(&mut policy, origin, goal, &free);
    assert_eq!(policy.last_step().unwrap().fallback, None, "GMR's mean");
    assert!(close(c.omega, -0.5), "{c:?}");
    // 0.5 s later, blocked outside the support: GMR's side (right), not
    // the freer edge (left).
    let c = step_at(&mut policy, 0.5, origin, goal, &blocked);
    assert_eq!(
        policy.last_step().unwrap().fallback,
        Some(Fallback::OutsideSupport)
    );
    assert!(c.v == 0.0 && close(c.omega, -turn), "turns right: {c:?}");
    // 1.5 s after GMR's step the turn is stale: the freer edge again.
    let c = step_at(&mut policy, 1.5, origin, goal, &blocked);
    assert!(c.v == 0.0 && close(c.omega, turn), "turns left: {c:?}");

    // With the rule off (model_side_s = 0) the freer edge at once.
    let off = StateConfig {
        model_side_s: 0.0,
        ..cfg
    };
    let mut policy = StatePolicy::new(model, off).unwrap();
    command_at(&mut policy, origin, goal, &free);
    let c = step_at(&mut policy, 0.5, origin, goal, &blocked);
    assert!(c.v == 0.0 && close(c.omega, turn), "turns left: {c:?}");
    // A negative window is refused.
    let bad = StateConfig {
        model_side_s: -1.0,
        ..cfg
    };
    let e = StatePolicy::new(toy_model(), bad).unwrap_err().to_string();
    assert!(e.contains("model_side_s"), "{e}");
}

#[test]
fn near_the_goal_the_policy_turns_to_it_rather_than_driving_past() {
    // A model whose data put the goal 0.5 m away at `bearing`, with the
    // command "drive on at 0.3 m/s, no turn".
    let model_at = |bearing: f64| one_component_model([0.5, bearing, 1.5, 1.5, 1.5, 0.3, 0.0]);
    let cfg = StateConfig::for_world(&WorldConfig::default());
    let free = scan(vec![f64::INFINITY; 11]);
    let origin = Pose2::default();
    // The goal 2 rad to the left: no forward speed, turn toward it.
    let mut policy = StatePolicy::new(model_at(2.0), cfg).unwrap();
    let goal = [0.5 * 2f64.cos(), 0.5 * 2f64.sin()];
    let c = command_at(&mut policy, origin, goal, &free);
    assert_eq!(policy.last_step().unwrap().fallback, None, "GMR's mean");
    assert!(
        c.v == 0.0 && close(c.omega, cfg.fallback_gain * 2.0),
        "{c:?}"
    );
    // 0.3 rad off: GMR's command, under max_v·cos 0.3 and the braking cap.
    let mut policy = StatePolicy::new(model_at(0.3), cfg).unwrap();
    let goal = [0.5 * 0.3f64.cos(), 0.5 * 0.3f64.sin()];
    let c = command_at(&mut policy, origin, goal, &free);
    assert!(close(c.v, 0.3) && close(c.omega, 0.0), "{c:?}");
}

#[test]
fn a_wrong_model_or_config_is_an_error_naming_it() {
    let cfg = StateConfig::for_world(&WorldConfig::default());
    let mut m = toy_model();
    m.config.n_sectors = 4;
    let e = StatePolicy::new(m, cfg).unwrap_err().to_string();
    assert!(e.contains("StateModel.gmm") && e.contains("retrain"), "{e}");
    let bad = StateConfig {
        fallback_v: 10.0,
        ..cfg
    };
    let e = StatePolicy::new(toy_model(), bad).unwrap_err().to_string();
    assert!(e.contains("fallback_v"), "{e}");
}

fn runs() -> usize {
    std::env::var("GMRNAV_STATE_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10)
}

fn summarise(name: &str, eps: &[(Episode, usize)]) -> f64 {
    let ok = eps
        .iter()
        .filter(|(e, _)| e.outcome == Outcome::Reached)
        .count();
    let coll = eps.iter().filter(|(e, _)| e.collisions > 0).count();
    let fb: usize = eps.iter().map(|(_, f)| f).sum();
    eprintln!(
        "{name}: {ok}/{} reached, {coll} with contact, {fb} fallback steps in all",
        eps.len()
    );
    for (e, f) in eps.iter().filter(|(e, _)| e.outcome != Outcome::Reached) {
        eprintln!(
            "  start {:?}: {:?}, {:.3} m from the goal after {:.1} s, {f} fallback steps",
            e.start, e.outcome, e.final_goal_distance_m, e.time_s
        );
    }
    ok as f64 / eps.len() as f64
}

/// `n` runs from unseen starts in the map's start region (seeds far from
/// the demonstrations' 0..n).
fn in_region_runs(state: &StateModel, map: &Map, n: usize) -> Vec<(Episode, usize)> {
    (0..n as u64)
        .into_par_iter()
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(10_000 + k);
            run_state(state, map, map.sample_start(&mut rng), k)
        })
        .collect()
}

/// `n` runs of the suite's goal_moved_0.5 case.
fn goal_moved_runs(state: &StateModel, map: &Map, n: usize) -> Vec<(Episode, usize)> {
    let suite = SuiteConfig::default();
    (0..n)
        .into_par_iter()
        .map(|k| {
            let s = setup_run(map, Case::GoalMoved05, k, &suite).unwrap();
            run_state(state, &s.map, s.start, s.seed)
        })
        .collect()
}

fn run_state(model: &StateModel, map: &Map, start: Pose2, seed: u64) -> (Episode, usize) {
    let wc = WorldConfig::default();
    let mut world = World::new(map, wc).unwrap();
    let mut cfg = StateConfig::for_world(&wc);
    if let Some(g) = std::env::var("GATE").ok().and_then(|s| s.parse().ok()) {
        cfg.support_gate = g;
    }
    let mut policy = StatePolicy::new(model.clone(), cfg).unwrap();
    let ep = run_episode(
        &mut world,
        &mut policy,
        start,
        seed,
        EpisodeLimits::default(),
        None,
    )
    .unwrap();
    (ep, policy.fallback_steps())
}

#[test]
fn the_state_policy_reaches_the_goal_and_follows_a_moved_one() {
    let dir = tempfile::tempdir().unwrap();
    let map = Map::builtin("task1").unwrap();
    support::record_demos("task1", 10, dir.path());
    // K by cross-validation for the state model; a short candidate list
    // keeps the dev-profile test quick (`train`'s default is 1..=12).
    let opts = train::Options {
        ks: vec![4, 8, 12],
        ..train::Options::new(dir.path())
    };
    let out = train::run(&opts, &mut ()).unwrap();
    eprint!("{}", out.tables.last().unwrap());
    // The section round-trips through model.json.
    let loaded = PolicyModel::load(&out.model_path).unwrap();
    let state = loaded.state.expect("train fits the state model");
    assert_eq!(state.chosen_k, out.model.state.as_ref().unwrap().chosen_k);
    assert!(state.selection.len() == 3 && !state.forced_k);
    assert_eq!(state.gmm.n_features(), 7);

    let n = runs();
    let in_region = in_region_runs(&state, &map, n);
    let rate = summarise("task1 in_region", &in_region);
    // Measured 10/10, 46/50 with GMRNAV_STATE_RUNS=50 (the K sweep and EM
    // are deterministic given the seed, so these are reproducible).
    assert!(rate >= 0.9, "in-region success rate {rate}");
    assert!(
        in_region.iter().all(|(e, _)| e.collisions == 0),
        "a collision in-region"
    );

    // The suite's goal_moved case (goal within 0.5 m of the demonstrations').
    let moved = goal_moved_runs(&state, &map, n);
    let rate = summarise("task1 goal_moved", &moved);
    // Measured 6/10 (24/50 with GMRNAV_STATE_RUNS=50; 0/10 here with
    // uncapped sector ranges). The failures time out near
    // the start: with one goal in every demonstration, the start's bearing
    // to a goal moved by up to 0.5 m is off the data, the features sit on
    // the support gate and the command alternates between GMR and the slow
    // fallback. Demonstrations with varied goals (`demo --vary-goal`) are
    // what covers those bearings.
    assert!(rate >= 0.4, "goal_moved success rate {rate}");
    assert!(
        moved.iter().all(|(e, _)| e.collisions == 0),
        "a collision with a moved goal"
    );
}

/// The same with demonstrations whose goals vary within 0.5 m
/// (`demo --vary-goal 0.5`): the moved goals' bearings are then in the data.
#[test]
fn with_varied_goal_demonstrations_the_state_policy_follows_a_moved_goal() {
    let dir = tempfile::tempdir().unwrap();
    let map = Map::builtin("task1").unwrap();
    let opts = control::jobs::demo::Options {
        n: 10,
        vary_goal: 0.5,
        ..control::jobs::demo::Options::paper("task1", dir.path())
    };
    control::jobs::demo::run(&opts, &mut ()).unwrap();
    let opts = train::Options {
        ks: vec![4, 8, 12],
        ..train::Options::new(dir.path())
    };
    let out = train::run(&opts, &mut ()).unwrap();
    eprint!("{}", out.tables.last().unwrap());
    let state = out.model.state.expect("train fits the state model");
    let n = runs();
    let in_region = in_region_runs(&state, &map, n);
    let r_in = summarise("task1 varied-goal demos, in_region", &in_region);
    let moved = goal_moved_runs(&state, &map, n);
    let r_moved = summarise("task1 varied-goal demos, goal_moved", &moved);
    // Measured 10/10 and 10/10; 48/50 and 49/50 with GMRNAV_STATE_RUNS=50.
    assert!(r_in >= 0.9, "in-region success rate {r_in}");
    assert!(r_moved >= 0.9, "goal_moved success rate {r_moved}");
    assert!(
        in_region
            .iter()
            .chain(&moved)
            .all(|(e, _)| e.collisions == 0),
        "a collision"
    );
}

#[test]
fn side_minima_keep_the_nearest_point_beside_the_robot_right_then_left() {
    // Facing +y at (1, 1), a fan of ±0.5 rad.
    let pose = Pose2 {
        x: 1.0,
        y: 1.0,
        theta: FRAC_PI_2,
    };
    let points = [
        [2.0, 1.0],                                           // right, 1 m
        [1.0, 1.8],                                           // ahead, in the fan: not a side
        [0.5, 1.0],                                           // left, 0.5 m
        [0.4, 1.1],                                           // left, farther than 0.5 m
        [1.0, 0.2],      // behind (180°): outside the ±135° band
        [3.0, 1.0],      // right, beyond the 1.5 m cap
        [f64::NAN, 1.0], // not a point
        [1.0 + 0.4f64.sin() * 0.3, 1.0 + 0.4f64.cos() * 0.3], // 0.3 m, in the fan
    ];
    let mut out = [0.0; 2];
    side_minima(points, &pose, 0.5, 1.5, &mut out);
    assert!(close(out[0], 1.0) && close(out[1], 0.5), "{out:?}");
    // Nothing beside: both at the cap.
    side_minima([[1.0, 1.8]], &pose, 0.5, 1.5, &mut out);
    assert_eq!(out, [1.5, 1.5]);
    assert!(close(half_fov(&scan(vec![1.0; 11])), 0.5));
}

/// A one-component model of 2 + 3 + 2 inputs, for the side features.
fn toy_side_model() -> StateModel {
    let mean = DVector::from_vec(vec![3.0, 0.0, 1.5, 1.5, 1.5, 1.5, 1.5, 0.3, 0.0]);
    let gmm = GaussianMixture::from_params(
        DVector::from_vec(vec![1.0]),
        vec![mean],
        vec![DMatrix::identity(9, 9) * 0.01],
        CovarianceType::Full,
    )
    .unwrap();
    let config = StateDataConfig {
        side_memory: true,
        ..StateDataConfig::default()
    };
    StateModel::from_gmm(gmm, config, 100)
}

#[test]
fn a_wall_that_left_the_fan_stays_in_the_side_features_until_reset() {
    // The failure of docs/method.md §21: a corner beside the robot, out of
    // the 57° fan, read as open floor. With the memory it is still there.
    let spec = RobotSpec::from_world(&WorldConfig::default());
    let cfg = StateConfig::for_world(&WorldConfig::default());
    let mut policy = StatePolicy::new(toy_side_model(), cfg).unwrap();
    assert_eq!(policy.model().n_inputs(), 7);
    let view_at = |t: f64, theta: f64, s: &LaserScan| {
        (
            Odometry {
                pose: Pose2 {
                    x: 0.0,
                    y: 0.0,
                    theta,
                },
                ..Odometry::default()
            },
            t,
            s.clone(),
        )
    };
    let step = |policy: &mut StatePolicy, (odom, t, s): (Odometry, f64, LaserScan), reset: bool| {
        let view = SensorView {
            t,
            odom,
            scan: &s,
            goal: [3.0, 0.0],
            spec: &spec,
        };
        if reset {
            policy.reset(&view).unwrap();
        }
        policy.command(&view).unwrap();
        policy.last_step().unwrap().features.clone()
    };
    // Facing +x, a wall 1 m ahead across the whole fan.
    let wall = LaserScan {
        stamp: 0.0,
        ..scan(vec![1.0; 11])
    };
    let f = step(&mut policy, view_at(0.0, 0.0, &wall), true);
    assert_eq!(&f[2..5], &[1.0, 1.0, 1.0], "the fan sees it");
    assert_eq!(&f[5..], &[1.5, 1.5], "nothing beside yet");
    // Turned left to face +y, the fan sees nothing: the wall is on the right.
    let free = LaserScan {
        stamp: 0.05,
        ..scan(vec![f64::INFINITY; 11])
    };
    let f = step(&mut policy, view_at(0.05, FRAC_PI_2, &free), false);
    assert_eq!(&f[2..5], &[1.5, 1.5, 1.5], "out of the fan");
    assert!((f[5] - 1.0).abs() < 1e-9, "remembered on the right: {f:?}");
    assert_eq!(f[6], 1.5);
    // A new run forgets it.
    let f = step(
        &mut policy,
        view_at(
            0.0,
            FRAC_PI_2,
            &LaserScan {
                stamp: 0.0,
                ..free.clone()
            },
        ),
        true,
    );
    assert_eq!(&f[5..], &[1.5, 1.5]);
}
