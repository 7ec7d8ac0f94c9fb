//! Map files: the shipped maps, and one bad-file test per kind of error,
//! each checking the field the error names.

use sim2d::SimError;
use sim2d::map::{Map, Shape};

const GOOD: &str = r#"{
  "name": "good",
  "size": [7.5, 5.0],
  "obstacles": [
    { "box": [3.5, 1.1, 4.1, 5.0] },
    { "circle": [5.5, 1.0, 0.3] },
    { "polygon": [[1.0, 0.3], [2.0, 0.3], [1.5, 0.8]] }
  ],
  "goal": [6.0, 3.0],
  "start": { "x": [0.5, 2.5], "y": [2.0, 4.0], "theta": [0.0, 0.0] },
  "moving": [
    { "shape": { "circle": [0.0, 0.0, 0.2] }, "path": [[5.0, 4.0], [6.5, 4.0]], "speed": 0.3 }
  ]
}"#;

/// Parses `GOOD` with `from` replaced by `to`, expecting an error on `field`.
fn expect_field(from: &str, to: &str, field: &str, reason_has: &str) {
    assert!(GOOD.contains(from), "test bug: {from:?} not in GOOD");
    let text = GOOD.replacen(from, to, 1);
    match Map::from_json(&text, "test.json") {
        Err(SimError::Map {
            source_name,
            field: f,
            reason,
        }) => {
            assert_eq!(source_name, "test.json");
            assert_eq!(f, field, "reason: {reason}");
            assert!(
                reason.contains(reason_has),
                "reason {reason:?} lacks {reason_has:?}"
            );
        }
        other => panic!("expected a map error on {field}, got {other:?}"),
    }
}

#[test]
fn good_map_parses_and_round_trips() {
    let map = Map::from_json(GOOD, "good.json").unwrap();
    assert_eq!(map.obstacles.len(), 3);
    assert_eq!(map.moving.len(), 1);
    let again = Map::from_json(&map.to_json(), "again").unwrap();
    assert_eq!(map, again);
}

#[test]
fn shipped_maps_match_the_method() {
    let t1 = Map::builtin("task1").unwrap();
    assert_eq!(t1.size, [7.5, 5.0]);
    assert_eq!(t1.goal, [6.0, 3.0]);
    assert_eq!(t1.obstacles[0].shape, Shape::Box([3.5, 1.1, 4.1, 5.0]));
    assert_eq!(
        (t1.start.x, t1.start.y, t1.start.theta),
        ([0.5, 2.5], [2.0, 4.0], [0.0, 0.0])
    );
    let t2 = Map::builtin("task2").unwrap();
    assert_eq!(t2.goal, [6.0, 2.0]);
    assert_eq!(t2.obstacles.len(), 2);
    assert_eq!((t2.start.x, t2.start.y), ([0.5, 2.0], [2.0, 3.5]));
    // The files on disk are the embedded ones.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps");
    assert_eq!(Map::load(&dir.join("task1.json")).unwrap(), t1);
    assert_eq!(Map::load(&dir.join("task2.json")).unwrap(), t2);
    assert!(matches!(
        Map::builtin("task3"),
        Err(SimError::InvalidArgument { name: "name", .. })
    ));
}

#[test]
fn distance_to_obstacles_is_exact() {
    let map = Map::from_json(GOOD, "good").unwrap();
    // Below the hanging box: 0.6 m to its bottom face (y = 1.1 at x = 3.8),
    // walls and the others are farther.
    assert!((map.distance_to_obstacles([3.8, 0.5]) - 0.5).abs() < 1e-12); // bottom wall is 0.5
    assert!((map.distance_to_obstacles([3.8, 0.7]) - 0.4).abs() < 1e-12); // box face at 1.1
    // Off the box's corner (4.1, 1.1) diagonally.
    let d = map.distance_to_obstacles([4.4, 0.7]);
    assert!((d - 0.5).abs() < 1e-12, "{d}");
    // Circle: 0.3 m radius at (5.5, 1.0).
    assert!((map.distance_to_obstacles([5.5, 1.7]) - 0.4).abs() < 1e-12);
    // Inside an obstacle and outside the map: 0.
    assert_eq!(map.distance_to_obstacles([3.8, 3.0]), 0.0);
    assert_eq!(map.distance_to_obstacles([-1.0, 3.0]), 0.0);
    // Open space: the nearest wall.
    assert!((map.distance_to_obstacles([1.0, 2.5]) - 1.0).abs() < 1e-12);
}

#[test]
fn negative_radius() {
    expect_field(
        "[5.5, 1.0, 0.3]",
        "[5.5, 1.0, -0.3]",
        "obstacles[1].circle",
        "radius",
    );
}

#[test]
fn zero_radius() {
    expect_field(
        "[5.5, 1.0, 0.3]",
        "[5.5, 1.0, 0.0]",
        "obstacles[1].circle",
        "> 0",
    );
}

#[test]
fn obstacle_outside_map() {
    expect_field(
        "[3.5, 1.1, 4.1, 5.0]",
        "[3.5, 1.1, 4.1, 5.5]",
        "obstacles[0].box",
        "outside the map",
    );
    expect_field(
        "[5.5, 1.0, 0.3]",
        "[7.4, 1.0, 0.3]",
        "obstacles[1].circle",
        "outside the map",
    );
}

#[test]
fn inverted_box() {
    expect_field(
        "[3.5, 1.1, 4.1, 5.0]",
        "[4.1, 1.1, 3.5, 5.0]",
        "obstacles[0].box",
        "xmin < xmax",
    );
}

#[test]
fn empty_polygon() {
    expect_field(
        "[[1.0, 0.3], [2.0, 0.3], [1.5, 0.8]]",
        "[]",
        "obstacles[2].polygon",
        "at least 3",
    );
}

#[test]
fn degenerate_polygon() {
    expect_field(
        "[1.5, 0.8]]",
        "[3.0, 0.3]]",
        "obstacles[2].polygon",
        "degenerate",
    );
    expect_field(
        "[2.0, 0.3], [1.5, 0.8]]",
        "[2.0, 0.3], [2.0, 0.3]]",
        "obstacles[2].polygon[2]",
        "repeats",
    );
}

#[test]
fn self_intersecting_polygon() {
    expect_field(
        "[[1.0, 0.3], [2.0, 0.3], [1.5, 0.8]]",
        "[[1.0, 0.3], [2.0, 0.8], [2.0, 0.3], [1.0, 0.8]]",
        "obstacles[2].polygon",
        "not simple",
    );
}

#[test]
fn goal_inside_obstacle() {
    expect_field(
        "\"goal\": [6.0, 3.0]",
        "\"goal\": [3.8, 3.0]",
        "goal",
        "inside obstacles[0]",
    );
}

#[test]
fn goal_within_robot_radius_of_obstacle() {
    expect_field(
        "\"goal\": [6.0, 3.0]",
        "\"goal\": [4.2, 3.0]",
        "goal",
        "robot radius",
    );
    expect_field(
        "\"goal\": [6.0, 3.0]",
        "\"goal\": [7.4, 3.0]",
        "goal",
        "border wall",
    );
}

#[test]
fn start_region_out_of_map() {
    expect_field(
        "\"x\": [0.5, 2.5]",
        "\"x\": [-0.5, 2.5]",
        "start.x",
        "leaves the map",
    );
    expect_field(
        "\"y\": [2.0, 4.0]",
        "\"y\": [2.0, 6.0]",
        "start.y",
        "leaves the map",
    );
}

#[test]
fn start_range_lo_above_hi() {
    expect_field(
        "\"x\": [0.5, 2.5]",
        "\"x\": [2.5, 0.5]",
        "start.x",
        "lo <= hi",
    );
    expect_field(
        "\"theta\": [0.0, 0.0]",
        "\"theta\": [1.0, 0.0]",
        "start.theta",
        "lo <= hi",
    );
}

#[test]
fn unknown_keys() {
    expect_field(
        "\"name\": \"good\"",
        "\"name\": \"good\", \"colour\": 1",
        "colour",
        "unknown key",
    );
    expect_field("{ \"box\"", "{ \"bx\"", "obstacles[0].bx", "unknown key");
    expect_field(
        "\"theta\": [0.0, 0.0]",
        "\"theta\": [0.0, 0.0], \"z\": [0, 1]",
        "start.z",
        "unknown key",
    );
    expect_field(
        "\"speed\": 0.3",
        "\"speed\": 0.3, \"phase\": 1",
        "moving[0].phase",
        "unknown key",
    );
}

#[test]
fn bad_json() {
    expect_field(
        "\"size\": [7.5, 5.0],",
        "\"size\": [7.5, 5.0]",
        "(file)",
        "not valid JSON",
    );
    // JSON has no NaN literal.
    expect_field("[7.5, 5.0]", "[NaN, 5.0]", "(file)", "not valid JSON");
}

#[test]
fn wrong_types_and_missing_fields() {
    expect_field(
        "\"size\": [7.5, 5.0]",
        "\"size\": [7.5]",
        "size",
        "expected 2 numbers",
    );
    expect_field(
        "\"size\": [7.5, 5.0]",
        "\"size\": [7.5, \"5\"]",
        "size[1]",
        "expected a number",
    );
    expect_field("\"goal\": [6.0, 3.0],", "", "goal", "missing");
    expect_field(
        "[3.5, 1.1, 4.1, 5.0] }",
        "[3.5, 1.1, 4.1, 5.0], \"circle\": [1, 1, 1] }",
        "obstacles[0]",
        "exactly one",
    );
    expect_field(
        "\"size\": [7.5, 5.0]",
        "\"size\": [0.0, 5.0]",
        "size",
        "> 0",
    );
}

#[test]
fn bad_moving_obstacles() {
    expect_field(
        "[[5.0, 4.0], [6.5, 4.0]]",
        "[[5.0, 4.0]]",
        "moving[0].path",
        "at least 2",
    );
    expect_field(
        "[[5.0, 4.0], [6.5, 4.0]]",
        "[[5.0, 4.0], [7.4, 4.0]]",
        "moving[0].path[1]",
        "outside the map",
    );
    expect_field(
        "\"speed\": 0.3",
        "\"speed\": -0.3",
        "moving[0].speed",
        "> 0",
    );
    expect_field(
        "[[5.0, 4.0], [6.5, 4.0]]",
        "[[5.0, 4.0], [5.0, 4.0]]",
        "moving[0].path",
        "zero length",
    );
    expect_field(
        "{ \"circle\": [0.0, 0.0, 0.2] }",
        "{ \"circle\": [0.0, 0.0, -0.2] }",
        "moving[0].shape.circle",
        "radius",
    );
}

#[test]
fn nan_in_a_map_built_in_code() {
    let mut map = Map::from_json(GOOD, "good").unwrap();
    map.obstacles[1].shape = Shape::Circle([5.5, f64::NAN, 0.3]);
    match map.validate() {
        Err(SimError::Map { field, reason, .. }) => {
            assert_eq!(field, "obstacles[1].circle[1]");
            assert!(reason.contains("finite"));
        }
        other => panic!("{other:?}"),
    }
    let mut map = Map::from_json(GOOD, "good").unwrap();
    map.goal = [f64::INFINITY, 1.0];
    assert!(matches!(map.validate(), Err(SimError::Map { field, .. }) if field == "goal[0]"));
}

#[test]
fn missing_file_names_the_path() {
    let err = Map::load(std::path::Path::new("/nonexistent/map.json")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/map.json"), "{err}");
}

#[test]
fn sample_start_is_uniform_in_the_region_and_seeded() {
    use rand::SeedableRng;
    let map = Map::builtin("task1").unwrap();
    let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let p = map.sample_start(&mut a);
        assert_eq!(p, map.sample_start(&mut b));
        assert!((0.5..=2.5).contains(&p.x) && (2.0..=4.0).contains(&p.y) && p.theta == 0.0);
    }
}
