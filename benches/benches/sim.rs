//! sim2d throughput: simulated seconds per wall-clock second.
//!
//! Criterion's throughput unit here is one *simulated second*, so the
//! "elem/s" figure it prints is the real-time factor.
//!
//! - `sim_task1_kinect/one_world`: one robot on task1, Kinect (640 beams) at
//!   30 Hz, physics 100 Hz, control 20 Hz; 10 simulated seconds per iteration.
//!   Target: ≥ 200× real time on one core.
//! - `sim_batch/threads_{1,2}`: 8 independent worlds, 2 simulated seconds
//!   each, stepped with rayon on a 1-thread and a 2-thread pool. Target:
//!   the 2-thread figure ≥ 1.8× the 1-thread one.
//! - `sim_batch64/threads_{1,2}`: the same with 64 worlds of 0.5 s each
//!   (issue 14: ≥ 1.9× on 2 cores).
//! - `sim_task1_kinect/one_world_parry_caster`: `one_world` with every beam
//!   through Rapier's query pipeline (`SensorBackend::Parry`), the path the
//!   analytic caster replaced, measured in the same run.
//!
//! - `sim_task1_kinect/one_world_cpu`: the same, timed by this thread's CPU
//!   time (Linux `/proc/thread-self/schedstat`) instead of the wall clock, so
//!   a machine shared with other jobs still shows what one core does.
//! - `sim_task1_no_sensor/one_world`: diagnostic, physics and control only.
//! - `sim_batch_cpu/threads_{1,2}`: diagnostic, the batches timed by the
//!   workers' summed CPU time (equal figures = no shared bottleneck).
//!
//! Run: `cargo bench -p gmrnav-benches --bench sim`.

use std::hint::black_box;
use std::iter::Sum;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, Throughput};
use rayon::ThreadPool;
use rayon::prelude::*;
use sim2d::sensor::SensorBackend;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Pose2, Twist};

const CONTROL_HZ: f64 = 20.0;

/// A command sequence that keeps the robot moving and turning through the
/// free part of the map (and sometimes into obstacles: contacts cost too).
fn command(k: usize) -> Twist {
    let t = k as f64 / CONTROL_HZ;
    Twist {
        v: 0.5,
        omega: 1.2 * (0.7 * t).sin(),
    }
}

/// Resets to `start` and runs `steps` control steps; returns the last x so
/// the work cannot be optimised away.
fn run(world: &mut World, start: Pose2, seed: u64, steps: usize) -> f64 {
    world.reset(start, seed).expect("free start");
    let mut x = 0.0;
    for k in 0..steps {
        x = world.step(command(k)).expect("finite command").pose.x;
    }
    x
}

/// CPU time this thread has run (Linux scheduler accounting, ns), if the
/// kernel exposes it.
fn thread_cpu_time() -> Option<Duration> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

fn one_world(c: &mut Criterion) {
    let map = Map::builtin("task1").expect("task1");
    let mut world = World::new(&map, WorldConfig::default()).expect("world");
    let start = map.start_centre();
    let sim_seconds = 10.0;
    let steps = (sim_seconds * CONTROL_HZ) as usize;
    let mut g = sim_group(c, "sim_task1_kinect", sim_seconds);
    g.bench_function("one_world", |b| {
        b.iter(|| black_box(run(&mut world, start, 1, steps)))
    });
    // The same world with every beam through Rapier's query pipeline, side
    // by side in this process: the old path the analytic caster replaced.
    let mut parry_world = World::new(&map, WorldConfig::default()).expect("world");
    parry_world.set_sensor_backend(SensorBackend::Parry);
    g.bench_function("one_world_parry_caster", |b| {
        b.iter(|| black_box(run(&mut parry_world, start, 1, steps)))
    });
    if thread_cpu_time().is_some() {
        g.bench_function("one_world_cpu", |b| {
            b.iter_custom(|iters| {
                let t0 = thread_cpu_time().unwrap_or_default();
                for _ in 0..iters {
                    black_box(run(&mut world, start, 1, steps));
                }
                thread_cpu_time().unwrap_or_default().saturating_sub(t0)
            })
        });
    }
    g.finish();
}

/// A benchmark group whose throughput unit is one simulated second, so the
/// "elem/s" criterion prints is the real-time factor.
fn sim_group<'a>(
    c: &'a mut Criterion,
    name: &str,
    sim_seconds: f64,
) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(sim_seconds as u64));
    g.sample_size(20);
    g
}

/// Runs `f(world, start, seed)` for every world of the batch on `pool`
/// (world i gets seed i) and sums the results.
fn on_each_world<T: Send + Sum>(
    pool: &ThreadPool,
    worlds: &mut [World],
    starts: &[Pose2],
    f: impl Fn(&mut World, Pose2, u64) -> T + Sync,
) -> T {
    pool.install(|| {
        worlds
            .par_iter_mut()
            .zip(starts.par_iter())
            .enumerate()
            .map(|(i, (w, s))| f(w, *s, i as u64))
            .sum()
    })
}

fn batch(c: &mut Criterion) {
    batch_of(c, "sim_batch", 8, 2.0);
    // Issue 14: 64 worlds (a gym VectorEnv's size), 0.5 simulated s each.
    batch_of(c, "sim_batch64", 64, 0.5);
}

/// `n_worlds` worlds on task1, `sim_seconds` each, on 1- and 2-thread
/// pools (wall clock, then the workers' summed CPU time).
fn batch_of(c: &mut Criterion, name: &str, n_worlds: usize, sim_seconds: f64) {
    let map = Map::builtin("task1").expect("task1");
    let steps = (sim_seconds * CONTROL_HZ) as usize;
    let mut worlds: Vec<World> = (0..n_worlds)
        .map(|_| World::new(&map, WorldConfig::default()).expect("world"))
        .collect();
    let starts: Vec<Pose2> = (0..n_worlds)
        .map(|i| Pose2 {
            x: 0.5 + 0.25 * (i % 8) as f64,
            y: 2.0 + 0.25 * (i % 8) as f64,
            theta: 0.0,
        })
        .collect();
    let pools: Vec<(usize, ThreadPool)> = [1usize, 2]
        .into_iter()
        .map(|threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            (threads, pool)
        })
        .collect();
    let batch_seconds = n_worlds as f64 * sim_seconds;
    let mut g = sim_group(c, name, batch_seconds);
    for (threads, pool) in &pools {
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                on_each_world(pool, &mut worlds, &starts, |w, s, seed| {
                    run(w, s, seed, steps)
                })
            })
        });
    }
    g.finish();

    // Diagnostic: the same batches timed by the CPU time the workers spent
    // (summed over threads). Equal figures for 1 and 2 threads mean the
    // worlds share nothing that serialises them, whatever else the machine
    // is running; the wall-clock pair above is the scaling itself.
    if thread_cpu_time().is_none() {
        return;
    }
    let mut g = sim_group(c, &format!("{name}_cpu"), batch_seconds);
    for (threads, pool) in &pools {
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    total += on_each_world(pool, &mut worlds, &starts, |w, s, seed| {
                        let t0 = thread_cpu_time().unwrap_or_default();
                        black_box(run(w, s, seed, steps));
                        thread_cpu_time().unwrap_or_default().saturating_sub(t0)
                    });
                }
                total
            })
        });
    }
    g.finish();
}

/// Diagnostic: the same run with the sensor almost off, to split the cost
/// between physics and ray casting.
fn physics_only(c: &mut Criterion) {
    let map = Map::builtin("task1").expect("task1");
    let mut cfg = WorldConfig::default();
    cfg.sensor.rate_hz = 1e-3;
    let mut world = World::new(&map, cfg).expect("world");
    let start = map.start_centre();
    let sim_seconds = 10.0;
    let steps = (sim_seconds * CONTROL_HZ) as usize;
    let mut g = sim_group(c, "sim_task1_no_sensor", sim_seconds);
    g.bench_function("one_world", |b| {
        b.iter(|| black_box(run(&mut world, start, 1, steps)))
    });
    g.finish();
}

gmrnav_benches::bench_main!(one_world, physics_only, batch);
