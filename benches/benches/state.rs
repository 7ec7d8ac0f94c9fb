//! Cost of one control step of the time-free state policy
//! (`control::policy::state`): the features from odometry and a Kinect-sized
//! scan, the support check, GMR of (v, ω) on 5 inputs, saturation. The model
//! is synthetic (K = 8 components along a path, the size `train` typically
//! chooses); the cost depends on K and the dimensions, not on the values.

use std::hint::black_box;

use control::controller::{RobotSpec, SensorController, SensorView};
use control::learn::state_data::{StateDataConfig, StateModel};
use control::policy::state::{StateConfig, StatePolicy};
use criterion::{Criterion, criterion_group, criterion_main};
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use sim2d::world::WorldConfig;
use sim2d::{LaserScan, Odometry, Pose2};

/// K components from 5 m to 0 m from the goal, obstacle nearest mid-way.
fn model(k: usize) -> StateModel {
    let means = (0..k)
        .map(|i| {
            let s = i as f64 / (k - 1) as f64;
            let sector = 1.5 - 1.0 * (1.0 - (2.0 * s - 1.0).abs());
            DVector::from_vec(vec![5.0 * (1.0 - s), 0.1, sector, sector, 1.5, 0.4, 0.1])
        })
        .collect();
    let mut cov = DMatrix::identity(7, 7) * 0.05;
    cov[(0, 5)] = 0.01;
    cov[(5, 0)] = 0.01;
    let gmm = GaussianMixture::from_params(
        DVector::from_element(k, 1.0 / k as f64),
        means,
        vec![cov; k],
        CovarianceType::Full,
    )
    .unwrap();
    // The fan's features only (5 inputs): the side features' memory is
    // perception's cost, benchmarked with the safety layer's.
    let config = StateDataConfig {
        side_memory: false,
        ..StateDataConfig::default()
    };
    StateModel::from_gmm(gmm, config, 3000)
}

fn bench(c: &mut Criterion) {
    let world = WorldConfig::default();
    let spec = RobotSpec::from_world(&world);
    let n = spec.sensor.n_beams;
    let fov = spec.sensor.fov;
    let scan = LaserScan {
        angle_min: -0.5 * fov,
        angle_max: 0.5 * fov,
        angle_increment: fov / (n as f64 - 1.0),
        range_min: spec.sensor.range_min,
        range_max: spec.sensor.range_max,
        ranges: (0..n)
            .map(|i| {
                if i < n / 3 {
                    f64::INFINITY
                } else {
                    1.5 + 0.01 * i as f64
                }
            })
            .collect(),
        ..LaserScan::default()
    };
    let view = |goal: [f64; 2]| SensorView {
        t: 1.0,
        odom: Odometry {
            pose: Pose2 {
                x: 0.0,
                y: 0.0,
                theta: 0.0,
            },
            ..Odometry::default()
        },
        scan: &scan,
        goal,
        spec: &spec,
    };
    let mut g = c.benchmark_group("state_policy");
    for k in [4, 8, 12] {
        let mut policy = StatePolicy::new(model(k), StateConfig::for_world(&world)).unwrap();
        let v = view([2.5, 0.25]);
        policy.reset(&v).unwrap();
        g.bench_function(format!("command_k{k}"), |b| {
            b.iter(|| black_box(policy.command(black_box(&v)).unwrap()))
        });
    }
    // A query outside the support: the check and the fallback, no GMR.
    let mut policy = StatePolicy::new(model(8), StateConfig::for_world(&world)).unwrap();
    let far = view([0.0, 30.0]);
    policy.reset(&far).unwrap();
    g.bench_function("command_fallback_k8", |b| {
        b.iter(|| black_box(policy.command(black_box(&far)).unwrap()))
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
