//! Varied demonstrations: each demonstration's own goal and obstacle layout,
//! drawn around the map's.
//!
//! Why: when every demonstration ends at the map's goal, the training rows
//! satisfy d_rg = o − x exactly, the GMMs of x and d_rg are mirror images
//! (Σ̂_rg = Σ̂_x at every t) and the fused target of METHOD §8 never leans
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
