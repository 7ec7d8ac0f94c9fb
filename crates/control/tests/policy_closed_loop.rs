//! Demonstrations recorded in the test (the demonstrator in sim2d) →
//! preprocessing → training → the GMR tracking policy in closed loop from
//! unseen in-region starts, on both paper maps.
//!
//! `GMRNAV_POLICY_RUNS` sets the number of closed-loop runs per map (default
//! 12, to keep the dev-profile test short; the README's numbers use 50).

mod support;

use control::episode::{Episode, EpisodeLimits, Outcome, run_episode};
use control::jobs::train;
use control::learn::policy_model::PolicyModel;
use control::policy::tracking::{PolicyConfig, TimeIndexing, TrackingPolicy};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim2d::Map;
use sim2d::world::{World, WorldConfig};

/// The `demo` and `train` jobs: `n_demos` demonstrations, K forced to `k`.
fn trained_model(map: &Map, n_demos: u32, k: usize) -> PolicyModel {
    let dir = tempfile::tempdir().unwrap();
    support::record_demos(&map.name, n_demos, dir.path());
    let opts = train::Options {
        k: Some(k),
        ..train::Options::new(dir.path())
    };
    train::run(&opts, &mut ()).unwrap().model
}

fn closed_loop(map: &Map, model: &PolicyModel, config: PolicyConfig, runs: u64) -> Vec<Episode> {
    closed_loop_from(map, map, model, config, runs)
}

/// Like [`closed_loop`], with the starts drawn from `starts`' start region.
fn closed_loop_from(
    map: &Map,
    starts: &Map,
    model: &PolicyModel,
    config: PolicyConfig,
    runs: u64,
) -> Vec<Episode> {
    (0..runs)
        .into_par_iter()
        .map(|k| {
            let wc = WorldConfig::default();
            let mut world = World::new(map, wc).unwrap();
            let mut policy = TrackingPolicy::new(model.clone(), config).unwrap();
            // Seeds far from the demonstrations' 0..n: unseen starts.
            let mut rng = ChaCha8Rng::seed_from_u64(10_000 + k);
            let start = starts.sample_start(&mut rng);
            run_episode(
                &mut world,
                &mut policy,
                start,
                k,
                EpisodeLimits::default(),
                None,
            )
            .unwrap()
        })
        .collect()
}

fn runs() -> u64 {
    std::env::var("GMRNAV_POLICY_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12)
}

fn summarise(name: &str, eps: &[Episode]) -> f64 {
    let ok = eps.iter().filter(|e| e.outcome == Outcome::Reached).count();
    let coll = eps.iter().filter(|e| e.collisions > 0).count();
    let clear = eps
        .iter()
        .map(|e| e.min_clearance_m)
        .fold(f64::INFINITY, f64::min);
    let tmax = eps.iter().map(|e| e.time_s).fold(0.0, f64::max);
    eprintln!(
        "{name}: {ok}/{} reached, {coll} with contact, min clearance {clear:.3} m, longest {tmax:.1} s",
        eps.len()
    );
    for e in eps.iter().filter(|e| e.outcome != Outcome::Reached) {
        eprintln!(
            "  start {:?}: {:?}, {:.3} m from the goal after {:.1} s",
            e.start, e.outcome, e.final_goal_distance_m, e.time_s
        );
    }
    ok as f64 / eps.len() as f64
}

/// The paper's experiment on both maps (K as the paper chose: 6 and 10).
#[test]
fn policy_reaches_the_goal_from_unseen_in_region_starts_on_both_maps() {
    for (name, k) in [("task1", 6), ("task2", 10)] {
        let map = Map::builtin(name).unwrap();
        let model = trained_model(&map, 8, k);
        let config = PolicyConfig::for_world(&WorldConfig::default());
        let eps = closed_loop(&map, &model, config, runs());
        let rate = summarise(name, &eps);
        assert!(rate >= 0.98, "{name}: success rate {rate}");
        assert!(eps.iter().all(|e| e.collisions == 0), "{name}: a collision");
    }
}

/// Compares the design choices on the same demonstrations and starts
/// (prints; run with `--ignored --nocapture` and GMRNAV_POLICY_RUNS=50 to
/// reproduce the README's table).
#[test]
#[ignore = "measurement: run explicitly"]
fn compare_design_choices() {
    for (name, k) in [("task1", 6), ("task2", 10)] {
        let map = Map::builtin(name).unwrap();
        let model = trained_model(&map, 8, k);
        let base = PolicyConfig::for_world(&WorldConfig::default());
        let phase = TimeIndexing::Phase {
            lag_free_m: 0.10,
            lag_stop_m: 0.30,
        };
        let nearest = TimeIndexing::Nearest { window_s: 1.0 };
        let catch_up = TimeIndexing::ClockCatchUp { window_s: 1.0 };
        let variants = [
            ("default (clock, h = 10)", base),
            (
                "clock, h = 1 (paper)",
                PolicyConfig {
                    horizon_steps: 1,
                    ..base
                },
            ),
            (
                "phase, h = 10",
                PolicyConfig {
                    time_indexing: phase,
                    ..base
                },
            ),
            (
                "nearest, h = 10",
                PolicyConfig {
                    time_indexing: nearest,
                    ..base
                },
            ),
            (
                "clock catch-up, h = 10",
                PolicyConfig {
                    time_indexing: catch_up,
                    ..base
                },
            ),
            (
                "no obstacle term",
                PolicyConfig {
                    use_obstacle: false,
                    ..base
                },
            ),
            (
                "obstacle gate 9.21",
                PolicyConfig {
                    obstacle_gate: 9.21,
                    ..base
                },
            ),
        ];
        for (label, cfg) in variants {
            summarise(
                &format!("{name} {label}"),
                &closed_loop(&map, &model, cfg, runs()),
            );
        }
        // Starts beyond the region: grown by 0.5 m on each side, kept 0.3 m
        // from the border walls.
        let mut grown = map.clone();
        let r = &mut grown.start;
        r.x = [(r.x[0] - 0.5).max(0.3), r.x[1] + 0.5];
        r.y = [
            (r.y[0] - 0.5).max(0.3),
            (r.y[1] + 0.5).min(map.size[1] - 0.3),
        ];
        for (label, ti) in [("clock", TimeIndexing::Clock), ("clock catch-up", catch_up)] {
            let cfg = PolicyConfig {
                time_indexing: ti,
                ..base
            };
            summarise(
                &format!("{name} beyond the region, {label}"),
                &closed_loop_from(&map, &grown, &model, cfg, runs()),
            );
        }
    }
}
