//! Cost of one control step of the safety layer at 640 beams (the Kinect
//! scan): the perception update it runs itself, the scene, and the filter.
//!
//! - `safety/step_640_beams_free`: task1, the robot driving towards the box
//!   with a 0.15 m circle crossing well ahead, range noise and wheel slip;
//!   the layer is warmed up over 3 s (a populated memory and a track), then
//!   one step with the next scan is timed. The wrapped command is
//!   admissible: the common case, one candidate checked.
//! - `safety/step_640_beams_intervening`: the same layer driven at 0.5 m/s
//!   straight at the box face until it brakes: after 45 steps (2.25 s) its
//!   centre is 0.30 m from the face, the wrapped 0.5 m/s would stop inside
//!   the margin (it needs 0.206 m clearance plus 0.15 m of stopping), so
//!   the whole window is searched and a slower admissible command is
//!   chosen. Most beams are then nearer than the Kinect's 0.45 m
//!   `range_min` (`−∞`), each a scene point: about 700 of them.
//!
//! Run: `cargo bench -p gmrnav-benches --bench safety`.

use std::hint::black_box;

use control::controller::{ConstantCommand, RobotSpec, SensorController, SensorView};
use control::safety::{SafetyConfig, SafetyLayer};
use criterion::{BatchSize, Criterion};
use gmrnav_benches::scene::task1_with_crossing;
use sim2d::{Observation, Pose2, Twist};

/// A layer warmed up over `steps` steps from `start`, and the next observation.
fn warmed(start: Pose2, cmd: Twist, steps: usize) -> (SafetyLayer, Observation, RobotSpec) {
    let (map, spec, mut world, mut obs) = task1_with_crossing(2.9, 1.6, start);
    let mut layer =
        SafetyLayer::new(Box::new(ConstantCommand(cmd)), SafetyConfig::default()).unwrap();
    SensorController::reset(
        &mut layer,
        &SensorView::from_observation(&obs, map.goal, &spec),
    )
    .unwrap();
    for _ in 0..steps {
        let view = SensorView::from_observation(&obs, map.goal, &spec);
        let c = SensorController::command(&mut layer, &view).unwrap();
        obs = world.step(c).unwrap();
    }
    (layer, obs, spec)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("safety");
    let cases = [
        (
            "step_640_beams_free",
            Pose2 {
                x: 0.8,
                y: 2.7,
                theta: 0.0,
            },
            Twist {
                v: 0.2,
                omega: 0.05,
            },
            60,
            false,
        ),
        (
            "step_640_beams_intervening",
            Pose2 {
                x: 2.2,
                y: 3.0,
                theta: 0.0,
            },
            Twist { v: 0.5, omega: 0.0 },
            // The layer starts braking at step 43 (0.35 m from the face):
            // 45 warm-up steps time a step in the middle of the braking.
            45,
            true,
        ),
    ];
    for (name, start, cmd, steps, intervenes) in cases {
        let (layer, next, spec) = warmed(start, cmd, steps);
        let goal = [6.0, 3.0];
        // The timed step is what the name says.
        let mut probe = layer.with_inner(Box::new(ConstantCommand(cmd)));
        SensorController::command(
            &mut probe,
            &SensorView::from_observation(&next, goal, &spec),
        )
        .unwrap();
        let d = probe.last_decision().unwrap();
        assert_eq!(d.intervened, intervenes, "{name}: {d:?}");
        if intervenes {
            // A real braking decision, not the infeasible fallback.
            assert!(d.admissible && d.cmd.v < cmd.v, "{name}: {d:?}");
        }
        g.bench_function(name, |b| {
            b.iter_batched(
                || layer.with_inner(Box::new(ConstantCommand(cmd))),
                |mut l| {
                    let view = SensorView::from_observation(black_box(&next), goal, &spec);
                    black_box(SensorController::command(&mut l, &view).unwrap())
                },
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

gmrnav_benches::bench_main!(bench);
