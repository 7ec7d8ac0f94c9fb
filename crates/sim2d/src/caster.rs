//! The fast ray caster behind the depth sensor: the map's geometry flattened
//! once into convex cells (half-plane lists) and circles, and a ray cast
//! against them analytically.
//!
//! Why: a Kinect scan is 640 rays. Through Rapier's query pipeline each ray
//! walks the broad-phase BVH and dispatches per shape (boxes by slab test,
//! circles by the quadratic, polygons and triangles by GJK ray casting),
//! about 1 µs per ray on the maps here. The maps have a handful of shapes, so
//! testing every shape with a closed formula over flat arrays is cheaper
//! than any tree, and the loops have no branches the compiler cannot turn
//! into selects.
//!
//! Semantics are those of parry's solid ray cast (`cast_ray(.., solid =
//! true)`): the smallest time of impact `t ∈ [0, max_toi]` along a unit
//! direction, `0` when the origin is inside a shape, none when nothing is
//! hit. Static shapes are cached once per world in world coordinates;
//! moving obstacles are cached in their body frame and cast with the ray
//! moved into that frame from the body's current Rapier pose (Rapier still
//! owns their motion). The equivalence test against parry on random maps
//! and rays is `tests/it/caster.rs`.

use crate::map::{Shape, is_convex, polygon_area, triangulate};

/// A convex cell: the intersection of half-planes `n · x ≤ d`, stored
/// flat as `[nx, ny, d]` in [`Scene::planes`].
#[derive(Debug, Clone, Copy)]
struct Cell {
    start: u32,
    len: u32,
}

/// Flattened geometry of a group of shapes in one frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scene {
    planes: Vec<[f64; 3]>,
    cells: Vec<Cell>,
    /// `[cx, cy, r²]`.
    circles: Vec<[f64; 3]>,
}

impl Scene {
    /// Adds an axis-aligned box `[xmin, ymin, xmax, ymax]`.
    pub(crate) fn add_box(&mut self, b: [f64; 4]) {
        let [x0, y0, x1, y1] = b;
        self.push_cell(&[
            [-1.0, 0.0, -x0],
            [1.0, 0.0, x1],
            [0.0, -1.0, -y0],
            [0.0, 1.0, y1],
        ]);
    }

    /// Adds a map shape the way the world turns it into colliders: a box,
    /// a circle, a convex polygon, or the triangles of a non-convex one.
    pub(crate) fn add_shape(&mut self, shape: &Shape) {
        match shape {
            Shape::Box(b) => self.add_box(*b),
            Shape::Circle([cx, cy, r]) => self.circles.push([*cx, *cy, r * r]),
            Shape::Polygon(pts) if is_convex(pts) => self.add_convex(pts),
            Shape::Polygon(pts) => {
                for tri in triangulate(pts).unwrap_or_default() {
                    self.add_convex(&tri);
                }
            }
        }
    }

    /// Adds a convex polygon (either orientation) as the half-planes of its
    /// edges; degenerate (zero-length) edges are skipped.
    fn add_convex(&mut self, pts: &[[f64; 2]]) {
        let ccw = polygon_area(pts) >= 0.0;
        let n = pts.len();
        let mut planes = Vec::with_capacity(n);
        for i in 0..n {
            let (a, b) = if ccw {
                (pts[i], pts[(i + 1) % n])
            } else {
                (pts[(i + 1) % n], pts[i])
            };
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = ex.hypot(ey);
            if len == 0.0 {
                continue;
            }
            // Outward normal of a counter-clockwise edge: (ey, -ex).
            let (nx, ny) = (ey / len, -ex / len);
            planes.push([nx, ny, nx * a[0] + ny * a[1]]);
        }
        self.push_cell(&planes);
    }

    fn push_cell(&mut self, planes: &[[f64; 3]]) {
        self.cells.push(Cell {
            start: self.planes.len() as u32,
            len: planes.len() as u32,
        });
        self.planes.extend_from_slice(planes);
    }

    /// Smallest time of impact in `[0, max_toi]` of the ray `o + t·d`
    /// (`d` unit) with any shape of the scene, if any.
    #[inline]
    pub(crate) fn cast(&self, o: [f64; 2], d: [f64; 2], max_toi: f64) -> Option<f64> {
        let mut best = max_toi;
        let mut hit = false;
        for cell in &self.cells {
            let planes = &self.planes[cell.start as usize..(cell.start + cell.len) as usize];
            // Cyrus–Beck clipping of the ray against the half-planes.
            let mut t_in = 0.0f64;
            let mut t_out = best;
            let mut ok = true;
            for &[nx, ny, dd] in planes {
                let denom = nx * d[0] + ny * d[1];
                let num = dd - (nx * o[0] + ny * o[1]);
                if denom == 0.0 {
                    // Parallel: inside the slab or not at all.
                    ok &= num >= 0.0;
                } else {
                    let t = num / denom;
                    if denom < 0.0 {
                        t_in = t_in.max(t);
                    } else {
                        t_out = t_out.min(t);
                    }
                }
            }
            if ok && t_in <= t_out {
                best = t_in;
                hit = true;
            }
        }
        for &[cx, cy, r2] in &self.circles {
            let (mx, my) = (o[0] - cx, o[1] - cy);
            let b = mx * d[0] + my * d[1];
            let c = mx * mx + my * my - r2;
            if c <= 0.0 {
                // Origin inside (or on) the disc: solid, time 0.
                best = 0.0;
                hit = true;
                continue;
            }
            if b >= 0.0 {
                continue;
            }
            let disc = b * b - c;
            if disc < 0.0 {
                continue;
            }
            let t = -b - disc.sqrt();
            if t <= best {
                best = t;
                hit = true;
            }
        }
        hit.then_some(best)
    }
}

/// The whole scene seen by the sensor: static shapes in world coordinates
/// and each moving obstacle's shape in its body frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct Caster {
    pub(crate) fixed: Scene,
    pub(crate) movers: Vec<Scene>,
}

impl Caster {
    /// Smallest time of impact within `max_toi` of the ray from `o` along
    /// unit `d`; `mover_poses[i]` is `(x, y, cos θ, sin θ)` of mover `i`'s body.
    #[inline]
    pub(crate) fn cast(
        &self,
        o: [f64; 2],
        d: [f64; 2],
        max_toi: f64,
        mover_poses: &[[f64; 4]],
    ) -> Option<f64> {
        let mut best = self.fixed.cast(o, d, max_toi);
        for (scene, &[x, y, c, s]) in self.movers.iter().zip(mover_poses) {
            // The ray in the body frame: rotate by -θ about the body origin.
            let (px, py) = (o[0] - x, o[1] - y);
            let lo = [c * px + s * py, -s * px + c * py];
            let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1]];
            if let Some(t) = scene.cast(lo, ld, best.unwrap_or(max_toi)) {
                best = Some(t);
            }
        }
        best
    }
}
