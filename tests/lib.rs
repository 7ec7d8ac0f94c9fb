//! Shared helpers for the end-to-end tests in `tests/tests/`.

use std::path::Path;

use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, Outcome, run_episode};
use control::learn::dataset::{PreprocessConfig, load_dataset};
use control::learn::policy_model::PolicyModel;
use control::learn::training::{TrainConfig, train};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim2d::Map;
use sim2d::record::Recorder;
use sim2d::world::{World, WorldConfig};

/// Records `n` demonstrations of `map` into `runs/demos/demo_NNN.mcap`, the
/// layout of the `demo` binary (without its index.json, so training takes
/// every file). Run k starts from `Map::sample_start` of seed k.
pub fn record_demos(map: &Map, n: u64, runs: &Path) -> Result<(), String> {
    let demos = runs.join("demos");
    std::fs::create_dir_all(&demos).map_err(|e| e.to_string())?;
    let cfg = WorldConfig::default();
    let mut world = World::new(map, cfg).map_err(|e| e.to_string())?;
    let mut d =
        Demonstrator::new(DemonstratorConfig::for_world(&cfg)).map_err(|e| e.to_string())?;
    for k in 0..n {
        let start = map.sample_start(&mut ChaCha8Rng::seed_from_u64(k));
        let path = demos.join(format!("demo_{k:03}.mcap"));
        let mut rec = Recorder::create(&path, map).map_err(|e| e.to_string())?;
        let ep = run_episode(
            &mut world,
            &mut d,
            start,
            k,
            EpisodeLimits::default(),
            Some(&mut rec),
        )
        .map_err(|e| e.to_string())?;
        if ep.outcome != Outcome::Reached {
            return Err(format!("demonstration {k} ended {:?}", ep.outcome));
        }
        rec.finish().map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Trains on `runs/demos` as the `train` binary does (default
/// preprocessing, K chosen by cross-validation over `ks`) and writes
/// `runs/model.json`.
pub fn train_model(runs: &Path, ks: Vec<usize>) -> Result<PolicyModel, String> {
    let ds = load_dataset(runs, &PreprocessConfig::default()).map_err(|e| e.to_string())?;
    let cfg = TrainConfig {
        ks,
        ..TrainConfig::default()
    };
    let fits = train(&ds, &cfg, &mut |_| {}).map_err(|e| e.to_string())?;
    let model = PolicyModel::from_training(&ds, &cfg, fits);
    model
        .save(&runs.join("model.json"))
        .map_err(|e| e.to_string())?;
    Ok(model)
}
