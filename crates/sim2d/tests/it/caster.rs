//! The analytic ray caster against parry's (Rapier's query pipeline) on
//! random maps, poses and rays: two worlds in lockstep, one per backend
//! (noise off, so their trajectories are identical), compared beam by beam.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim2d::map::{MovingObstacle, Shape};
use sim2d::sensor::{SensorBackend, SensorConfig};
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Pose2, Twist};

use crate::open_map;

/// Largest |analytic − parry| allowed for a finite range (m). Boxes and
/// circles agree to a few ulps; polygons and triangles go through parry's
/// GJK ray cast, whose own error is of this order.
const TOL: f64 = 1e-9;

fn random_map(rng: &mut ChaCha8Rng) -> Map {
    let (w, h) = (rng.random_range(4.0..9.0), rng.random_range(3.0..7.0));
    let mut shapes = Vec::new();
    for _ in 0..rng.random_range(2..7) {
        let (x, y) = (
            rng.random_range(1.5..w - 1.0),
            rng.random_range(0.7..h - 1.0),
        );
        let s = rng.random_range(0.1..0.6);
        shapes.push(match rng.random_range(0..4) {
            0 => Shape::Box([x, y, x + s, y + rng.random_range(0.1..0.8)]),
            1 => Shape::Circle([x, y, s]),
            2 => Shape::Polygon(vec![[x, y], [x + s, y], [x + 0.5 * s, y + s]]),
            // An L: non-convex, so triangulated.
            _ => Shape::Polygon(vec![
                [x, y],
                [x + s, y],
                [x + s, y + 0.3 * s],
                [x + 0.3 * s, y + 0.3 * s],
                [x + 0.3 * s, y + s],
                [x, y + s],
            ]),
        });
    }
    let mut map = open_map(w, h, shapes);
    map.moving.push(MovingObstacle {
        shape: Shape::Box([-0.15, -0.1, 0.15, 0.1]),
        path: vec![[1.5, 0.4], [w - 0.5, h - 0.5]],
        speed: 0.5,
    });
    map
}

fn free_pose(map: &Map, rng: &mut ChaCha8Rng) -> Option<Pose2> {
    (0..200).find_map(|_| {
        let p = [
            rng.random_range(0.3..map.size[0] - 0.3),
            rng.random_range(0.3..map.size[1] - 0.3),
        ];
        // Clear of the static shapes and of the mover's start.
        let clear = map.distance_to_obstacles(p) > 0.25 && (p[0] - 1.5).hypot(p[1] - 0.4) > 0.6;
        clear.then(|| Pose2 {
            x: p[0],
            y: p[1],
            theta: rng.random_range(-3.2..3.2),
        })
    })
}

fn compare(a: &[f64], b: &[f64], what: &str) -> (usize, f64) {
    assert_eq!(a.len(), b.len());
    let (mut finite, mut worst) = (0, 0.0f64);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if x.is_finite() || y.is_finite() {
            let d = (x - y).abs();
            assert!(d <= TOL, "{what} beam {i}: analytic {x} vs parry {y}");
            finite += 1;
            worst = worst.max(d);
        } else {
            assert_eq!(x, y, "{what} beam {i}");
        }
    }
    (finite, worst)
}

fn check_maps(n_maps: u64, steps: usize, sensor: SensorConfig) {
    let config = WorldConfig {
        sensor,
        ..WorldConfig::default()
    };
    let mut hits = 0;
    for seed in 0..n_maps {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let map = random_map(&mut rng);
        let Some(start) = free_pose(&map, &mut rng) else {
            continue;
        };
        let mut fast = World::new(&map, config).unwrap();
        let mut slow = World::new(&map, config).unwrap();
        assert_eq!(fast.sensor_backend(), SensorBackend::Analytic);
        slow.set_sensor_backend(SensorBackend::Parry);
        let (a, b) = (
            fast.reset(start, seed).unwrap(),
            slow.reset(start, seed).unwrap(),
        );
        hits += compare(&a.scan.ranges, &b.scan.ranges, &format!("map {seed} reset")).0;
        for k in 0..steps {
            let cmd = Twist {
                v: rng.random_range(-0.2..0.7),
                omega: rng.random_range(-2.0..2.0),
            };
            let (a, b) = (fast.step(cmd).unwrap(), slow.step(cmd).unwrap());
            assert_eq!(a.pose, b.pose, "the sensor must not change the physics");
            hits += compare(
                &a.scan.ranges,
                &b.scan.ranges,
                &format!("map {seed} step {k}"),
            )
            .0;
            assert_eq!(a.closest_point.is_some(), b.closest_point.is_some());
        }
    }
    // The test must test something: most beams hit a wall or obstacle.
    assert!(hits > 1000, "only {hits} finite beams compared");
}

#[test]
fn analytic_caster_matches_parry_on_random_maps() {
    check_maps(12, 30, SensorConfig::kinect());
}

#[test]
fn analytic_caster_matches_parry_with_a_full_ring_and_no_min_range() {
    check_maps(
        8,
        20,
        SensorConfig {
            range_min: 0.0,
            range_max: 6.0,
            ..SensorConfig::lidar360()
        },
    );
}

#[test]
fn analytic_caster_matches_parry_on_the_builtin_maps() {
    for name in ["task1", "task2"] {
        let map = Map::builtin(name).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut fast = World::new(&map, WorldConfig::default()).unwrap();
        let mut slow = World::new(&map, WorldConfig::default()).unwrap();
        slow.set_sensor_backend(SensorBackend::Parry);
        for run in 0..5 {
            let start = map.sample_start(&mut rng);
            fast.reset(start, run).unwrap();
            slow.reset(start, run).unwrap();
            for k in 0..60 {
                let cmd = Twist {
                    v: 0.5,
                    omega: rng.random_range(-1.5..1.5),
                };
                let (a, b) = (fast.step(cmd).unwrap(), slow.step(cmd).unwrap());
                compare(
                    &a.scan.ranges,
                    &b.scan.ranges,
                    &format!("{name} run {run} step {k}"),
                );
            }
        }
    }
}
