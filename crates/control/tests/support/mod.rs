//! Helpers shared by the control crate's integration tests.

use std::path::Path;

use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim2d::Map;
use sim2d::record::Recorder;
use sim2d::world::{World, WorldConfig};

/// Records `n` demonstrations of `map` into `dir/demos/demo_000.mcap`, …
/// (no index.json: the dataset then takes every .mcap). Demonstration k
/// starts where seed k puts it in the start region and uses world seed k;
/// each must reach the goal.
pub fn record_demos(map: &Map, n: u64, dir: &Path) {
    let demos = dir.join("demos");
    std::fs::create_dir_all(&demos).unwrap();
    let cfg = WorldConfig::default();
    let mut world = World::new(map, cfg).unwrap();
    let mut d = Demonstrator::new(DemonstratorConfig::for_world(&cfg)).unwrap();
    for k in 0..n {
        let start = map.sample_start(&mut ChaCha8Rng::seed_from_u64(k));
        let path = demos.join(format!("demo_{k:03}.mcap"));
        let mut rec = Recorder::create(&path, map).unwrap();
        let ep = run_episode(
            &mut world,
            &mut d,
            start,
            k,
            EpisodeLimits::default(),
            Some(&mut rec),
        )
        .unwrap();
        assert_eq!(ep.outcome, Outcome::Reached, "demonstration {k} failed");
        rec.finish().unwrap();
    }
}
