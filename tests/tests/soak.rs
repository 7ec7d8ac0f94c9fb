//! Long-run soak: many episodes in one process through the episode loop,
//! with the process's resident memory (VmRSS) measured after a warm-up and
//! at the end.
//!
//! The episodes alternate the two builtin maps, each from a seeded start in
//! its start region, the demonstrator driving (it plans on every reset), 2 s
//! of simulated time each; every 100th is recorded to MCAP. The bound: the
//! resident memory grows by at most [`RSS_BOUND_KB`] between the warm-up and
//! the end. A leak of even 1 KB per episode would break it over the 10 000
//! episodes of the soak; the allocator's own slack stays well inside it.
//!
//! `cargo test --release -p gmrnav-tests --test soak -- --include-ignored`
//! runs the 10 000; the regular run does 100.

use std::time::Instant;

use control::ControlError;
use control::demonstrator::{Demonstrator, DemonstratorConfig};
use control::episode::{EpisodeLimits, run_episode};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim2d::Map;
use sim2d::record::{RecordOptions, Recorder};
use sim2d::world::{World, WorldConfig};

/// The allowed growth of the resident memory from the warm-up to the end.
const RSS_BOUND_KB: u64 = 8 * 1024;
/// Episodes before the first measurement (allocator pools, lazy statics).
const WARM_UP: usize = 50;

/// The resident memory of this process (kB), from /proc/self/status.
fn rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Runs `n` episodes (module docs); returns the RSS after the warm-up and
/// at the end (kB), when /proc is there.
fn soak(n: usize) -> (Option<u64>, Option<u64>) {
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let config = WorldConfig::default();
    let maps = [
        Map::builtin("task1").unwrap(),
        Map::builtin("task2").unwrap(),
    ];
    let mut worlds: Vec<World> = maps
        .iter()
        .map(|m| World::new(m, config).unwrap())
        .collect();
    let mut demonstrator = Demonstrator::new(DemonstratorConfig::for_world(&config)).unwrap();
    let limits = EpisodeLimits {
        max_time_s: 2.0,
        ..EpisodeLimits::default()
    };
    let mut rss_start = None;
    let (mut steps, mut refused) = (0usize, 0usize);
    for i in 0..n {
        if i == WARM_UP.min(n / 2) {
            rss_start = rss_kb();
        }
        let m = i % 2;
        let mut rng = ChaCha8Rng::seed_from_u64(i as u64);
        let start = maps[m].sample_start(&mut rng);
        let mut recorder = (i % 100 == 0).then(|| {
            Recorder::create_with(
                &dir.path().join("soak.mcap"),
                &maps[m],
                RecordOptions::default(),
            )
            .unwrap()
        });
        match run_episode(
            &mut worlds[m],
            &mut demonstrator,
            start,
            i as u64,
            limits,
            recorder.as_mut(),
        ) {
            Ok(ep) => {
                assert!(
                    ep.cmds
                        .iter()
                        .all(|c| c.v.is_finite() && c.omega.is_finite()),
                    "episode {i}: a non-finite command"
                );
                assert!(ep.time_s <= limits.max_time_s + 1e-6, "episode {i}");
                steps += ep.t.len();
            }
            // A start the planner cannot use is refused, not a failure of
            // the loop.
            Err(ControlError::Blocked { .. } | ControlError::NoPath { .. }) => refused += 1,
            Err(e) => panic!("episode {i}: {e}"),
        }
        if let Some(r) = recorder {
            r.finish().unwrap();
        }
    }
    let rss_end = rss_kb();
    eprintln!(
        "soak: {n} episodes ({steps} control steps, {refused} starts refused) in {:.1} s; \
         VmRSS {rss_start:?} kB after {} episodes, {rss_end:?} kB at the end",
        t0.elapsed().as_secs_f64(),
        WARM_UP.min(n / 2),
    );
    assert!(refused * 10 <= n, "{refused} of {n} starts refused");
    (rss_start, rss_end)
}

fn assert_flat((start, end): (Option<u64>, Option<u64>)) {
    let (Some(start), Some(end)) = (start, end) else {
        eprintln!("no /proc/self/status here: resident memory not measured");
        return;
    };
    assert!(
        end <= start + RSS_BOUND_KB,
        "resident memory grew from {start} kB to {end} kB (bound +{RSS_BOUND_KB} kB)"
    );
}

#[test]
fn a_hundred_episodes_in_one_process_keep_memory_flat() {
    assert_flat(soak(100));
}

#[test]
#[ignore = "soak: 10 000 episodes; run with --release -- --include-ignored"]
fn ten_thousand_episodes_in_one_process_keep_memory_flat() {
    assert_flat(soak(10_000));
}
