//! Same map, seed and commands → bit-identical trajectories, pinned by a
//! golden digest.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};
use sim2d::sensor::SensorConfig;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Observation, Twist};

/// A noisy-sensor, slipping-odometry run on task1 with seeded random
/// commands, hashed over the f64 bits of every pose, odometry pose and the
/// first and closest scan values.
fn run(world: &mut World, seed: u64, steps: usize) -> (String, Vec<Observation>) {
    let map = world.map().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start = map.sample_start(&mut rng);
    let mut obs = vec![world.reset(start, seed).unwrap()];
    for _ in 0..steps {
        let cmd = Twist {
            v: rng.random_range(-0.2..0.8),
            omega: rng.random_range(-2.0..2.0),
        };
        obs.push(world.step(cmd).unwrap());
    }
    let mut h = Sha256::new();
    for o in &obs {
        for x in [
            o.t,
            o.pose.x,
            o.pose.y,
            o.pose.theta,
            o.odom.pose.x,
            o.odom.pose.y,
            o.odom.pose.theta,
            o.scan.ranges[0],
            o.closest_point.map_or(f64::NAN, |p| p[0]),
        ] {
            h.update(x.to_bits().to_le_bytes());
        }
        h.update(o.contact_count.to_le_bytes());
    }
    let hex = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    (hex, obs)
}

fn config() -> WorldConfig {
    WorldConfig {
        sensor: SensorConfig {
            noise: true,
            ..SensorConfig::kinect()
        },
        odom_slip: 0.02,
        ..WorldConfig::default()
    }
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    let map = Map::builtin("task1").unwrap();
    let mut a = World::new(&map, config()).unwrap();
    let mut b = World::new(&map, config()).unwrap();
    let (ha, oa) = run(&mut a, 5, 300);
    // b runs another seed first: a reset must not remember earlier runs.
    let (hx, _) = run(&mut b, 6, 100);
    let (hb, ob) = run(&mut b, 5, 300);
    assert_eq!(oa, ob);
    assert_eq!(ha, hb);
    assert_ne!(ha, hx);
}

#[test]
fn worlds_stepped_on_threads_match_the_serial_run() {
    let map = Map::builtin("task2").unwrap();
    let serial: Vec<String> = (0..4)
        .map(|s| run(&mut World::new(&map, config()).unwrap(), s, 60).0)
        .collect();
    let threaded: Vec<String> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..4)
            .map(|s| {
                let map = &map;
                sc.spawn(move || run(&mut World::new(map, config()).unwrap(), s, 60).0)
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(serial, threaded);
}

/// The pinned digest of 400 control steps (20 s) on task1, seed 2026.
/// If a deliberate change to the simulation alters it, update it in the same
/// commit and say why; an accidental change is a determinism regression.
const GOLDEN: &str = "d60a3e0dde1a99dec4cab123eed99f6a8e02e2cfc950db6c39be1cf3e38e3a30";

#[test]
fn golden_digest() {
    let map = Map::builtin("task1").unwrap();
    let mut w = World::new(&map, config()).unwrap();
    let (hex, obs) = run(&mut w, 2026, 400);
    assert!((obs.last().unwrap().t - 20.0).abs() < 1e-9);
    assert_eq!(hex, GOLDEN, "trajectory digest changed");
}
