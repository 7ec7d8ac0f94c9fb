//! Recording round trip, atomic writing and bad-frame rejection.

mod record_support;

use std::collections::BTreeMap;
use std::path::Path;

use record_support::{frames, test_map};
use sim2d::SimError;
use sim2d::read::read_run;
use sim2d::record::{Frame, RecordOptions, Recorder};

fn record(path: &Path, frames: &[Frame], metadata: BTreeMap<String, String>) -> std::path::PathBuf {
    let options = RecordOptions {
        metadata,
        sensor_offset: 0.1,
    };
    let mut rec = Recorder::create_with(path, &test_map(), options).unwrap();
    for f in frames {
        rec.write(f).unwrap();
    }
    rec.finish().unwrap()
}

#[test]
fn round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let written = frames(41);
    let meta = BTreeMap::from([
        ("seed".to_string(), "42".to_string()),
        ("demonstrator".to_string(), "astar+pure-pursuit".to_string()),
    ]);
    let out = record(&path, &written, meta.clone());
    assert_eq!(out, path);
    assert!(!dir.path().join("run.mcap.partial").exists());

    let run = read_run(&path).unwrap();
    assert_eq!(run.len(), written.len());
    assert_eq!(run.map_name, "record-test");
    assert_eq!(run.map, test_map());
    assert_eq!(run.goal, [6.5, 1.0]);
    assert_eq!(run.metadata, meta);
    for (i, f) in written.iter().enumerate() {
        assert_eq!(run.t[i].to_bits(), f.t.to_bits(), "t of frame {i}");
        assert_eq!(run.pose[i], f.pose, "pose of frame {i}");
        assert_eq!(run.odom[i], f.odom, "odom of frame {i}");
        assert_eq!(run.cmd[i], f.cmd, "cmd of frame {i}");
        assert_eq!(
            run.closest_point[i], f.closest_point,
            "closest point of frame {i}"
        );
        assert_eq!(run.scans[i], f.scan, "scan of frame {i}");
        assert_eq!(run.contacts[i], f.contact_count);
        assert_eq!(
            run.paper[i],
            f.paper_variables(),
            "paper variables of frame {i}"
        );
    }
    assert_eq!(run.contact_count, written.last().unwrap().contact_count);
    // The fixture has what the test is about: +∞ ranges, missing closest
    // points, and headings beyond π that a quaternion would wrap.
    let inf = run
        .scans
        .iter()
        .flat_map(|s| &s.ranges)
        .filter(|r| **r == f64::INFINITY)
        .count();
    assert!(inf > 0);
    assert!(run.closest_point.iter().any(Option::is_none));
    assert!(run.pose.iter().any(|p| p.theta > std::f64::consts::PI));
    assert!(run.paper.iter().any(|p| !p.has_obstacle));
}

#[test]
fn paper_variables_follow_the_documented_definitions() {
    let f = &frames(3)[1];
    let p = f.paper_variables();
    let c = f.closest_point.unwrap();
    assert!(p.has_obstacle);
    assert_eq!(
        [p.x, p.y, p.theta],
        [f.odom.pose.x, f.odom.pose.y, f.odom.pose.theta]
    );
    assert_eq!(
        p.d_rg,
        [f.goal[0] - f.odom.pose.x, f.goal[1] - f.odom.pose.y]
    );
    // The world-frame offset is rotated by the odometry heading error.
    let err = f.odom.pose.theta - f.pose.theta;
    let (dx, dy) = (c[0] - f.pose.x, c[1] - f.pose.y);
    let expect = [
        err.cos() * dx - err.sin() * dy,
        err.sin() * dx + err.cos() * dy,
    ];
    assert!((p.d_ro[0] - expect[0]).abs() < 1e-15 && (p.d_ro[1] - expect[1]).abs() < 1e-15);
    // Exact odometry: d_ro is exactly closest point − position.
    let mut exact = f.clone();
    exact.odom.pose = exact.pose;
    assert_eq!(exact.paper_variables().d_ro, [dx, dy]);
    // Nothing in range: has_obstacle false, d_ro = range_max straight ahead.
    exact.closest_point = None;
    let q = exact.paper_variables();
    let th = exact.odom.pose.theta;
    assert!(!q.has_obstacle);
    assert_eq!(q.d_ro, [4.0 * th.cos(), 4.0 * th.sin()]);
}

#[test]
fn an_empty_run_reads_back_empty() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.mcap");
    Recorder::create(&path, &test_map())
        .unwrap()
        .finish()
        .unwrap();
    let run = read_run(&path).unwrap();
    assert!(run.is_empty());
    assert_eq!(run.goal, test_map().goal);
    assert_eq!(run.contact_count, 0);
}

/// A complete earlier recording under `path`, and its bytes.
fn previous_file(path: &Path) -> Vec<u8> {
    record(path, &frames(5), BTreeMap::new());
    std::fs::read(path).unwrap()
}

#[test]
fn dropping_without_finish_leaves_no_file_and_keeps_the_previous_one() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let partial = dir.path().join("run.mcap.partial");
    let before = previous_file(&path);
    {
        let mut rec = Recorder::create(&path, &test_map()).unwrap();
        assert_eq!(rec.partial_path(), partial);
        for f in &frames(30) {
            rec.write(f).unwrap();
        }
        assert!(partial.exists(), "writing goes to the partial file");
        assert_eq!(
            std::fs::read(&path).unwrap(),
            before,
            "final path untouched while writing"
        );
    }
    assert!(!partial.exists(), "the partial file is removed");
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert_eq!(read_run(&path).unwrap().len(), 5);

    // Same with no earlier file: nothing appears under the final name.
    let fresh = dir.path().join("fresh.mcap");
    drop(Recorder::create(&fresh, &test_map()).unwrap());
    assert!(!fresh.exists());
    assert!(!dir.path().join("fresh.mcap.partial").exists());
}

#[test]
fn a_panic_mid_run_leaves_no_file_and_keeps_the_previous_one() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let before = previous_file(&path);
    let p = path.clone();
    let result = std::panic::catch_unwind(move || {
        let mut rec = Recorder::create(&p, &test_map()).unwrap();
        for (k, f) in frames(30).iter().enumerate() {
            rec.write(f).unwrap();
            if k == 20 {
                panic!("controller crashed");
            }
        }
        rec.finish().unwrap();
    });
    assert!(result.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert!(!dir.path().join("run.mcap.partial").exists());
}

#[test]
fn a_killed_process_leaves_only_a_partial_file_that_reads_as_truncated() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let before = previous_file(&path);
    let mut rec = Recorder::create(&path, &test_map()).unwrap();
    for f in &frames(30) {
        rec.write(f).unwrap();
    }
    // No destructor runs when a process is killed.
    std::mem::forget(rec);
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let partial = dir.path().join("run.mcap.partial");
    match read_run(&partial) {
        Err(SimError::Recording { path, reason }) => {
            assert!(path.ends_with("run.mcap.partial"));
            assert!(reason.contains("truncated"), "{reason}");
        }
        other => panic!("expected a truncation error, got {other:?}"),
    }
    // A new recording of the same name replaces the stale partial file.
    record(&path, &frames(7), BTreeMap::new());
    assert_eq!(read_run(&path).unwrap().len(), 7);
    assert!(!partial.exists());
}

fn rejected(rec: &mut Recorder, frame: &Frame, field: &str) {
    match rec.write(frame) {
        Err(SimError::InvalidArgument { name, reason }) => {
            assert_eq!(name, field, "{reason}");
        }
        other => panic!("expected an error on {field}, got {other:?}"),
    }
}

#[test]
fn bad_frames_are_rejected_by_field_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.mcap");
    let good = frames(6);
    let mut rec = Recorder::create(&path, &test_map()).unwrap();
    rec.write(&good[0]).unwrap();
    rec.write(&good[1]).unwrap();

    let mut f = good[2].clone();
    f.pose.x = f64::NAN;
    rejected(&mut rec, &f, "frame.pose");
    let mut f = good[2].clone();
    f.odom.twist.v = f64::INFINITY;
    rejected(&mut rec, &f, "frame.odom");
    let mut f = good[2].clone();
    f.cmd.omega = f64::NAN;
    rejected(&mut rec, &f, "frame.cmd");
    let mut f = good[2].clone();
    f.closest_point = Some([f64::NAN, 0.0]);
    rejected(&mut rec, &f, "frame.closest_point");
    let mut f = good[2].clone();
    f.t = good[0].t;
    rejected(&mut rec, &f, "frame.t");
    let mut f = good[2].clone();
    f.t = -1.0;
    rejected(&mut rec, &f, "frame.t");
    let mut f = good[2].clone();
    f.goal = [1.0, 1.0];
    rejected(&mut rec, &f, "frame.goal");
    let mut f = good[2].clone();
    f.scan.ranges[3] = f64::NAN;
    rejected(&mut rec, &f, "frame.scan.ranges");
    let mut f = good[2].clone();
    f.scan.stamp = -0.5;
    rejected(&mut rec, &f, "frame.scan.stamp");
    let mut f = good[2].clone();
    f.scan.range_max = f64::NAN;
    rejected(&mut rec, &f, "frame.scan");
    // Frame 3 shares frame 2's scan stamp; changing its content is an error.
    rec.write(&good[2]).unwrap();
    let mut f = good[3].clone();
    f.scan.ranges[0] += 1.0;
    rejected(&mut rec, &f, "frame.scan");

    for f in &good[3..] {
        rec.write(f).unwrap();
    }
    rec.finish().unwrap();
    let run = read_run(&path).unwrap();
    assert_eq!(run.len(), good.len(), "rejected frames wrote nothing");
    assert_eq!(run.pose, good.iter().map(|f| f.pose).collect::<Vec<_>>());
}

#[test]
fn bad_paths_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    match Recorder::create(dir.path(), &test_map()) {
        Err(SimError::Recording { reason, .. }) => {
            assert!(reason.contains("directory"), "{reason}")
        }
        other => panic!("expected an error, got {:?}", other.map(|_| ())),
    }
    let missing_dir = dir.path().join("no/such/dir/run.mcap");
    assert!(matches!(
        Recorder::create(&missing_dir, &test_map()),
        Err(SimError::Io { .. })
    ));
    assert!(matches!(
        read_run(&dir.path().join("absent.mcap")),
        Err(SimError::Io { .. })
    ));
}

#[test]
fn the_same_frames_give_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let a = record(&dir.path().join("a.mcap"), &frames(25), BTreeMap::new());
    let b = record(&dir.path().join("b.mcap"), &frames(25), BTreeMap::new());
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

#[test]
fn a_recorder_can_move_to_another_thread() {
    fn send<T: Send>(_: &T) {}
    let dir = tempfile::tempdir().unwrap();
    let rec = Recorder::create(&dir.path().join("t.mcap"), &test_map()).unwrap();
    send(&rec);
    let path = std::thread::spawn(move || rec.finish().unwrap())
        .join()
        .unwrap();
    assert!(read_run(&path).unwrap().is_empty());
}
