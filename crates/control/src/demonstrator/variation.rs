//! Varied demonstrations: each demonstration's own goal and obstacle layout,
//! drawn around the map's.
//!
//! Why: when every demonstration ends at the map's goal, the training rows
//! satisfy d_rg = o − x exactly, the GMMs of x and d_rg are mirror images
//! (Σ̂_rg = Σ̂_x at every t) and the fused target of docs/method.md §9 never leans
//! towards the goal term. Demonstrations whose goals differ make d_rg tight
//! and x wide near the end, which is the information the frames need.
//!
//! [`vary_map`] draws one demonstration's map from its own seed
//! ([`variation_seed`] of the run seed), so adding demonstrations does not
//! change earlier ones:
//! - the goal uniform in the disc of radius [`DemoVariation::goal_radius_m`]
//!   round the map's goal;
//! - every static obstacle translated by its own vector drawn uniformly from the
//!   disc of radius [`DemoVariation::obstacle_radius_m`], a box clipped to the
//!   map as the suite's `obstacle_moved` case does (the helpers of
//!   [`crate::sampling`]).
//!
//! A draw is kept when every moved obstacle stays inside the map and the goal
//! keeps [`DemoVariation::min_clearance_m`] (the demonstrator's inflation
//! radius + 1 cm) from the moved geometry; otherwise the whole layout is drawn
//! again (rejection sampling, at most [`MAX_DRAWS`] draws), so the kept layouts
//! are uniform over the valid ones. With both radii 0 the map is returned
//! unchanged and no random number is drawn: the paper's setup.

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sim2d::map::{Map, Obstacle};

use crate::demonstrator::DemonstratorConfig;
use crate::error::{Result, non_negative};
use crate::sampling::{MAX_DRAWS, draw_disc, is_free, moved_shape, shape_inside, too_many};

/// Key of the user metadata (MCAP `gmrnav.user`) holding the JSON of the map a
/// varied demonstration was drawn around; `train` uses it as the training
/// set's map. Absent in an unvaried recording, whose own map is the base.
pub const BASE_MAP_KEY: &str = "base_map_json";

/// How each demonstration's map varies around the base map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoVariation {
    /// Radius of the disc round the map's goal the goal is drawn from (m; 0 = fixed goal).
    pub goal_radius_m: f64,
    /// Radius of the disc each static obstacle's translation is drawn from (m; 0 = fixed).
    pub obstacle_radius_m: f64,
    /// Clearance the drawn goal keeps from the static geometry (m; default the
    /// demonstrator's inflation radius + 1 cm, 0.287 m, as the suite's).
    pub min_clearance_m: f64,
}

impl Default for DemoVariation {
    /// No variation (the paper's setup), with the suite's clearance.
    fn default() -> Self {
        Self {
            goal_radius_m: 0.0,
            obstacle_radius_m: 0.0,
            min_clearance_m: DemonstratorConfig::default().grid.inflation_radius() + 0.01,
        }
    }
}

impl DemoVariation {
    /// Whether nothing varies (both radii 0).
    pub fn is_none(&self) -> bool {
        self.goal_radius_m == 0.0 && self.obstacle_radius_m == 0.0
    }

    /// Checks every field (finite, ≥ 0).
    pub fn validate(&self) -> Result<()> {
        non_negative("DemoVariation.goal_radius_m", self.goal_radius_m)?;
        non_negative("DemoVariation.obstacle_radius_m", self.obstacle_radius_m)?;
        non_negative("DemoVariation.min_clearance_m", self.min_clearance_m)
    }
}

/// The seed of the variation of the demonstration with run seed `run_seed`
/// (SplitMix64 with its own salt): independent of the run's start and world
/// noise, which are drawn from `run_seed` itself and so stay as they were.
pub fn variation_seed(run_seed: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    const SALT: u64 = 0x7661_7279_0000_0000; // "vary"
    mix(mix(run_seed) ^ SALT)
}

/// One demonstration's map: `base` with its goal and static obstacles drawn as
/// the module docs say, from `seed` (pure: the same arguments give the same
/// map). With no variation, `base` unchanged.
///
/// # Errors
/// An invalid `variation`, or no valid layout in [`MAX_DRAWS`] draws (the
/// radii or the clearance leave no free goal on this map).
pub fn vary_map(base: &Map, variation: &DemoVariation, seed: u64) -> Result<Map> {
    variation.validate()?;
    if variation.is_none() {
        return Ok(base.clone());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..MAX_DRAWS {
        let mut map = base.clone();
        let mut inside = true;
        if variation.obstacle_radius_m > 0.0 {
            for obstacle in &mut map.obstacles {
                let d = draw_disc(&mut rng, variation.obstacle_radius_m);
                obstacle.shape = moved_shape(&obstacle.shape, d, base.size);
                inside &= shape_inside(&obstacle.shape, base.size);
            }
        }
        if variation.goal_radius_m > 0.0 {
            let d = draw_disc(&mut rng, variation.goal_radius_m);
            map.goal = [base.goal[0] + d[0], base.goal[1] + d[1]];
        }
        if inside && is_free(&map, map.goal, variation.min_clearance_m) && map.validate().is_ok() {
            return Ok(map);
        }
    }
    Err(too_many(
        "DemoVariation",
        "--vary-goal, --vary-obstacle or the clearance",
    ))
}

/// What varied in one demonstration, for `index.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoLayout {
    /// The seed the layout was drawn from ([`variation_seed`] of the run seed).
    pub variation_seed: u64,
    /// The demonstration's goal.
    pub goal: [f64; 2],
    /// Its static obstacles, as moved.
    pub obstacles: Vec<Obstacle>,
}

impl DemoLayout {
    /// The layout of `map`, drawn from `variation_seed`.
    pub fn of(map: &Map, variation_seed: u64) -> Self {
        Self {
            variation_seed,
            goal: map.goal,
            obstacles: map.obstacles.clone(),
        }
    }
}

/// The user metadata a varied demonstration adds to its recording: the radii,
/// the variation seed, its goal and obstacles (also in the recorded map, the
/// `gmrnav.run` record's `map_json`) and the base map ([`BASE_MAP_KEY`]).
pub fn variation_metadata(
    base: &Map,
    variation: &DemoVariation,
    layout: &DemoLayout,
) -> BTreeMap<String, String> {
    // Serialising numbers and shapes cannot fail (as in `Map::to_json`).
    let goal = serde_json::to_string(&layout.goal).unwrap_or_default();
    let obstacles = serde_json::to_string(&layout.obstacles).unwrap_or_default();
    let mut m = BTreeMap::new();
    m.insert("vary_goal_m".into(), variation.goal_radius_m.to_string());
    m.insert(
        "vary_obstacle_m".into(),
        variation.obstacle_radius_m.to_string(),
    );
    m.insert("variation_seed".into(), layout.variation_seed.to_string());
    m.insert("goal".into(), goal);
    m.insert("obstacles".into(), obstacles);
    m.insert(BASE_MAP_KEY.into(), base.to_json());
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim2d::map::Shape;

    fn task1() -> Map {
        Map::builtin("task1").unwrap()
    }

    fn goal_only(r: f64) -> DemoVariation {
        DemoVariation {
            goal_radius_m: r,
            ..DemoVariation::default()
        }
    }

    #[test]
    fn no_variation_is_the_base_map() {
        let base = task1();
        let none = DemoVariation::default();
        assert!(none.is_none());
        for seed in [0, 1, u64::MAX] {
            assert_eq!(vary_map(&base, &none, seed).unwrap(), base);
        }
        assert!((none.min_clearance_m - 0.287).abs() < 1e-9);
    }

    #[test]
    fn a_layout_depends_on_its_seed_only() {
        let base = task1();
        let v = DemoVariation {
            goal_radius_m: 1.0,
            obstacle_radius_m: 0.2,
            ..DemoVariation::default()
        };
        let a = vary_map(&base, &v, 7).unwrap();
        assert_eq!(vary_map(&base, &v, 7).unwrap(), a);
        assert_ne!(vary_map(&base, &v, 8).unwrap().goal, a.goal);
        assert_ne!(variation_seed(1), variation_seed(2));
        // Not the run seed itself, whose stream draws the start.
        assert_ne!(variation_seed(1), 1);
    }

    #[test]
    fn goals_are_uniform_in_the_disc_and_free() {
        let base = task1();
        let v = goal_only(0.5);
        let n = 4000;
        let (mut sum, mut sum2) = ([0.0; 2], 0.0);
        for seed in 0..n {
            let m = vary_map(&base, &v, variation_seed(seed)).unwrap();
            let d = [m.goal[0] - base.goal[0], m.goal[1] - base.goal[1]];
            let r2 = d[0] * d[0] + d[1] * d[1];
            assert!(r2 <= 0.25 + 1e-12, "{d:?}");
            assert!(is_free(&m, m.goal, v.min_clearance_m));
            assert_eq!(m.obstacles, base.obstacles);
            sum[0] += d[0];
            sum[1] += d[1];
            sum2 += r2;
        }
        let n = n as f64;
        // Uniform in the disc: E[d] = 0 (σ of the mean ≈ 0.25/√n = 0.004),
        // E[|d|²] = R²/2 = 0.125 (σ of the mean ≈ 0.072/√n = 0.0011).
        assert!(
            sum[0].abs() / n < 0.015 && sum[1].abs() / n < 0.015,
            "{sum:?}"
        );
        assert!((sum2 / n - 0.125).abs() < 0.005, "{}", sum2 / n);
    }

    #[test]
    fn goals_keep_the_clearance_where_the_disc_reaches_the_geometry() {
        // A 1.5 m disc round (6, 3) reaches the right wall (x = 7.5) and the
        // box (x ≤ 4.1): every kept goal stays 0.287 m off both.
        let base = task1();
        let v = goal_only(1.5);
        let mut near_wall = 0;
        for seed in 0..500 {
            let m = vary_map(&base, &v, seed).unwrap();
            assert!(base.distance_to_obstacles(m.goal) >= v.min_clearance_m);
            near_wall += usize::from(m.goal[0] > 7.0);
        }
        assert!(near_wall > 0, "the disc's edge is reached");
    }

    #[test]
    fn each_obstacle_moves_within_the_radius() {
        // task1's box hangs from the top wall: x0, x1 and y0 move freely, y1 is clipped.
        let base = task1();
        let Shape::Box(b) = base.obstacles[0].shape else {
            panic!("task1's obstacle is a box")
        };
        let v = DemoVariation {
            obstacle_radius_m: 0.3,
            ..DemoVariation::default()
        };
        let mut max_shift: f64 = 0.0;
        for seed in 0..300 {
            let m = vary_map(&base, &v, seed).unwrap();
            assert_eq!(m.goal, base.goal);
            let Shape::Box(o) = m.obstacles[0].shape else {
                panic!("still a box")
            };
            let (dx, dy) = (o[0] - b[0], o[1] - b[1]);
            assert!((o[2] - b[2] - dx).abs() < 1e-12);
            assert!(dx.hypot(dy) <= 0.3 + 1e-12);
            assert!((o[3] - (b[3] + dy).min(base.size[1])).abs() < 1e-12);
            max_shift = max_shift.max(dx.hypot(dy));
        }
        assert!(max_shift > 0.25, "{max_shift}");
    }

    #[test]
    fn impossible_or_invalid_variations_are_errors() {
        let base = task1();
        let v = DemoVariation {
            goal_radius_m: 0.1,
            min_clearance_m: 5.0,
            ..DemoVariation::default()
        };
        let e = vary_map(&base, &v, 0).unwrap_err().to_string();
        assert!(
            e.contains("DemoVariation") && e.contains("--vary-goal"),
            "{e}"
        );
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            let e = vary_map(&base, &goal_only(bad), 0).unwrap_err().to_string();
            assert!(e.contains("goal_radius_m"), "{e}");
        }
    }

    #[test]
    fn the_metadata_names_the_layout_and_the_base_map() {
        let base = task1();
        let v = goal_only(0.5);
        let m = vary_map(&base, &v, 3).unwrap();
        let layout = DemoLayout::of(&m, 3);
        let meta = variation_metadata(&base, &v, &layout);
        assert_eq!(Map::from_json(&meta[BASE_MAP_KEY], "meta").unwrap(), base);
        let goal: [f64; 2] = serde_json::from_str(&meta["goal"]).unwrap();
        assert_eq!(goal, m.goal);
        let obstacles: Vec<Obstacle> = serde_json::from_str(&meta["obstacles"]).unwrap();
        assert_eq!(obstacles, m.obstacles);
        assert_eq!(meta["vary_goal_m"], "0.5");
        assert_eq!(meta["variation_seed"], "3");
    }
}
