//! The scan matcher's map: a normal-distributions transform (NDT, Biber &
//! Straßer, "The normal distributions transform: a new approach to laser
//! scan matching", IROS 2003) in the frame the robot was reset in.
//!
//! The plane is cut into square cells; each cell keeps the running moments
//! of the returns entered into it (count, sum, sum of outer products), so
//! its returns are summarised as a Gaussian: a mean, and a covariance that
//! is long and thin along a wall. A return is then matched to a cell's
//! Gaussian by its Mahalanobis distance: sub-cell accurate, where matching
//! to occupied cells is biased towards the cells' centres by up to half a
//! cell per scan, and that bias walks.

/// No cell yet.
const NONE: u32 = u32::MAX;

/// A cell's running moments.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
    syy: f64,
}

/// A cell's Gaussian, ready for matching: its mean and inverse covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellGaussian {
    /// Mean of the cell's returns (m).
    pub mean: [f64; 2],
    /// Inverse of the regularised covariance, `[a, b, c]` for `[[a, b], [b, c]]` (1/m²).
    pub info: [f64; 3],
}

/// The NDT map (module docs): a square window of cells round where the
/// map was started, each looked up directly (a matcher's step reads 9
/// cells per return).
#[derive(Debug, Clone)]
pub struct NdtMap {
    /// Lower-left corner of the window (m).
    origin: [f64; 2],
    inv_cell: f64,
    /// Cells per side of the window.
    side: usize,
    /// Per cell of the window (row-major), its index in `moments` and
    /// `gaussians`, or [`NONE`].
    index: Vec<u32>,
    moments: Vec<Moments>,
    gaussians: Vec<Option<CellGaussian>>,
    /// Added to each covariance's diagonal (m²): a wall's Gaussian is
    /// otherwise singular across it.
    floor: f64,
    /// Fewest returns a cell needs to be matched against.
    min_count: f64,
    /// Returns after which a cell is settled and takes no more: the map
    /// then holds what the cell looked like when first seen well, and
    /// the matching errors of later scans do not seep into it.
    max_count: f64,
    /// Major over minor variance beyond which a cell is a line
    /// ([`information`]).
    line_ratio: f64,
    /// Cells with a Gaussian.
    matched_cells: usize,
    /// The cells an insert touched (kept to reuse its allocation).
    touched: Vec<usize>,
}

impl NdtMap {
    /// An empty map on the square of side `extent` (m) centred on `centre`
    /// (returns outside it are not entered), cells of side `cell` (m), each
    /// covariance widened by `floor_sigma²` (m), matched once it holds
    /// `min_count` returns and settled at `max_count`. `extent / cell` must
    /// be finite and at most a few thousand (the caller checks it).
    pub fn new(
        centre: [f64; 2],
        extent: f64,
        cell: f64,
        floor_sigma: f64,
        min_count: usize,
        max_count: usize,
    ) -> Self {
        let side = (extent / cell).ceil().max(1.0) as usize;
        let half = 0.5 * side as f64 * cell;
        Self {
            origin: [centre[0] - half, centre[1] - half],
            inv_cell: 1.0 / cell,
            side,
            index: vec![NONE; side * side],
            moments: Vec::new(),
            gaussians: Vec::new(),
            floor: floor_sigma * floor_sigma,
            min_count: min_count as f64,
            max_count: max_count.max(min_count) as f64,
            line_ratio: 25.0,
            matched_cells: 0,
            touched: Vec::new(),
        }
    }

    /// The window cell (column, row) of `p`; may be outside the window.
    fn cell_of(&self, p: [f64; 2]) -> (i64, i64) {
        (
            crate::exact_math::floor_i64((p[0] - self.origin[0]) * self.inv_cell),
            crate::exact_math::floor_i64((p[1] - self.origin[1]) * self.inv_cell),
        )
    }

    /// The slot of window cell `(i, j)`, if inside the window.
    fn slot(&self, (i, j): (i64, i64)) -> Option<usize> {
        let n = self.side as i64;
        (i >= 0 && j >= 0 && i < n && j < n).then(|| j as usize * self.side + i as usize)
    }

    /// Enters the returns `points` (world frame) and refreshes the Gaussians
    /// of the cells they fell in.
    pub fn insert(&mut self, points: &[[f64; 2]]) {
        let mut touched = std::mem::take(&mut self.touched);
        touched.clear();
        for &p in points {
            if !(p[0].is_finite() && p[1].is_finite()) {
                continue;
            }
            let Some(slot) = self.slot(self.cell_of(p)) else {
                continue;
            };
            if self.index[slot] == NONE {
                self.index[slot] = self.moments.len() as u32;
                self.moments.push(Moments::default());
                self.gaussians.push(None);
            }
            let k = self.index[slot] as usize;
            let m = &mut self.moments[k];
            if m.n >= self.max_count {
                continue;
            }
            m.n += 1.0;
            m.sx += p[0];
            m.sy += p[1];
            m.sxx += p[0] * p[0];
            m.sxy += p[0] * p[1];
            m.syy += p[1] * p[1];
            touched.push(k);
        }
        touched.sort_unstable();
        touched.dedup();
        for &k in &touched {
            let m = self.moments[k];
            if m.n < self.min_count {
                continue;
            }
            let (mx, my) = (m.sx / m.n, m.sy / m.n);
            let cxx = (m.sxx / m.n - mx * mx).max(0.0) + self.floor;
            let cyy = (m.syy / m.n - my * my).max(0.0) + self.floor;
            let cxy = m.sxy / m.n - mx * my;
            if let Some(info) = information(cxx, cxy, cyy, self.line_ratio) {
                self.matched_cells += usize::from(self.gaussians[k].is_none());
                self.gaussians[k] = Some(CellGaussian {
                    mean: [mx, my],
                    info,
                });
            }
        }
        self.touched = touched;
    }

    /// The Gaussian of the point's cell or of one of its 8 neighbours
    /// nearest to it in Mahalanobis distance, with that squared distance.
    pub fn nearest(&self, p: [f64; 2]) -> Option<(CellGaussian, f64)> {
        let (i, j) = self.cell_of(p);
        let n = self.side as i64;
        let mut best: Option<(CellGaussian, f64)> = None;
        let mut consider = |k: u32| {
            if k == NONE {
                return;
            }
            if let Some(g) = &self.gaussians[k as usize] {
                let d2 = mahalanobis2(g, p);
                if best.is_none_or(|(_, b)| d2 < b) {
                    best = Some((*g, d2));
                }
            }
        };
        if i >= 1 && j >= 1 && i + 1 < n && j + 1 < n {
            // The whole 3 × 3 block is inside the window: three rows of
            // three neighbouring slots, in the general loop's order.
            let (i, j) = (i as usize, j as usize);
            for row in j - 1..=j + 1 {
                let start = row * self.side + i - 1;
                for &k in &self.index[start..start + 3] {
                    consider(k);
                }
            }
        } else {
            for dj in -1..=1 {
                for di in -1..=1 {
                    if let Some(slot) = self.slot((i + di, j + dj)) {
                        consider(self.index[slot]);
                    }
                }
            }
        }
        best
    }

    /// Cells with a Gaussian.
    pub fn len(&self) -> usize {
        self.matched_cells
    }

    /// Whether no cell has a Gaussian yet.
    pub fn is_empty(&self) -> bool {
        self.matched_cells == 0
    }
}

/// The information matrix `[a, b, c]` of the covariance `[[cxx, cxy],
/// [cxy, cyy]]`: its inverse, except for a cell whose returns lie on a line
/// (the major axis over `line_ratio` times the minor): then only the
/// distance across the line counts, `n nᵀ / λ_minor`. A wall's cells so
/// say nothing of where along the wall the robot is, which a return's
/// distance to a cell's mean would (the edge of what has been seen pulls
/// the pose along the wall, scan after scan, and that bias walks).
fn information(cxx: f64, cxy: f64, cyy: f64, line_ratio: f64) -> Option<[f64; 3]> {
    let half_tr = 0.5 * (cxx + cyy);
    let disc = (0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy).sqrt();
    let (big, small) = (half_tr + disc, half_tr - disc);
    if !(small.is_finite() && small > 0.0) {
        return None;
    }
    if big > line_ratio * small {
        // The minor axis: the eigenvector of `small`, from whichever row of
        // (C − λI) v = 0 is the better conditioned.
        let (a, b) = ((small - cyy, cxy), (cxy, small - cxx));
        let (nx, ny) = if a.0 * a.0 + a.1 * a.1 >= b.0 * b.0 + b.1 * b.1 {
            a
        } else {
            b
        };
        let len2 = nx * nx + ny * ny;
        let k = 1.0 / (small * len2);
        Some([k * nx * nx, k * nx * ny, k * ny * ny])
    } else {
        let det = cxx * cyy - cxy * cxy;
        Some([cyy / det, -cxy / det, cxx / det])
    }
}

/// `(p − μ)ᵀ Σ⁻¹ (p − μ)`.
pub fn mahalanobis2(g: &CellGaussian, p: [f64; 2]) -> f64 {
    let (dx, dy) = (p[0] - g.mean[0], p[1] - g.mean[1]);
    let [a, b, c] = g.info;
    a * dx * dx + 2.0 * b * dx * dy + c * dy * dy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_becomes_a_thin_gaussian_on_it() {
        let mut m = NdtMap::new([0.0, 0.0], 8.0, 0.25, 0.01, 5, 100);
        let pts: Vec<[f64; 2]> = (0..50)
            .map(|k| [0.01 + 0.004 * f64::from(k), 1.1])
            .collect();
        m.insert(&pts);
        let (g, d2) = m.nearest([0.1, 1.1]).unwrap();
        assert!((g.mean[1] - 1.1).abs() < 1e-9 && d2 < 1.0, "{g:?} {d2}");
        // 2 cm off the wall is two floor sigmas across it, and along it is cheap.
        let (_, across) = m.nearest([0.1, 1.12]).unwrap();
        let (_, along) = m.nearest([0.24, 1.1]).unwrap();
        assert!((across - 4.0).abs() < 0.5, "{across}");
        assert!(along < 1e-9, "{along}");
        assert!(m.nearest([3.0, 3.0]).is_none());
    }
}
