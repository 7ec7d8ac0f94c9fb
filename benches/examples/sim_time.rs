//! Times the simulator's `one_world` workload (task1, Kinect 640 beams at
//! 30 Hz, physics 100 Hz, control 20 Hz, 10 simulated seconds per run) by
//! this thread's CPU time, and prints one JSON line. A small, fixed target
//! for `perf record`, and a quick check that a change keeps the scans: the
//! line carries a hash of every observation's ranges.
//!
//! ```text
//! cargo run --release -p gmrnav-benches --example sim_time -- [kinect|no_sensor|noise|batch64|cores] RUNS
//! ```
//! `noise` is `kinect` with the sensor's range noise on. `batch64` is the
//! `sim_batch64` bench's workload (64 worlds × 0.5 simulated s, RUNS
//! times) on a 1- and a 2-thread rayon pool, with each worker's CPU time:
//! on a machine busy with other jobs the wall clock says little, but the
//! 2-thread run's busiest worker bounds its wall time from below, so
//! (1-thread CPU) / (busiest 2-thread worker's CPU) is the scaling the
//! worlds allow, whatever the rest of the machine does.
//!
//! `cores` is the machine's own ceiling for that ratio: RUNS rounds of a
//! pure register workload (integer and floating-point dependency chains, no
//! memory traffic), each on one thread and then on two at once, printing
//! each round's wall-clock scaling. Two hardware threads of one core, or a
//! host that gives the second virtual core less than a whole one, show here
//! as a ratio under 2 that no change to the worlds can beat.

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

/// The `batch64` mode: see the module docs.
fn batch64(runs: usize) -> Result<(), Box<dyn std::error::Error>> {
    use rayon::prelude::*;
    let map = Map::builtin("task1")?;
    let n = 64;
    let mut worlds = (0..n)
        .map(|_| World::new(&map, WorldConfig::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let starts: Vec<sim2d::Pose2> = (0..n)
        .map(|i| sim2d::Pose2 {
            x: 0.5 + 0.25 * (i % 8) as f64,
            y: 2.0 + 0.25 * (i % 8) as f64,
            theta: 0.0,
        })
        .collect();
    let mut line = Vec::new();
    let mut cpu_1 = 0.0;
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let per_thread: Vec<std::sync::Mutex<Duration>> =
            (0..threads).map(|_| Default::default()).collect();
        let wall0 = Instant::now();
        for _ in 0..runs {
            pool.install(|| {
                worlds
                    .par_iter_mut()
                    .zip(starts.par_iter())
                    .enumerate()
                    .try_for_each(|(i, (w, s))| -> Result<(), sim2d::SimError> {
                        let t0 = thread_cpu_time().unwrap_or_default();
                        w.reset(*s, i as u64)?;
                        for k in 0..10 {
                            let t = k as f64 / 20.0;
                            w.step(Twist {
                                v: 0.5,
                                omega: 1.2 * (0.7 * t).sin(),
                            })?;
                        }
                        let dt = thread_cpu_time().unwrap_or_default().saturating_sub(t0);
                        let me = rayon::current_thread_index().unwrap_or(0);
                        *per_thread[me].lock().expect("not poisoned") += dt;
                        Ok(())
                    })
            })?;
        }
        let wall = wall0.elapsed().as_secs_f64() * 1e3 / runs as f64;
        let cpu: Vec<f64> = per_thread
            .iter()
            .map(|d| d.lock().expect("not poisoned").as_secs_f64() * 1e3 / runs as f64)
            .collect();
        if threads == 1 {
            cpu_1 = cpu[0];
        }
        let busiest = cpu.iter().cloned().fold(0.0, f64::max);
        line.push(format!(
            "\"threads_{threads}\": {{\"wall_ms\": {wall:.3}, \"cpu_ms_per_thread\": {cpu:.3?}, \"bound_scaling\": {:.3}}}",
            cpu_1 / busiest
        ));
    }
    println!(
        "{{\"mode\": \"batch64\", \"runs\": {runs}, {}}}",
        line.join(", ")
    );
    Ok(())
}

/// A register-only workload of `n` rounds (module docs, `cores`).
fn register_work(seed: u64, n: u64) -> u64 {
    let mut x = seed | 1;
    let mut f = 1.000_001 + seed as f64 * 1e-12;
    for i in 0..n {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(i);
        f = f * 1.000_000_1 + 1e-9;
    }
    x ^ f.to_bits()
}

/// The `cores` mode: see the module docs.
fn cores(runs: usize) {
    const N: u64 = 200_000_000;
    let mut ratios = Vec::new();
    let mut sink = 0;
    for round in 0..runs as u64 {
        let t0 = Instant::now();
        sink ^= register_work(round, N);
        let one = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let both: Vec<u64> = std::thread::scope(|s| {
            let h: Vec<_> = (0..2u64)
                .map(|k| s.spawn(move || register_work(round + 100 * (k + 1), N)))
                .collect();
            h.into_iter().map(|h| h.join().unwrap_or(0)).collect()
        });
        let two = t0.elapsed().as_secs_f64();
        sink ^= both.iter().fold(0, |a, b| a ^ b);
        ratios.push(format!("{:.3}", 2.0 * one / two));
    }
    println!(
        "{{\"mode\": \"cores\", \"runs\": {runs}, \"scaling_2_threads\": [{}], \"sink\": {}}}",
        ratios.join(", "),
        sink % 10
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("kinect", String::as_str);
    let runs: usize = args.get(2).map_or(Ok(200), |s| s.parse())?;
    if mode == "batch64" {
        return batch64(runs);
    }
    if mode == "cores" {
        cores(runs);
        return Ok(());
    }
    let mut cfg = WorldConfig::default();
    match mode {
        "kinect" => {}
        "noise" => cfg.sensor.noise = true,
        "no_sensor" => cfg.sensor.rate_hz = 1e-3,
        other => {
            return Err(
                format!("mode {other:?}: use kinect, no_sensor, noise, batch64 or cores").into(),
            );
        }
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
