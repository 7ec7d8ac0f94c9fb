//! Scan-matched odometry (`control::localise`) against the simulator's
//! ground truth (read here, in the tests only), and its bad-input errors.

use control::controller::{Access, Controller, Localisation, RobotSpec, SensorView};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::eval::{Case, SuiteConfig, setup_run};
use control::localise::{ScanMatched, ScanOdometry, ScanOdometryConfig};
use control::sanitise::{ScanCheckConfig, ScanSanitiser};
use control::{ControlError, Result};
use sim2d::map::Map;
use sim2d::world::{World, WorldConfig};
use sim2d::{LaserScan, Odometry, Pose2, Twist};

/// Drives the demonstrator (ground-truth localisation, so its path does not
/// depend on the estimators) through in-region run `k` of task1 with the
/// suite's noise and slip, feeding a scan-matched estimator on the way;
/// returns the (scan-matched, wheel) position errors at the goal.
fn errors_at_goal(k: usize) -> Result<(f64, f64)> {
    let map = Map::builtin("task1")?;
    let cfg = SuiteConfig::default();
    let wc = cfg.world_config(&WorldConfig::default());
    assert!(
        wc.odom_slip > 0.0 && wc.sensor.noise,
        "the suite's noise is on"
    );
    let setup = setup_run(&map, Case::InRegion, k, &cfg)?;
    let mut world = World::new(&setup.map, wc)?;
    let mut obs = world.reset(setup.start, setup.seed)?;
    let spec = RobotSpec::from_world(&wc);
    let mut sanitiser = ScanSanitiser::new(ScanCheckConfig::default())?;
    let mut demonstrator = Demonstrator::new(DemonstratorConfig::for_world(&wc))?;
    let mut estimator = ScanOdometry::new(ScanOdometryConfig::default())?;
    let goal = setup.map.goal;
    {
        let view = sanitiser.view(&obs, goal, &spec);
        let Access::MapAware(c) = demonstrator.access() else {
            unreachable!("the demonstrator is map-aware")
        };
        c.reset(&setup.map, &view, &Localisation::ground_truth(&obs))?;
        estimator.reset(&view)?;
    }
    while obs.t < 60.0 {
        let view = sanitiser.view(&obs, goal, &spec);
        let est = estimator.update(&view)?;
        let Access::MapAware(c) = demonstrator.access() else {
            unreachable!("the demonstrator is map-aware")
        };
        let cmd = c.command(&view, &Localisation::ground_truth(&obs))?;
        let t = obs.pose;
        if (goal[0] - t.x).hypot(goal[1] - t.y) < 0.1 && obs.odom.twist.v.abs() < 0.02 {
            let o = obs.odom.pose;
            return Ok((
                (est.x - t.x).hypot(est.y - t.y),
                (o.x - t.x).hypot(o.y - t.y),
            ));
        }
        obs = world.step(cmd)?;
    }
    panic!("run {k}: the demonstrator did not reach the goal");
}

#[test]
fn the_scan_matched_pose_stays_near_the_truth_where_wheel_odometry_drifts() -> Result<()> {
    // Runs 0 and 2 drift most on wheel odometry (0.22 m at the goal, against
    // the suite's 0.10 m tolerance); 1 and 3 little (about 0.05 m).
    let mut worst_wheel: f64 = 0.0;
    for k in 0..4 {
        let (scan, wheel) = errors_at_goal(k)?;
        assert!(
            scan <= 0.07,
            "run {k}: scan-matched error {scan:.3} m (wheel {wheel:.3} m)"
        );
        worst_wheel = worst_wheel.max(wheel);
        if wheel > 0.15 {
            assert!(
                scan < 0.35 * wheel,
                "run {k}: {scan:.3} m against wheel {wheel:.3} m"
            );
        }
    }
    assert!(worst_wheel > 0.15, "no run drifted: the test shows nothing");
    Ok(())
}

/// A 101-beam scan at time 0, every beam a return at 2 m.
fn fan_scan() -> LaserScan {
    LaserScan {
        stamp: 0.0,
        angle_min: -0.5,
        angle_max: 0.5,
        angle_increment: 0.01,
        range_min: 0.45,
        range_max: 8.0,
        ranges: vec![2.0; 101],
    }
}

/// A view of `scan` at time `t` with odometry pose `pose`.
fn view<'a>(t: f64, pose: Pose2, scan: &'a LaserScan, spec: &'a RobotSpec) -> SensorView<'a> {
    SensorView {
        t,
        odom: Odometry {
            pose,
            twist: Twist::default(),
        },
        scan,
        goal: [1.0, 0.0],
        spec,
    }
}

#[test]
fn bad_input_is_an_error_naming_what_is_wrong() {
    let bad = ScanOdometryConfig {
        cell: 0.0,
        ..ScanOdometryConfig::default()
    };
    let e = ScanOdometry::new(bad).unwrap_err();
    assert!(e.to_string().contains("ScanOdometryConfig.cell"), "{e}");
    let bad = ScanOdometryConfig {
        min_inlier_fraction: 1.5,
        ..ScanOdometryConfig::default()
    };
    let e = ScanOdometry::new(bad).unwrap_err();
    assert!(e.to_string().contains("min_inlier_fraction"), "{e}");

    let spec = RobotSpec::from_world(&WorldConfig::default());
    let scan = fan_scan();
    let mut est = ScanOdometry::new(ScanOdometryConfig::default()).unwrap();
    est.reset(&view(0.0, Pose2::default(), &scan, &spec))
        .unwrap();
    let nan = Pose2 {
        x: f64::NAN,
        ..Pose2::default()
    };
    let e = est.update(&view(0.05, nan, &scan, &spec)).unwrap_err();
    assert!(
        matches!(
            e,
            ControlError::InvalidArgument {
                name: "view.odom.pose.x",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_map_aware_controller_stays_map_aware() {
    let dwa = control::baselines::BaselineKind::Dwa
        .make(&WorldConfig::default())
        .unwrap();
    let mut wrapped = ScanMatched::new(dwa, ScanOdometryConfig::default()).unwrap();
    assert_eq!(wrapped.name(), "dwa+slam");
    assert!(matches!(wrapped.access(), Access::MapAware(_)));
}

/// Remembers the odometry of every view it is shown.
struct Recorder(std::sync::Arc<std::sync::Mutex<Vec<Odometry>>>);

impl control::controller::SensorController for Recorder {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.0.lock().unwrap().push(view.odom);
        Ok(())
    }
    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        self.0.lock().unwrap().push(view.odom);
        Ok(Twist::default())
    }
}

impl Controller for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }
    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}

#[test]
fn the_wrapped_controller_sees_the_estimate_and_the_wheels_twist() {
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let mut wrapped = ScanMatched::new(
        Box::new(Recorder(seen.clone())),
        ScanOdometryConfig::default(),
    )
    .unwrap();
    assert_eq!(wrapped.name(), "recorder+slam");
    let spec = RobotSpec::from_world(&WorldConfig::default());
    let mut scan = fan_scan();
    let start = Pose2 {
        x: 1.0,
        y: 2.0,
        theta: 0.3,
    };
    let moved = Pose2 { x: 1.05, ..start };
    let twist = Twist {
        v: 0.4,
        omega: -0.1,
    };
    let Access::Sensors(c) = wrapped.access() else {
        unreachable!("sensor-only")
    };
    c.reset(&view(0.0, start, &scan, &spec)).unwrap();
    scan.stamp = 0.05;
    let mut v = view(0.05, moved, &scan, &spec);
    v.odom.twist = twist;
    c.command(&v).unwrap();
    let (est, _) = wrapped.estimator().estimate();
    let seen = seen.lock().unwrap();
    // At reset the estimate is the odometry (exact there); then the
    // estimate, whatever the match made of it, with the wheels' twist.
    assert_eq!(seen[0].pose, start);
    assert_eq!(seen[1].pose, est);
    assert_eq!(seen[1].twist, twist);
}

#[test]
fn an_odometry_jump_the_wheels_did_not_make_is_not_taken_for_motion() {
    let spec = RobotSpec::from_world(&WorldConfig::default());
    let scan = fan_scan();
    let start = Pose2 {
        x: 1.0,
        y: 2.0,
        theta: 0.0,
    };
    let mut est = ScanOdometry::new(ScanOdometryConfig::default()).unwrap();
    est.reset(&view(0.0, start, &scan, &spec)).unwrap();
    // 2 cm in a 50 ms period at 0.4 m/s: motion, followed.
    let mut v = view(0.05, Pose2 { x: 1.02, ..start }, &scan, &spec);
    v.odom.twist = Twist { v: 0.4, omega: 0.0 };
    let p = est.update(&v).unwrap();
    assert!((p.x - 1.02).abs() < 1e-12, "{p:?}");
    // Then 0.2 m in the next period with the wheels at rest: a jump.
    let v = view(0.10, Pose2 { x: 1.22, ..start }, &scan, &spec);
    let p = est.update(&v).unwrap();
    assert!((p.x - 1.02).abs() < 1e-12, "{p:?}");
    assert_eq!(est.stats().odometry_jumps, 1);
}
