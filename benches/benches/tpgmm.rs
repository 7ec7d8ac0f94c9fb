//! Cost of one control step of the TP-GMM policies
//! (`control::policy::tpgmm`): TP-GMR on t in each frame (2 for `tpgmm`, 3
//! for `tpgmm-map` with one obstacle), each mapped to the world, their
//! product, and the paper's shared solve and differential-drive conversion.
//! The model is synthetic (K components along a 6 m motion, the size `train`
//! typically chooses); the cost depends on K and the number of frames, not
//! on the values.

use std::hint::black_box;

use control::controller::{
    Localisation, MapAwareController, RobotSpec, SensorController, SensorView,
};
use control::learn::tpgmm_data::{TpFrames, TpGmmModel};
use control::policy::tpgmm::{TpGmmMapPolicy, TpGmmPolicy};
use control::policy::tracking::PolicyConfig;
use criterion::{Criterion, criterion_group, criterion_main};
use gmm_core::tpgmm::TpGmm;
use nalgebra::{DMatrix, DVector};
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Map, Odometry, Pose2};

/// K components over [0, 15] s; frame j's mean moves from −3 m to 3 m along
/// its x axis, with a t–x correlation so GMR has a slope.
fn model(k: usize, frames: TpFrames) -> TpGmmModel {
    let p = frames.n_frames();
    let means = (0..p)
        .map(|j| {
            (0..k)
                .map(|i| {
                    let s = i as f64 / (k - 1) as f64;
                    DVector::from_vec(vec![15.0 * s, 6.0 * s - 3.0 + 0.1 * j as f64, 0.2])
                })
                .collect()
        })
        .collect();
    let mut cov = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 0.3, 0.1]));
    cov[(0, 1)] = 0.2;
    cov[(1, 0)] = 0.2;
    let covs = (0..p).map(|_| vec![cov.clone(); k]).collect();
    let tp = TpGmm::from_params(1, DVector::from_element(k, 1.0 / k as f64), means, covs).unwrap();
    TpGmmModel::from_model(tp, frames).unwrap()
}

fn bench(c: &mut Criterion) {
    let world = WorldConfig::default();
    let spec = RobotSpec::from_world(&world);
    let cfg = PolicyConfig::for_world(&world);
    let scan = LaserScan::default();
    let map = Map::builtin("task1").unwrap();
    let view = |t: f64| SensorView {
        t,
        odom: Odometry {
            pose: Pose2 {
                x: 1.5,
                y: 3.0,
                theta: 0.0,
            },
            ..Odometry::default()
        },
        scan: &scan,
        goal: map.goal,
        spec: &spec,
    };
    let mut g = c.benchmark_group("tpgmm_policy");
    for k in [4, 8, 12] {
        let mut policy = TpGmmPolicy::new(model(k, TpFrames::StartGoal), 15.0, cfg).unwrap();
        policy.reset(&view(0.0)).unwrap();
        let v = view(5.0);
        g.bench_function(format!("command_k{k}"), |b| {
            b.iter(|| black_box(policy.command(black_box(&v)).unwrap()))
        });
    }
    let frames = TpFrames::StartGoalObstacles { n_obstacles: 1 };
    let mut policy = TpGmmMapPolicy::new(model(8, frames), 15.0, cfg).unwrap();
    let loc = Localisation {
        pose: view(0.0).odom.pose,
    };
    policy.reset(&map, &view(0.0), &loc).unwrap();
    let v = view(5.0);
    g.bench_function("command_map_k8", |b| {
        b.iter(|| black_box(policy.command(black_box(&v), &loc).unwrap()))
    });
    g.finish();
}

// Plots are off: criterion's plotters backend needs system fonts that CI
// machines may lack, and the numbers are what we compare.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
