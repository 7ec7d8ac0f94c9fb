//! An independent reader (the official Python `mcap` and
//! `mcap-protobuf-support` packages, tests/python/read_mcap.py) reads a
//! recording: channels, schema names, message counts, +∞ in the scans and
//! every field of gmrnav's own messages through their stored descriptor.

mod record_support;

use std::process::Command;

use record_support::{BEAMS, frames, test_map};
use serde_json::Value;
use sim2d::record::{RecordOptions, Recorder};

fn python() -> String {
    std::env::var("GMRNAV_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

/// A float printed by the script with repr(), parsed exactly.
fn num(v: &Value) -> f64 {
    v.as_str()
        .unwrap_or_else(|| panic!("expected a repr string, got {v}"))
        .parse()
        .unwrap()
}

#[test]
fn python_mcap_reads_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let written = frames(30);
    let options = RecordOptions {
        metadata: [("seed".to_string(), "7".to_string())].into(),
        sensor_offset: 0.1,
    };
    let mut rec = Recorder::create_with(&path, &test_map(), options).unwrap();
    for f in &written {
        rec.write(f).unwrap();
    }
    rec.finish().unwrap();

    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/read_mcap.py");
    let py = python();
    let out = Command::new(&py)
        .arg(script)
        .arg(&path)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {py} ({e}): set GMRNAV_PYTHON to a Python with \
             `pip install mcap mcap-protobuf-support`"
            )
        });
    assert!(
        out.status.success(),
        "{py} {script} failed ({}); it needs `pip install mcap mcap-protobuf-support` \
         (or set GMRNAV_PYTHON):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();

    let n = written.len() as u64;
    let n_scans = written.len().div_ceil(2) as u64;
    let expect = [
        ("/pose", "foxglove.PoseInFrame", n),
        ("/odom", "foxglove.PoseInFrame", n),
        ("/tf", "foxglove.FrameTransform", n),
        ("/scan", "foxglove.LaserScan", n_scans),
        ("/cmd_vel", "gmrnav.Twist2DStamped", n),
        ("/paper", "gmrnav.PaperVariables", n),
        ("/state", "gmrnav.FrameState", n),
        ("/map", "foxglove.SceneUpdate", 1),
    ];
    let channels = json["channels"].as_object().unwrap();
    assert_eq!(channels.len(), expect.len(), "{channels:?}");
    for (topic, schema, count) in expect {
        let c = &channels[topic];
        assert_eq!(c["schema"], schema, "{topic}");
        assert_eq!(c["schema_encoding"], "protobuf", "{topic}");
        assert_eq!(c["message_encoding"], "protobuf", "{topic}");
        assert_eq!(c["count"].as_u64(), Some(count), "{topic}");
    }

    let meta = &json["metadata"];
    assert_eq!(meta["gmrnav.run"]["map_name"], "record-test");
    assert_eq!(meta["gmrnav.run"]["format"], "gmrnav-run");
    assert_eq!(meta["gmrnav.user"]["seed"], "7");
    assert_eq!(meta["gmrnav.summary"]["frame_count"], n.to_string());

    // +∞ survives the file: as many as were written, and no NaN.
    let mut posinf = 0;
    let mut last_stamp = f64::NAN;
    for f in &written {
        if f.scan.stamp != last_stamp {
            posinf += f
                .scan
                .ranges
                .iter()
                .filter(|r| **r == f64::INFINITY)
                .count();
            last_stamp = f.scan.stamp;
        }
    }
    let scan = &json["scan"];
    assert!(posinf > 0);
    assert_eq!(scan["posinf"].as_u64(), Some(posinf as u64));
    assert_eq!(scan["nan"].as_u64(), Some(0));
    assert_eq!(scan["frame_id"], "base_link");
    for b in scan["beams"].as_array().unwrap() {
        assert_eq!(b.as_u64(), Some(BEAMS as u64));
    }
    assert_eq!(num(&scan["start_angle"][0]), written[0].scan.angle_min);
    assert_eq!(num(&scan["end_angle"][0]), written[0].scan.angle_max);

    // Every field of /state and /paper, decoded from the stored descriptor.
    let states = json["state"].as_array().unwrap();
    let papers = json["paper"].as_array().unwrap();
    assert_eq!(states.len(), written.len());
    for (i, f) in written.iter().enumerate() {
        let s = &states[i];
        assert_eq!(s["log_time"].as_u64(), Some((f.t * 1e9).round() as u64));
        assert_eq!(num(&s["t"]), f.t);
        let pose: Vec<f64> = s["pose"].as_array().unwrap().iter().map(num).collect();
        assert_eq!(pose, [f.pose.x, f.pose.y, f.pose.theta]);
        let odom: Vec<f64> = s["odom_pose"].as_array().unwrap().iter().map(num).collect();
        assert_eq!(odom, [f.odom.pose.x, f.odom.pose.y, f.odom.pose.theta]);
        let tw: Vec<f64> = s["odom_twist"]
            .as_array()
            .unwrap()
            .iter()
            .map(num)
            .collect();
        assert_eq!(tw, [f.odom.twist.v, f.odom.twist.omega]);
        let cmd: Vec<f64> = s["cmd"].as_array().unwrap().iter().map(num).collect();
        assert_eq!(cmd, [f.cmd.v, f.cmd.omega]);
        let cp = s["closest_point"]
            .as_array()
            .map(|a| [num(&a[0]), num(&a[1])]);
        assert_eq!(cp, f.closest_point, "frame {i}");
        let goal: Vec<f64> = s["goal"].as_array().unwrap().iter().map(num).collect();
        assert_eq!(goal, f.goal);
        assert_eq!(s["contact_count"].as_u64(), Some(f.contact_count));
        assert_eq!(s["scan_index"].as_u64(), Some((i / 2) as u64));
        assert_eq!(num(&s["scan_stamp"]), f.scan.stamp);
        assert_eq!(num(&s["scan_angle_increment"]), f.scan.angle_increment);
        assert_eq!(num(&s["scan_range_max"]), f.scan.range_max);
        assert_eq!(s["scan_beam_count"].as_u64(), Some(BEAMS as u64));

        let p = &papers[i];
        let pv = f.paper_variables();
        assert_eq!(num(&p["t"]), pv.t);
        assert_eq!(
            [num(&p["x"]), num(&p["y"]), num(&p["theta"])],
            [pv.x, pv.y, pv.theta]
        );
        assert_eq!(p["has_obstacle"].as_bool(), Some(pv.has_obstacle));
        assert_eq!([num(&p["d_ro"][0]), num(&p["d_ro"][1])], pv.d_ro);
        assert_eq!([num(&p["d_rg"][0]), num(&p["d_rg"][1])], pv.d_rg);
    }
    // walls, 3 obstacles, 1 moving obstacle, goal, start region.
    assert_eq!(json["map_entities"].as_u64(), Some(7));
}
