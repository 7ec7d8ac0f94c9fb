//! The `track` binary: bad input is exit code 2 with a message naming it,
//! and leaves previous outputs alone.

use std::process::Command;

fn track(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_track"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn missing_or_corrupt_model_and_missing_map_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.json");
    let m = model.to_str().unwrap();
    let (code, err) = track(&["--model", m]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--model") && err.contains("no such file"),
        "{err}"
    );

    std::fs::write(&model, "not json").unwrap();
    let prev = dir.path().join("track");
    std::fs::create_dir_all(&prev).unwrap();
    std::fs::write(prev.join("report.json"), "previous").unwrap();
    let (code, err) = track(&["--model", m]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--model"), "{err}");
    assert_eq!(
        std::fs::read_to_string(prev.join("report.json")).unwrap(),
        "previous"
    );

    let (code, err) = track(&["--model", m, "--map", "task9"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--map task9"), "{err}");
    let (code, err) = track(&["--model", m, "--map", "/no/such/map.json"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--map"), "{err}");
}

#[test]
fn help_documents_the_options() {
    let out = Command::new(env!("CARGO_BIN_EXE_track"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("Run the GMR tracking policy (and the demonstrator)"),
        "--help does not open with what track does:\n{text}"
    );
    for opt in ["--model", "--map", "--n", "--seed", "--eval", "--out"] {
        assert!(text.contains(opt), "--help lacks {opt}");
    }
}
