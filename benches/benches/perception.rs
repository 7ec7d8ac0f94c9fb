//! Cost of one perception update at 640 beams (the Kinect scan): memory
//! expiry, clearing and insertion, clustering and tracking.
//!
//! - `perception/update_640_beams`: task1 with a 0.15 m circle crossing
//!   ahead, the robot driving towards the box with range noise and wheel
//!   slip; the perception is warmed up over 3 s (a populated memory and a
//!   confirmed track), then one update with the next scan is timed.
//!
//! Run: `cargo bench -p gmrnav-benches --bench perception`.

use std::hint::black_box;

use control::perception::{Perception, PerceptionConfig};
use criterion::{BatchSize, Criterion};
use gmrnav_benches::scene::task1_with_crossing;
use sim2d::world::World;
use sim2d::{Pose2, Twist};

fn bench(c: &mut Criterion) {
    let start = Pose2 {
        x: 0.8,
        y: 2.7,
        theta: 0.0,
    };
    let (_, spec, mut world, _) = task1_with_crossing(2.5, 1.0, start);
    let mut perception = Perception::new(PerceptionConfig::default()).unwrap();
    let cmd = Twist {
        v: 0.2,
        omega: 0.05,
    };
    let feed = |world: &mut World, p: &mut Perception| {
        let obs = world.step(cmd).unwrap();
        p.update_parts(obs.t, obs.odom.pose, &obs.scan, spec.sensor.mount_offset)
            .unwrap();
        obs
    };
    for _ in 0..60 {
        feed(&mut world, &mut perception);
    }
    // The next view, with a scan the warmed-up perception has not seen.
    let next = world.step(cmd).unwrap();
    assert!(next.scan.stamp > perception.last_stamp().unwrap());
    let mut g = c.benchmark_group("perception");
    g.bench_function("update_640_beams", |b| {
        b.iter_batched(
            || perception.clone(),
            |mut p| {
                let done = p
                    .update_parts(
                        next.t,
                        next.odom.pose,
                        black_box(&next.scan),
                        spec.sensor.mount_offset,
                    )
                    .unwrap();
                black_box((done, p.tracks().len(), p.memory().len()))
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

gmrnav_benches::bench_main!(bench);
