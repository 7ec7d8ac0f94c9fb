//! The classical baselines in closed loop: `dwa` and `apf` reach task1's
//! goal from the nominal start without noise, end near it without contact
//! with the suite's noise, and drive on odometry, not the ground truth a
//! map-aware controller is handed.

use control::baselines::BaselineKind;
use control::baselines::dwa::{Dwa, DwaConfig};
use control::controller::{Localisation, MapAwareController, RobotSpec, SensorView};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use control::eval::SuiteConfig;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Pose2};

const NOMINAL: Pose2 = Pose2 {
    x: 1.5,
    y: 3.0,
    theta: 0.0,
};

#[test]
fn both_reach_task1_goal_from_the_nominal_start() {
    let map = Map::builtin("task1").unwrap();
    let noisy = SuiteConfig::default().world_config(&WorldConfig::default());
    for (config, label) in [(WorldConfig::default(), "noise-free"), (noisy, "noisy")] {
        for kind in BaselineKind::ALL {
            let mut world = World::new(&map, config).unwrap();
            let mut c = kind.make(&config).unwrap();
            assert_eq!(c.name(), kind.name());
            let ep = run_episode(
                &mut world,
                c.as_mut(),
                NOMINAL,
                3,
                EpisodeLimits {
                    goal_tolerance_m: 0.15,
                    ..EpisodeLimits::default()
                },
                None,
            )
            .unwrap();
            let what = format!(
                "{} {label}: {:?} after {:.1} s, {:.2} m from the goal, {} contacts",
                kind.name(),
                ep.outcome,
                ep.time_s,
                ep.final_goal_distance_m,
                ep.collisions
            );
            if label == "noise-free" {
                assert_eq!(ep.outcome, Outcome::Reached, "{what}");
            } else {
                // On odometry alone the stop can be off by its drift (0.2 m
                // over this run's 7 m at this seed): no contact, and near.
                assert_eq!(ep.collisions, 0, "{what}");
                assert!(ep.final_goal_distance_m < 0.3, "{what}");
            }
            assert!(ep.reached || label == "noisy", "{what}");
        }
    }
}

/// The `Localisation` a map-aware controller is handed is ignored: a wrong
/// one gives the same commands as the true one.
#[test]
fn the_ground_truth_pose_is_not_used() {
    let map = Map::builtin("task1").unwrap();
    let config = WorldConfig::default();
    let spec = RobotSpec::from_world(&config);
    let mut world = World::new(&map, config).unwrap();
    let mut obs = world.reset(NOMINAL, 1).unwrap();
    let mut a = Dwa::new(DwaConfig::for_world(&config)).unwrap();
    let mut b = a.clone();
    let wrong = Localisation {
        pose: Pose2 {
            x: 6.0,
            y: 1.0,
            theta: 2.0,
        },
    };
    let view = SensorView::from_observation(&obs, map.goal, &spec);
    a.reset(&map, &view, &Localisation::ground_truth(&obs))
        .unwrap();
    b.reset(&map, &view, &wrong).unwrap();
    for _ in 0..40 {
        let view = SensorView::from_observation(&obs, map.goal, &spec);
        let ca = a.command(&view, &Localisation::ground_truth(&obs)).unwrap();
        let cb = b.command(&view, &wrong).unwrap();
        assert_eq!(ca, cb);
        obs = world.step(ca).unwrap();
    }
}
