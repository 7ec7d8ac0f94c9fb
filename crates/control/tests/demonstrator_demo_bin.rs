//! The `demo` binary: outputs, index, exit codes, and that a failed run leaves
//! the previous demonstrations intact.

use std::path::Path;
use std::process::Command;

fn demo(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_demo"))
        .args(args)
        .output()
        .expect("runs the demo binary")
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn records_n_demonstrations_with_an_index_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("task2");
    // The paper's setup (one goal): every run ends at the map's goal.
    let o = demo(&[
        "--map",
        "task2",
        "--n",
        "2",
        "--seed",
        "5",
        "--vary-goal",
        "0",
        "--vary-obstacle",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let demos = out.join("demos");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(demos.join("index.json")).unwrap()).unwrap();
    assert_eq!(index["map"], "task2");
    assert_eq!(index["seed"], 5);
    let list = index["demos"].as_array().unwrap();
    assert_eq!(list.len(), 2);
    for (i, d) in list.iter().enumerate() {
        let file = format!("demo_{i:03}.mcap");
        assert_eq!(d["file"], file.as_str());
        assert_eq!(d["outcome"], "reached");
        let run = sim2d::read::read_run(&demos.join(&file)).unwrap();
        assert_eq!(run.map_name, "task2");
        assert_eq!(run.t.len(), d["frames"].as_u64().unwrap() as usize);
        let last = run.pose[run.pose.len() - 1];
        assert!((last.x - 6.0).hypot(last.y - 2.0) <= 0.10);
        let start = d["start"].as_array().unwrap();
        assert!((run.pose[0].x - start[0].as_f64().unwrap()).abs() < 1e-9);
    }
    // No temporary folder is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with(".demos"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // Same seed, same first demonstration, bit for bit.
    let out2 = dir.path().join("again");
    let o = demo(&[
        "--map",
        "task2",
        "--n",
        "1",
        "--seed",
        "5",
        "--vary-goal",
        "0",
        "--vary-obstacle",
        "0",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = sim2d::read::read_run(&demos.join("demo_000.mcap")).unwrap();
    let b = sim2d::read::read_run(&out2.join("demos/demo_000.mcap")).unwrap();
    assert_eq!(a.pose, b.pose);
    assert_eq!(a.cmd, b.cmd);
}

#[test]
fn bad_input_exits_with_code_2_and_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let o = demo(&["--map", "task9", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--map task9"), "{}", stderr(&o));
    let bad_json = dir.path().join("bad.json");
    std::fs::write(&bad_json, "{\"size\": [1, 2],").unwrap();
    let o = demo(&[
        "--map",
        bad_json.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // A goal the planner cannot use (0.2 m from the obstacle: inside the inflation band).
    let mut map: serde_json::Value =
        serde_json::from_str(&sim2d::Map::builtin("task1").unwrap().to_json()).unwrap();
    map["goal"] = serde_json::json!([4.3, 3.0]);
    let tight = dir.path().join("goal.json");
    std::fs::write(&tight, map.to_string()).unwrap();
    let o = demo(&[
        "--map",
        tight.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("goal"), "{}", stderr(&o));
    for n in ["0", "-3", "ten"] {
        let o = demo(&[&format!("--n={n}"), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "--n {n}: {}", stderr(&o));
        assert!(stderr(&o).contains("--n"), "{}", stderr(&o));
    }
    // An output "folder" that is a file.
    let file = dir.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let o = demo(&["--n", "1", "--out", file.join("sub").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
    let o = demo(&["--odom-slip=-1", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--odom-slip"), "{}", stderr(&o));
    let o = demo(&["--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("--map"));
    assert!(
        help.starts_with("Record demonstrations of the built-in navigation stack"),
        "{help}"
    );
}

#[test]
fn a_map_file_without_a_name_is_labelled_by_its_file_stem() {
    let dir = tempfile::tempdir().unwrap();
    let mut map: serde_json::Value =
        serde_json::from_str(&sim2d::Map::builtin("task1").unwrap().to_json()).unwrap();
    map.as_object_mut().unwrap().remove("name");
    let path = dir.path().join("corridor.json");
    std::fs::write(&path, map.to_string()).unwrap();
    let out = dir.path().join("c");
    let o = demo(&[
        "--map",
        path.to_str().unwrap(),
        "--n",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("1 demonstrations of corridor in"),
        "{stdout}"
    );
    let index = control::learn::demo_index::DemoIndex::load(&out.join("demos/index.json")).unwrap();
    assert_eq!(index.map, "corridor");
    let run = sim2d::read::read_run(&out.join("demos/demo_000.mcap")).unwrap();
    assert_eq!(run.map_name, "corridor");
}

#[test]
fn a_run_that_fails_leaves_the_previous_demonstrations_intact() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t1");
    let o = demo(&["--n", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let index = std::fs::read(out.join("demos/index.json")).unwrap();
    let mcap = std::fs::read(out.join("demos/demo_000.mcap")).unwrap();
    // A map whose start region lies in the planner's inflation band: every run
    // fails to plan, the binary gives up.
    let mut map: serde_json::Value =
        serde_json::from_str(&sim2d::Map::builtin("task1").unwrap().to_json()).unwrap();
    map["start"]["x"] = serde_json::json!([0.2, 0.22]);
    let path = dir.path().join("tight.json");
    std::fs::write(&path, map.to_string()).unwrap();
    let o = demo(&[
        "--map",
        path.to_str().unwrap(),
        "--n",
        "3",
        "--max-failures",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("not saved"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("demos/index.json")).unwrap(), index);
    assert_eq!(
        std::fs::read(out.join("demos/demo_000.mcap")).unwrap(),
        mcap
    );
    assert!(!Path::new(&out.join("demos/demo_001.mcap")).exists());
}

#[test]
fn a_killed_run_leaves_the_previous_demonstrations_intact_and_the_next_run_cleans_up() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t1");
    let o = demo(&["--n", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let index = std::fs::read(out.join("demos/index.json")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_demo"))
        .args(["--n", "500", "--seed", "9", "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until it has written its first demonstration, then kill it hard.
    let tmp = out.join(format!(".demos.tmp-{}", child.id()));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !tmp.join("demo_001.mcap").exists() {
        assert!(std::time::Instant::now() < deadline, "no progress in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read(out.join("demos/index.json")).unwrap(), index);
    assert!(!out.join("demos/demo_001.mcap").exists());
    assert!(tmp.exists(), "the killed run's folder is left aside");
    let o = demo(&["--n", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!tmp.exists(), "the next run removes it");
}

/// Every file of `OUT/demos`, by name.
fn files(demos: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(demos)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn zero_variation_records_the_unvaried_demonstrations_bit_for_bit() {
    use sha2::{Digest, Sha256};
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain");
    let zero = dir.path().join("zero");
    let common = ["--map", "task2", "--n", "2", "--seed", "5", "--out"];
    let o = demo(&[&common[..], &[plain.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let flags = ["--vary-goal", "0", "--vary-obstacle", "0"];
    let o = demo(&[&common[..], &[zero.to_str().unwrap()], &flags[..]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (files(&plain.join("demos")), files(&zero.join("demos")));
    assert_eq!(a.len(), 3, "two recordings and the index");
    // The defaults vary the goal and obstacles since `demo --n 20
    // --vary-goal 1.0 --vary-obstacle 0.4` became them; zero variation is
    // the paper's setup: the very files `demo --map task2 --n 2 --seed 5`
    // wrote before the variation existed (SHA-256 of each, in name order).
    // The two recordings' digests changed once, with the analytic ray
    // caster (sim2d `caster`): its ranges differ from parry's in the last
    // bits (≤ 1e-9 m, sim2d tests/it/caster.rs), which the MCAP stores
    // bit for bit. The index (poses, times, lengths, clearances) did not
    // change: the runs themselves are the same.
    assert!(a != b, "the default is varied");
    let before = [
        "015a64ee19f9ec82e99bdf5fcf979b2e2d9b69571ba1ddc1500ddcba17b33965",
        "d287a75cd8c471380231c0acde5827fcc2a10f542bc6c4929d6a7d181fc5edf0",
        "612bddbcd3e0a431426a395b196afbdadd1d9d6edc2ad8e10ee77c81687db5da",
    ];
    for ((name, bytes), want) in b.iter().zip(before) {
        let got: String = Sha256::digest(bytes)
            .iter()
            .map(|x| format!("{x:02x}"))
            .collect();
        assert_eq!(got, want, "{name} differs from the unvaried recording");
    }
    // Recorded on the map itself, with no variation metadata and no layout in the index.
    let base = sim2d::Map::builtin("task2").unwrap();
    let run = sim2d::read::read_run(&zero.join("demos/demo_000.mcap")).unwrap();
    assert_eq!(run.map, base);
    assert!(
        !run.metadata.contains_key("base_map_json"),
        "{:?}",
        run.metadata
    );
    let index = String::from_utf8(b[2].1.clone()).unwrap();
    assert!(!index.contains("variation"), "{index}");
}

#[test]
fn varied_demonstrations_record_their_own_goal_and_obstacles() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("varied");
    let args = |n: &'static str, out: &Path| {
        let mut v: Vec<String> = ["--map", "task2", "--seed", "1", "--n", n]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend(["--vary-goal", "0.5", "--vary-obstacle", "0.2", "--out"].map(String::from));
        v.push(out.to_str().unwrap().to_string());
        v
    };
    let run_demo = |a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        demo(&a)
    };
    let o = run_demo(args("3", &out));
    assert!(o.status.success(), "{}", stderr(&o));
    let base = sim2d::Map::builtin("task2").unwrap();
    let demos = out.join("demos");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(demos.join("index.json")).unwrap()).unwrap();
    let typed = control::learn::demo_index::DemoIndex::load(&demos.join("index.json")).unwrap();
    assert!(typed.variation.is_some() && typed.demos.iter().all(|d| d.layout.is_some()));
    assert_eq!(index["variation"]["goal_radius_m"], 0.5);
    assert_eq!(index["variation"]["obstacle_radius_m"], 0.2);
    let mut goals = Vec::new();
    for d in index["demos"].as_array().unwrap() {
        let goal: [f64; 2] = serde_json::from_value(d["layout"]["goal"].clone()).unwrap();
        let obstacles: Vec<sim2d::map::Obstacle> =
            serde_json::from_value(d["layout"]["obstacles"].clone()).unwrap();
        assert!((goal[0] - base.goal[0]).hypot(goal[1] - base.goal[1]) <= 0.5);
        goals.push(goal);
        // task2's boxes hang from a wall (y clipped there): the translation is
        // read from the unclipped edges.
        for (o, b) in obstacles.iter().zip(&base.obstacles) {
            let (sim2d::map::Shape::Box(m), sim2d::map::Shape::Box(b)) = (&o.shape, &b.shape)
            else {
                panic!("task2 has boxes only");
            };
            let dx = m[0] - b[0];
            let dy = if b[3] == base.size[1] {
                m[1] - b[1]
            } else {
                m[3] - b[3]
            };
            assert!((m[2] - b[2] - dx).abs() < 1e-12);
            assert!(dx.hypot(dy) <= 0.2 && dx != 0.0, "{m:?} from {b:?}");
        }
        // The recording holds the run's own map, the base map and the layout.
        let run = sim2d::read::read_run(&demos.join(d["file"].as_str().unwrap())).unwrap();
        assert_eq!(run.map.goal, goal);
        assert_eq!(run.goal, goal);
        assert_eq!(run.map.obstacles, obstacles);
        let recorded_base = sim2d::Map::from_json(&run.metadata["base_map_json"], "meta").unwrap();
        assert_eq!(recorded_base, base);
        let meta_goal: [f64; 2] = serde_json::from_str(&run.metadata["goal"]).unwrap();
        assert_eq!(meta_goal, goal);
        let last = run.pose[run.pose.len() - 1];
        assert!((last.x - goal[0]).hypot(last.y - goal[1]) <= 0.10);
    }
    assert!(goals[0] != goals[1] && goals[1] != goals[2], "{goals:?}");
    // Fewer demonstrations of the same seed: the same first ones, bit for bit.
    let fewer = dir.path().join("fewer");
    let o = run_demo(args("2", &fewer));
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["demo_000.mcap", "demo_001.mcap"] {
        assert!(
            std::fs::read(demos.join(f)).unwrap()
                == std::fs::read(fewer.join("demos").join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn bad_variation_exits_with_code_2_and_names_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    for (flag, v) in [("--vary-goal", "-1"), ("--vary-obstacle", "nan")] {
        let o = demo(&[&format!("{flag}={v}"), "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{flag} {v}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
    assert!(!out.join("demos").exists());
}

#[test]
fn a_folder_named_like_a_builtin_map_does_not_shadow_it() {
    // `runs/task1/` made by the README's commands, then `demo --map task1`
    // run from `runs/`: the folder is not a map file.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("task2")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_demo"))
        .current_dir(dir.path())
        .args(["--map", "task2", "--n", "1", "--out", "out"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("out/demos/demo_000.mcap").is_file());
}
