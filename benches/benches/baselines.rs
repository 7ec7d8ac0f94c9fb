//! Cost of one control step of the classical baselines at 640 beams (the
//! Kinect scan), perception update included.
//!
//! - `baselines/dwa_step_640_beams`: task1 with a 0.15 m circle crossing
//!   ahead of the robot, range noise and wheel slip on; the DWA drives for
//!   3 s (a populated memory, a confirmed moving track), then one command on
//!   the next view is timed: perception update, obstacle and path fields,
//!   20 × 21 rollouts of 17 poses, critics.
//! - `baselines/apf_step_640_beams`: the same for the potential field.
//! - `baselines/nearest_field_build_80x80`: the DWA's per-step kernel alone,
//!   the nearest-return field on its 4 m × 4 m, 5 cm grid (80 × 80 cells)
//!   from 2 000 seeds: a wall, a box outline and scattered returns.
//!
//! Run: `cargo bench -p gmrnav-benches --bench baselines`.

use std::hint::black_box;

use control::baselines::apf::{Apf, ApfConfig};
use control::baselines::dwa::{Dwa, DwaConfig};
use control::baselines::field::NearestField;
use control::controller::{Localisation, MapAwareController, RobotSpec, SensorView};
use criterion::{BatchSize, Criterion};
use gmrnav_benches::scene::task1_with_crossing;
use sim2d::{Map, Observation, Pose2};

/// The world, warmed up by `c` for 3 s, and the next observation.
fn warm<C: MapAwareController>(c: &mut C) -> (Map, RobotSpec, Observation) {
    let start = Pose2 {
        x: 0.8,
        y: 2.7,
        theta: 0.0,
    };
    let (map, spec, mut world, mut obs) = task1_with_crossing(2.5, 1.0, start);
    let loc = Localisation::ground_truth(&obs);
    c.reset(
        &map,
        &SensorView::from_observation(&obs, map.goal, &spec),
        &loc,
    )
    .unwrap();
    for _ in 0..60 {
        let cmd = c
            .command(&SensorView::from_observation(&obs, map.goal, &spec), &loc)
            .unwrap();
        obs = world.step(cmd).unwrap();
    }
    (map, spec, obs)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("baselines");
    let mut dwa = Dwa::new(DwaConfig::default()).unwrap();
    let (map, spec, obs) = warm(&mut dwa);
    let loc = Localisation::ground_truth(&obs);
    g.bench_function("dwa_step_640_beams", |b| {
        b.iter_batched(
            || dwa.clone(),
            |mut d| {
                let view = SensorView::from_observation(black_box(&obs), map.goal, &spec);
                black_box(d.command(&view, &loc).unwrap())
            },
            BatchSize::SmallInput,
        )
    });
    let mut apf = Apf::new(ApfConfig::default()).unwrap();
    let (map, spec, obs) = warm(&mut apf);
    g.bench_function("apf_step_640_beams", |b| {
        b.iter_batched(
            || apf.clone(),
            |mut a| {
                let view = SensorView::from_observation(black_box(&obs), map.goal, &spec);
                black_box(a.command(&view, &loc).unwrap())
            },
            BatchSize::SmallInput,
        )
    });
    // 2 000 seeds as a memory holds them: a wall, a box and clutter
    // (deterministic, no RNG needed).
    let mut seeds: Vec<[f64; 2]> = (0..800).map(|i| [1.5, -2.0 + 0.005 * i as f64]).collect();
    seeds.extend((0..800).map(|i| {
        let a = i as f64 * std::f64::consts::TAU / 800.0;
        [
            0.4 + 0.3 * a.cos().signum() * a.cos().abs().sqrt(),
            -0.6 + 0.3 * a.sin(),
        ]
    }));
    seeds.extend((0..400).map(|i| {
        let u = (i as f64 * 0.618_034).fract();
        let w = (i as f64 * 0.414_214).fract();
        [-1.9 + 3.8 * u, -1.9 + 3.8 * w]
    }));
    let mut field = NearestField::new();
    g.bench_function("nearest_field_build_80x80", |b| {
        b.iter(|| {
            field.build([0.0, 0.0], 2.0, 0.05, black_box(&seeds).iter().copied());
            black_box(field.distance([0.3, 0.2]))
        })
    });
    g.finish();
}

gmrnav_benches::bench_main!(bench);
