//! The tracking policy's pieces: the closed-form step against a numerical
//! optimisation of the imitation metric, the non-holonomic conversion, the
//! heading fusion and the scan's closest point; and that the policy is driven
//! by the sensor view alone (by type, and by replaying a run with its ground
//! truth scrambled).

use std::f64::consts::{FRAC_PI_2, PI};

use base::angle::wrap_angle;
use control::controller::{RobotSpec, SensorController, SensorView};
use control::learn::dataset::{PreprocessConfig, Variable};
use control::learn::policy_model::{PolicyModel, TrainRecord, VariableModel};
use control::policy::tracking::{
    PolicyConfig, TimeIndexing, TrackingPolicy, closest_scan_point, diff_drive_command,
    fuse_heading,
};
use gmm_core::gmr::Gmr;
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use sim2d::map::Map;
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Odometry, Pose2, Twist};

/// A two-component GMM over [t, v] whose v moves linearly with t and is
/// correlated with it (so GMR's covariance depends on t).
fn gmm(dim: usize, start: &[f64], end: &[f64], spread: f64) -> GaussianMixture {
    let d = dim + 1;
    let mut means = Vec::new();
    let mut covs = Vec::new();
    for (c, t) in [2.0, 8.0].into_iter().enumerate() {
        let mut m = vec![t];
        for j in 0..dim {
            m.push(start[j] + (end[j] - start[j]) * t / 10.0);
        }
        means.push(DVector::from_vec(m));
        let var = spread * (1.0 + c as f64);
        let mut s = DMatrix::identity(d, d) * var;
        s[(0, 0)] = 9.0;
        for j in 1..d {
            // Correlation ±0.4 between t and each output.
            s[(0, j)] = 0.4 * (3.0 * var.sqrt()) * (end[j - 1] - start[j - 1]).signum();
            s[(j, 0)] = s[(0, j)];
        }
        if dim == 2 {
            s[(1, 2)] = 0.2 * var;
            s[(2, 1)] = 0.2 * var;
        }
        covs.push(s);
    }
    GaussianMixture::from_params(
        DVector::from_vec(vec![0.5, 0.5]),
        means,
        covs,
        CovarianceType::Full,
    )
    .unwrap()
}

fn model() -> PolicyModel {
    let goal = [6.0, 3.0];
    let vars = [
        (Variable::X, gmm(2, &[1.0, 3.0], &[6.0, 3.0], 0.04)),
        (Variable::Theta, gmm(1, &[0.0], &[0.3], 0.01)),
        (Variable::DRo, gmm(2, &[2.0, -1.0], &[1.0, 0.5], 0.09)),
        (Variable::DRg, gmm(2, &[5.0, 0.0], &[0.0, 0.0], 0.05)),
    ];
    PolicyModel {
        map_name: "task1".into(),
        map_digest: String::new(),
        goal,
        t_points: 200,
        mean_duration: 10.0,
        dt: 0.05,
        n_demos: 5,
        preprocess: PreprocessConfig::default(),
        train: TrainRecord {
            seed: 0,
            n_folds: 5,
            ks: vec![2],
            forced_k: Some(2),
            reg_covar_rel: 1e-6,
            tol: 1e-4,
            max_iter: 500,
        },
        variables: vars
            .into_iter()
            .map(|(v, g)| VariableModel {
                variable: v,
                input_dims: vec![0],
                output_dims: (1..=v.dim()).collect(),
                chosen_k: 2,
                forced_k: true,
                reg_covar: 0.0,
                selection: vec![],
                gmm: g,
            })
            .collect(),
        state: None,
        tpgmm: None,
        tpgmm_map: None,
    }
}

/// One beam straight ahead returning at `r`.
fn scan_with_return(r: f64) -> LaserScan {
    let n = 11;
    let mut ranges = vec![f64::INFINITY; n];
    ranges[5] = r;
    LaserScan {
        stamp: 0.0,
        angle_min: -0.5,
        angle_max: 0.5,
        angle_increment: 0.1,
        range_min: 0.45,
        range_max: 4.0,
        ranges,
    }
}

/// The default world's robot.
static SPEC: std::sync::LazyLock<RobotSpec> =
    std::sync::LazyLock::new(|| RobotSpec::from_world(&WorldConfig::default()));

/// What the policy is given at time `t`: odometry at `pose` (at rest), `scan`, `goal`.
fn sensed(t: f64, pose: Pose2, scan: &LaserScan, goal: [f64; 2]) -> SensorView<'_> {
    SensorView {
        t,
        odom: Odometry {
            pose,
            twist: Twist { v: 0.0, omega: 0.0 },
        },
        scan,
        goal,
        spec: &SPEC,
    }
}

fn config() -> PolicyConfig {
    PolicyConfig {
        // Accept any sighting, so the obstacle term is always in the solve.
        obstacle_gate: 1e300,
        ..PolicyConfig::for_world(&WorldConfig::default())
    }
}

/// The imitation metric P(x) of docs/method.md §9 with every constraint substituted:
/// −Σ_v (v(x) − v̂)ᵀ W_v (v(x) − v̂), x the next position.
/// One term of the metric: v(x) = s·x + c, as (c, W, v̂, s).
type Term = (Vector2<f64>, Matrix2<f64>, Vector2<f64>, f64);

fn metric(x: Vector2<f64>, terms: &[Term]) -> f64 {
    // Each term: v(x) = s·x + c with s = ±1; (c, W, v̂, s).
    -terms
        .iter()
        .map(|(c, w, vh, s)| {
            let e = x * *s + c - vh;
            (e.transpose() * w * e)[(0, 0)]
        })
        .sum::<f64>()
}

/// Compass search: a derivative-free maximiser independent of the closed form.
fn maximise(f: impl Fn(Vector2<f64>) -> f64, mut x: Vector2<f64>) -> Vector2<f64> {
    let mut step = 1.0;
    let dirs = [
        Vector2::new(1.0, 0.0),
        Vector2::new(-1.0, 0.0),
        Vector2::new(0.0, 1.0),
        Vector2::new(0.0, -1.0),
        Vector2::new(1.0, 1.0) / 2f64.sqrt(),
        Vector2::new(-1.0, -1.0) / 2f64.sqrt(),
        Vector2::new(1.0, -1.0) / 2f64.sqrt(),
        Vector2::new(-1.0, 1.0) / 2f64.sqrt(),
    ];
    while step > 1e-11 {
        let fx = f(x);
        match dirs.iter().map(|d| x + d * step).find(|y| f(*y) > fx) {
            Some(y) => x = y,
            None => step *= 0.5,
        }
    }
    x
}

fn m2(c: &DMatrix<f64>) -> Matrix2<f64> {
    Matrix2::new(c[(0, 0)], c[(0, 1)], c[(1, 0)], c[(1, 1)])
}

#[test]
fn policy_step_is_the_numerical_optimum_of_the_imitation_metric() {
    let m = model();
    let mut policy = TrackingPolicy::new(m.clone(), config()).unwrap();
    let map = Map::builtin("task1").unwrap();
    let pose = Pose2 {
        x: 2.1,
        y: 2.8,
        theta: 0.2,
    };
    let scan = scan_with_return(1.5);
    let view = sensed(3.0, pose, &scan, map.goal);
    policy.reset(&view).unwrap();
    policy.command(&view).unwrap();
    let step = *policy.last_step().unwrap();
    assert!(step.obstacle_used);
    let tq = step.t_query;
    assert!((tq - (3.0 + 10.0 * 0.05)).abs() < 1e-12, "query time {tq}");
    // Independent GMR queries and the metric with the constraints
    // x̂: x; d_rg = o − x; d_ro = p − x (p the scan's point).
    let pred = |v: Variable, out: &[usize]| {
        Gmr::new(&m.variable(v).gmm, &[0], out)
            .unwrap()
            .predict(&[tq])
            .unwrap()
    };
    let px = pred(Variable::X, &[1, 2]);
    let prg = pred(Variable::DRg, &[1, 2]);
    let pro = pred(Variable::DRo, &[1, 2]);
    let p = closest_scan_point(&scan, &pose, 0.0).unwrap();
    let (s, c) = pose.theta.sin_cos();
    assert!((p[0] - (pose.x + 1.5 * c)).abs() < 1e-12 && (p[1] - (pose.y + 1.5 * s)).abs() < 1e-12);
    let v = |d: &DVector<f64>| Vector2::new(d[0], d[1]);
    let inv = |c: &DMatrix<f64>| m2(c).try_inverse().unwrap();
    let goal = Vector2::new(map.goal[0], map.goal[1]);
    let terms = [
        (Vector2::zeros(), inv(&px.cov), v(&px.mean), 1.0),
        (goal, inv(&prg.cov), v(&prg.mean), -1.0),
        (Vector2::new(p[0], p[1]), inv(&pro.cov), v(&pro.mean), -1.0),
    ];
    let best = maximise(|x| metric(x, &terms), Vector2::new(pose.x, pose.y));
    assert!(
        (best[0] - step.x_star[0]).abs() < 1e-7 && (best[1] - step.x_star[1]).abs() < 1e-7,
        "numerical optimum {best:?} vs policy x* {:?}",
        step.x_star
    );
    // ẋ* over the look-ahead, and its body-frame components.
    let h = 10.0 * 0.05;
    assert!((step.x_dot[0] - (step.x_star[0] - pose.x) / h).abs() < 1e-9);
    assert!((step.u[0] - (c * step.x_dot[0] + s * step.x_dot[1])).abs() < 1e-12);
    assert!((step.u[1] - (-s * step.x_dot[0] + c * step.x_dot[1])).abs() < 1e-12);
}

#[test]
fn without_a_return_the_obstacle_term_is_dropped() {
    let m = model();
    let mut policy = TrackingPolicy::new(m, config()).unwrap();
    let map = Map::builtin("task1").unwrap();
    let pose = Pose2 {
        x: 2.1,
        y: 2.8,
        theta: 0.2,
    };
    // A return closer than range_min is not valid either.
    for scan in [scan_with_return(f64::INFINITY), scan_with_return(0.2)] {
        let view = sensed(3.0, pose, &scan, map.goal);
        policy.reset(&view).unwrap();
        policy.command(&view).unwrap();
        assert!(!policy.last_step().unwrap().obstacle_used);
    }
}

#[test]
fn the_gate_drops_a_return_the_demonstrations_never_saw() {
    let mut cfg = config();
    cfg.obstacle_gate = 4.0;
    let mut policy = TrackingPolicy::new(model(), cfg).unwrap();
    let map = Map::builtin("task1").unwrap();
    // d̂_ro at t≈3.5 is about (1.65, −0.5); a wall 0.5 m behind-left is far from it.
    let pose = Pose2 {
        x: 2.1,
        y: 2.8,
        theta: PI - 0.3,
    };
    let scan = scan_with_return(0.5);
    let view = sensed(3.0, pose, &scan, map.goal);
    policy.reset(&view).unwrap();
    policy.command(&view).unwrap();
    assert!(!policy.last_step().unwrap().obstacle_used);
}

#[test]
fn pure_forward_motion_drives_straight() {
    let cfg = config();
    let cmd = diff_drive_command([0.3, 0.0], 0.0, 0.0, 0.0, &cfg);
    assert!((cmd.v - 0.3).abs() < 1e-12 && cmd.omega.abs() < 1e-12);
    // Same in a rotated frame.
    let a = 2.5_f64;
    let cmd = diff_drive_command([0.3 * a.cos(), 0.3 * a.sin()], a, a, 0.0, &cfg);
    assert!((cmd.v - 0.3).abs() < 1e-12 && cmd.omega.abs() < 1e-12);
}

#[test]
fn pure_rotation_turns_in_place() {
    let cfg = config();
    let cmd = diff_drive_command([0.0, 0.0], 0.0, 0.4, 0.0, &cfg);
    assert_eq!(cmd.v, 0.0);
    assert!((cmd.omega - cfg.heading_gain * 0.4).abs() < 1e-12);
    // Feed-forward adds, and the result saturates at the robot's limit.
    let cmd = diff_drive_command([0.0, 0.0], 0.0, 0.0, 0.7, &cfg);
    assert!((cmd.omega - 0.7).abs() < 1e-12);
    let cmd = diff_drive_command([0.0, 0.0], 0.0, -3.0, 0.0, &cfg);
    assert_eq!(cmd.omega, -cfg.max_omega);
}

#[test]
fn sideways_desired_motion_gives_no_speed_and_a_turn_towards_it() {
    let cfg = config();
    // The robot faces +x; the solve asks for +y. The heading target is the
    // motion direction (fused with θ̂ = 0 when θ̂ is much less certain).
    let target = fuse_heading(FRAC_PI_2, 1e-4, 0.0, 1.0);
    assert!((target - FRAC_PI_2).abs() < 1e-3);
    let cmd = diff_drive_command([0.0, 0.4], 0.0, target, 0.0, &cfg);
    assert!(cmd.v.abs() < 1e-12, "v = {}", cmd.v);
    assert!(cmd.omega > 1.0, "ω = {}", cmd.omega);
    // To the right: turns the other way.
    let cmd = diff_drive_command([0.0, -0.4], 0.0, -target, 0.0, &cfg);
    assert!(cmd.v.abs() < 1e-12 && cmd.omega < -1.0);
    // Backwards: the robot does not reverse, it turns.
    let cmd = diff_drive_command([-0.4, 0.0], 0.0, PI - 0.1, 0.0, &cfg);
    assert_eq!(cmd.v, 0.0);
    assert!(cmd.omega.abs() > 1.0);
}

#[test]
fn speed_saturates_and_tapers_with_the_heading_error() {
    let cfg = config();
    let cmd = diff_drive_command([5.0, 0.0], 0.0, 0.0, 0.0, &cfg);
    assert_eq!(cmd.v, cfg.max_v);
    let half = diff_drive_command([0.4, 0.0], 0.0, cfg.turn_in_place_rad / 2.0, 0.0, &cfg);
    assert!((half.v - 0.2).abs() < 1e-12);
}

#[test]
fn heading_fusion_weights_by_precision_on_the_circle() {
    // Equal variances: the mean on the circle, across the ±π cut.
    let h = fuse_heading(PI - 0.1, 1.0, -PI + 0.3, 1.0);
    assert!(wrap_angle(h - (PI + 0.1)).abs() < 1e-12, "{h}");
    // 3:1 precision.
    let h = fuse_heading(1.0, 1.0, 0.0, 3.0);
    assert!((h - 0.75).abs() < 1e-12);
    // No motion: θ̂ alone.
    assert_eq!(fuse_heading(2.0, f64::INFINITY, 0.3, 1.0), 0.3);
}

#[test]
fn closest_scan_point_uses_the_shortest_valid_beam_and_the_mount_offset() {
    let mut scan = scan_with_return(2.0);
    scan.ranges[0] = 1.0; // at angle −0.5
    scan.ranges[10] = 0.3; // below range_min: ignored
    let pose = Pose2 {
        x: 1.0,
        y: 2.0,
        theta: FRAC_PI_2,
    };
    let p = closest_scan_point(&scan, &pose, 0.1).unwrap();
    // Body: (0.1 + cos(−0.5), sin(−0.5)); rotated by +90°.
    let b = [0.1 + (-0.5f64).cos(), (-0.5f64).sin()];
    assert!((p[0] - (1.0 - b[1])).abs() < 1e-12 && (p[1] - (2.0 + b[0])).abs() < 1e-12);
    assert!(closest_scan_point(&scan_with_return(f64::INFINITY), &pose, 0.0).is_none());
}

#[test]
fn the_policy_stops_at_the_goal_and_needs_a_reset() {
    let mut policy = TrackingPolicy::new(model(), config()).unwrap();
    let pose = Pose2 {
        x: 5.98,
        y: 3.01,
        theta: 0.0,
    };
    let scan = scan_with_return(f64::INFINITY);
    let view = sensed(9.0, pose, &scan, Map::builtin("task1").unwrap().goal);
    assert!(policy.command(&view).is_err(), "command before reset");
    policy.reset(&view).unwrap();
    let cmd = policy.command(&view).unwrap();
    assert_eq!((cmd.v, cmd.omega), (0.0, 0.0));
}

#[test]
fn bad_configurations_are_rejected_by_name() {
    let base = config();
    for (cfg, name) in [
        (
            PolicyConfig {
                horizon_steps: 0,
                ..base
            },
            "horizon_steps",
        ),
        (
            PolicyConfig {
                heading_gain: f64::NAN,
                ..base
            },
            "heading_gain",
        ),
        (
            PolicyConfig {
                time_indexing: TimeIndexing::Phase {
                    lag_free_m: 0.3,
                    lag_stop_m: 0.1,
                },
                ..base
            },
            "time_indexing",
        ),
    ] {
        let e = TrackingPolicy::new(model(), cfg).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}

/// A straight demonstration from (1, 3) to (6, 3) over `duration` s, heading
/// rising linearly 0 → 0.2 rad, as a preprocessed `Demo` with `n` rows.
fn straight_demo(n: usize, duration: f64) -> control::learn::dataset::Demo {
    let goal = [6.0, 3.0];
    let s = |i: usize| i as f64 / (n - 1) as f64;
    let x = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 + 5.0 * s(i) } else { 3.0 });
    let d_rg = DMatrix::from_fn(n, 2, |i, j| goal[j] - x[(i, j)]);
    control::learn::dataset::Demo {
        source: "straight".into(),
        duration,
        theta: (0..n).map(|i| 0.2 * s(i)).collect(),
        d_ro: DMatrix::from_element(n, 2, 1.0),
        seen: vec![true; n],
        x,
        d_rg,
        goal,
    }
}

#[test]
fn recorded_reference_interpolates_and_maps_time() {
    use control::policy::reference::{RecordedReference, Reference};
    let r = RecordedReference::from_demo(&straight_demo(11, 5.0), 10.0).unwrap();
    assert_eq!(r.duration(), 5.0);
    // Half-way between rows 2 and 3 (t = 1.25 s): x = 1 + 5·0.25.
    let p = r.at(1.25);
    assert!((p.x[0] - 2.25).abs() < 1e-12 && (p.x[1] - 3.0).abs() < 1e-12);
    assert!((p.d_rg[0] - 3.75).abs() < 1e-12);
    assert!((p.theta - 0.05).abs() < 1e-12);
    assert!((p.theta_rate - 0.04).abs() < 1e-12);
    // Clamped past the end, where the heading no longer moves.
    let e = r.at(99.0);
    assert!((e.x[0] - 6.0).abs() < 1e-12 && e.theta_rate == 0.0);
    // Own time → model time by the ratio of the durations.
    assert!((r.model_time(2.5) - 5.0).abs() < 1e-12);
    assert_eq!(r.start().x, 1.0);
}

#[test]
fn recorded_reference_rejects_bad_input() {
    use control::policy::reference::RecordedReference;
    let e = RecordedReference::from_demo(&straight_demo(1, 5.0), 10.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("reference demonstration") && e.contains(">= 2 rows"),
        "{e}"
    );
    let e = RecordedReference::from_demo(&straight_demo(5, 0.0), 10.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("duration"), "{e}");
    let e = RecordedReference::from_demo(&straight_demo(5, 5.0), f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(e.contains("model_duration"), "{e}");
    let mut d = straight_demo(5, 5.0);
    d.x[(2, 1)] = f64::NAN;
    let e = RecordedReference::from_demo(&d, 10.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 2"), "{e}");
}

#[test]
fn policy_with_reference_tracks_the_reference_means() {
    use control::policy::reference::RecordedReference;
    use std::sync::Arc;
    // A reference 0.5 m above the GMR mean: the policy must aim at it.
    let mut demo = straight_demo(21, 10.0);
    for i in 0..21 {
        demo.x[(i, 1)] = 3.5;
        demo.d_rg[(i, 1)] = -0.5;
    }
    let r = Arc::new(RecordedReference::from_demo(&demo, 10.0).unwrap());
    let cfg = PolicyConfig {
        use_obstacle: false,
        horizon_steps: 1,
        ..config()
    };
    let mut plain = TrackingPolicy::new(model(), cfg).unwrap();
    let mut p = TrackingPolicy::new(model(), cfg).unwrap().with_reference(r);
    assert_eq!(p.end_time(), 10.0);
    assert!((p.expected_position(5.0).unwrap()[1] - 3.5).abs() < 1e-12);
    assert!((plain.expected_position(5.0).unwrap()[1] - 3.5).abs() > 0.3);
    let map = Map::builtin("task1").unwrap();
    let pose = Pose2 {
        x: 1.0,
        y: 3.5,
        theta: 0.0,
    };
    let scan = scan_with_return(f64::INFINITY);
    let view = sensed(0.0, pose, &scan, map.goal);
    p.reset(&view).unwrap();
    p.command(&view).unwrap();
    let s = *p.last_step().unwrap();
    // On the reference: x* is the reference's next point (x̂ and o − d̂_rg agree).
    assert!((s.x_hat[1] - 3.5).abs() < 1e-12, "{s:?}");
    assert!((s.x_star[1] - 3.5).abs() < 1e-9, "{s:?}");
    assert!(s.x_star[0] > 1.0 && s.cmd.v > 0.0, "{s:?}");
}

// The policy is sensor-only: built from a model and a configuration, reset and
// commanded with a `SensorView`, never given the map, the ground-truth pose or
// the simulator's closest point.

/// Compiles only if `T` does *not* implement `MapAwareController`: with an
/// implementation both impls below apply and `_` is ambiguous (the
/// `static_assertions::assert_not_impl_any!` construction).
trait NotMapAware<A> {
    fn check() {}
}
impl<T: ?Sized> NotMapAware<()> for T {}
/// The marker of the second impl.
struct IsMapAware;
impl<T: ?Sized + control::controller::MapAwareController> NotMapAware<IsMapAware> for T {}

#[test]
fn the_policy_is_driven_by_the_sensor_view_alone() {
    use control::controller::{Access, Controller};
    fn sensor_controller<T: SensorController>() {}
    sensor_controller::<TrackingPolicy>();
    // A compile-time check: this line stops compiling if TrackingPolicy
    // becomes a MapAwareController, the only way to be given the map.
    let () = <TrackingPolicy as NotMapAware<_>>::check();
    // The view's fields, exhaustively: a field added to it (a ground-truth
    // pose, say) stops this from compiling and has to be justified here.
    let scan = scan_with_return(1.5);
    let SensorView {
        t: _,
        odom: _,
        scan: _,
        goal: _,
        spec: _,
    } = sensed(0.0, Pose2::default(), &scan, [0.0; 2]);
    let RobotSpec {
        body: _,
        sensor: _,
        control_dt: _,
    } = *SPEC;
    // And the episode loop drives it as it says.
    let mut policy = TrackingPolicy::new(model(), config()).unwrap();
    assert!(matches!(policy.access(), Access::Sensors(_)));
}

#[test]
fn the_policys_commands_depend_only_on_the_sensor_view() {
    use control::episode::{EpisodeLimits, run_episode};
    use sim2d::Observation;
    use sim2d::world::World;
    let map = Map::builtin("task1").unwrap();
    // Wheel slip: odometry drifts away from the ground-truth pose.
    let cfg = WorldConfig {
        odom_slip: 0.05,
        ..WorldConfig::default()
    };
    let spec = RobotSpec::from_world(&cfg);
    let start = Pose2 {
        x: 1.0,
        y: 3.0,
        theta: 0.1,
    };
    let (seed, steps) = (7, 120);
    let limits = EpisodeLimits {
        max_time_s: steps as f64 * spec.control_dt,
        ..EpisodeLimits::default()
    };
    let mut world = World::new(&map, cfg).unwrap();
    let mut policy = TrackingPolicy::new(model(), config()).unwrap();
    let ep = run_episode(&mut world, &mut policy, start, seed, limits, None).unwrap();
    assert_eq!(ep.cmds.len(), steps + 1, "the run went to its time limit");

    // Replay the same world with three policies: one given views of
    // observations whose ground truth is scrambled, one given views whose
    // odometry is replaced by the ground-truth pose (what a leak would look
    // like), one given true views as a control.
    let scramble = |obs: &Observation| Observation {
        pose: Pose2 {
            x: -40.0 - obs.pose.x,
            y: 25.0,
            theta: 3.0 - obs.pose.theta,
        },
        closest_point: Some([1e3, -1e3]),
        collided: !obs.collided,
        contact_count: obs.contact_count + 1000,
        ..obs.clone()
    };
    let leak = |obs: &Observation| Observation {
        odom: sim2d::Odometry {
            pose: obs.pose,
            ..obs.odom
        },
        ..obs.clone()
    };
    let mut scrambled = TrackingPolicy::new(model(), config()).unwrap();
    let mut leaky = TrackingPolicy::new(model(), config()).unwrap();
    let mut obs = world.reset(start, seed).unwrap();
    let (mut drift, mut leaky_differs, mut seen) = (0.0f64, false, 0);
    for (k, cmd) in ep.cmds.iter().enumerate() {
        let s = scramble(&obs);
        let l = leak(&obs);
        let sv = SensorView::from_observation(&s, map.goal, &spec);
        let lv = SensorView::from_observation(&l, map.goal, &spec);
        if k == 0 {
            scrambled.reset(&sv).unwrap();
            leaky.reset(&lv).unwrap();
        }
        let c = scrambled.command(&sv).unwrap();
        assert_eq!(
            (c.v.to_bits(), c.omega.to_bits()),
            (cmd.v.to_bits(), cmd.omega.to_bits()),
            "step {k}: scrambled ground truth changed the command ({c:?} vs {cmd:?})"
        );
        let c = leaky.command(&lv).unwrap();
        leaky_differs |= c != *cmd;
        seen += usize::from(scrambled.last_step().unwrap().obstacle_used);
        let o = obs.odom.pose;
        drift = drift.max((o.x - obs.pose.x).hypot(o.y - obs.pose.y));
        obs = world.step(*cmd).unwrap();
    }
    // Not vacuous: odometry and ground truth parted, the policy used the scan,
    // and a policy given the ground-truth pose would have commanded otherwise.
    assert!(drift > 1e-3, "odometry drift {drift} m");
    assert!(seen > 0, "the obstacle term was never used");
    assert!(leaky_differs, "a leaked ground-truth pose went unnoticed");
}
