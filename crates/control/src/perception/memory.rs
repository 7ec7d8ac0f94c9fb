//! A short-term obstacle memory: scan returns kept in the odometry frame for
//! a bounded time, on a grid, and cleared where a later scan sees through
//! them.
//!
//! # What it holds
//! Every valid return of every processed scan is put into the cell of a
//! square grid (side [`MemoryConfig::cell`], 3 cm by default) in the
//! odometry frame. A cell holds one point: the latest return that fell in it,
//! with the stamp of its scan. The memory therefore grows with the area seen,
//! not with the number of scans, and is capped at
//! [`MemoryConfig::max_points`] (the oldest points go first).
//!
//! # How it forgets
//! - **By age**: a point older than [`MemoryConfig::retention`] (2.5 s by
//!   default) is dropped. Odometry drifts, and the world moves; 2.5 s at
//!   the TurtleBot's 0.7 m/s is 1.75 m of travel, enough to remember the
//!   wall the robot just turned away from while odometry drift over that
//!   time stays at the centimetre level.
//! - **By contradiction**: a remembered point that lies inside the current
//!   scan's cone is dropped when the beams through it (the nearest beam and
//!   its two neighbours) all see beyond it by more than the margin
//!   `m(r) = clear_margin + clear_margin_quad · r²` (r the point's range;
//!   4 cm + 3 σ of the Kinect's range noise σ = 1.5e-3 · r²: 5.8 cm at 2 m,
//!   11 cm at 4 m), or report no return (`+∞`) while the point is closer
//!   than `range_max − m(r)`. A point on the back of a receding obstacle
//!   therefore lingers until the surface behind it is `m(r)` farther. This is what keeps the
//!   memory right when a moving obstacle leaves: the beams now pass through
//!   where it was. A beam that is too close (`−∞`) or invalid (NaN) is no
//!   evidence of free space and clears nothing.

use std::collections::HashMap;

use crate::exact_math::floor_i64;
use std::hash::{BuildHasherDefault, Hasher};

use super::{Beam, ScanFrame};
use crate::error::{Result, non_negative, positive};

/// Parameters of the [`ObstacleMemory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryConfig {
    /// How long a point is kept after the scan that saw it (s), > 0.
    pub retention: f64,
    /// Side of the grid cells points are downsampled to (m), > 0.
    pub cell: f64,
    /// Most points kept, ≥ 1; the oldest go first beyond it.
    pub max_points: usize,
    /// Constant part of how much farther than a remembered point a beam
    /// must see to clear it (m), ≥ 0: above the cell size, so a wall does
    /// not clear itself.
    pub clear_margin: f64,
    /// Part of that margin per squared metre of the point's range (1/m),
    /// ≥ 0: three standard deviations of a range noise σ = k · r².
    pub clear_margin_quad: f64,
    /// Whether a `−∞` beam (something nearer than `range_min`) renews the
    /// points it passes within `range_min` of the sensor (off by default).
    /// The beam confirms something is there; without it, a wall the robot
    /// stopped at closer than `range_min` is forgotten after `retention`,
    /// though the robot is still in front of it.
    pub hold_too_close: bool,
    /// Radius (m) round the sensor within which a point that no beam of
    /// the current scan covers (outside its cone) is renewed with each scan
    /// (0 = off, the default), ≥ 0, if its cell held returns for
    /// `hold_min_seen_s` and in `hold_min_scans` scans (a static surface,
    /// not a mover's trail). The
    /// sensor cannot refresh or contradict
    /// a point beside the robot, so its age says nothing about it: without
    /// this, a robot that stands beside a box for `retention` forgets it
    /// and may turn into it. Forgotten instead once the robot has moved
    /// that far away, or the cone sweeps over it and sees through.
    pub hold_unseen_m: f64,
    /// How long (s) a point's cell must have held returns before it is held
    /// unseen, ≥ 0 (default 1): a static surface stays put in its cell
    /// for as long as it is in view, a moving obstacle's surface crosses a
    /// 3 cm cell in about 0.1 s at 0.3 m/s, so its trail is not held (it
    /// expires with `retention` as before).
    pub hold_min_seen_s: f64,
    /// How many scans must have seen a return in a point's cell before it
    /// is held unseen (default 15, half a second of the Kinect's 30 Hz).
    /// The time gate alone let a mover's returns through: a `moving_*`
    /// obstacle goes back and forth and comes back to its own cells, so
    /// the first and last sightings of a cell can be seconds apart after
    /// a few scans; held beside the robot, they kept a robot standing in
    /// the mover's way until it came back (demonstrator+safety,
    /// moving_obstacle, task1: 26 collided runs of 200 against 18 without
    /// the layer). A static surface in view is seen by every scan.
    pub hold_min_scans: u32,
}

impl Default for MemoryConfig {
    fn default() -> Self {
        Self {
            retention: 2.5,
            cell: 0.03,
            max_points: 8000,
            clear_margin: 0.04,
            clear_margin_quad: 3.0 * sim2d::sensor::KINECT_NOISE_COEFF,
            hold_too_close: false,
            hold_unseen_m: 0.0,
            hold_min_seen_s: 1.0,
            hold_min_scans: 15,
        }
    }
}

impl MemoryConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<()> {
        positive("MemoryConfig.retention", self.retention)?;
        positive("MemoryConfig.cell", self.cell)?;
        non_negative("MemoryConfig.clear_margin", self.clear_margin)?;
        non_negative("MemoryConfig.clear_margin_quad", self.clear_margin_quad)?;
        non_negative("MemoryConfig.hold_unseen_m", self.hold_unseen_m)?;
        non_negative("MemoryConfig.hold_min_seen_s", self.hold_min_seen_s)?;
        if self.max_points == 0 {
            return Err(crate::ControlError::InvalidArgument {
                name: "MemoryConfig.max_points",
                reason: "must be at least 1 (it bounds the memory's size)".into(),
            });
        }
        Ok(())
    }
}

/// One remembered return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryPoint {
    /// Position in the odometry frame (m).
    pub p: [f64; 2],
    /// Stamp until which it counts as fresh (s): the scan that saw it, or
    /// later where a hold renewed it ([`MemoryConfig::hold_too_close`],
    /// [`MemoryConfig::hold_unseen_m`]). Retention runs from it.
    pub t: f64,
    /// Stamp of the last scan that saw it (s): also renewed by a `−∞` beam
    /// over it (evidence that something is there now), but not by the hold
    /// of unseen points. Where a moving obstacle was when it left this
    /// return: the safety layer's trails are matched against it.
    pub seen: f64,
    /// Stamp of the first scan that saw a return in its cell, since the
    /// cell was last empty (s): `t − since` is how long the surface stayed
    /// put there.
    pub since: f64,
    /// How many scans saw a return in its cell since the cell was last
    /// empty (several returns of one scan count once).
    pub scans: u32,
}

type Cell = (i64, i64);

/// A multiply-rotate hasher for grid cells (the FxHash scheme): fixed keys,
/// so every run is identical, and a few times cheaper than the default
/// SipHash for the 640 look-ups of each scan. Cells are not chosen by an
/// adversary, so hash flooding is no concern.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, v: u64) {
        const K: u64 = 0x517c_c1b7_2722_0a95;
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(K);
    }

    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
}

/// The short-term obstacle memory (see the module docs).
#[derive(Debug, Clone)]
pub struct ObstacleMemory {
    config: MemoryConfig,
    points: Vec<MemoryPoint>,
    /// `cells[i]` is the grid cell of `points[i]`.
    cells: Vec<Cell>,
    /// Cell → index into `points`. A fixed-key hasher keeps every run
    /// identical (the default one is seeded per process).
    index: HashMap<Cell, usize, BuildHasherDefault<CellHasher>>,
    /// The cell of the last insert and its index: the beams of a scan hit
    /// a surface in order, a few dozen to a cell, so most inserts find
    /// their cell here without hashing. Cleared whenever indices move
    /// (a removal, a rebuild); an insert only appends or updates.
    last: Option<(Cell, usize)>,
}

impl ObstacleMemory {
    /// An empty memory; fails on an invalid `config`.
    pub fn new(config: MemoryConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            points: Vec::new(),
            cells: Vec::new(),
            index: HashMap::default(),
            last: None,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &MemoryConfig {
        &self.config
    }

    /// The remembered points, in a deterministic order.
    pub fn points(&self) -> &[MemoryPoint] {
        &self.points
    }

    /// Number of remembered points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether nothing is remembered.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.points.clear();
        self.cells.clear();
        self.index.clear();
        self.last = None;
    }

    fn cell_of(&self, p: [f64; 2]) -> Cell {
        // Saturating float → int casts: a point 1e18 m away cannot wrap onto
        // a near cell (and finite points never get here as NaN).
        (
            floor_i64(p[0] / self.config.cell),
            floor_i64(p[1] / self.config.cell),
        )
    }

    fn remove_at(&mut self, i: usize) {
        let cell = self.cells[i];
        self.last = None;
        self.index.remove(&cell);
        self.points.swap_remove(i);
        self.cells.swap_remove(i);
        if i < self.points.len() {
            self.index.insert(self.cells[i], i);
        }
    }

    /// Remembers the return `p` seen at `t`, replacing the cell's older point.
    pub(crate) fn insert(&mut self, p: [f64; 2], t: f64) {
        let cell = self.cell_of(p);
        let found = match self.last {
            Some((c, i)) if c == cell => Some(i),
            _ => self.index.get(&cell).copied(),
        };
        match found {
            Some(i) => {
                self.last = Some((cell, i));
                let old = self.points[i];
                // A later stamp is a new scan; the same stamp is another
                // beam of the scan that already counted.
                let scans = old.scans + u32::from(t > old.seen);
                self.points[i] = MemoryPoint {
                    p,
                    t,
                    seen: t,
                    since: old.since.min(t),
                    scans,
                };
            }
            None => {
                self.last = Some((cell, self.points.len()));
                self.index.insert(cell, self.points.len());
                self.points.push(MemoryPoint {
                    p,
                    t,
                    seen: t,
                    since: t,
                    scans: 1,
                });
                self.cells.push(cell);
            }
        }
    }

    /// Drops the points older than the retention time at `now`.
    pub(crate) fn expire(&mut self, now: f64) {
        let oldest = now - self.config.retention;
        let mut i = 0;
        while i < self.points.len() {
            if self.points[i].t < oldest {
                self.remove_at(i);
            } else {
                i += 1;
            }
        }
    }

    /// Drops the points that the scan `beams`, taken from `frame`, sees
    /// through (see the module docs).
    pub(crate) fn clear_seen_through(&mut self, frame: &ScanFrame, beams: &[Beam]) {
        let n = beams.len();
        if n == 0 {
            return;
        }
        let (m0, m2) = (self.config.clear_margin, self.config.clear_margin_quad);
        let (hs, hc) = frame.heading.sin_cos();
        let mut i = 0;
        while i < self.points.len() {
            let p = self.points[i].p;
            let (dx, dy) = (p[0] - frame.origin[0], p[1] - frame.origin[1]);
            // In the sensor frame.
            let (x, y) = (hc * dx + hs * dy, -hs * dx + hc * dy);
            let seen_through = frame.beam_of(x, y).is_some_and(|k| {
                // Plain sqrt: hypot's overflow care costs time and a
                // scan's points are metres away.
                let r = (x * x + y * y).sqrt();
                let margin = m0 + m2 * r * r;
                let neighbours = [k.wrapping_sub(1), k, k + 1];
                neighbours.iter().all(|&j| {
                    let j = if frame.full_ring {
                        j.wrapping_add(n) % n
                    } else if j >= n {
                        // Past an edge of the cone: the nearest beam
                        // alone decides.
                        k
                    } else {
                        j
                    };
                    match beams[j] {
                        Beam::Return(rb) => rb > r + margin,
                        Beam::NoReturn => r < frame.range_max - margin,
                        Beam::TooClose | Beam::Invalid => false,
                    }
                })
            });
            if seen_through {
                self.remove_at(i);
            } else {
                i += 1;
            }
        }
    }

    /// Renews (stamps `now`) every point within `range_min` of the sensor
    /// whose nearest beam of `frame` is `−∞` ([`MemoryConfig::hold_too_close`]).
    pub(crate) fn hold_too_close(
        &mut self,
        frame: &ScanFrame,
        beams: &[Beam],
        range_min: f64,
        now: f64,
    ) {
        let (hs, hc) = frame.heading.sin_cos();
        let r2 = range_min * range_min;
        for m in &mut self.points {
            let (dx, dy) = (m.p[0] - frame.origin[0], m.p[1] - frame.origin[1]);
            if dx * dx + dy * dy > r2 {
                continue;
            }
            let (x, y) = (hc * dx + hs * dy, -hs * dx + hc * dy);
            if frame
                .beam_of(x, y)
                .is_some_and(|k| beams.get(k) == Some(&Beam::TooClose))
            {
                // A `−∞` beam over it is evidence that something is there
                // now: it counts as seen, not only as kept.
                m.t = m.t.max(now);
                m.seen = m.seen.max(now);
            }
        }
    }

    /// Renews the points within `hold_unseen_m` of the sensor that no beam
    /// of `frame` covers and whose cell held returns for at least
    /// `hold_min_seen_s`, in at least `hold_min_scans` scans (see
    /// [`MemoryConfig::hold_unseen_m`]).
    pub(crate) fn hold_unseen(&mut self, frame: &ScanFrame, now: f64) {
        let r = self.config.hold_unseen_m;
        if r <= 0.0 {
            return;
        }
        let (min_seen, min_scans) = (self.config.hold_min_seen_s, self.config.hold_min_scans);
        let (hs, hc) = frame.heading.sin_cos();
        for m in &mut self.points {
            let (dx, dy) = (m.p[0] - frame.origin[0], m.p[1] - frame.origin[1]);
            if dx * dx + dy * dy > r * r || m.t - m.since < min_seen || m.scans < min_scans {
                continue;
            }
            let (x, y) = (hc * dx + hs * dy, -hs * dx + hc * dy);
            if frame.beam_of(x, y).is_none() {
                m.t = m.t.max(now);
            }
        }
    }

    /// Drops the oldest points beyond `max_points`.
    pub(crate) fn enforce_capacity(&mut self) {
        let max = self.config.max_points;
        if self.points.len() <= max {
            return;
        }
        // Oldest first; ties broken by cell so the order never depends on
        // the hash map.
        let mut order: Vec<usize> = (0..self.points.len()).collect();
        order.sort_by(|&a, &b| {
            self.points[a]
                .t
                .total_cmp(&self.points[b].t)
                .then(self.cells[a].cmp(&self.cells[b]))
        });
        let keep = &order[order.len() - max..];
        let mut kept_idx = keep.to_vec();
        kept_idx.sort_unstable();
        let points: Vec<MemoryPoint> = kept_idx.iter().map(|&i| self.points[i]).collect();
        let cells: Vec<Cell> = kept_idx.iter().map(|&i| self.cells[i]).collect();
        self.points = points;
        self.cells = cells;
        self.last = None;
        self.index.clear();
        for (i, c) in self.cells.iter().enumerate() {
            self.index.insert(*c, i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> ScanFrame {
        ScanFrame::new([0.0, 0.0], 0.0, -0.5, 1.0 / 100.0, 101, 4.0)
    }

    /// A cell seen in a few scans on two passes 1.2 s apart (a mover that
    /// went back and forth) is not held beside the robot, though its first
    /// and last sightings pass the time gate; one seen by every scan for
    /// the same time is. The beams of one scan count once.
    #[test]
    fn only_a_surface_seen_scan_after_scan_is_held_unseen() {
        let config = MemoryConfig {
            hold_unseen_m: 0.6,
            ..MemoryConfig::default()
        };
        // The sensor faces away (heading π): no beam covers the point.
        let behind = ScanFrame::new([0.0, 0.0], std::f64::consts::PI, -0.5, 0.01, 101, 4.0);
        let held_after = |stamps: &[f64]| {
            let mut m = ObstacleMemory::new(config).unwrap();
            for &t in stamps {
                m.insert([0.3, 0.0], t);
                m.insert([0.301, 0.0], t);
            }
            let last = *stamps.last().unwrap();
            let scans = m.points()[0].scans;
            m.hold_unseen(&behind, last + 3.0);
            m.expire(last + 3.0);
            (scans, m.len() == 1)
        };
        let two_passes = [0.0, 0.033, 1.2, 1.233];
        assert_eq!(held_after(&two_passes), (4, false));
        let every_scan: Vec<f64> = (0..=37).map(|k| k as f64 / 30.0).collect();
        assert_eq!(held_after(&every_scan), (38, true));
    }

    #[test]
    fn one_point_per_cell_and_expiry() {
        let mut m = ObstacleMemory::new(MemoryConfig::default()).unwrap();
        m.insert([1.001, 1.001], 0.0);
        m.insert([1.002, 1.002], 0.1);
        m.insert([2.0, 1.0], 1.0);
        assert_eq!(m.len(), 2);
        m.expire(2.65);
        assert_eq!(
            m.points(),
            &[MemoryPoint {
                p: [2.0, 1.0],
                t: 1.0,
                seen: 1.0,
                since: 1.0,
                scans: 1
            }]
        );
    }

    #[test]
    fn cleared_only_when_seen_through() {
        let mut m = ObstacleMemory::new(MemoryConfig::default()).unwrap();
        // Straight ahead at 2 m (beam 50) and at 3 m off to the side, out of
        // the cone.
        m.insert([2.0, 0.0], 0.0);
        m.insert([0.0, 3.0], 0.0);
        let mut beams = vec![Beam::Return(2.02); 101];
        m.clear_seen_through(&frame(), &beams);
        assert_eq!(m.len(), 2, "a return at the point's range keeps it");
        beams[50] = Beam::TooClose;
        beams[49] = Beam::NoReturn;
        beams[51] = Beam::NoReturn;
        m.clear_seen_through(&frame(), &beams);
        assert_eq!(m.len(), 2, "a too-close beam is no evidence of free space");
        beams[50] = Beam::Invalid;
        m.clear_seen_through(&frame(), &beams);
        assert_eq!(m.len(), 2, "an invalid beam is no evidence of free space");
        beams[50] = Beam::Return(3.5);
        m.clear_seen_through(&frame(), &beams);
        assert_eq!(
            m.points(),
            &[MemoryPoint {
                p: [0.0, 3.0],
                t: 0.0,
                seen: 0.0,
                since: 0.0,
                scans: 1
            }]
        );
    }

    #[test]
    fn capacity_drops_oldest() {
        let cfg = MemoryConfig {
            max_points: 2,
            ..MemoryConfig::default()
        };
        let mut m = ObstacleMemory::new(cfg).unwrap();
        m.insert([0.0, 0.0], 0.0);
        m.insert([1.0, 0.0], 0.2);
        m.insert([2.0, 0.0], 0.1);
        m.enforce_capacity();
        let mut ts: Vec<f64> = m.points().iter().map(|p| p.t).collect();
        ts.sort_by(f64::total_cmp);
        assert_eq!(ts, vec![0.1, 0.2]);
        // The index still finds every kept cell.
        m.insert([1.001, 0.001], 0.3);
        assert_eq!(m.len(), 2);
    }

    #[test]
    fn bad_config_is_named() {
        let e = ObstacleMemory::new(MemoryConfig {
            cell: f64::NAN,
            ..MemoryConfig::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("MemoryConfig.cell"), "{e}");
    }
}
