//! Known-answer geometry tests of the depth sensor.

use sim2d::map::Shape;
use sim2d::sensor::SensorConfig;
use sim2d::world::WorldConfig;

use crate::{open_map, pose, world_at};

fn config(sensor: SensorConfig) -> WorldConfig {
    WorldConfig {
        sensor,
        ..WorldConfig::default()
    }
}

#[test]
fn beam_facing_wall_returns_distance_minus_mount_offset() {
    let map = open_map(7.5, 5.0, vec![]);
    for offset in [0.0, 0.1] {
        let sensor = SensorConfig {
            n_beams: 641, // an odd count puts beam 320 exactly at angle 0
            mount_offset: offset,
            ..SensorConfig::kinect()
        };
        for d in [0.7, 1.0, 2.5, 3.9] {
            let world = world_at(&map, config(sensor), pose(7.5 - d, 2.5, 0.0));
            let scan = &world.observation().scan;
            let (amin, _, inc) = sensor.angles();
            assert_eq!(scan.angle_min, amin);
            assert_eq!(scan.angle_increment, inc);
            let centre = scan.ranges[320];
            assert!(
                (centre - (d - offset)).abs() < 1e-6,
                "d = {d}, offset = {offset}: got {centre}"
            );
            // Every beam of the fan hits the same wall: r = (d - offset) / cos(a).
            for (i, &r) in scan.ranges.iter().enumerate() {
                let a = amin + inc * i as f64;
                let expect = (d - offset) / a.cos();
                if expect <= sensor.range_max {
                    assert!((r - expect).abs() < 1e-6, "beam {i}: {r} vs {expect}");
                } else {
                    assert_eq!(r, f64::INFINITY, "beam {i} beyond range");
                }
            }
            // The closest return is the wall point straight ahead.
            let cp = world.observation().closest_point.expect("wall in range");
            assert!(
                (cp[0] - 7.5).abs() < 1e-6 && (cp[1] - 2.5).abs() < 1e-6,
                "{cp:?}"
            );
        }
    }
}

#[test]
fn open_map_beyond_range_is_all_infinity() {
    let map = open_map(20.0, 20.0, vec![]);
    for sensor in [SensorConfig::kinect(), SensorConfig::lidar360()] {
        let world = world_at(&map, config(sensor), pose(10.0, 10.0, 0.3));
        let obs = world.observation();
        assert_eq!(obs.scan.ranges.len(), sensor.n_beams);
        assert!(obs.scan.ranges.iter().all(|&r| r == f64::INFINITY));
        assert_eq!(obs.closest_point, None);
    }
}

/// Distance along a unit ray from `o` at angle `a` to the circle, if hit.
fn ray_circle(o: [f64; 2], a: f64, c: [f64; 2], r: f64) -> Option<f64> {
    let (dx, dy) = (a.cos(), a.sin());
    let (fx, fy) = (o[0] - c[0], o[1] - c[1]);
    let b = fx * dx + fy * dy;
    let disc = b * b - (fx * fx + fy * fy - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

#[test]
fn circle_obstacle_returns_analytic_hit_distance() {
    let (c, r) = ([5.0, 2.9], 0.6);
    let map = open_map(10.0, 6.0, vec![Shape::Circle([c[0], c[1], r])]);
    let sensor = SensorConfig {
        mount_offset: 0.05,
        ..SensorConfig::kinect()
    };
    let p = pose(2.6, 2.5, 0.1);
    let world = world_at(&map, config(sensor), p);
    let scan = &world.observation().scan;
    let o = sensor.origin(p);
    let (mut hits, mut misses) = (0, 0);
    for (i, &got) in scan.ranges.iter().enumerate() {
        let a = p.theta + scan.angle_min + scan.angle_increment * i as f64;
        match ray_circle(o, a, c, r) {
            Some(expect) => {
                hits += 1;
                assert!((got - expect).abs() < 1e-6, "beam {i}: {got} vs {expect}");
            }
            // Past the circle the beam runs to the far wall, out of range.
            None => {
                misses += 1;
                assert_eq!(got, f64::INFINITY, "beam {i}");
            }
        }
    }
    assert!(hits > 50 && misses > 50, "hits {hits}, misses {misses}");
    // The closest point lies on the circle, on the line to its centre.
    let cp = world.observation().closest_point.expect("circle seen");
    let dist_c = (cp[0] - c[0]).hypot(cp[1] - c[1]);
    assert!((dist_c - r).abs() < 1e-6);
    let best = (c[0] - o[0]).hypot(c[1] - o[1]) - r;
    let got = (cp[0] - o[0]).hypot(cp[1] - o[1]);
    // The fan is discrete: the best beam is within half an increment of the centre line.
    assert!(got >= best - 1e-9 && got < best + 1e-3, "{got} vs {best}");
}

#[test]
fn too_close_is_negative_infinity_and_not_the_closest_point() {
    let map = open_map(7.5, 5.0, vec![]);
    let sensor = SensorConfig {
        n_beams: 641,
        ..SensorConfig::kinect()
    };
    let world = world_at(&map, config(sensor), pose(7.5 - 0.3, 2.5, 0.0));
    let obs = world.observation();
    assert_eq!(obs.scan.ranges[320], f64::NEG_INFINITY);
    // Edge beams reach 0.3/cos(28.5°) = 0.342 m: still too close.
    assert!(obs.scan.ranges.iter().all(|&r| r == f64::NEG_INFINITY));
    assert_eq!(obs.closest_point, None);
}

#[test]
fn first_scan_after_each_reset_matches_the_new_pose() {
    let map = open_map(7.5, 5.0, vec![]);
    let sensor = SensorConfig {
        n_beams: 641,
        ..SensorConfig::kinect()
    };
    let mut world = world_at(&map, config(sensor), pose(5.0, 2.5, 0.0));
    for _ in 0..10 {
        world.step(sim2d::Twist { v: 0.5, omega: 0.0 }).unwrap();
    }
    for (x, theta, expect) in [(6.0, 0.0, 1.5), (2.0, std::f64::consts::PI, 2.0)] {
        let obs = world.reset(pose(x, 2.5, theta), 1).unwrap();
        assert!(
            (obs.scan.ranges[320] - expect).abs() < 1e-6,
            "{:?}",
            obs.scan.ranges[320]
        );
        assert_eq!(obs.scan.stamp, 0.0);
    }
}

#[test]
fn scans_refresh_at_the_sensor_rate() {
    let map = open_map(7.5, 5.0, vec![]);
    let mut world = world_at(&map, WorldConfig::default(), pose(2.0, 2.5, 0.0));
    let mut stamps = vec![world.observation().scan.stamp];
    for _ in 0..20 {
        let obs = world.step(sim2d::Twist { v: 0.4, omega: 0.0 }).unwrap();
        if stamps.last() != Some(&obs.scan.stamp) {
            stamps.push(obs.scan.stamp);
        }
    }
    // Over 1 s at 30 Hz with 100 Hz physics: a scan at the first physics
    // step at or after each k/30 s (0.00, 0.04, 0.07, 0.10, ...); a control
    // step every 0.05 s sees the latest one: 0.04 at t = 0.05, 0.10 at 0.10.
    assert!(
        (stamps[1] - 0.04).abs() < 1e-9 && (stamps[2] - 0.10).abs() < 1e-9,
        "{stamps:?}"
    );
    assert_eq!(stamps.len(), 21, "{stamps:?}");
}

#[test]
fn noise_is_seeded_and_has_the_quadratic_sigma() {
    let map = open_map(7.5, 5.0, vec![]);
    let sensor = SensorConfig {
        noise: true,
        n_beams: 2000,
        fov: 0.2,
        ..SensorConfig::kinect()
    };
    let mut world = world_at(&map, config(sensor), pose(4.0, 2.5, 0.0));
    let a = world.reset(pose(4.0, 2.5, 0.0), 11).unwrap().scan.ranges;
    let b = world.reset(pose(4.0, 2.5, 0.0), 11).unwrap().scan.ranges;
    let c = world.reset(pose(4.0, 2.5, 0.0), 12).unwrap().scan.ranges;
    assert_eq!(a, b);
    assert_ne!(a, c);
    let (amin, _, inc) = sensor.angles();
    let errs: Vec<f64> = a
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let truth = 3.5 / (amin + inc * i as f64).cos();
            (r - truth) / (1.5e-3 * truth * truth)
        })
        .collect();
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let sd = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 0.1, "standardised mean {mean}");
    assert!((sd - 1.0).abs() < 0.08, "standardised sd {sd}");
}

#[test]
fn polygon_obstacle_is_seen_where_it_is() {
    // An L-shaped (non-convex) polygon whose inner face is at x = 5.
    let l = vec![
        [5.0, 1.0],
        [6.0, 1.0],
        [6.0, 4.0],
        [5.5, 4.0],
        [5.5, 2.0],
        [5.0, 2.0],
    ];
    let map = open_map(7.5, 5.0, vec![Shape::Polygon(l)]);
    let sensor = SensorConfig {
        n_beams: 641,
        ..SensorConfig::kinect()
    };
    let world = world_at(&map, config(sensor), pose(3.0, 1.5, 0.0));
    assert!((world.observation().scan.ranges[320] - 2.0).abs() < 1e-6);
    let world = world_at(&map, config(sensor), pose(3.0, 3.0, 0.0));
    assert!((world.observation().scan.ranges[320] - 2.5).abs() < 1e-6);
    assert!((map.distance_to_obstacles([4.0, 1.5]) - 1.0).abs() < 1e-12);
    assert_eq!(map.distance_to_obstacles([5.2, 1.5]), 0.0);
}

#[test]
fn skipping_unobservable_scans_changes_no_observation() {
    // Observed every physics step, every 30 Hz scan is cast; observed at
    // 20 Hz, only the last one due in each control step is. The scans the
    // 20 Hz world reports must be exactly the 100 Hz world's at those times.
    let map = sim2d::Map::builtin("task1").unwrap();
    let every = WorldConfig {
        control_hz: 100.0,
        ..WorldConfig::default()
    };
    let mut a = world_at(&map, WorldConfig::default(), pose(1.0, 3.0, 0.0));
    let mut b = world_at(&map, every, pose(1.0, 3.0, 0.0));
    let mut stamps_b = std::collections::BTreeSet::new();
    for k in 0..60 {
        let cmd = sim2d::Twist {
            v: 0.5,
            omega: (k as f64 * 0.1).sin(),
        };
        let oa = a.step(cmd).unwrap();
        let mut ob = b.observation().clone();
        for _ in 0..5 {
            ob = b.step(cmd).unwrap();
            stamps_b.insert((ob.scan.stamp * 1e6).round() as i64);
        }
        assert_eq!(oa.pose, ob.pose);
        assert_eq!(oa.scan, ob.scan, "step {k}");
        assert_eq!(oa.closest_point, ob.closest_point);
    }
    // The 100 Hz world saw every 30 Hz scan over 3 s: 0.00 .. 3.00 s.
    assert!(stamps_b.len() >= 89, "{}", stamps_b.len());
}
