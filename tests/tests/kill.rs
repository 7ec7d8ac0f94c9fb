//! Crash tests of the jobs: `demo`, `train` and `track` killed with SIGKILL
//! at seeded random moments, 10 times each.
//!
//! The jobs run in a child process: this test binary itself, re-run with
//! [`CHILD`] set, calls the job (the same library function the binaries
//! call) and exits. The kill moments are drawn uniformly within the job's
//! duration, measured on the full run that makes the previous outputs.
//!
//! After every kill:
//! - the previous outputs are intact, bit for bit (the jobs are
//!   deterministic, so a run that finished before the kill wrote the same
//!   bytes), and they load (the index and every MCAP, the model, the
//!   report);
//! - every partial output is a hidden sibling (`.demos.tmp-<pid>`, …) that
//!   no job reads: the next job, run with the leftovers in place, reads the
//!   previous outputs only;
//! - the next run of the same job that got as far as its own staging
//!   removed the leftovers of the killed one, and the last full run leaves
//!   none.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use control::jobs::{demo, track, train};
use control::learn::demo_index::DemoIndex;
use control::learn::policy_model::PolicyModel;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Set to `<job>` in the child: run that job on [`RUNS`] and exit.
const CHILD: &str = "GMRNAV_KILL_TEST_JOB";
/// The runs folder of the child's job.
const RUNS: &str = "GMRNAV_KILL_TEST_RUNS";
/// This test's name, for the child's test filter.
const TEST: &str = "sigkill_at_random_moments_leaves_the_previous_outputs_intact";
/// Kills per job.
const KILLS: usize = 10;

/// The jobs, small: two demonstrations, K in {1, 2}, one run of 5 s.
fn demo_opts(runs: &Path) -> demo::Options {
    demo::Options {
        n: 2,
        ..demo::Options::new("task1", runs)
    }
}

fn train_opts(runs: &Path) -> train::Options {
    train::Options {
        ks: vec![1, 2],
        ..train::Options::new(runs)
    }
}

fn track_opts(runs: &Path) -> track::Options {
    track::Options {
        n: Some(1),
        max_time: 5.0,
        ..track::Options::new(runs.join("model.json"), "task1")
    }
}

/// The child's side: runs the job and exits with its status.
fn child(job: &str) -> ! {
    let runs = PathBuf::from(std::env::var_os(RUNS).expect("the runs folder is set"));
    let ok = match job {
        "demo" => demo::run(&demo_opts(&runs), &mut ()).map(drop),
        "train" => train::run(&train_opts(&runs), &mut ()).map(drop),
        "track" => track::run(&track_opts(&runs), &mut ()).map(drop),
        other => panic!("unknown job {other}"),
    };
    if let Err(e) = &ok {
        eprintln!("{job}: {e}");
    }
    std::process::exit(i32::from(ok.is_err()));
}

fn spawn(job: &str, runs: &Path) -> std::process::Child {
    Command::new(std::env::current_exe().unwrap())
        .args([TEST, "--exact", "--nocapture", "--test-threads", "1"])
        .env(CHILD, job)
        .env(RUNS, runs)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("runs this test binary as the job's process")
}

/// The job's full run in a child; returns its duration.
fn run_to_end(job: &str, runs: &Path) -> Duration {
    let t0 = Instant::now();
    let status = spawn(job, runs).wait().unwrap();
    assert!(status.success(), "{job} failed: {status}");
    t0.elapsed()
}

/// Every visible file under `dir` (the outputs a job reads), with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            if e.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The hidden entries of `runs`: the jobs' leftovers.
fn leftovers(runs: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(runs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

/// The outputs the jobs so far wrote load: the index and its MCAPs, the
/// model, the report.
fn outputs_load(runs: &Path, upto: &str) {
    let index = DemoIndex::load(&runs.join("demos/index.json")).unwrap();
    assert_eq!(index.demos.len(), 2);
    for d in &index.demos {
        let run = sim2d::read::read_run(&runs.join("demos").join(&d.file)).unwrap();
        assert_eq!(run.t.len(), d.frames);
    }
    if upto == "demo" {
        return;
    }
    PolicyModel::load(&runs.join("model.json")).unwrap();
    if upto == "train" {
        return;
    }
    let text = std::fs::read_to_string(runs.join("track/report.json")).unwrap();
    let report: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(report["format"], control::eval::report::FORMAT);
    assert!(runs.join("figures/fig11_tracking_path.png").exists());
}

/// The destinations a job stages or writes atomically, as the prefixes of
/// their leftovers.
fn destinations(job: &str) -> &'static [&'static str] {
    match job {
        "demo" => &[".demos."],
        "train" => &[".model.json.tmp"],
        _ => &[".track.", ".figures."],
    }
}

/// Kills `job` [`KILLS`] times at seeded moments within `duration`, and
/// checks the outputs after every kill (module docs).
fn kill_repeatedly(job: &str, runs: &Path, duration: Duration, rng: &mut ChaCha8Rng) {
    let before = snapshot(runs);
    let mut finished = 0;
    for k in 0..KILLS {
        let at = duration.mul_f64(rng.random::<f64>());
        let mut child = spawn(job, runs);
        let pid = child.id().to_string();
        let earlier = leftovers(runs);
        std::thread::sleep(at);
        // SIGKILL on Unix; an error only says the child had already exited.
        let _ = child.kill();
        let status = child.wait().unwrap();
        let completed = status.success();
        finished += usize::from(completed);
        if snapshot(runs) != before && leftovers(runs).iter().any(|n| n.contains(".old-")) {
            // Killed between the two renames of a swap (a window of
            // microseconds): the previous output is aside, and the next run
            // puts it back before anything else.
            eprintln!("{job} kill {k}: mid-swap; the next run restores the output");
            run_to_end(job, runs);
        }
        assert_eq!(
            snapshot(runs),
            before,
            "{job} kill {k} at {at:?}: the outputs changed"
        );
        outputs_load(runs, job);
        let now = leftovers(runs);
        for prefix in destinations(job) {
            // The killed run got past its staging of this destination (it
            // finished, or its own partial output is there): the earlier
            // runs' leftovers of it are gone.
            let own = |n: &String| n.starts_with(prefix) && n.ends_with(&pid);
            if completed || now.iter().any(own) {
                let stale: Vec<&String> = now
                    .iter()
                    .filter(|n| n.starts_with(prefix) && !n.ends_with(&pid))
                    .collect();
                assert!(
                    stale.is_empty(),
                    "{job} kill {k}: the earlier leftovers {stale:?} of {earlier:?} were not removed"
                );
            }
        }
        eprintln!(
            "{job} kill {k}: at {:.0} ms of {:.0} ms, {}; leftovers {now:?}",
            at.as_secs_f64() * 1e3,
            duration.as_secs_f64() * 1e3,
            if completed { "had finished" } else { "killed" },
        );
    }
    assert!(
        finished < KILLS,
        "{job}: no kill landed before the end of the job"
    );
}

/// With the leftovers of killed runs in place, the next job reads the
/// previous outputs only.
fn next_job_reads_the_previous_outputs(job: &str, runs: &Path) {
    match job {
        "demo" => {
            // A planted partial recording, as a kill mid-write leaves one.
            let fake = runs.join(".demos.tmp-4000000");
            std::fs::create_dir_all(&fake).unwrap();
            let good = std::fs::read(runs.join("demos/demo_000.mcap")).unwrap();
            std::fs::write(fake.join("demo_000.mcap"), &good[..good.len() / 2]).unwrap();
            std::fs::write(fake.join("demo_002.mcap"), &good[..100]).unwrap();
            let out = train::run(
                &train::Options {
                    out: Some(runs.join("probe_model.json")),
                    ..train_opts(runs)
                },
                &mut (),
            )
            .unwrap();
            assert!(
                out.dataset_summary.starts_with("2 demonstrations"),
                "{}",
                out.dataset_summary
            );
            let main = PolicyModel::load(&runs.join("model.json"));
            // Trained on the same demonstrations as the model of the main
            // line (when it exists yet): the same bundle.
            if let Ok(main) = main {
                assert_eq!(main.to_json(), out.model.to_json());
            }
            std::fs::remove_file(runs.join("probe_model.json")).unwrap();
        }
        "train" => {
            std::fs::write(runs.join(".model.json.tmp4000000"), "{\"format\": ").unwrap();
            // The planted half-written model would not parse: the track job
            // must read model.json only.
            let out = track::run(
                &track::Options {
                    out: Some(runs.join("probe_track")),
                    figures: false,
                    ..track_opts(runs)
                },
                &mut (),
            );
            assert!(out.is_ok(), "{:?}", out.err());
            std::fs::remove_dir_all(runs.join("probe_track")).unwrap();
        }
        _ => {
            // report.json is read by no job; the acceptance checker and the
            // README read it. It parses (checked after every kill).
        }
    }
}

#[test]
fn sigkill_at_random_moments_leaves_the_previous_outputs_intact() {
    if let Ok(job) = std::env::var(CHILD) {
        child(&job);
    }
    let t0 = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("task1");
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for job in ["demo", "train", "track"] {
        let duration = run_to_end(job, &runs);
        outputs_load(&runs, job);
        assert!(leftovers(&runs).is_empty(), "{:?}", leftovers(&runs));
        kill_repeatedly(job, &runs, duration, &mut rng);
        next_job_reads_the_previous_outputs(job, &runs);
        let before = snapshot(&runs);
        run_to_end(job, &runs);
        assert_eq!(
            leftovers(&runs),
            Vec::<String>::new(),
            "{job}: the full run after the kills left leftovers"
        );
        assert_eq!(snapshot(&runs), before);
    }
    eprintln!("kill test: {:.1} s", t0.elapsed().as_secs_f64());
}
