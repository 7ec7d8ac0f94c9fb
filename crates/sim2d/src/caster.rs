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
//!
//! A scan casts the whole fan at once ([`Caster::cast_fan`]): per scan, each
//! shape's numerators are computed once and the shape is culled to the
//! beams that can reach it (its angular silhouette, its distance); the
//! survivors are clipped [`LANES`] beams at a time in fixed-length blocks
//! that LLVM vectorises (compiled for AVX-512 and AVX2 too, chosen at run
//! time). Each beam goes through the same operations in the same order as
//! `Scene::cast` one ray at a time, so the fan gives the same bits; the
//! unit test below checks it on random scenes and fans.

// The lane kernels index several [f64; LANES] blocks by one lane index:
// the loops state the block's shape, and LLVM turns them into vector code.
#![allow(clippy::needless_range_loop)]

use multiversion::multiversion;

use crate::map::{Shape, is_convex, polygon_area, triangulate};

/// A convex cell: the intersection of half-planes `n · x ≤ d`, stored
/// flat as `[nx, ny, d]` in [`Scene::planes`].
#[derive(Debug, Clone, Copy)]
struct Cell {
    start: u32,
    len: u32,
    /// Its corners, `[vstart, vstart + vlen)` in [`Scene::verts`], for the
    /// fan's culling (the half-planes alone do not give them cheaply).
    vstart: u32,
    vlen: u32,
}

/// Flattened geometry of a group of shapes in one frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scene {
    planes: Vec<[f64; 3]>,
    cells: Vec<Cell>,
    /// The cells' corners.
    verts: Vec<[f64; 2]>,
    /// `[cx, cy, r²]`.
    circles: Vec<[f64; 3]>,
    /// The circles' radii (for the fan's culling), in [`Scene::circles`]' order.
    radii: Vec<f64>,
}

impl Scene {
    /// Adds an axis-aligned box `[xmin, ymin, xmax, ymax]`.
    pub(crate) fn add_box(&mut self, b: [f64; 4]) {
        let [x0, y0, x1, y1] = b;
        self.push_cell(
            &[
                [-1.0, 0.0, -x0],
                [1.0, 0.0, x1],
                [0.0, -1.0, -y0],
                [0.0, 1.0, y1],
            ],
            &[[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        );
    }

    /// Adds a map shape the way the world turns it into colliders: a box,
    /// a circle, a convex polygon, or the triangles of a non-convex one.
    pub(crate) fn add_shape(&mut self, shape: &Shape) {
        match shape {
            Shape::Box(b) => self.add_box(*b),
            Shape::Circle([cx, cy, r]) => {
                self.circles.push([*cx, *cy, r * r]);
                self.radii.push(*r);
            }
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
        self.push_cell(&planes, pts);
    }

    fn push_cell(&mut self, planes: &[[f64; 3]], verts: &[[f64; 2]]) {
        self.cells.push(Cell {
            start: self.planes.len() as u32,
            len: planes.len() as u32,
            vstart: self.verts.len() as u32,
            vlen: verts.len() as u32,
        });
        self.planes.extend_from_slice(planes);
        self.verts.extend_from_slice(verts);
    }

    /// Smallest time of impact in `[0, max_toi]` of the ray `o + t·d`
    /// (`d` unit) with any shape of the scene, if any. One ray at a time:
    /// the reference [`Scene::cast_fan`] is tested against, bit for bit.
    #[cfg(test)]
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
    /// unit `d`; `mover_poses[i]` is mover `i`'s body pose. One ray at a
    /// time: the reference [`Caster::cast_fan`] is tested against.
    #[cfg(test)]
    pub(crate) fn cast(
        &self,
        o: [f64; 2],
        d: [f64; 2],
        max_toi: f64,
        mover_poses: &[BodyPose],
    ) -> Option<f64> {
        let mut best = self.fixed.cast(o, d, max_toi);
        for (scene, p) in self.movers.iter().zip(mover_poses) {
            let (x, y, c, s) = (p.x, p.y, p.cos, p.sin);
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

/// A moving obstacle's body pose for a scan: position, heading and its
/// cosine and sine (as Rapier reports them, computed once per scan).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BodyPose {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) angle: f64,
    pub(crate) cos: f64,
    pub(crate) sin: f64,
}

/// Where the beams of a scan point: beam `i` is at world angle
/// `heading + angle_min + i · inc` (up to the rounding of its precomputed
/// direction, far inside the culling margins).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FanGeom {
    pub(crate) heading: f64,
    pub(crate) angle_min: f64,
    pub(crate) inc: f64,
    pub(crate) n: usize,
}

/// Angular margin (rad) added on both sides of a shape's silhouette before
/// it is turned into beam indices (one more beam is added on each side).
/// The silhouette's angles are exact to ~1e-12 rad for shapes farther than
/// [`NEAR`] from the sensor, so this is very conservative; culling only
/// ever saves work, never changes a beam.
const ANGLE_MARGIN: f64 = 1e-6;

/// A shape whose boundary is within this distance (m) of the ray origin
/// (or that contains it) is tested against every beam: its silhouette is
/// too wide, or too ill-conditioned, to cull by.
const NEAR: f64 = 1e-3;

/// Beams per block of the lane kernels: eight f64, one AVX-512 register
/// (two AVX2 ones, four SSE2 ones); LLVM turns the fixed-length loops over
/// a block into vector code.
const LANES: usize = 8;

/// The per-scan scratch of [`Caster::cast_fan`], kept by the world so a
/// scan allocates nothing. The per-beam arrays are padded to whole blocks
/// of [`LANES`] (the padding beams point along +x and are never read
/// back), so the kernels only ever see whole, aligned blocks.
#[derive(Debug, Clone, Default)]
pub(crate) struct Fan {
    /// World-frame unit direction of each beam, x and y.
    pub(crate) dx: Vec<f64>,
    pub(crate) dy: Vec<f64>,
    /// Each beam's time of impact so far (`max_toi` until something is hit).
    pub(crate) toi: Vec<f64>,
    /// 1 where the beam hit something, 0 elsewhere.
    pub(crate) hit: Vec<f64>,
    /// One cell's `d − n·o` per half-plane (constant over a scan).
    nums: Vec<f64>,
    /// Beam index ranges `[lo, hi)` a shape can be hit by.
    spans: Vec<(usize, usize)>,
}

impl Fan {
    /// Sizes the scratch for `n` beams (padded to whole blocks); the
    /// caller then fills `dx[..n]`, `dy[..n]`.
    pub(crate) fn resize(&mut self, n: usize) {
        let padded = n.div_ceil(LANES) * LANES;
        self.dx.resize(padded, 1.0);
        self.dy.resize(padded, 0.0);
        self.toi.resize(padded, 0.0);
        self.hit.resize(padded, 0.0);
    }
}

impl FanGeom {
    /// Pushes onto `out` the beam index ranges whose beams can point into
    /// the wedge of world angles `[a0, a0 + width]` (widened by the
    /// margins), ascending and disjoint. Anything it cannot bound (a
    /// degenerate fan, a fan wider than a turn, a non-finite angle, a
    /// wedge of π or more) gives every beam.
    fn wedge_spans(&self, a0: f64, width: f64, out: &mut Vec<(usize, usize)>) {
        use std::f64::consts::{PI, TAU};
        let n = self.n;
        let r0 = (a0 - self.heading - self.angle_min - ANGLE_MARGIN).rem_euclid(TAU);
        let w = width + 2.0 * ANGLE_MARGIN;
        let bounded = n >= 2
            && self.inc > 0.0
            && self.inc * n as f64 <= TAU + 1e-9
            && r0.is_finite()
            && w.is_finite()
            && width < PI;
        if !bounded {
            out.push((0, n));
            return;
        }
        // The wedge's start relative to the first beam, in [0, 2π); a fan
        // spans at most one turn, so the wedge one turn back and one
        // forward are the only other places it can meet beams.
        let mut done = 0usize;
        for k in [-1.0, 0.0, 1.0] {
            let s = r0 + k * TAU;
            let lo = (s / self.inc).floor() - 1.0;
            let hi = ((s + w) / self.inc).ceil() + 2.0;
            let (lo, hi) = (
                lo.clamp(0.0, n as f64) as usize,
                hi.clamp(0.0, n as f64) as usize,
            );
            let lo = lo.max(done);
            if lo < hi {
                out.push((lo, hi));
                done = hi;
            }
        }
    }
}

impl Scene {
    /// Casts every beam of `fan` from `o` against the scene, in the
    /// scene's frame: `rot = Some((cos θ, sin θ))` turns the world
    /// directions into a body frame at heading θ = `frame_angle` (a
    /// mover), `None` is the world frame. Each beam's `toi` and `hit` are
    /// updated exactly as `Scene::cast` would update its `best`, with the
    /// same operations in the same order per beam, so the results are the
    /// same bits; shapes a beam cannot reach are skipped for it (culled by
    /// their angular silhouette and distance from `o`).
    fn cast_fan(
        &self,
        o: [f64; 2],
        max_toi: f64,
        rot: Option<[f64; 2]>,
        frame_angle: f64,
        geom: &FanGeom,
        fan: &mut Fan,
    ) {
        scene_fan(self, o, max_toi, rot, frame_angle, geom, fan);
    }
}

/// [`Scene::cast_fan`]'s body, compiled for AVX-512 and for AVX2 besides
/// the baseline and chosen at run time by the CPU (`multiversion`): the
/// lane kernels inlined into it become 8- or 4-wide vector code. Rust never
/// fuses a multiply and an add on its own, so every target computes the
/// same bits.
#[multiversion(targets("x86_64+avx2+fma+avx512f+avx512vl+avx512dq", "x86_64+avx2+fma"))]
fn scene_fan(
    scene: &Scene,
    o: [f64; 2],
    max_toi: f64,
    rot: Option<[f64; 2]>,
    frame_angle: f64,
    geom: &FanGeom,
    fan: &mut Fan,
) {
    let this = scene;
    let Fan {
        dx,
        dy,
        toi,
        hit,
        nums,
        spans,
    } = fan;
    for cell in &this.cells {
        let planes = &this.planes[cell.start as usize..(cell.start + cell.len) as usize];
        let verts = &this.verts[cell.vstart as usize..(cell.vstart + cell.vlen) as usize];
        nums.clear();
        // How far outside the cell `o` is, at least (the largest
        // half-plane violation is a lower bound of the distance).
        let mut outside = f64::NEG_INFINITY;
        for &[nx, ny, dd] in planes {
            // The numerator of every beam's Cyrus–Beck parameter, as
            // `Scene::cast` computes it per ray.
            let num = dd - (nx * o[0] + ny * o[1]);
            nums.push(num);
            outside = outside.max(-num);
        }
        if outside > max_toi + NEAR {
            continue;
        }
        spans.clear();
        if outside <= NEAR || verts.is_empty() {
            spans.push((0, geom.n));
        } else {
            // The silhouette: the corners seen furthest clockwise and
            // counter-clockwise (the cell spans less than π from a
            // point outside it, so the cross product orders them).
            let u = |v: [f64; 2]| [v[0] - o[0], v[1] - o[1]];
            let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
            let (mut right, mut left) = (u(verts[0]), u(verts[0]));
            for &v in &verts[1..] {
                let w = u(v);
                if cross(right, w) < 0.0 {
                    right = w;
                }
                if cross(left, w) > 0.0 {
                    left = w;
                }
            }
            let a0 = right[1].atan2(right[0]);
            let width = (left[1].atan2(left[0]) - a0).rem_euclid(std::f64::consts::TAU);
            geom.wedge_spans(a0 + frame_angle, width, spans);
        }
        for &(a, b) in spans.iter() {
            let blocks = a / LANES..b.div_ceil(LANES);
            match rot {
                None => cell_blocks::<false>(planes, nums, [1.0, 0.0], blocks, dx, dy, toi, hit),
                Some(r) => cell_blocks::<true>(planes, nums, r, blocks, dx, dy, toi, hit),
            }
        }
    }
    for (&[cx, cy, r2], &r) in this.circles.iter().zip(&this.radii) {
        let (mx, my) = (o[0] - cx, o[1] - cy);
        let c = mx * mx + my * my - r2;
        let dist = mx.hypot(my);
        if dist - r > max_toi + NEAR {
            continue;
        }
        spans.clear();
        if dist - r <= NEAR {
            spans.push((0, geom.n));
        } else {
            let half = (r / dist).asin();
            let bearing = (-my).atan2(-mx);
            geom.wedge_spans(bearing - half + frame_angle, 2.0 * half, spans);
        }
        for &(a, b) in spans.iter() {
            let blocks = a / LANES..b.div_ceil(LANES);
            match rot {
                None => circle_blocks::<false>([mx, my, c], [1.0, 0.0], blocks, dx, dy, toi, hit),
                Some(r) => circle_blocks::<true>([mx, my, c], r, blocks, dx, dy, toi, hit),
            }
        }
    }
}

impl Caster {
    /// Casts the whole fan from `o` (world frame) with `fan.dx`, `fan.dy`
    /// filled with the beams' world directions: afterwards `fan.hit[i]`
    /// says whether beam `i` hit something within `max_toi` and
    /// `fan.toi[i]` is its time of impact, the same bits as
    /// `Caster::cast` for that beam.
    pub(crate) fn cast_fan(
        &self,
        o: [f64; 2],
        max_toi: f64,
        mover_poses: &[BodyPose],
        geom: &FanGeom,
        fan: &mut Fan,
    ) {
        fan.toi.fill(max_toi);
        fan.hit.fill(0.0);
        self.fixed.cast_fan(o, max_toi, None, 0.0, geom, fan);
        for (scene, p) in self.movers.iter().zip(mover_poses) {
            // The origin in the body frame, as `Caster::cast` moves it.
            let (px, py) = (o[0] - p.x, o[1] - p.y);
            let lo = [p.cos * px + p.sin * py, -p.sin * px + p.cos * py];
            scene.cast_fan(lo, max_toi, Some([p.cos, p.sin]), p.angle, geom, fan);
        }
    }
}

/// Block `k` (beams `k·LANES ..`) of a padded per-beam array.
#[inline(always)]
fn block(v: &[f64], k: usize) -> [f64; LANES] {
    v[k * LANES..(k + 1) * LANES]
        .try_into()
        .expect("arrays are padded to whole blocks")
}

/// One convex cell against the beam blocks `blocks`: `Scene::cast`'s
/// Cyrus–Beck clipping, [`LANES`] beams at a time, its branches turned
/// into selects (the parallel-and-outside case makes the entry time +∞,
/// which then fails the test as `ok = false` does). `ROT` turns each world
/// direction into the body frame by `(c, s)` first, as `Caster::cast` does.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // The cell, the rotation, the blocks and four per-beam arrays.
fn cell_blocks<const ROT: bool>(
    planes: &[[f64; 3]],
    nums: &[f64],
    [c, s]: [f64; 2],
    blocks: std::ops::Range<usize>,
    dx: &[f64],
    dy: &[f64],
    toi: &mut [f64],
    hit: &mut [f64],
) {
    for k in blocks {
        let (wx, wy) = (block(dx, k), block(dy, k));
        let (mut ux, mut uy) = (wx, wy);
        if ROT {
            for l in 0..LANES {
                ux[l] = c * wx[l] + s * wy[l];
                uy[l] = -s * wx[l] + c * wy[l];
            }
        }
        let best = block(toi, k);
        let mut t_in = [0.0f64; LANES];
        let mut t_out = best;
        for (&[nx, ny, _], &num) in planes.iter().zip(nums) {
            for l in 0..LANES {
                let denom = nx * ux[l] + ny * uy[l];
                let t = num / denom;
                // `max`/`min` as compares: no NaN reaches them (the
                // divisor is non-zero where they are taken); on a tie the
                // held value stays, the same value (the bit-for-bit test
                // covers the signed zeros of rays from a shape's corner).
                t_in[l] = if denom < 0.0 && t > t_in[l] {
                    t
                } else if denom == 0.0 && num < 0.0 {
                    f64::INFINITY
                } else {
                    t_in[l]
                };
                t_out[l] = if denom > 0.0 && t < t_out[l] {
                    t
                } else {
                    t_out[l]
                };
            }
        }
        let mut h = block(hit, k);
        let mut out = best;
        for l in 0..LANES {
            let accept = t_in[l] <= t_out[l];
            out[l] = if accept { t_in[l] } else { best[l] };
            h[l] = if accept { 1.0 } else { h[l] };
        }
        toi[k * LANES..(k + 1) * LANES].copy_from_slice(&out);
        hit[k * LANES..(k + 1) * LANES].copy_from_slice(&h);
    }
}

/// One circle (`[mx, my, c]`: the origin minus the centre, and
/// `|m|² − r²`, in the scene's frame) against the beam blocks `blocks`:
/// `Scene::cast`'s quadratic with its branches turned into selects.
#[inline(always)]
fn circle_blocks<const ROT: bool>(
    [mx, my, c]: [f64; 3],
    [rc, rs]: [f64; 2],
    blocks: std::ops::Range<usize>,
    dx: &[f64],
    dy: &[f64],
    toi: &mut [f64],
    hit: &mut [f64],
) {
    // Inside (or on) the disc: solid, time 0, for every beam.
    let inside = c <= 0.0;
    for k in blocks {
        let (wx, wy) = (block(dx, k), block(dy, k));
        let best = block(toi, k);
        let mut h = block(hit, k);
        let mut out = best;
        for l in 0..LANES {
            let (ux, uy) = if ROT {
                (rc * wx[l] + rs * wy[l], -rs * wx[l] + rc * wy[l])
            } else {
                (wx[l], wy[l])
            };
            let b = mx * ux + my * uy;
            let disc = b * b - c;
            let t = -b - disc.sqrt();
            let accept = inside || (b < 0.0 && disc >= 0.0 && t <= best[l]);
            out[l] = if inside {
                0.0
            } else if accept {
                t
            } else {
                best[l]
            };
            h[l] = if accept { 1.0 } else { h[l] };
        }
        toi[k * LANES..(k + 1) * LANES].copy_from_slice(&out);
        hit[k * LANES..(k + 1) * LANES].copy_from_slice(&h);
    }
}

#[cfg(test)]
mod tests {
    //! The fan against the per-ray caster, bit for bit: every range of
    //! every scan (noise on, so the draw order is checked too) and the
    //! closest point, on random scenes, poses and fans, with the ray
    //! origins also put on shape boundaries and inside shapes.

    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::sensor::{ScanResult, SensorConfig, beam_directions, cast_scan, cast_scan_fan};
    use crate::types::Pose2;

    fn random_shape(rng: &mut ChaCha8Rng, around: [f64; 2]) -> Shape {
        let (x, y) = (
            around[0] + rng.random_range(-3.0..3.0),
            around[1] + rng.random_range(-3.0..3.0),
        );
        let s = rng.random_range(0.05..1.5);
        match rng.random_range(0..5) {
            0 => Shape::Box([x, y, x + s, y + rng.random_range(0.05..2.0)]),
            1 => Shape::Circle([x, y, s]),
            2 => Shape::Polygon(vec![[x, y], [x + s, y], [x + 0.5 * s, y + s]]),
            3 => Shape::Polygon(vec![[x, y], [x, y + s], [x + s, y]]), // clockwise
            _ => Shape::Polygon(vec![
                [x, y],
                [x + s, y],
                [x + s, y + 0.3 * s],
                [x + 0.3 * s, y + 0.3 * s],
                [x + 0.3 * s, y + s],
                [x, y + s],
            ]),
        }
    }

    /// A ray origin: mostly free space, sometimes on a shape's corner or
    /// edge, or inside it.
    fn origin(rng: &mut ChaCha8Rng, shapes: &[Shape]) -> [f64; 2] {
        let free = [rng.random_range(-1.0..6.0), rng.random_range(-1.0..6.0)];
        match (rng.random_range(0..6), shapes.first()) {
            (0, Some(Shape::Box([x0, y0, x1, _]))) => [*x0, *y0 + 0.0 * x1],
            (1, Some(Shape::Box([x0, y0, x1, _]))) => [0.5 * (x0 + x1), *y0],
            (2, Some(Shape::Circle([cx, cy, r]))) => [cx + r, *cy],
            (3, Some(Shape::Circle([cx, cy, _]))) => [*cx, *cy],
            (4, Some(Shape::Polygon(p))) => p[0],
            _ => free,
        }
    }

    fn fans() -> Vec<SensorConfig> {
        let k = SensorConfig::kinect();
        vec![
            k,
            SensorConfig { noise: true, ..k },
            SensorConfig {
                range_min: 0.0,
                range_max: 6.0,
                ..SensorConfig::lidar360()
            },
            SensorConfig {
                range_min: 0.0,
                range_max: 6.0,
                noise: true,
                ..SensorConfig::lidar360()
            },
            SensorConfig { n_beams: 1, ..k },
            SensorConfig {
                n_beams: 3,
                fov: std::f64::consts::TAU,
                ..k
            },
            SensorConfig {
                n_beams: 13,
                fov: 3.0,
                range_max: 2.0,
                ..k
            },
            SensorConfig {
                n_beams: 100,
                fov: 9.0,
                ..k
            },
        ]
    }

    #[test]
    fn the_fan_gives_the_per_ray_scan_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(14);
        let mut fan = Fan::default();
        let (mut a, mut b) = (ScanResult::default(), ScanResult::default());
        let mut hits = 0usize;
        for case in 0..300 {
            let mut caster = Caster::default();
            let mut shapes = Vec::new();
            for _ in 0..rng.random_range(1..8) {
                let s = random_shape(&mut rng, [2.5, 2.5]);
                caster.fixed.add_shape(&s);
                shapes.push(s);
            }
            let mut poses = Vec::new();
            for _ in 0..rng.random_range(0..3) {
                let mut m = Scene::default();
                m.add_shape(&random_shape(&mut rng, [0.0, 0.0]));
                caster.movers.push(m);
                let angle: f64 = rng.random_range(-4.0..4.0);
                poses.push(BodyPose {
                    x: rng.random_range(0.0..5.0),
                    y: rng.random_range(0.0..5.0),
                    angle,
                    cos: angle.cos(),
                    sin: angle.sin(),
                });
            }
            for cfg in fans() {
                let dirs = beam_directions(&cfg);
                let o = origin(&mut rng, &shapes);
                let pose = Pose2 {
                    x: o[0],
                    y: o[1],
                    theta: rng.random_range(-3.2..3.2),
                };
                let seed = rng.random::<u64>();
                let (mut ra, mut rb) = (
                    ChaCha8Rng::seed_from_u64(seed),
                    ChaCha8Rng::seed_from_u64(seed),
                );
                let k = 1.5e-3;
                let na = cfg.noise.then_some((&mut ra, k));
                let nb = cfg.noise.then_some((&mut rb, k));
                cast_scan(
                    &cfg,
                    &dirs,
                    |o, d, max| caster.cast(o, d, max, &poses),
                    pose,
                    0.5,
                    na,
                    &mut a,
                );
                cast_scan_fan(
                    &cfg, &dirs, &caster, &poses, &mut fan, pose, 0.5, nb, &mut b,
                );
                assert_eq!(a.scan.ranges.len(), b.scan.ranges.len());
                for (i, (x, y)) in a.scan.ranges.iter().zip(&b.scan.ranges).enumerate() {
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "case {case}, {} beams, beam {i}: per ray {x}, fan {y}",
                        cfg.n_beams
                    );
                    hits += usize::from(x.is_finite());
                }
                assert_eq!(a.closest_point, b.closest_point, "case {case}");
                assert_eq!(a.scan, b.scan, "case {case}");
            }
        }
        // Most beams see something, so the comparison is not of misses.
        assert!(hits > 50_000, "only {hits} finite ranges compared");
    }

    #[test]
    fn culling_skips_what_no_beam_can_reach() {
        let geom = FanGeom {
            heading: 0.0,
            angle_min: -0.5,
            inc: 0.01,
            n: 101,
        };
        let mut spans = Vec::new();
        // A wedge straight ahead, 0.1 rad wide: about beams 45..55.
        geom.wedge_spans(-0.05, 0.1, &mut spans);
        assert_eq!(spans.len(), 1);
        let (lo, hi) = spans[0];
        assert!(lo <= 45 && hi >= 56 && hi - lo <= 16, "{spans:?}");
        // Behind the sensor: no beam.
        spans.clear();
        geom.wedge_spans(3.0, 0.2, &mut spans);
        assert!(spans.is_empty(), "{spans:?}");
        // A full ring whose wedge crosses the seam meets both ends.
        let ring = FanGeom {
            heading: 0.0,
            angle_min: -std::f64::consts::PI,
            inc: std::f64::consts::TAU / 360.0,
            n: 360,
        };
        spans.clear();
        ring.wedge_spans(3.1, 0.2, &mut spans);
        assert_eq!(spans.len(), 2, "{spans:?}");
        assert_eq!((spans[0].0, spans[1].1), (0, 360), "{spans:?}");
    }
}
