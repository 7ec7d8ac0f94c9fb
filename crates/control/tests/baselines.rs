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

/// The suite without recording (`track --eval --policy all` writes an MCAP
/// per learned-policy and baseline run; this prints the same statistics and
/// writes nothing): `GMRNAV_MODEL=runs/task1/model.json GMRNAV_MAP=task1
/// GMRNAV_RUNS=40 cargo test --release -p control --test baselines --
/// --ignored --nocapture`.
#[test]
#[ignore = "measurement: minutes in release"]
fn suite_table_without_recording() {
    use control::demonstrator::{Demonstrator, DemonstratorConfig};
    use control::eval::report::ControllerStats;
    use control::eval::{Case, run_case};
    use control::learn::policy_model::PolicyModel;
    use control::policy::PolicyKind;

    let var = |k: &str| std::env::var(k).unwrap_or_else(|_| panic!("set {k}"));
    let map = control::jobs::cli::load_map(&var("GMRNAV_MAP")).unwrap();
    let model = PolicyModel::load(std::path::Path::new(&var("GMRNAV_MODEL"))).unwrap();
    let runs: usize = var("GMRNAV_RUNS").parse().unwrap();
    let mut suite = SuiteConfig {
        runs,
        ..SuiteConfig::default()
    };
    // GMRNAV_NOISE=0: the noise-free suite (`track --no-noise`).
    let noise = std::env::var("GMRNAV_NOISE").as_deref() != Ok("0");
    if !noise {
        suite = suite.noise_free();
    }
    // GMRNAV_ONLY=dwa,apf: only these controllers.
    let only = std::env::var("GMRNAV_ONLY").ok();
    let keep = |name: &str| {
        only.as_ref()
            .is_none_or(|o| o.split(',').any(|n| n == name))
    };
    let world = suite.world_config(&WorldConfig::default());
    type Make<'a> =
        Box<dyn Fn() -> control::Result<Box<dyn control::controller::Controller>> + Sync + 'a>;
    let mut makers: Vec<(String, Make<'_>)> = Vec::new();
    for k in PolicyKind::ALL {
        let model = &model;
        makers.push((k.name().into(), Box::new(move || k.make(model, &world))));
    }
    for b in BaselineKind::ALL {
        makers.push((b.name().into(), Box::new(move || b.make(&world))));
    }
    let dconf = DemonstratorConfig::for_world(&world);
    makers.push((
        "demonstrator".into(),
        Box::new(move || Ok(Box::new(Demonstrator::new(dconf)?) as Box<_>)),
    ));
    makers.retain(|(n, _)| keep(n));
    println!(
        "map {} runs {runs} (noise {})",
        map.name,
        if noise { "on" } else { "off" }
    );
    for case in Case::ALL {
        for (name, make) in &makers {
            let r = run_case(&map, case, &suite, make.as_ref(), &world, None, &|| {}).unwrap();
            let s = ControllerStats::from_runs(name, &r);
            // How far the timed-out runs ended from the goal (ground truth).
            let late: Vec<f64> = r
                .iter()
                .filter(|x| x.outcome == Some(Outcome::TimedOut))
                .map(|x| x.metrics.final_goal_distance_m)
                .collect();
            let late_mean =
                (!late.is_empty()).then(|| late.iter().sum::<f64>() / late.len() as f64);
            println!(
                "{:<20} {:<13} success {:>3}/{} ({:.0} %) collided {:>3} timed_out {:>3} (ending {:.2?} m from the goal) refused {:>2} time {:?}",
                case.name(),
                name,
                s.successes,
                s.runs,
                100.0 * s.success_rate,
                s.collisions,
                s.timeouts,
                late_mean,
                s.refused,
                s.time_s.map(|t| (t * 10.0).round() / 10.0)
            );
        }
    }
}
