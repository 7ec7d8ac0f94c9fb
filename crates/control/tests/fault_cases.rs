//! The fault cases (`fault_*`): every controller kind runs each of them
//! without a panic and without a non-finite command, and the episode loop
//! catches a controller that returns one.

mod support;

use control::ControlError;
use control::baselines::BaselineKind;
use control::controller::{Access, SensorController, SensorView};
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{Controller, EpisodeLimits, run_episode};
use control::eval::{Case, SuiteConfig, run_case, setup_run};
use control::jobs::train;
use control::policy::PolicyKind;
use control::safety::{SafetyConfig, SafetyLayer};
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Twist};

/// Drives forward, then returns NaN from `t_nan` on.
struct BreaksAt {
    t_nan: f64,
}

impl SensorController for BreaksAt {
    fn reset(&mut self, _view: &SensorView<'_>) -> control::Result<()> {
        Ok(())
    }
    fn command(&mut self, view: &SensorView<'_>) -> control::Result<Twist> {
        let v = if view.t >= self.t_nan { f64::NAN } else { 0.2 };
        Ok(Twist { v, omega: 0.0 })
    }
}

impl Controller for BreaksAt {
    fn name(&self) -> &str {
        "breaks-at"
    }
    fn access(&mut self) -> Access<'_> {
        Access::Sensors(self)
    }
}

#[test]
fn a_nan_command_is_an_error_naming_the_controller() {
    let map = Map::builtin("task1").unwrap();
    let mut world = World::new(&map, WorldConfig::default()).unwrap();
    let setup = setup_run(&map, Case::InRegion, 0, &SuiteConfig::default()).unwrap();
    let e = run_episode(
        &mut world,
        &mut BreaksAt { t_nan: 0.5 },
        setup.start,
        setup.seed,
        EpisodeLimits::default(),
        None,
    )
    .unwrap_err();
    match &e {
        ControlError::NonFiniteCommand {
            controller, t_s, v, ..
        } => {
            assert_eq!(controller, "breaks-at");
            assert!((t_s - 0.5).abs() < 1e-9 && v.is_nan());
        }
        other => panic!("wrong error: {other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("breaks-at") && msg.contains("non-finite"),
        "{msg}"
    );
    // The same through the suite's runner: an error, not a panic.
    let cfg = SuiteConfig {
        runs: 1,
        ..SuiteConfig::default()
    };
    let make = || -> control::Result<Box<dyn Controller>> { Ok(Box::new(BreaksAt { t_nan: 0.0 })) };
    let e = run_case(
        &map,
        Case::FaultCorruptBeams,
        &cfg,
        &make,
        &cfg.world_config(&WorldConfig::default()),
        None,
        &|| {},
    )
    .unwrap_err();
    assert!(matches!(e, ControlError::NonFiniteCommand { .. }), "{e}");
}

/// Every fault case, one run each (12 s, past both dropouts' earliest
/// times and the jump's median), for every controller kind: the four
/// learned policies and the paper policy under the safety layer, both
/// baselines, the demonstrator and the demonstrator under the safety layer.
/// `run_case` returns an error on a non-finite command, so an `Ok` here
/// means none was ever issued.
#[test]
fn every_controller_survives_every_fault_case() {
    let map = Map::builtin("task1").unwrap();
    let dir = tempfile::tempdir().unwrap();
    support::record_demos("task1", 3, dir.path());
    let model = train::run(
        &train::Options {
            k: Some(3),
            ..train::Options::new(dir.path())
        },
        &mut (),
    )
    .unwrap()
    .model;
    let suite = SuiteConfig {
        runs: 1,
        limits: EpisodeLimits {
            max_time_s: 12.0,
            ..SuiteConfig::default().limits
        },
        ..SuiteConfig::default()
    };
    let world = suite.world_config(&WorldConfig::default());
    type Make<'a> = Box<dyn Fn() -> control::Result<Box<dyn Controller>> + Sync + 'a>;
    let mut makers: Vec<(String, Make<'_>)> = Vec::new();
    for kind in PolicyKind::ALL {
        let (m, w) = (&model, &world);
        makers.push((kind.name().into(), Box::new(move || kind.make(m, w))));
    }
    let (m, w) = (&model, &world);
    makers.push((
        "paper+safety".into(),
        Box::new(move || {
            Ok(Box::new(SafetyLayer::new(
                PolicyKind::Paper.make(m, w)?,
                SafetyConfig::default(),
            )?) as Box<dyn Controller>)
        }),
    ));
    for b in BaselineKind::ALL {
        let w = &world;
        makers.push((b.name().into(), Box::new(move || b.make(w))));
    }
    let dconf = DemonstratorConfig::for_world(&world);
    makers.push((
        "demonstrator".into(),
        Box::new(move || Ok(Box::new(Demonstrator::new(dconf)?) as Box<dyn Controller>)),
    ));
    makers.push((
        "demonstrator+safety".into(),
        Box::new(move || {
            Ok(Box::new(SafetyLayer::new(
                Box::new(Demonstrator::new(dconf)?),
                SafetyConfig::default(),
            )?) as Box<dyn Controller>)
        }),
    ));
    for case in Case::FAULTS {
        for (name, make) in &makers {
            let runs = run_case(&map, case, &suite, make.as_ref(), &world, None, &|| {})
                .unwrap_or_else(|e| panic!("{} / {name}: {e}", case.name()));
            for r in &runs {
                assert!(
                    r.cmds
                        .iter()
                        .all(|c| c.v.is_finite() && c.omega.is_finite()),
                    "{} / {name}",
                    case.name()
                );
                assert!(r.metrics.min_clearance_m.is_finite() || r.outcome.is_none());
            }
        }
    }
}

/// The fault cases' setups are the in-region case's kind of start, with
/// their own seeds; the world gets the case's faults and keeps the suite's
/// noise; a nominal case's world is unchanged.
#[test]
fn fault_cases_set_the_world_and_keep_their_own_seeds() {
    let map = Map::builtin("task1").unwrap();
    let cfg = SuiteConfig::default();
    let base = cfg.world_config(&WorldConfig::default());
    assert_eq!(Case::InRegion.world_config(&base), base);
    let r = map.start;
    for case in Case::FAULTS {
        assert!(case.is_fault() && case.name().starts_with("fault_"));
        let w = case.world_config(&base);
        assert_ne!(w, base, "{}", case.name());
        assert!(w.sensor.noise && w.odom_slip == cfg.odom_slip_sigma);
        let s = setup_run(&map, case, 0, &cfg).unwrap();
        assert_eq!(s.map, map);
        assert!(s.start.x >= r.x[0] && s.start.x <= r.x[1]);
        assert_ne!(
            s.seed,
            setup_run(&map, Case::InRegion, 0, &cfg).unwrap().seed
        );
    }
    // --no-noise keeps the 3× noise on (the case is the noise).
    let quiet = cfg.noise_free().world_config(&WorldConfig::default());
    let w = Case::FaultNoise3x.world_config(&quiet);
    assert!(w.sensor.noise && w.faults.range_noise_scale == 3.0);
    assert!(!Case::FaultLatency.world_config(&quiet).sensor.noise);
    // Selection by name and group.
    assert_eq!(Case::parse_list("faults").unwrap(), Case::FAULTS.to_vec());
    assert_eq!(Case::parse_list("nominal").unwrap(), Case::NOMINAL.to_vec());
    assert_eq!(
        Case::parse_list("fault_latency, in_region,fault_latency").unwrap(),
        vec![Case::InRegion, Case::FaultLatency]
    );
    let e = Case::parse_list("fault_nope").unwrap_err().to_string();
    assert!(
        e.contains("fault_nope") && e.contains("fault_weak_wheel"),
        "{e}"
    );
}
