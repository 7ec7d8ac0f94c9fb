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
    /// Per cell, its seed's x and y (`+∞` for [`NONE`], so that a distance
    /// to no seed is `+∞` without a test): the propagation reads a
    /// neighbour's seed without going through `seeds`.
    sx: Vec<f64>,
    sy: Vec<f64>,
    /// Per cell of the row being swept, whether the cell kept its own seed
    /// against the previous row's three (the tie rule of [`Self::sweep_row`]).
    own_won: Vec<bool>,
    /// The previous row of a sweep with a cell of no seed at each end.
    pad_k: Vec<u32>,
    pad_x: Vec<f64>,
    pad_y: Vec<f64>,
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
        self.sx.clear();
        self.sy.clear();
        self.sx.resize(n * n, f64::INFINITY);
        self.sy.resize(n * n, f64::INFINITY);
        self.own_won.clear();
        self.own_won.resize(n, false);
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
                self.sx[c] = s[0];
                self.sy[c] = s[1];
            }
        }
        if self.seeds.is_empty() {
            return;
        }
        // The two raster passes (module docs): upward, each row takes the
        // nearest of its own seed, its left neighbour's (just updated) and
        // the previous row's three below it, then its right neighbour's
        // back along the row; downward, the mirror image.
        for iy in 0..n {
            self.sweep_row(iy, iy.checked_sub(1), 1);
        }
        for iy in (0..n).rev() {
            self.sweep_row(iy, (iy + 1 < n).then_some(iy + 1), -1);
        }
    }

    /// One row of a raster pass, direction `s` (+1 upward, −1 downward):
    /// each cell takes, of its own seed and its neighbours' at `(−s, 0)`,
    /// then `(−s, ∓1)`, `(0, ∓1)`, `(+s, ∓1)` (the row `prev`), the first
    /// strictly nearest in that order; then, sweeping back, its
    /// neighbour's at `(+s, 0)` if strictly nearer. This is the plain
    /// neighbour-by-neighbour relaxation, bit for bit, in three loops: the
    /// previous row's three neighbours first (independent across the row),
    /// then the in-row neighbour in sweep order (the one dependency), which
    /// wins a tie exactly when the cell had not kept its own seed (it comes
    /// right after the cell's own seed in the order).
    fn sweep_row(&mut self, iy: usize, prev: Option<usize>, s: isize) {
        let n = self.n;
        let cy = self.cy[iy];
        let row = iy * n..(iy + 1) * n;
        // The previous row, padded with a cell of no seed at each end so
        // that every cell has its three neighbours there (a missing one is
        // +∞ away and never nearer).
        self.pad_k.clear();
        self.pad_x.clear();
        self.pad_y.clear();
        match prev {
            Some(py) => {
                let pr = py * n..(py + 1) * n;
                self.pad_k.push(NONE);
                self.pad_k.extend_from_slice(&self.nearest[pr.clone()]);
                self.pad_k.push(NONE);
                for (pad, src) in [(&mut self.pad_x, &self.sx), (&mut self.pad_y, &self.sy)] {
                    pad.push(f64::INFINITY);
                    pad.extend_from_slice(&src[pr.clone()]);
                    pad.push(f64::INFINITY);
                }
            }
            None => {
                self.pad_k.resize(n + 2, NONE);
                self.pad_x.resize(n + 2, f64::INFINITY);
                self.pad_y.resize(n + 2, f64::INFINITY);
            }
        }
        let (k, d2) = (&mut self.nearest[row.clone()], &mut self.d2[row.clone()]);
        let (sx, sy) = (&mut self.sx[row.clone()], &mut self.sy[row]);
        let (pk, px, py) = (&self.pad_k[..], &self.pad_x[..], &self.pad_y[..]);
        let (cxs, own_won) = (&self.cx[..n], &mut self.own_won[..n]);
        // The previous row's three neighbours, in order, without branches:
        // the nearest of the cell and them is a chain of selects.
        for ix in 0..n {
            let cx = cxs[ix];
            let (mut bk, mut bd, mut bx, mut by) = (k[ix], d2[ix], sx[ix], sy[ix]);
            let mut own = true;
            for dx in [-s, 0, s] {
                let j = (ix + 1).wrapping_add_signed(dx);
                let (x, y) = (px[j], py[j]);
                let d = (x - cx).powi(2) + (y - cy).powi(2);
                let nearer = d < bd;
                bk = if nearer { pk[j] } else { bk };
                bd = if nearer { d } else { bd };
                bx = if nearer { x } else { bx };
                by = if nearer { y } else { by };
                own &= !nearer;
            }
            (k[ix], d2[ix], sx[ix], sy[ix]) = (bk, bd, bx, by);
            own_won[ix] = own;
        }
        // The in-row neighbour behind, in sweep order (a tie goes to it
        // unless the cell kept its own seed), then the one ahead on the way
        // back (strictly nearer only). The neighbour's seed rides in
        // registers from one cell to the next.
        for (behind, tie_rule) in [(s > 0, true), (s < 0, false)] {
            let at = |t: usize| if behind { t } else { n - 1 - t };
            let first = at(0);
            let (mut nk, mut nx, mut ny) = (k[first], sx[first], sy[first]);
            for t in 1..n {
                let ix = at(t);
                let cx = cxs[ix];
                let d = (nx - cx).powi(2) + (ny - cy).powi(2);
                // `|` and `&`, not `||` and `&&`: no branch to mispredict.
                let take = (d < d2[ix]) | (tie_rule & (d == d2[ix]) & !own_won[ix] & d.is_finite());
                k[ix] = if take { nk } else { k[ix] };
                d2[ix] = if take { d } else { d2[ix] };
                sx[ix] = if take { nx } else { sx[ix] };
                sy[ix] = if take { ny } else { sy[ix] };
                (nk, nx, ny) = (k[ix], sx[ix], sy[ix]);
            }
        }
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

    /// The plain neighbour-by-neighbour relaxation the sweeps must equal:
    /// each cell in raster order against its neighbours one by one, in the
    /// module docs' order, strictly nearer wins.
    fn reference_nearest(f: &NearestField) -> Vec<u32> {
        let n = f.n as isize;
        let mut k: Vec<u32> = vec![NONE; f.nearest.len()];
        let mut d2 = vec![f64::INFINITY; f.nearest.len()];
        for (i, s) in f.seeds.iter().enumerate() {
            let c = f.cell_inside(*s).expect("kept seeds are inside");
            let d = f.d2_to_centre(c, *s);
            if k[c] == NONE || d < d2[c] {
                k[c] = i as u32;
                d2[c] = d;
            }
        }
        let mut relax = |ix: isize, iy: isize, offs: &[(isize, isize)]| {
            let c = (iy * n + ix) as usize;
            let (cx, cy) = (f.cx[ix as usize], f.cy[iy as usize]);
            for &(dx, dy) in offs {
                let (jx, jy) = (ix + dx, iy + dy);
                if jx < 0 || jy < 0 || jx >= n || jy >= n {
                    continue;
                }
                let j = k[(jy * n + jx) as usize];
                if j == NONE {
                    continue;
                }
                let s = f.seeds[j as usize];
                let d = (s[0] - cx).powi(2) + (s[1] - cy).powi(2);
                if d < d2[c] {
                    k[c] = j;
                    d2[c] = d;
                }
            }
        };
        let up = [(-1, 0), (-1, -1), (0, -1), (1, -1)];
        let down = [(1, 0), (1, 1), (0, 1), (-1, 1)];
        for iy in 0..n {
            (0..n).for_each(|ix| relax(ix, iy, &up));
            (0..n).rev().for_each(|ix| relax(ix, iy, &[(1, 0)]));
        }
        for iy in (0..n).rev() {
            (0..n).rev().for_each(|ix| relax(ix, iy, &down));
            (0..n).for_each(|ix| relax(ix, iy, &[(-1, 0)]));
        }
        k
    }

    /// The three-loop sweeps pick every cell's seed as the plain
    /// relaxation does, ties included: seeds on the grid's lattice (equal
    /// distances from many centres), a wall, scattered points, a lone one.
    #[test]
    fn the_sweeps_equal_the_plain_relaxation() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut f = NearestField::new();
        for case in 0..60 {
            let mut seeds: Vec<[f64; 2]> = Vec::new();
            match case % 4 {
                0 => seeds.extend((0..40).map(|_| {
                    [
                        0.05 * rng.random_range(-38..38) as f64,
                        0.05 * rng.random_range(-38..38) as f64,
                    ]
                })),
                1 => seeds.extend((0..60).map(|i| [0.8, -1.0 + 0.03 * i as f64])),
                2 => seeds.extend(
                    (0..rng.random_range(1..300))
                        .map(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)]),
                ),
                _ => seeds.push([rng.random_range(-1.9..1.9), rng.random_range(-1.9..1.9)]),
            }
            let centre = [0.025 * rng.random_range(-4..4) as f64, 0.0];
            f.build(centre, 2.0, 0.05, seeds.iter().copied());
            assert_eq!(f.nearest, reference_nearest(&f), "case {case}");
        }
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
