//! Writes small MCAP seeds for the `mcap_run` target from a real recording:
//! the first `n` frames of a `demo` run, re-recorded with sim2d's own
//! `Recorder` (the same map, goal, metadata and scans), so the seeds are
//! real files of the current format yet a few KB instead of the ~1.3 MB of
//! a whole demonstration.
//!
//! `cargo afl build --release --example mcap_seeds &&
//!  target/release/examples/mcap_seeds DEMO.mcap OUT_DIR 1 4 16`

use std::path::PathBuf;

use sim2d::read::read_run;
use sim2d::record::{Frame, RecordOptions, Recorder};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, demo, out, counts @ ..] = args.as_slice() else {
        return Err("usage: mcap_seeds DEMO.mcap OUT_DIR N...".into());
    };
    let run = read_run(&PathBuf::from(demo))?;
    let stem = PathBuf::from(demo)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for n in counts {
        let n: usize = n.parse()?;
        let path = PathBuf::from(out).join(format!("{stem}_first{n}.mcap"));
        let options = RecordOptions {
            metadata: run.metadata.clone(),
            ..RecordOptions::default()
        };
        let mut rec = Recorder::create_with(&path, &run.map, options)?;
        for i in 0..n.min(run.len()) {
            rec.write(&Frame {
                t: run.t[i],
                pose: run.pose[i],
                odom: run.odom[i],
                scan: run.scans[i].clone(),
                cmd: run.cmd[i],
                closest_point: run.closest_point[i],
                goal: run.goal,
                contact_count: run.contacts[i],
            })?;
        }
        rec.finish()?;
        let back = read_run(&path)?;
        println!("{}: {} frames", path.display(), back.len());
    }
    Ok(())
}
