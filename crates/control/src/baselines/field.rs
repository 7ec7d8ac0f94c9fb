//! A nearest-point field on a square grid round the robot: for any query
//! point, the seed point (an obstacle return, a point of the global path)
//! nearest to it, in O(1).
//!
//! # How
//! Each seed is put into its cell (a cell keeps the seed nearest to its
//! centre); then two raster passes propagate to every cell the nearest seed
//! of its already visited 8-neighbours (upward, row by row: left,
//! lower-left, lower, lower-right, then back along the row from the right;
//! downward: the mirror image), the nearest-seed variant of the two-pass
//! chamfer distance transform (Danielsson's 8SSEDT). A query returns the exact
//! distance to its cell's seed. The propagated seed is the true nearest one
//! except near the bisectors of two seeds, where it may be the second
//! nearest; the error is below a cell's diagonal, and it is a few
//! millimetres at the 5 cm cells used here (checked against brute force in
//! the tests).
//!
//! # Why a grid
//! A DWA step scores 400 rollouts of 18 poses against a memory of up to a
//! few thousand returns: 7200 × thousands of distances per control step
//! by brute force, against one 80 × 80 propagation (two passes over 6400
//! cells) and 7200 look-ups with the field.

/// No seed in a cell yet.
const NONE: u32 = u32::MAX;

/// The nearest-point field (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct NearestField {
    /// Lower-left corner of the grid (m).
    origin: [f64; 2],
    /// Cell side (m).
    res: f64,
    /// Cells per side.
    n: usize,
    /// The seeds kept (those inside the grid).
    seeds: Vec<[f64; 2]>,
    /// Per cell (row-major, y rows), the index of its nearest seed, or [`NONE`].
    nearest: Vec<u32>,
    /// Per cell, the squared distance from its centre to its seed (`+∞` for
    /// [`NONE`]): kept so that a relaxation computes only its neighbours'.
    d2: Vec<f64>,
    /// Cell centres' x per column and y per row (m).
    cx: Vec<f64>,
    cy: Vec<f64>,
}

impl NearestField {
    /// An empty field: every distance is `+∞`.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the field on the square of half-side `half` (m) centred on
    /// `centre`, cells of side `res` (m), from the finite `seeds` inside it.
    /// A non-finite or non-positive `half` or `res` gives an empty field.
    pub fn build(
        &mut self,
        centre: [f64; 2],
        half: f64,
        res: f64,
        seeds: impl IntoIterator<Item = [f64; 2]>,
    ) {
        self.seeds.clear();
        self.nearest.clear();
        self.d2.clear();
        self.n = 0;
        let usable = half.is_finite()
            && res.is_finite()
            && half > 0.0
            && res > 0.0
            && centre[0].is_finite()
            && centre[1].is_finite();
        if !usable {
            return;
        }
        // At most 1024 cells a side: a mistaken tiny `res` cannot allocate
        // gigabytes.
        let n = ((2.0 * half / res).ceil() as usize).clamp(1, 1024);
        self.n = n;
        self.res = res;
        self.origin = [
            centre[0] - 0.5 * n as f64 * res,
            centre[1] - 0.5 * n as f64 * res,
        ];
        self.nearest.resize(n * n, NONE);
        self.d2.resize(n * n, f64::INFINITY);
        // The centres as `d2_to_centre` computes them, once per column and row.
        self.cx.clear();
        self.cy.clear();
        self.cx
            .extend((0..n).map(|i| self.origin[0] + (i as f64 + 0.5) * res));
        self.cy
            .extend((0..n).map(|i| self.origin[1] + (i as f64 + 0.5) * res));
        for s in seeds {
            let Some(c) = self.cell_inside(s) else {
                continue;
            };
            let k = self.seeds.len() as u32;
            self.seeds.push(s);
            let d2 = self.d2_to_centre(c, s);
            if self.nearest[c] == NONE || d2 < self.d2[c] {
                self.nearest[c] = k;
                self.d2[c] = d2;
            }
        }
        if self.seeds.is_empty() {
            return;
        }
        // The two raster passes (module docs). The border cells check only
        // their neighbours inside the grid, the inner ones all four without
        // a bounds test; a neighbour holding the same seed as the cell, or
        // as the neighbour checked just before, cannot be strictly nearer
        // and is passed over. Each cell so takes the seed the plain
        // neighbour-by-neighbour minimum takes, bit for bit.
        let n = n as isize;
        let up = [(-1, 0), (-1, -1), (0, -1), (1, -1)];
        let down = [(1, 0), (1, 1), (0, 1), (-1, 1)];
        for iy in 0..n {
            for ix in 0..n {
                self.relax(ix, iy, &up);
            }
            for ix in (0..n).rev() {
                self.relax(ix, iy, &[(1, 0)]);
            }
        }
        for iy in (0..n).rev() {
            for ix in (0..n).rev() {
                self.relax(ix, iy, &down);
            }
            for ix in 0..n {
                self.relax(ix, iy, &[(-1, 0)]);
            }
        }
    }

    /// Takes for cell `(ix, iy)` the nearest of its own seed and those of
    /// the neighbours at `offsets`.
    #[inline]
    fn relax(&mut self, ix: isize, iy: isize, offsets: &[(isize, isize)]) {
        let n = self.n as isize;
        let c = (iy * n + ix) as usize;
        let mut best = self.nearest[c];
        let mut best_d2 = self.d2[c];
        let (cx, cy) = (self.cx[ix as usize], self.cy[iy as usize]);
        let inner = ix > 0 && iy > 0 && ix < n - 1 && iy < n - 1;
        let mut last = NONE;
        for &(dx, dy) in offsets {
            let (jx, jy) = (ix + dx, iy + dy);
            if !inner && (jx < 0 || jy < 0 || jx >= n || jy >= n) {
                continue;
            }
            let k = self.nearest[(jy * n + jx) as usize];
            if k == NONE || k == best || k == last {
                continue;
            }
            last = k;
            let s = self.seeds[k as usize];
            let d2 = (s[0] - cx).powi(2) + (s[1] - cy).powi(2);
            if d2 < best_d2 {
                best = k;
                best_d2 = d2;
            }
        }
        self.nearest[c] = best;
        self.d2[c] = best_d2;
    }

    fn d2_to_centre(&self, c: usize, s: [f64; 2]) -> f64 {
        let (ix, iy) = (c % self.n, c / self.n);
        let cx = self.origin[0] + (ix as f64 + 0.5) * self.res;
        let cy = self.origin[1] + (iy as f64 + 0.5) * self.res;
        (s[0] - cx).powi(2) + (s[1] - cy).powi(2)
    }

    /// The cell of `p` if it lies inside the grid.
    fn cell_inside(&self, p: [f64; 2]) -> Option<usize> {
        let fx = (p[0] - self.origin[0]) / self.res;
        let fy = (p[1] - self.origin[1]) / self.res;
        // Written so that NaN fails the test.
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.n as f64 && fy < self.n as f64) {
            return None;
        }
        Some(fy as usize * self.n + fx as usize)
    }

    /// The cell of `p`, clamped to the grid (a query outside gets the
    /// border's seed: a lower bound of what lies beyond is unknown anyway).
    fn cell_clamped(&self, p: [f64; 2]) -> usize {
        let top = (self.n - 1) as f64;
        let fx = ((p[0] - self.origin[0]) / self.res).clamp(0.0, top);
        let fy = ((p[1] - self.origin[1]) / self.res).clamp(0.0, top);
        fy as usize * self.n + fx as usize
    }

    /// The seed nearest to `q` (see the module docs for the accuracy), if
    /// any; `None` for an empty field or a non-finite `q`.
    pub fn nearest(&self, q: [f64; 2]) -> Option<[f64; 2]> {
        if self.seeds.is_empty() || !(q[0].is_finite() && q[1].is_finite()) {
            return None;
        }
        let k = self.nearest[self.cell_clamped(q)];
        (k != NONE).then(|| self.seeds[k as usize])
    }

    /// The distance from `q` to its nearest seed (m); `+∞` when there is none.
    #[inline]
    pub fn distance(&self, q: [f64; 2]) -> f64 {
        self.nearest(q).map_or(f64::INFINITY, |s| {
            ((s[0] - q[0]).powi(2) + (s[1] - q[1]).powi(2)).sqrt()
        })
    }

    /// The distance from `q` to the polyline through the seeds in their
    /// order (a path's points), `+∞` when there is none: the distance to the
    /// two segments at the nearest seed, so that it does not rise and fall
    /// between the points as [`NearestField::distance`] does. Seeds that
    /// left the grid and came back make a chord between their neighbours.
    pub fn polyline_distance(&self, q: [f64; 2]) -> f64 {
        if self.seeds.is_empty() || !(q[0].is_finite() && q[1].is_finite()) {
            return f64::INFINITY;
        }
        let k = self.nearest[self.cell_clamped(q)];
        if k == NONE {
            return f64::INFINITY;
        }
        let k = k as usize;
        let s = &self.seeds;
        let mut best = ((s[k][0] - q[0]).powi(2) + (s[k][1] - q[1]).powi(2)).sqrt();
        for (a, b) in [(k.wrapping_sub(1), k), (k, k + 1)] {
            if a >= s.len() || b >= s.len() {
                continue;
            }
            let (a, b) = (s[a], s[b]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            if len2 <= 1e-18 {
                continue;
            }
            let t = (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
            best = best.min((q[0] - a[0] - t * dx).hypot(q[1] - a[1] - t * dy));
        }
        best
    }

    /// The seeds inside the grid.
    pub fn seeds(&self) -> &[[f64; 2]] {
        &self.seeds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn brute(seeds: &[[f64; 2]], q: [f64; 2]) -> f64 {
        seeds
            .iter()
            .map(|s| (s[0] - q[0]).hypot(s[1] - q[1]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Against brute force: within a cell's diagonal everywhere, within a
    /// centimetre at the 95th percentile.
    #[test]
    fn matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // A wall, a box corner and scattered points.
        let mut seeds: Vec<[f64; 2]> = (0..60).map(|i| [0.8, -1.0 + 0.03 * i as f64]).collect();
        seeds.extend((0..20).map(|i| [-0.5 + 0.03 * i as f64, -0.9]));
        seeds.extend((0..30).map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)]));
        let mut f = NearestField::new();
        f.build([0.1, 0.0], 2.0, 0.05, seeds.iter().copied());
        // The random seeds left of x = −1.9 are outside the grid.
        assert!(f.seeds().len() < seeds.len() && f.seeds().len() > 90);
        let mut errs: Vec<f64> = (0..2000)
            .map(|_| {
                let q = [rng.random_range(-1.8..2.0), rng.random_range(-1.9..2.0)];
                let e = f.distance(q) - brute(f.seeds(), q);
                assert!(e >= -1e-12, "the field's seed is a real seed, never nearer");
                e
            })
            .collect();
        errs.sort_by(f64::total_cmp);
        let diag = 0.05 * std::f64::consts::SQRT_2;
        assert!(
            errs[errs.len() - 1] < diag,
            "max error {}",
            errs[errs.len() - 1]
        );
        assert!(
            errs[errs.len() * 95 / 100] < 0.01,
            "p95 {}",
            errs[errs.len() * 95 / 100]
        );
    }

    #[test]
    fn empty_and_garbage_give_infinity() {
        let mut f = NearestField::new();
        assert_eq!(f.distance([0.0, 0.0]), f64::INFINITY);
        f.build([0.0, 0.0], 1.0, 0.05, [[f64::NAN, 0.0], [5.0, 5.0]]);
        assert_eq!(f.distance([0.0, 0.0]), f64::INFINITY);
        f.build([0.0, 0.0], f64::NAN, 0.05, [[0.0, 0.0]]);
        assert_eq!(f.distance([0.0, 0.0]), f64::INFINITY);
        f.build([0.0, 0.0], 1.0, 0.05, [[0.5, 0.0]]);
        assert!((f.distance([0.0, 0.0]) - 0.5).abs() < 1e-12);
        assert_eq!(f.distance([f64::NAN, 0.0]), f64::INFINITY);
        // Outside the grid: the border's seed, at its true distance.
        assert!((f.distance([3.0, 0.0]) - 2.5).abs() < 1e-12);
        // A polyline: the distance to its segments, not its points.
        f.build([0.0, 0.0], 1.0, 0.05, [[-0.5, 0.0], [0.0, 0.0], [0.5, 0.0]]);
        assert!((f.polyline_distance([0.26, 0.1]) - 0.1).abs() < 1e-12);
        assert!((f.distance([0.26, 0.1]) - 0.24f64.hypot(0.1)).abs() < 1e-12);
        assert_eq!(f.polyline_distance([f64::NAN, 0.0]), f64::INFINITY);
    }
}
