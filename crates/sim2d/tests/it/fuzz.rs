//! Property tests: no map text, however wrong, makes loading panic, and any
//! map that loads gives a world that steps.

use proptest::prelude::*;
use sim2d::world::{World, WorldConfig};
use sim2d::{Map, Twist};

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        -2.0..10.0f64,
        Just(0.0),
        Just(-1.0),
        Just(1e308),
        Just(-1e308)
    ]
}

fn shape_json() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::array::uniform4(num()).prop_map(|b| format!("{{\"box\": {b:?}}}")),
        prop::array::uniform3(num()).prop_map(|c| format!("{{\"circle\": {c:?}}}")),
        prop::collection::vec(prop::array::uniform2(num()), 0..6)
            .prop_map(|p| format!("{{\"polygon\": {p:?}}}")),
        Just("{\"triangle\": [1, 2]}".to_string()),
        Just("[1, 2, 3]".to_string()),
    ]
}

fn map_json() -> impl Strategy<Value = String> {
    (
        prop::array::uniform2(num()),
        prop::collection::vec(shape_json(), 0..4),
        prop::array::uniform2(num()),
        prop::array::uniform4(num()),
        prop::option::of((shape_json(), prop::collection::vec(prop::array::uniform2(num()), 0..4), num())),
    )
        .prop_map(|(size, obs, goal, st, mv)| {
            let moving = match mv {
                Some((s, p, v)) => format!(", \"moving\": [{{\"shape\": {s}, \"path\": {p:?}, \"speed\": {v:?}}}]"),
                None => String::new(),
            };
            format!(
                "{{\"size\": {size:?}, \"obstacles\": [{}], \"goal\": {goal:?}, \"start\": {{\"x\": [{:?}, {:?}], \"y\": [{:?}, {:?}], \"theta\": [0.0, 0.0]}}{moving}}}",
                obs.join(", "),
                st[0], st[1], st[2], st[3]
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn loading_never_panics_and_valid_maps_run(text in map_json()) {
        if let Ok(map) = Map::from_json(&text, "fuzz") {
            let mut world = World::new(&map, WorldConfig::default()).expect("a valid map builds a world");
            for _ in 0..3 {
                let obs = world.step(Twist { v: 0.5, omega: 0.5 }).expect("finite command");
                prop_assert!(obs.pose.x.is_finite() && obs.pose.y.is_finite());
            }
        }
    }

    #[test]
    fn truncated_text_is_an_error_not_a_panic(cut in 0usize..200) {
        let text = include_str!("../../../../maps/task2.json");
        let cut = cut.min(text.len() - 1);
        prop_assert!(Map::from_json(&text[..cut], "cut").is_err());
    }
}

/// Random but plausible maps (obstacles of every kind at random places, goal
/// anywhere): many validate, and every one that does runs with contacts and
/// scans, without a panic or a NaN.
#[test]
fn random_plausible_maps_validate_or_fail_cleanly() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
    let mut valid = 0;
    for _ in 0..150 {
        let mut obs = Vec::new();
        for _ in 0..rng.random_range(0..4) {
            let (x, y) = (rng.random_range(2.0..7.5), rng.random_range(-0.5..5.0));
            obs.push(match rng.random_range(0..3) {
                0 => format!(
                    "{{\"box\": [{x}, {y}, {}, {}]}}",
                    x + rng.random_range(-0.2..1.5),
                    y + rng.random_range(-0.2..1.5)
                ),
                1 => format!(
                    "{{\"circle\": [{x}, {y}, {}]}}",
                    rng.random_range(-0.1..0.8)
                ),
                _ => format!(
                    "{{\"polygon\": [[{x}, {y}], [{}, {y}], [{}, {}], [{}, {}]]}}",
                    x + 0.8,
                    x + rng.random_range(0.0..0.8),
                    y + rng.random_range(0.1..0.8),
                    x + rng.random_range(0.0..0.8),
                    y + rng.random_range(-0.5..0.8)
                ),
            });
        }
        let text = format!(
            "{{\"size\": [7.5, 5.0], \"obstacles\": [{}], \"goal\": [{}, {}], \"start\": {{\"x\": [0.5, 1.5], \"y\": [1.0, 4.0], \"theta\": [-1.0, 1.0]}}}}",
            obs.join(", "),
            rng.random_range(0.0..7.5),
            rng.random_range(0.0..5.0)
        );
        if let Ok(map) = Map::from_json(&text, "random") {
            valid += 1;
            let mut world = World::new(&map, WorldConfig::default()).expect("valid map");
            let start = map.sample_start(&mut rng);
            world
                .reset(start, 1)
                .expect("start region is clear of the walls");
            for _ in 0..40 {
                let o = world.step(Twist { v: 0.7, omega: 0.3 }).expect("step");
                assert!(o.pose.x.is_finite() && o.pose.y.is_finite() && o.pose.theta.is_finite());
                assert!(o.scan.ranges.iter().all(|r| !r.is_nan()));
            }
        }
    }
    assert!(
        valid >= 30,
        "only {valid} of 150 random maps were valid: the generator is too wild"
    );
}
