//! Each fault of `sim2d::fault` does what its docs say, seeded.

use sim2d::fault::FaultConfig;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Observation, Twist};

use crate::{open_map, pose};

fn with(faults: FaultConfig) -> WorldConfig {
    WorldConfig {
        faults,
        ..WorldConfig::default()
    }
}

/// `steps` control steps of a constant command on an open 10 × 10 map from
/// (2, 5) heading +x, reset with `seed`.
fn drive(config: WorldConfig, seed: u64, cmd: Twist, steps: usize) -> Vec<Observation> {
    let map = open_map(10.0, 10.0, vec![]);
    let mut w = World::new(&map, config).unwrap();
    let mut out = vec![w.reset(pose(2.0, 5.0, 0.0), seed).unwrap()];
    for _ in 0..steps {
        out.push(w.step(cmd).unwrap());
    }
    out
}

const CRUISE: Twist = Twist { v: 0.3, omega: 0.0 };

#[test]
fn no_fault_is_the_default() {
    assert_eq!(WorldConfig::default().faults, FaultConfig::NONE);
    assert!(!FaultConfig::NONE.any());
    assert!(
        FaultConfig {
            odom_jump_m: 0.2,
            ..FaultConfig::NONE
        }
        .any()
    );
}

#[test]
fn scan_dropout_freezes_the_stamp_for_its_duration_twice() {
    let faults = FaultConfig {
        scan_dropouts: 2,
        scan_dropout_s: 0.5,
        ..FaultConfig::NONE
    };
    let obs = drive(with(faults), 7, CRUISE, 240); // 12 s at 20 Hz
    // Stale spans: consecutive observations with the same stamp.
    let period = 1.0 / 30.0;
    let mut gaps = Vec::new();
    for w in obs.windows(2) {
        let age = w[1].t - w[1].scan.stamp;
        if age > 0.1 {
            gaps.push((w[1].t, age));
        }
        assert!(w[1].scan.stamp >= w[0].scan.stamp);
    }
    // The longest age of a scan in each stale span: 0.5 s + at most one
    // scan period + one control period (when the observation falls).
    let mut spans: Vec<(f64, f64)> = Vec::new();
    for (t, age) in gaps {
        match spans.last_mut() {
            Some((end, a)) if t - *end < 0.06 => {
                *end = t;
                *a = a.max(age);
            }
            _ => spans.push((t, age)),
        }
    }
    assert_eq!(spans.len(), 2, "two dropouts: {spans:?}");
    for (end, age) in &spans {
        assert!(
            *age >= 0.5 - 0.05 && *age <= 0.5 + period + 0.05 + 1e-9,
            "dropout ending {end}: scan {age} s old"
        );
        assert!(*end > 1.0 && *end < 10.0 + 0.6, "inside the window: {end}");
    }
    // Seeded: another seed, other times; the same seed, the same scans.
    let again = drive(with(faults), 7, CRUISE, 240);
    assert_eq!(obs, again);
    let other = drive(with(faults), 8, CRUISE, 240);
    let stamps = |o: &[Observation]| o.iter().map(|x| x.scan.stamp).collect::<Vec<_>>();
    assert_ne!(stamps(&obs), stamps(&other));
    // Outside the dropouts the scan is fresh (younger than a period + a step).
    let nominal = drive(WorldConfig::default(), 7, CRUISE, 240);
    assert!(nominal.iter().all(|o| o.t - o.scan.stamp < period + 1e-9));
}

#[test]
fn corrupt_beams_are_ten_percent_of_every_scan_of_each_kind() {
    let faults = FaultConfig {
        corrupt_beam_fraction: 0.1,
        ..FaultConfig::NONE
    };
    // In a box, every beam hits a wall: the clean scan has all ranges valid.
    let map = open_map(3.0, 3.0, vec![]);
    let mut clean = World::new(&map, WorldConfig::default()).unwrap();
    let mut bad = World::new(&map, with(faults)).unwrap();
    let p = pose(1.5, 1.5, 0.3);
    let mut c = clean.reset(p, 3).unwrap();
    let mut b = bad.reset(p, 3).unwrap();
    let (mut nan, mut neg, mut huge, mut plausible) = (0, 0, 0, 0);
    for step in 0..20 {
        let n = c.scan.ranges.len();
        let changed: Vec<usize> = (0..n)
            .filter(|&i| c.scan.ranges[i].to_bits() != b.scan.ranges[i].to_bits())
            .collect();
        assert_eq!(changed.len(), 64, "scan {step}: 10 % of 640 beams");
        for &i in &changed {
            let r = b.scan.ranges[i];
            if r.is_nan() {
                nan += 1;
            } else if r < 0.0 {
                neg += 1;
            } else if r > b.scan.range_max {
                assert!(r >= 10.0 * b.scan.range_max && r <= 1000.0 * b.scan.range_max);
                huge += 1;
            } else {
                assert!(r >= b.scan.range_min);
                plausible += 1;
            }
        }
        // The closest point is the corrupted scan's, not the clean one's.
        let cp = b.closest_point.expect("valid returns remain");
        assert!(cp[0].is_finite() && cp[1].is_finite());
        // The robot rests: every new scan is a new draw over the same scene.
        c = clean.step(Twist::default()).unwrap();
        b = bad.step(Twist::default()).unwrap();
    }
    // 20 scans (1 s at 30 Hz, rounded by the control steps) × 64 beams,
    // a quarter each kind on average.
    let total = nan + neg + huge + plausible;
    for (what, k) in [
        ("NaN", nan),
        ("negative", neg),
        ("huge", huge),
        ("plausible", plausible),
    ] {
        let f = k as f64 / total as f64;
        assert!((0.18..0.32).contains(&f), "{what}: {k} of {total}");
    }
}

#[test]
fn noise_scale_multiplies_the_range_noise() {
    let map = open_map(6.0, 6.0, vec![]);
    let p = pose(3.0, 3.0, 0.0); // 3 m to the wall ahead
    let noisy = |scale: f64| {
        let mut cfg = with(FaultConfig {
            range_noise_scale: scale,
            ..FaultConfig::NONE
        });
        cfg.sensor.noise = true;
        let mut w = World::new(&map, cfg).unwrap();
        w.reset(p, 11).unwrap().scan.ranges
    };
    let exact = World::new(&map, WorldConfig::default())
        .unwrap()
        .reset(p, 11)
        .unwrap()
        .scan
        .ranges;
    let (one, three) = (noisy(1.0), noisy(3.0));
    // Same stream, same z: the error triples beam by beam.
    for i in 0..exact.len() {
        let (e1, e3) = (one[i] - exact[i], three[i] - exact[i]);
        if e1.is_finite() && e3.is_finite() && e1.abs() > 1e-6 {
            assert!((e3 / e1 - 3.0).abs() < 1e-6, "beam {i}: {e1} vs {e3}");
        }
    }
}

#[test]
fn systematic_slip_reads_five_percent_more_travel() {
    let faults = FaultConfig {
        odom_wheel_scale: [1.05, 1.05],
        ..FaultConfig::NONE
    };
    let obs = drive(with(faults), 0, CRUISE, 100);
    let last = obs.last().unwrap();
    let truth = last.pose.x - 2.0;
    let odom = last.odom.pose.x - 2.0;
    assert!(truth > 1.0);
    assert!((odom / truth - 1.05).abs() < 1e-6, "{odom} vs {truth}");
    // Straight on both wheels alike: no heading error.
    assert!(last.odom.pose.theta.abs() < 1e-12);
}

#[test]
fn odometry_jumps_once_by_the_size_asked() {
    let faults = FaultConfig {
        odom_jump_m: 0.2,
        ..FaultConfig::NONE
    };
    let obs = drive(with(faults), 5, CRUISE, 240);
    let err = |o: &Observation| [o.odom.pose.x - o.pose.x, o.odom.pose.y - o.pose.y];
    let mut jumps = 0;
    for w in obs.windows(2) {
        let (a, b) = (err(&w[0]), err(&w[1]));
        let d = (b[0] - a[0]).hypot(b[1] - a[1]);
        if d > 1e-6 {
            jumps += 1;
            assert!((d - 0.2).abs() < 1e-9, "jump of {d} m at t = {}", w[1].t);
            assert!(w[1].t > 1.0 && w[1].t <= 10.0 + 0.05);
        }
    }
    assert_eq!(jumps, 1);
    // The heading is kept.
    assert!(
        obs.iter()
            .all(|o| (o.odom.pose.theta - o.pose.theta).abs() < 1e-9)
    );
    // Another seed, another direction.
    let other = drive(with(faults), 6, CRUISE, 240);
    assert_ne!(err(obs.last().unwrap()), err(other.last().unwrap()));
}

#[test]
fn latency_delays_a_step_command_by_100_ms() {
    let faults = FaultConfig {
        command_latency_s: 0.1,
        ..FaultConfig::NONE
    };
    // Physics at 100 Hz, control at 100 Hz, so every physics step is seen.
    let cfg = |f| WorldConfig {
        control_hz: 100.0,
        ..with(f)
    };
    let speeds = |c: WorldConfig| -> Vec<f64> {
        let map = open_map(10.0, 10.0, vec![]);
        let mut w = World::new(&map, c).unwrap();
        w.reset(pose(2.0, 5.0, 0.0), 0).unwrap();
        (0..40)
            .map(|_| w.step(CRUISE).unwrap().odom.twist.v)
            .collect()
    };
    let now = speeds(cfg(FaultConfig::NONE));
    let late = speeds(cfg(faults));
    assert!(now[0] > 0.0);
    assert!(
        late[..10].iter().all(|&v| v == 0.0),
        "nothing before 100 ms"
    );
    for (k, (l, n)) in late[10..].iter().zip(&now).enumerate() {
        assert!((l - n).abs() < 1e-12, "step {}", k + 10);
    }
    // Not a whole number of physics steps: a clear error.
    let e = World::new(
        &open_map(10.0, 10.0, vec![]),
        with(FaultConfig {
            command_latency_s: 0.105,
            ..FaultConfig::NONE
        }),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("faults.command_latency_s") && e.contains("0.01"),
        "{e}"
    );
}

#[test]
fn a_weak_left_wheel_curves_the_robot_left_and_odometry_sees_it() {
    let faults = FaultConfig {
        wheel_gain: [0.8, 1.0],
        ..FaultConfig::NONE
    };
    let obs = drive(with(faults), 0, CRUISE, 100);
    let last = obs.last().unwrap();
    // The right wheel is faster: the robot turns left (counter-clockwise).
    assert!(last.pose.theta > 0.5, "heading {}", last.pose.theta);
    // Cruise: (0.8 + 1)/2 of the commanded speed.
    assert!((last.odom.twist.v - 0.9 * 0.3).abs() < 1e-9);
    // Odometry measures the true wheel motion (exact without slip noise).
    assert!((last.odom.pose.theta - last.pose.theta).abs() < 1e-6);
    assert!((last.odom.pose.x - last.pose.x).hypot(last.odom.pose.y - last.pose.y) < 1e-6);
}

#[test]
fn bad_fault_configs_name_the_field() {
    let map = Map::builtin("task1").unwrap();
    for (f, field) in [
        (
            FaultConfig {
                corrupt_beam_fraction: 1.5,
                ..FaultConfig::NONE
            },
            "faults.corrupt_beam_fraction",
        ),
        (
            FaultConfig {
                scan_dropouts: 100,
                scan_dropout_s: 0.5,
                ..FaultConfig::NONE
            },
            "faults.scan_dropout_s",
        ),
        (
            FaultConfig {
                window_s: [5.0, 1.0],
                ..FaultConfig::NONE
            },
            "faults.window_s",
        ),
        (
            FaultConfig {
                wheel_gain: [f64::NAN, 1.0],
                ..FaultConfig::NONE
            },
            "faults.wheel_gain",
        ),
        (
            FaultConfig {
                odom_wheel_scale: [1.0, -1.0],
                ..FaultConfig::NONE
            },
            "faults.odom_wheel_scale",
        ),
        (
            FaultConfig {
                odom_jump_m: f64::INFINITY,
                ..FaultConfig::NONE
            },
            "faults.odom_jump_m",
        ),
        (
            FaultConfig {
                range_noise_scale: -3.0,
                ..FaultConfig::NONE
            },
            "faults.range_noise_scale",
        ),
        (
            FaultConfig {
                command_latency_s: 60.0,
                ..FaultConfig::NONE
            },
            "faults.command_latency_s",
        ),
    ] {
        let e = World::new(&map, with(f)).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}
