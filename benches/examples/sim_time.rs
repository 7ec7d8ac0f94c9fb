//! Times the simulator's `one_world` workload (task1, Kinect 640 beams at
//! 30 Hz, physics 100 Hz, control 20 Hz, 10 simulated seconds per run) by
//! this thread's CPU time, and prints one JSON line. A small, fixed target
//! for `perf record`, and a quick check that a change keeps the scans: the
//! line carries a hash of every observation's ranges.
//!
//! ```text
//! cargo run --release -p gmrnav-benches --example sim_time -- [kinect|no_sensor|noise] RUNS
//! ```
//! `noise` is `kinect` with the sensor's range noise on.

use std::hash::{DefaultHasher, Hash, Hasher};
use std::time::{Duration, Instant};

use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Twist};

/// CPU time this thread has run (Linux scheduler accounting), if exposed.
fn thread_cpu_time() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("kinect", String::as_str);
    let runs: usize = args.get(2).map_or(Ok(200), |s| s.parse())?;
    let mut cfg = WorldConfig::default();
    match mode {
        "kinect" => {}
        "noise" => cfg.sensor.noise = true,
        "no_sensor" => cfg.sensor.rate_hz = 1e-3,
        other => return Err(format!("mode {other:?}: use kinect, no_sensor or noise").into()),
    }
    let map = Map::builtin("task1")?;
    let mut world = World::new(&map, cfg)?;
    let start = map.start_centre();
    let steps = 200;
    let mut hasher = DefaultHasher::new();
    let wall0 = Instant::now();
    let cpu0 = thread_cpu_time().unwrap_or_default();
    for run in 0..runs {
        world.reset(start, 1)?;
        for k in 0..steps {
            let t = k as f64 / 20.0;
            let obs = world.step(Twist {
                v: 0.5,
                omega: 1.2 * (0.7 * t).sin(),
            })?;
            // Hash the first run only: the same inputs give the same run.
            if run == 0 {
                for r in &obs.scan.ranges {
                    r.to_bits().hash(&mut hasher);
                }
                obs.pose.x.to_bits().hash(&mut hasher);
            }
        }
    }
    let cpu = thread_cpu_time().unwrap_or_default().saturating_sub(cpu0);
    let wall = wall0.elapsed();
    let per_run_ms = |d: Duration| d.as_secs_f64() * 1e3 / runs as f64;
    println!(
        "{{\"mode\": \"{mode}\", \"runs\": {runs}, \"cpu_ms_per_10s\": {:.3}, \"wall_ms_per_10s\": {:.3}, \"realtime_cpu\": {:.0}, \"digest\": \"{:016x}\"}}",
        per_run_ms(cpu),
        per_run_ms(wall),
        10.0 / (cpu.as_secs_f64() / runs as f64),
        hasher.finish()
    );
    Ok(())
}
