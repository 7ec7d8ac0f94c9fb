//! The occupancy grid of a map: static obstacles and border walls rasterised
//! exactly, a Euclidean distance transform, the inflation band and a cost that
//! decays with the distance to obstacles (the costmap of a ROS navigation stack).
//!
//! # Choices
//! - Cell `(ix, iy)` covers `[ix·r, (ix+1)·r) × [iy·r, (iy+1)·r)` for resolution `r`;
//!   the origin is the map's lower-left corner.
//! - A cell is *occupied* when an obstacle's interior overlaps the cell's square
//!   with positive area, or the square reaches beyond the map border (the walls).
//!   The overlap tests are exact for boxes, circles and polygons ([`super::geometry`]).
//! - The distance transform is the exact Euclidean distance transform of the
//!   occupied raster (Felzenszwalb & Huttenlocher 2012, two 1-D passes): the distance
//!   from a cell centre to the nearest occupied cell centre. The true distance from a
//!   free cell centre to the geometry is at least that minus half a cell diagonal, so
//!   the grid stores the *clearance* `max(0, d − r·√2/2)`, a guaranteed lower bound,
//!   and takes the minimum with the exact distance to the border walls.
//! - A cell is *traversable* when its clearance is at least the inflation radius
//!   (robot radius + margin): a robot centred there touches nothing.
//! - Cost of a traversable cell: `exp(−(clearance − inflation) / cost_decay)` in (0, 1],
//!   1 at the edge of the inflation band, decaying with distance; the planner
//!   multiplies a move's length by `1 + cost_weight·cost`.

use sim2d::map::Map;

use super::geometry::shape_overlaps_rect;
use crate::error::{ControlError, Result, non_negative, positive};

/// Parameters of the occupancy grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridConfig {
    /// Cell size (m); default 0.05.
    pub resolution: f64,
    /// Robot body radius (m); default sim2d's `RobotConfig::default()` radius
    /// (0.177, TurtleBot 2).
    pub robot_radius: f64,
    /// Extra clearance beyond the radius that the planner keeps (m); default 0.10.
    pub margin: f64,
    /// Length scale of the cost decay beyond the inflation band (m); default 0.30.
    pub cost_decay: f64,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self {
            resolution: 0.05,
            robot_radius: sim2d::robot::RobotConfig::default().radius,
            margin: 0.10,
            cost_decay: 0.30,
        }
    }
}

impl GridConfig {
    /// The inflation radius: robot radius + margin (m).
    pub fn inflation_radius(&self) -> f64 {
        self.robot_radius + self.margin
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("GridConfig.resolution", self.resolution)?;
        positive("GridConfig.robot_radius", self.robot_radius)?;
        non_negative("GridConfig.margin", self.margin)?;
        positive("GridConfig.cost_decay", self.cost_decay)
    }
}

/// A rasterised, inflated map with a distance field and a cost.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    config: GridConfig,
    nx: usize,
    ny: usize,
    occupied: Vec<bool>,
    clearance: Vec<f64>,
}

/// Cells beyond this count are refused: a typo in the resolution should be an
/// error, not an out-of-memory abort.
const MAX_CELLS: usize = 50_000_000;

impl OccupancyGrid {
    /// Rasterises `map`'s static obstacles and border walls.
    pub fn from_map(map: &Map, config: &GridConfig) -> Result<Self> {
        config.validate()?;
        let [w, h] = map.size;
        positive("Map.size[0]", w)?;
        positive("Map.size[1]", h)?;
        let r = config.resolution;
        let nx = (w / r).ceil() as usize;
        let ny = (h / r).ceil() as usize;
        if nx.saturating_mul(ny) > MAX_CELLS {
            return Err(ControlError::InvalidArgument {
                name: "GridConfig.resolution",
                reason: format!(
                    "{r} m gives {nx} x {ny} cells for a {w} x {h} m map (limit {MAX_CELLS}): use a coarser resolution"
                ),
            });
        }
        let mut occupied = vec![false; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let cell = [
                    ix as f64 * r,
                    iy as f64 * r,
                    (ix + 1) as f64 * r,
                    (iy + 1) as f64 * r,
                ];
                // A cell reaching past the border overlaps the wall.
                let wall = cell[2] > w + 1e-9 || cell[3] > h + 1e-9;
                occupied[iy * nx + ix] = wall
                    || map
                        .obstacles
                        .iter()
                        .any(|o| shape_overlaps_rect(&o.shape, cell));
            }
        }
        let sq = squared_edt(&occupied, nx, ny);
        let half_diag = r * std::f64::consts::FRAC_1_SQRT_2;
        let mut clearance = vec![0.0; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let i = iy * nx + ix;
                if occupied[i] {
                    continue;
                }
                let centre = [(ix as f64 + 0.5) * r, (iy as f64 + 0.5) * r];
                let raster = (sq[i].sqrt() * r - half_diag).max(0.0);
                clearance[i] = raster.min(map.distance_to_walls(centre));
            }
        }
        Ok(Self {
            config: *config,
            nx,
            ny,
            occupied,
            clearance,
        })
    }

    /// The parameters the grid was built with.
    pub fn config(&self) -> &GridConfig {
        &self.config
    }

    /// Number of columns (x).
    pub fn width(&self) -> usize {
        self.nx
    }

    /// Number of rows (y).
    pub fn height(&self) -> usize {
        self.ny
    }

    /// Cell size (m).
    pub fn resolution(&self) -> f64 {
        self.config.resolution
    }

    /// The cell containing `p`, or `None` outside the grid.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let r = self.config.resolution;
        let (fx, fy) = (p[0] / r, p[1] / r);
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        (ix < self.nx && iy < self.ny).then_some((ix, iy))
    }

    /// The centre of a cell (m).
    pub fn centre(&self, ix: usize, iy: usize) -> [f64; 2] {
        let r = self.config.resolution;
        [(ix as f64 + 0.5) * r, (iy as f64 + 0.5) * r]
    }

    /// Whether the cell overlaps an obstacle or a wall.
    pub fn is_occupied(&self, ix: usize, iy: usize) -> bool {
        self.occupied[iy * self.nx + ix]
    }

    /// A lower bound on the distance from the cell centre to the static geometry (m).
    pub fn clearance(&self, ix: usize, iy: usize) -> f64 {
        self.clearance[iy * self.nx + ix]
    }

    /// Whether a robot centred on the cell keeps the inflation radius.
    pub fn is_traversable(&self, ix: usize, iy: usize) -> bool {
        self.clearance(ix, iy) >= self.config.inflation_radius()
    }

    /// Cost of a cell in [0, 1]; 1 for cells that are not traversable.
    pub fn cost(&self, ix: usize, iy: usize) -> f64 {
        let c = self.clearance(ix, iy);
        let infl = self.config.inflation_radius();
        if c < infl {
            1.0
        } else {
            (-(c - infl) / self.config.cost_decay).exp()
        }
    }

    /// A lower bound on the distance from any point `p` to the static geometry:
    /// the clearance of its cell's centre minus the distance to that centre
    /// (a distance field is 1-Lipschitz). 0 outside the grid.
    pub fn clearance_at(&self, p: [f64; 2]) -> f64 {
        match self.cell_of(p) {
            None => 0.0,
            Some((ix, iy)) => {
                let c = self.centre(ix, iy);
                (self.clearance(ix, iy) - (p[0] - c[0]).hypot(p[1] - c[1])).max(0.0)
            }
        }
    }

    /// Whether a robot centred at `p` is certain to keep the inflation radius.
    pub fn is_free_point(&self, p: [f64; 2]) -> bool {
        self.clearance_at(p) >= self.config.inflation_radius()
    }

    /// Cost at a point: the cost of its cell (1 outside the grid).
    pub fn cost_at(&self, p: [f64; 2]) -> f64 {
        self.cell_of(p).map_or(1.0, |(ix, iy)| self.cost(ix, iy))
    }
}

/// Squared Euclidean distance (in cells²) from every cell centre to the nearest
/// occupied cell centre; huge where there is none.
fn squared_edt(occupied: &[bool], nx: usize, ny: usize) -> Vec<f64> {
    const FAR: f64 = 1e20;
    let mut grid: Vec<f64> = occupied
        .iter()
        .map(|&o| if o { 0.0 } else { FAR })
        .collect();
    let n = nx.max(ny);
    let (mut f, mut d) = (vec![0.0; n], vec![0.0; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0; n + 1]);
    for iy in 0..ny {
        f[..nx].copy_from_slice(&grid[iy * nx..(iy + 1) * nx]);
        edt_1d(&f[..nx], &mut d[..nx], &mut v, &mut z);
        grid[iy * nx..(iy + 1) * nx].copy_from_slice(&d[..nx]);
    }
    for ix in 0..nx {
        for iy in 0..ny {
            f[iy] = grid[iy * nx + ix];
        }
        edt_1d(&f[..ny], &mut d[..ny], &mut v, &mut z);
        for iy in 0..ny {
            grid[iy * nx + ix] = d[iy];
        }
    }
    grid
}

/// One-dimensional squared distance transform of a sampled function `f`
/// (lower envelope of parabolas).
fn edt_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let sq = |q: usize| (q * q) as f64;
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        // z[0] = −∞, so the search always stops at k = 0 at the latest.
        let mut s = ((f[q] + sq(q)) - (f[v[k]] + sq(v[k]))) / (2.0 * (q - v[k]) as f64);
        while s <= z[k] {
            k -= 1;
            s = ((f[q] + sq(q)) - (f[v[k]] + sq(v[k]))) / (2.0 * (q - v[k]) as f64);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dx = q as f64 - p as f64;
        *dq = dx * dx + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim2d::map::{Obstacle, Shape, StartRegion};

    fn map_with(obstacles: Vec<Shape>) -> Map {
        Map {
            name: "test".into(),
            size: [4.0, 3.0],
            obstacles: obstacles
                .into_iter()
                .map(|shape| Obstacle { shape })
                .collect(),
            goal: [3.5, 1.5],
            start: StartRegion {
                x: [0.5, 1.0],
                y: [1.0, 2.0],
                theta: [0.0, 0.0],
            },
            moving: vec![],
        }
    }

    #[test]
    fn edt_matches_brute_force() {
        let (nx, ny) = (13, 9);
        let occ: Vec<bool> = (0..nx * ny).map(|i| i % 17 == 3 || i == 50).collect();
        let sq = squared_edt(&occ, nx, ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let mut best = f64::INFINITY;
                for jy in 0..ny {
                    for jx in 0..nx {
                        if occ[jy * nx + jx] {
                            let d =
                                (ix as f64 - jx as f64).powi(2) + (iy as f64 - jy as f64).powi(2);
                            best = best.min(d);
                        }
                    }
                }
                assert_eq!(sq[iy * nx + ix], best, "cell ({ix}, {iy})");
            }
        }
    }

    #[test]
    fn box_is_rasterised_exactly() {
        let map = map_with(vec![Shape::Box([1.0, 1.0, 1.52, 2.0])]);
        let g = OccupancyGrid::from_map(&map, &GridConfig::default()).unwrap();
        assert_eq!((g.width(), g.height()), (80, 60));
        // x ∈ [1.0, 1.52] covers columns 20..=30 (30 covers [1.50, 1.55)).
        for ix in 0..80 {
            let expected = (20..=30).contains(&ix);
            assert_eq!(g.is_occupied(ix, 30), expected, "column {ix}");
        }
        assert!(!g.is_occupied(25, 19) && g.is_occupied(25, 20) && g.is_occupied(25, 39));
        assert!(!g.is_occupied(25, 40));
    }

    #[test]
    fn clearance_is_a_tight_lower_bound_of_the_true_distance() {
        let map = map_with(vec![
            Shape::Box([1.0, 1.0, 1.5, 2.0]),
            Shape::Circle([2.7, 1.0, 0.3]),
            Shape::Polygon(vec![[2.5, 2.2], [3.4, 2.4], [2.8, 2.8]]),
        ]);
        let cfg = GridConfig::default();
        let g = OccupancyGrid::from_map(&map, &cfg).unwrap();
        let slack = cfg.resolution * 2f64.sqrt();
        for iy in 0..g.height() {
            for ix in 0..g.width() {
                let truth = map.distance_to_obstacles(g.centre(ix, iy));
                let c = g.clearance(ix, iy);
                assert!(c <= truth + 1e-12, "({ix},{iy}) {c} > {truth}");
                assert!(c >= truth - slack - 1e-12, "({ix},{iy}) {c} << {truth}");
            }
        }
    }

    #[test]
    fn cost_decays_and_inflation_blocks() {
        let map = map_with(vec![Shape::Box([1.0, 0.0, 1.5, 2.0])]);
        let g = OccupancyGrid::from_map(&map, &GridConfig::default()).unwrap();
        // Moving right from the box's face along y = 1, the cost decays.
        let row = g.cell_of([0.0, 1.0]).unwrap().1;
        let costs: Vec<f64> = (31..45).map(|ix| g.cost(ix, row)).collect();
        assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{costs:?}");
        assert_eq!(g.cost(31, row), 1.0);
        assert!(!g.is_traversable(31, row));
        assert!(g.is_traversable(44, row));
        assert!(!g.is_free_point([1.6, 1.0]) && g.is_free_point([2.0, 1.0]));
    }

    #[test]
    fn bad_config_is_an_error_naming_the_field() {
        let map = map_with(vec![]);
        for (cfg, field) in [
            (
                GridConfig {
                    resolution: 0.0,
                    ..Default::default()
                },
                "resolution",
            ),
            (
                GridConfig {
                    resolution: f64::NAN,
                    ..Default::default()
                },
                "resolution",
            ),
            (
                GridConfig {
                    margin: -0.1,
                    ..Default::default()
                },
                "margin",
            ),
            (
                GridConfig {
                    robot_radius: f64::INFINITY,
                    ..Default::default()
                },
                "robot_radius",
            ),
            (
                GridConfig {
                    cost_decay: 0.0,
                    ..Default::default()
                },
                "cost_decay",
            ),
            (
                GridConfig {
                    resolution: 1e-5,
                    ..Default::default()
                },
                "resolution",
            ),
        ] {
            let e = OccupancyGrid::from_map(&map, &cfg).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }
}
