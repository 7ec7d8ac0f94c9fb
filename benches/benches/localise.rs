//! Cost of one scan-matched odometry update (`control::localise`) at 640
//! beams: the odometry prediction, the match of every 4th beam's return
//! against the NDT map, the Kalman update and the map insert.
//!
//! - `localise/update_640_beams`: task1, the robot driving towards the box
//!   with range noise and wheel slip; the estimator is warmed up over 3 s
//!   (a populated map), then one update with the next scan is timed.
//!
//! Run: `cargo bench -p gmrnav-benches --bench localise`.

use std::hint::black_box;

use control::controller::SensorView;
use control::localise::{ScanOdometry, ScanOdometryConfig};
use criterion::{BatchSize, Criterion};
use gmrnav_benches::scene::task1_with_crossing;
use sim2d::{Pose2, Twist};

fn bench(c: &mut Criterion) {
    let start = Pose2 {
        x: 0.8,
        y: 2.7,
        theta: 0.0,
    };
    let (map, spec, mut world, first) = task1_with_crossing(2.5, 1.0, start);
    let goal = map.goal;
    let mut estimator = ScanOdometry::new(ScanOdometryConfig::default()).unwrap();
    let cmd = Twist {
        v: 0.2,
        omega: 0.05,
    };
    estimator
        .reset(&SensorView::from_observation(&first, goal, &spec))
        .unwrap();
    for _ in 0..60 {
        let obs = world.step(cmd).unwrap();
        estimator
            .update(&SensorView::from_observation(&obs, goal, &spec))
            .unwrap();
    }
    let next = world.step(cmd).unwrap();
    let mut g = c.benchmark_group("localise");
    g.bench_function("update_640_beams", |b| {
        b.iter_batched(
            || estimator.clone(),
            // The estimator is returned, so that freeing its map is not timed.
            |mut e| {
                let view = SensorView::from_observation(black_box(&next), goal, &spec);
                let pose = black_box(e.update(&view).unwrap());
                (e, pose)
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

gmrnav_benches::bench_main!(bench);
