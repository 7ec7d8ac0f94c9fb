//! The command filter of the safety layer: the math of [`super`]'s module
//! docs, on a [`Scene`] already in the robot's frame. Pure and allocation
//! free per call (the scene's buffers are reused), so it can be tested and
//! benchmarked apart from the perception that fills the scene.

use std::f64::consts::{FRAC_PI_2, TAU};

use sim2d::Twist;

use super::response::Response;

/// Below this curvature (1/m) an arc is taken as straight: over the 2 m of a
/// horizon the two differ by at most `s²κ/2` = 0.2 mm.
const KAPPA_STRAIGHT: f64 = 1e-4;

/// A moving obstacle as the filter sees it: a disc moving at constant velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mover {
    /// Centre at the view's time (m, robot frame: x ahead, y left).
    pub p: [f64; 2],
    /// Velocity (m/s, robot frame).
    pub v: [f64; 2],
    /// Radius of the disc that covers it (m).
    pub radius: f64,
    /// Standard deviation of its speed (m/s): the predicted position's
    /// uncertainty grows by this per second.
    pub speed_sigma: f64,
}

/// What the filter checks a command against, in the robot's frame at the
/// view's time (origin at the robot's centre, x along its heading).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// Static obstacle points (remembered returns) (m).
    pub points: Vec<[f64; 2]>,
    /// Moving obstacles.
    pub movers: Vec<Mover>,
}

impl Scene {
    /// Empties the scene, keeping its buffers.
    pub fn clear(&mut self) {
        self.points.clear();
        self.movers.clear();
    }
}

/// The robot's limits and the filter's parameters for one call of
/// [`choose`] (see [`super::SafetyConfig`] for what each means).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Robot radius (m).
    pub radius: f64,
    /// Maximum |v| (m/s).
    pub max_v: f64,
    /// Maximum |ω| (rad/s).
    pub max_omega: f64,
    /// Maximum |dv/dt| (m/s²).
    pub max_accel: f64,
    /// Maximum |dω/dt| (rad/s²).
    pub max_alpha: f64,
    /// Control period (s).
    pub dt: f64,
    /// Clearance kept from static points beyond the radius (m).
    pub static_margin: f64,
    /// Clearance kept from movers beyond both radii (m).
    pub moving_margin: f64,
    /// Standard deviations of a mover's predicted position kept clear.
    pub track_sigmas: f64,
    /// Prediction horizon (s).
    pub horizon: f64,
    /// How much closer than now a point already inside the margin may get (m).
    pub inside_tolerance: f64,
    /// Whether the filter may pick a reverse command itself.
    pub allow_reverse: bool,
    /// Samples of v across the dynamic window.
    pub v_samples: usize,
    /// Samples of ω across the dynamic window.
    pub omega_samples: usize,
    /// Bisection steps from the best sample towards the wrapped command.
    pub refine_steps: u32,
    /// The base's estimated response to commands (the twist it realises
    /// per commanded twist), when it is confidently not nominal; `None`
    /// predicts the commanded twist itself.
    pub response: Option<Response>,
}

/// The filter's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The command to issue.
    pub cmd: Twist,
    /// Whether it differs from the wrapped command.
    pub intervened: bool,
    /// Whether a command with no predicted violation over the horizon was
    /// found (`false`: the least bad one, the latest violation, was taken).
    pub admissible: bool,
}

/// The dynamic window: what the rate limiter lets the robot reach within one
/// control period from `current`, within the speed limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// `[lo, hi]` of v (m/s).
    pub v: [f64; 2],
    /// `[lo, hi]` of ω (rad/s).
    pub omega: [f64; 2],
}

impl Window {
    /// The window from `current` under `lim`; with `allow_reverse` off,
    /// v ≥ 0 where the window reaches it.
    pub fn new(current: Twist, lim: &Limits) -> Self {
        let (dv, dw) = (lim.max_accel * lim.dt, lim.max_alpha * lim.dt);
        let floor = if lim.allow_reverse { -lim.max_v } else { 0.0 };
        let v_hi = (current.v + dv).min(lim.max_v);
        let v_lo = (current.v - dv).max(floor).min(v_hi);
        let w = [
            (current.omega - dw).max(-lim.max_omega),
            (current.omega + dw).min(lim.max_omega),
        ];
        // A current speed outside the limits (a reset mid-motion) leaves an
        // empty range: take the reachable point nearest to the limits.
        let omega = if w[0] <= w[1] { w } else { [w[1], w[1]] };
        Self {
            v: [v_lo, v_hi],
            omega,
        }
    }

    /// What the rate limiter makes of `cmd` after one period: `cmd` clamped
    /// into the window (the limiter clamps each axis on its own).
    pub fn clamp(&self, cmd: Twist) -> Twist {
        Twist {
            v: cmd.v.clamp(self.v[0], self.v[1]),
            omega: cmd.omega.clamp(self.omega[0], self.omega[1]),
        }
    }
}

/// Where the robot's centre is after arc length `s` along the arc of
/// curvature `kappa` from the origin, heading +x.
pub fn arc_point(kappa: f64, s: f64) -> [f64; 2] {
    if kappa.abs() < KAPPA_STRAIGHT {
        return [s, 0.0];
    }
    let a = kappa * s;
    // 1 − cos a = 2 sin²(a/2): no cancellation at small a.
    let h = (0.5 * a).sin();
    [a.sin() / kappa, 2.0 * h * h / kappa]
}

/// The arc length at which the robot's centre, moving forward from the
/// origin along the arc of curvature `kappa`, first comes within `d` of `p`
/// (`+∞` if it never does). The origin must be farther than `d` from `p`.
///
/// The centre runs round the circle of radius R = 1/|κ| about
/// C = (0, 1/κ); at travel angle φ = s/R its distance to p satisfies
/// `|x − p|² = ρ² + R² − 2ρR·cos(φ − Δ)` with ρ = |p − C| and Δ the travel
/// angle at which the centre is nearest to p. It is within `d` for
/// `|φ − Δ| ≤ w = acos((ρ² + R² − d²) / 2ρR)`: the first entry is at
/// φ = Δ − w.
pub fn first_hit(kappa: f64, p: [f64; 2], d: f64) -> f64 {
    if kappa.abs() < KAPPA_STRAIGHT {
        let dy2 = d * d - p[1] * p[1];
        if dy2 <= 0.0 {
            return f64::INFINITY;
        }
        let s = p[0] - dy2.sqrt();
        return if s >= 0.0 {
            s
        } else if p[0] + dy2.sqrt() > 0.0 {
            // Already within d (rounding at the start): hit now.
            0.0
        } else {
            f64::INFINITY
        };
    }
    let r = 1.0 / kappa.abs();
    let q = [p[0], p[1] - 1.0 / kappa];
    let rho = q[0].hypot(q[1]);
    if rho <= 1e-12 {
        // p at the circle's centre: the distance is R all the way round.
        return if r <= d { 0.0 } else { f64::INFINITY };
    }
    let c = (rho * rho + r * r - d * d) / (2.0 * rho * r);
    if c >= 1.0 {
        return f64::INFINITY;
    }
    let w = c.max(-1.0).acos();
    let sign = kappa.signum();
    // The centre starts at angle −sign·π/2 round C and turns with sign.
    let gamma = q[1].atan2(q[0]);
    let delta = crate::exact_math::rem_euclid_tau(sign * (gamma + sign * FRAC_PI_2));
    if delta + w >= TAU {
        // The start lies inside the hit interval (rounding): hit now.
        return 0.0;
    }
    (delta - w).max(0.0) * r
}

/// Margin (m) of [`ArcBand::misses`]: far above the rounding of
/// [`first_hit`] (about 1e-8 rad of `acos` near a tangent, times R ≤ 1e4 m:
/// 0.1 mm), so that a point it skips would have had a computed first hit
/// beyond the band's length too.
const BAND_MARGIN: f64 = 0.01;

/// The region swept by the first `len` metres of an arc from the origin, as
/// the chord to the arc's end dilated by the sagitta: a cheap test, before
/// [`first_hit`]'s `acos` and `atan2`, that a point cannot be met within
/// `len`.
///
/// Why it is exact: for an arc of at most half a turn every point of it
/// projects onto the chord segment within the sagitta `h = 2R sin²(φ/4)`
/// (φ = |κ|·len), so a point farther than `d + h + BAND_MARGIN` from the
/// chord is farther than `d + BAND_MARGIN` from the arc, and its first hit
/// (true or as computed) lies beyond `len + BAND_MARGIN − 0.1 mm`. With
/// `len` the candidate's reach under its continuations
/// ([`Profile::reach`]), a hit beyond it gives no violation within the
/// horizon (`time_at` is then `+∞` or past the horizon), as a skipped point
/// gives none: the first violation time, and so the filter's decision, is
/// the same bit for bit. Longer arcs (more than half a turn) skip nothing.
#[derive(Debug, Clone, Copy)]
struct ArcBand {
    /// End of the chord (the arc's point at `len`).
    end: [f64; 2],
    /// `1/|end|²`, 0 for a zero chord.
    inv_len2: f64,
    /// Sagitta plus [`BAND_MARGIN`] (m); `+∞` when nothing may be skipped.
    pad: f64,
}

impl ArcBand {
    fn new(kappa: f64, len: f64) -> Self {
        let nothing = Self {
            end: [0.0, 0.0],
            inv_len2: 0.0,
            pad: f64::INFINITY,
        };
        if !(len.is_finite() && len >= 0.0 && kappa.is_finite()) {
            return nothing;
        }
        // The same straight/curved split as `first_hit` and `arc_point`.
        let sagitta = if kappa.abs() < KAPPA_STRAIGHT {
            0.0
        } else {
            let phi = kappa.abs() * len;
            if phi > std::f64::consts::PI {
                return nothing;
            }
            let h = (0.25 * phi).sin();
            2.0 * h * h / kappa.abs()
        };
        let end = arc_point(kappa, len);
        let len2 = end[0] * end[0] + end[1] * end[1];
        Self {
            end,
            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
            pad: sagitta + BAND_MARGIN,
        }
    }

    /// Whether `q` is certainly farther than `d` from the arc's first `len`
    /// metres, by [`BAND_MARGIN`] at least.
    #[inline]
    fn misses(&self, q: [f64; 2], d: f64) -> bool {
        let t = ((q[0] * self.end[0] + q[1] * self.end[1]) * self.inv_len2).clamp(0.0, 1.0);
        let (dx, dy) = (q[0] - t * self.end[0], q[1] - t * self.end[1]);
        let r = d + self.pad;
        // NaN or an infinite pad compare false: nothing skipped.
        dx * dx + dy * dy > r * r
    }
}

/// The speed profile after the first control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Continuation {
    /// Braking along the same arc to a stop, then standing.
    Brake,
    /// Holding the command to the horizon.
    Keep,
}

/// One candidate's arc and speed profile (in the travel frame: mirrored in
/// x for a reverse command, so that travel is always forward).
#[derive(Debug, Clone, Copy)]
struct Profile {
    /// Speed (m/s), ≥ 0.
    s: f64,
    /// Curvature of the travel (1/m).
    kappa: f64,
    /// −1 for reverse (mirror x), else 1.
    mirror: f64,
    /// Braking deceleration along the arc (m/s²).
    b: f64,
    dt: f64,
}

impl Profile {
    fn new(u: Twist, lim: &Limits) -> Self {
        match lim.response {
            None => Self::nominal(u, lim),
            Some(r) => Self::with_response(u, &r, lim),
        }
    }

    /// The travel of `u` under a non-nominal response: the base realises
    /// `M·u` ([`super::response`]). Braking scales the command along its
    /// ray, u(t) = σ(t)·u with σ falling from 1 to 0 in
    /// `T_b = max(|v|/a, |ω|/α)` (each axis within its limit), so the
    /// realised twist σ(t)·M·u keeps its curvature and its speed falls at
    /// `|(M·u).v| / T_b`.
    fn with_response(u: Twist, r: &Response, lim: &Limits) -> Self {
        let m = r.motion(u);
        let s = m.v.abs();
        let mirror = if m.v < 0.0 { -1.0 } else { 1.0 };
        let omega = mirror * m.omega;
        let kappa = if s > 0.0 { omega / s } else { 0.0 };
        let t_brake = (u.v.abs() / lim.max_accel).max(u.omega.abs() / lim.max_alpha);
        let b = if t_brake > 0.0 {
            s / t_brake
        } else {
            lim.max_accel
        };
        Self {
            s,
            kappa,
            mirror,
            b: if b > 0.0 { b } else { lim.max_accel },
            dt: lim.dt,
        }
    }

    /// The travel of `u` with nominal kinematics (the command is the motion).
    fn nominal(u: Twist, lim: &Limits) -> Self {
        let s = u.v.abs();
        let mirror = if u.v < 0.0 { -1.0 } else { 1.0 };
        // Mirroring x turns reverse into forward travel with ω negated.
        let omega = mirror * u.omega;
        let kappa = if s > 0.0 { omega / s } else { 0.0 };
        // Braking at constant curvature: ω = κ·v falls at κ·b ≤ α.
        let b = if omega == 0.0 {
            lim.max_accel
        } else {
            lim.max_accel.min(lim.max_alpha * s / omega.abs())
        };
        Self {
            s,
            kappa,
            mirror,
            b,
            dt: lim.dt,
        }
    }

    /// Arc length travelled by time `t` under `c`.
    fn length_at(&self, c: Continuation, t: f64) -> f64 {
        match c {
            Continuation::Keep => self.s * t,
            Continuation::Brake => {
                if t <= self.dt {
                    return self.s * t;
                }
                let tau = (t - self.dt).min(self.s / self.b);
                self.s * self.dt + self.s * tau - 0.5 * self.b * tau * tau
            }
        }
    }

    /// Time at which arc length `len` is reached under `c` (`+∞` if never).
    fn time_at(&self, c: Continuation, len: f64) -> f64 {
        if !len.is_finite() || self.s <= 0.0 {
            return if len <= 0.0 { 0.0 } else { f64::INFINITY };
        }
        match c {
            Continuation::Keep => len / self.s,
            Continuation::Brake => {
                let first = self.s * self.dt;
                if len <= first {
                    return len / self.s;
                }
                let rest = len - first;
                let stop = self.s * self.s / (2.0 * self.b);
                if rest >= stop {
                    return f64::INFINITY;
                }
                // s·τ − b·τ²/2 = rest, the earlier root.
                let disc = (self.s * self.s - 2.0 * self.b * rest).max(0.0);
                self.dt + (self.s - disc.sqrt()) / self.b
            }
        }
    }

    /// The robot's centre at time `t` under `c`, in the robot frame.
    fn position(&self, c: Continuation, t: f64) -> [f64; 2] {
        let p = arc_point(self.kappa, self.length_at(c, t));
        [self.mirror * p[0], p[1]]
    }

    /// The longest arc the profile can travel within `horizon` under either continuation.
    fn reach(&self, horizon: f64, keep: bool) -> f64 {
        if keep {
            self.s * horizon
        } else {
            self.s * self.dt + self.s * self.s / (2.0 * self.b)
        }
    }
}

/// Reused buffers of [`choose`].
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// Static points within reach, in the travel frame of a forward command,
    /// with the distance each must be kept at.
    near: Vec<([f64; 2], f64)>,
}

/// The required distance from the robot's centre to a static point, given
/// its current distance `d0`: the margin, or for a point already inside it,
/// not closer than now less the tolerance.
fn static_required(lim: &Limits, d0: f64) -> f64 {
    let want = lim.radius + lim.static_margin;
    want.min(d0 - lim.inside_tolerance).max(1e-6)
}

/// The first time within the horizon at which command `u` (reached within
/// the first period, then continued by braking or by holding it) violates a
/// clearance; `+∞` if it never does under one of the two continuations.
fn violation_time(
    u: Twist,
    scene: &Scene,
    near: &[([f64; 2], f64)],
    lim: &Limits,
    max_reach: f64,
) -> f64 {
    let prof = Profile::new(u, lim);
    // The first static hit along the arc, over the points within reach.
    let mut s_hit = f64::INFINITY;
    if prof.s > 0.0 {
        let band = ArcBand::new(
            prof.kappa,
            prof.reach(lim.horizon, !scene.movers.is_empty()),
        );
        for &(p, d) in near {
            if p[0] * p[0] + p[1] * p[1] > (max_reach + d) * (max_reach + d) {
                continue;
            }
            let q = [prof.mirror * p[0], p[1]];
            if band.misses(q, d) {
                continue;
            }
            s_hit = s_hit.min(first_hit(prof.kappa, q, d));
        }
    }
    let conts: &[Continuation] = if scene.movers.is_empty() {
        // Static points only: a stopped robot is safe, and the braking
        // path is a prefix of the held one, so braking decides.
        &[Continuation::Brake]
    } else {
        &[Continuation::Brake, Continuation::Keep]
    };
    let steps = (lim.horizon / lim.dt).ceil().max(1.0) as usize;
    let mut best = 0.0f64;
    for &c in conts {
        let mut t_viol = prof.time_at(c, s_hit);
        if t_viol > lim.horizon {
            t_viol = f64::INFINITY;
        }
        for m in &scene.movers {
            let d0 = m.p[0].hypot(m.p[1]);
            let base = lim.radius + m.radius + lim.moving_margin;
            for k in 1..=steps {
                let t = (k as f64 * lim.dt).min(lim.horizon);
                if t >= t_viol {
                    break;
                }
                let x = prof.position(c, t);
                let o = [m.p[0] + m.v[0] * t, m.p[1] + m.v[1] * t];
                let need = (base + lim.track_sigmas * m.speed_sigma * t)
                    .min(d0 - lim.inside_tolerance)
                    .max(1e-6);
                let (dx, dy) = (x[0] - o[0], x[1] - o[1]);
                if dx * dx + dy * dy < need * need {
                    t_viol = t;
                    break;
                }
            }
        }
        best = best.max(t_viol);
        if best == f64::INFINITY {
            break;
        }
    }
    best
}

/// Squared distance of `u` from the wrapped command `w`, each axis in units
/// of what the robot can change in one period.
fn cost(u: Twist, w: Twist, lim: &Limits) -> f64 {
    let dv = (u.v - w.v) / (lim.max_accel * lim.dt);
    let dw = (u.omega - w.omega) / (lim.max_alpha * lim.dt);
    dv * dv + dw * dw
}

/// Whether command `u` is admissible in `scene` under `lim` (the check
/// [`choose`] applies; for tests and diagnostics).
pub fn admissible(u: Twist, current: Twist, scene: &Scene, lim: &Limits) -> bool {
    let mut scratch = Scratch::default();
    let window = Window::new(current, lim);
    prepare(&mut scratch, scene, lim, &window, u);
    let reach = max_reach(scene, lim, &window, u);
    violation_time(window.clamp(u), scene, &scratch.near, lim, reach).is_infinite()
}

/// The longest arc any candidate may travel (m): what bounds the static
/// points worth checking.
fn max_reach(scene: &Scene, lim: &Limits, window: &Window, wrapped: Twist) -> f64 {
    let keep = !scene.movers.is_empty();
    let w = window.clamp(wrapped);
    let mut r = 0.0f64;
    for v in [window.v[0], window.v[1], w.v] {
        for omega in [
            window.omega[0],
            window.omega[1],
            0.0f64.clamp(window.omega[0], window.omega[1]),
            w.omega,
        ] {
            r = r.max(Profile::new(Twist { v, omega }, lim).reach(lim.horizon, keep));
        }
    }
    r
}

/// Keeps the static points within reach, with their required distances.
fn prepare(scratch: &mut Scratch, scene: &Scene, lim: &Limits, window: &Window, wrapped: Twist) {
    let reach = max_reach(scene, lim, window, wrapped);
    let want = lim.radius + lim.static_margin;
    let r2 = (reach + want) * (reach + want);
    scratch.near.clear();
    for &p in &scene.points {
        let d2 = p[0] * p[0] + p[1] * p[1];
        if d2 <= r2 && d2.is_finite() {
            scratch.near.push((p, static_required(lim, d2.sqrt())));
        }
    }
}

/// The command to issue instead of `wrapped` (module docs of [`super`]):
/// `wrapped` itself, bit for bit, when what the rate limiter makes of it is
/// admissible; else the admissible command of the dynamic window nearest to
/// it; else the one whose first predicted violation comes latest.
///
/// `current` is the robot's velocity (the rate limiter's state).
pub fn choose(
    scratch: &mut Scratch,
    scene: &Scene,
    current: Twist,
    wrapped: Twist,
    lim: &Limits,
) -> Decision {
    let window = Window::new(current, lim);
    // A non-finite wrapped command (a broken controller) is judged as a stop
    // request, so the filter never returns NaN.
    let finite = wrapped.v.is_finite() && wrapped.omega.is_finite();
    let w = if finite { wrapped } else { Twist::default() };
    prepare(scratch, scene, lim, &window, w);
    let reach = max_reach(scene, lim, &window, w);
    let near = &scratch.near;
    let applied = window.clamp(w);
    if finite && violation_time(applied, scene, near, lim, reach).is_infinite() {
        return Decision {
            cmd: wrapped,
            intervened: false,
            admissible: true,
        };
    }
    let nv = lim.v_samples.max(2);
    let nw = lim.omega_samples.max(2);
    let lerp = |r: [f64; 2], i: usize, n: usize| r[0] + (r[1] - r[0]) * i as f64 / (n - 1) as f64;
    // (cost, cmd) of the nearest admissible sample; (t, cost, cmd) of the latest violation.
    let mut best_ok: Option<(f64, Twist)> = None;
    let mut best_bad: Option<(f64, f64, Twist)> = None;
    for i in 0..nv {
        let v = lerp(window.v, i, nv);
        for j in 0..nw {
            let u = Twist {
                v,
                omega: lerp(window.omega, j, nw),
            };
            let c = cost(u, w, lim);
            if best_ok.is_some_and(|(bc, _)| c >= bc) {
                continue;
            }
            let t = violation_time(u, scene, near, lim, reach);
            if t.is_infinite() {
                best_ok = Some((c, u));
            } else if best_bad.is_none_or(|(bt, bc, _)| t > bt || (t == bt && c < bc)) {
                best_bad = Some((t, c, u));
            }
        }
    }
    match best_ok {
        Some((_, mut ok)) => {
            // Along the segment to the clamped wrapped command the cost falls
            // monotonically (it is convex and least at that end): bisect
            // towards it, always keeping an admissible end.
            let mut bad = applied;
            for _ in 0..lim.refine_steps {
                let mid = Twist {
                    v: 0.5 * (ok.v + bad.v),
                    omega: 0.5 * (ok.omega + bad.omega),
                };
                if violation_time(mid, scene, near, lim, reach).is_infinite() {
                    ok = mid;
                } else {
                    bad = mid;
                }
            }
            Decision {
                cmd: ok,
                intervened: true,
                admissible: true,
            }
        }
        None => Decision {
            cmd: best_bad.map_or(applied, |(_, _, u)| u),
            intervened: true,
            admissible: false,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_hit_matches_a_walk_along_the_arc() {
        let points = [[1.0, 0.1], [0.5, 0.6], [-0.3, 0.2], [0.2, -0.9], [2.0, 2.0]];
        for kappa in [0.0, 5e-5, 0.3, -0.8, 2.5, -4.0] {
            for p in points {
                let d = 0.25;
                let exact = first_hit(kappa, p, d);
                // Walk 1 mm at a time over 2 full turns at most.
                let mut walked = f64::INFINITY;
                let mut s = 0.0;
                while s < 12.0 {
                    let x = arc_point(kappa, s);
                    if (x[0] - p[0]).hypot(x[1] - p[1]) < d {
                        walked = s;
                        break;
                    }
                    s += 1e-3;
                }
                if walked.is_infinite() {
                    assert!(exact >= 11.99, "κ {kappa}, p {p:?}: {exact} vs never");
                } else {
                    assert!(
                        (exact - walked).abs() < 2e-3,
                        "κ {kappa}, p {p:?}: {exact} vs {walked}"
                    );
                }
            }
        }
    }

    /// A point the band skips is never met within the band's length, as
    /// `first_hit` computes it (what makes the skip exact).
    #[test]
    fn arc_band_skips_only_points_met_beyond_its_length() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut skipped, mut kept) = (0usize, 0usize);
        for _ in 0..20_000 {
            let kappa = match rng.random_range(0..4) {
                0 => rng.random_range(-5e-5..5e-5),
                1 => rng.random_range(-1e-3..1e-3),
                _ => rng.random_range(-8.0..8.0),
            };
            let len = rng.random_range(0.0..1.5);
            let q: [f64; 2] = [rng.random_range(-2.5..2.5), rng.random_range(-2.5..2.5)];
            let d = rng.random_range(0.05..0.4);
            if q[0].hypot(q[1]) <= d {
                continue;
            }
            let band = ArcBand::new(kappa, len);
            if band.misses(q, d) {
                skipped += 1;
                let s = first_hit(kappa, q, d);
                assert!(s > len, "κ {kappa}, len {len}, q {q:?}, d {d}: hit at {s}");
            } else {
                kept += 1;
            }
        }
        assert!(
            skipped > 5000 && kept > 1000,
            "{skipped} skipped, {kept} kept"
        );
        // More than half a turn, or a non-finite length: nothing skipped.
        assert!(!ArcBand::new(4.0, 1.0).misses([100.0, 0.0], 0.1));
        assert!(!ArcBand::new(0.5, f64::INFINITY).misses([100.0, 0.0], 0.1));
    }

    fn limits() -> Limits {
        Limits {
            radius: 0.176,
            max_v: 0.7,
            max_omega: std::f64::consts::PI,
            max_accel: 1.0,
            max_alpha: 3.0,
            dt: 0.05,
            static_margin: 0.03,
            moving_margin: 0.05,
            track_sigmas: 1.0,
            horizon: 2.0,
            inside_tolerance: 0.005,
            allow_reverse: false,
            v_samples: 11,
            omega_samples: 11,
            refine_steps: 8,
            response: None,
        }
    }

    /// An independent check of admissibility: the unicycle integrated at
    /// 2 ms under both continuations (braking v and ω together at the
    /// curvature-preserving rate), every distance tested at every step.
    fn brute_admissible(u: Twist, scene: &Scene, lim: &Limits, slack: f64) -> bool {
        let h = 2e-3;
        let n = (lim.horizon / h).round() as usize;
        let s = u.v.abs();
        let b = if u.omega == 0.0 {
            lim.max_accel
        } else {
            lim.max_accel.min(lim.max_alpha * s / u.omega.abs())
        };
        let conts: &[bool] = if scene.movers.is_empty() {
            &[true]
        } else {
            &[true, false]
        };
        'cont: for &brake in conts {
            let (mut x, mut y, mut th) = (0.0f64, 0.0f64, 0.0f64);
            let (mut v, mut w) = (u.v, u.omega);
            for k in 1..=n {
                let t = k as f64 * h;
                if brake && t > lim.dt + 1e-12 && v != 0.0 {
                    let nv = (v.abs() - b * h).max(0.0) * v.signum();
                    w *= nv / v;
                    v = nv;
                }
                x += v * h * th.cos();
                y += v * h * th.sin();
                th += w * h;
                for &p in &scene.points {
                    let d0 = p[0].hypot(p[1]);
                    let need = static_required(lim, d0) - slack;
                    if (x - p[0]).hypot(y - p[1]) < need {
                        continue 'cont;
                    }
                }
                for m in &scene.movers {
                    let d0 = m.p[0].hypot(m.p[1]);
                    let need = (lim.radius
                        + m.radius
                        + lim.moving_margin
                        + lim.track_sigmas * m.speed_sigma * t)
                        .min(d0 - lim.inside_tolerance)
                        .max(1e-6)
                        - slack;
                    let o = [m.p[0] + m.v[0] * t, m.p[1] + m.v[1] * t];
                    if (x - o[0]).hypot(y - o[1]) < need {
                        continue 'cont;
                    }
                }
            }
            return true;
        }
        false
    }

    /// The filter's choice against a brute-force search over a 61 × 61
    /// grid of the window: admissible by the independent check, and no
    /// farther from the wrapped command than the best brute-force command
    /// plus one cell of the filter's own 11 × 11 grid.
    #[test]
    fn choice_matches_a_brute_force_grid_search() {
        let lim = limits();
        // A wall 0.6 m ahead, a post to the left; and the same with a mover
        // crossing from the right.
        let wall: Vec<[f64; 2]> = (0..60)
            .map(|i| [0.36, -0.9 + 0.03 * f64::from(i)])
            .collect();
        let mut points = wall.clone();
        points.push([0.35, 0.3]);
        let crossing = Mover {
            p: [1.0, -1.2],
            v: [0.0, 0.45],
            radius: 0.22,
            speed_sigma: 0.03,
        };
        let head_on = Mover {
            p: [1.6, 0.15],
            v: [-0.6, 0.0],
            radius: 0.2,
            speed_sigma: 0.03,
        };
        let scenes = [
            Scene {
                points: points.clone(),
                movers: vec![],
            },
            Scene {
                points: vec![[0.5, -0.6]],
                movers: vec![head_on],
            },
            Scene {
                points: vec![],
                movers: vec![Mover {
                    p: [1.4, 0.2],
                    v: [-0.3, 0.0],
                    ..head_on
                }],
            },
            Scene {
                points: vec![[3.0, 3.0]],
                movers: vec![crossing],
            },
            Scene {
                points: wall[..10].to_vec(),
                movers: vec![crossing],
            },
        ];
        // (current velocity, wrapped command).
        let cases = [
            (Twist { v: 0.5, omega: 0.0 }, Twist { v: 0.7, omega: 0.2 }),
            (
                Twist {
                    v: 0.55,
                    omega: 0.1,
                },
                Twist { v: 0.7, omega: 0.0 },
            ),
            (
                Twist {
                    v: 0.52,
                    omega: -0.2,
                },
                Twist {
                    v: 0.6,
                    omega: -0.5,
                },
            ),
            (Twist { v: 0.4, omega: 0.3 }, Twist { v: 0.4, omega: 0.3 }),
            (
                Twist {
                    v: 0.3,
                    omega: -0.5,
                },
                Twist {
                    v: 0.6,
                    omega: -1.0,
                },
            ),
        ];
        let (mut interventions, mut infeasible) = (0, 0);
        for scene in &scenes {
            for &(current, wrapped) in &cases {
                let mut scratch = Scratch::default();
                let d = choose(&mut scratch, scene, current, wrapped, &lim);
                assert!(d.cmd.v.is_finite() && d.cmd.omega.is_finite());
                let win = Window::new(current, &lim);
                let n = 61;
                let mut brute: Option<f64> = None;
                for i in 0..n {
                    for j in 0..n {
                        let u = Twist {
                            v: win.v[0] + (win.v[1] - win.v[0]) * i as f64 / (n - 1) as f64,
                            omega: win.omega[0]
                                + (win.omega[1] - win.omega[0]) * j as f64 / (n - 1) as f64,
                        };
                        let c = cost(u, wrapped, &lim).sqrt();
                        if brute.is_none_or(|b| c < b) && brute_admissible(u, scene, &lim, 0.0) {
                            brute = Some(c);
                        }
                    }
                }
                if !d.intervened {
                    assert!(brute_admissible(win.clamp(wrapped), scene, &lim, 2e-3));
                    continue;
                }
                let Some(brute) = brute else {
                    // Nothing admissible on the fine grid: the filter must
                    // say so rather than claim a command is safe.
                    assert!(!d.admissible, "{d:?} claimed admissible");
                    infeasible += 1;
                    continue;
                };
                interventions += 1;
                assert!(d.admissible, "{d:?}: the brute force found one at {brute}");
                assert!(
                    brute_admissible(d.cmd, scene, &lim, 2e-3),
                    "{d:?} is not admissible by the brute-force check"
                );
                let mine = cost(d.cmd, wrapped, &lim).sqrt();
                let cell = 2.0 * std::f64::consts::SQRT_2 / 10.0;
                assert!(mine <= brute + cell, "{mine} vs brute {brute}: {d:?}");
            }
        }
        assert!(
            interventions >= 3 && infeasible >= 1,
            "the scenes should make the filter act: {interventions} {infeasible}"
        );
    }

    /// Under a weak left wheel a turn in place drives the robot forward
    /// (0.1·h·ω): with the estimated response the filter refuses it beside
    /// a point already inside the margin, which the nominal model (pure
    /// rotation) lets through, and it still lets the robot leave.
    #[test]
    fn a_weak_wheel_turn_in_place_cannot_creep_in() {
        let mut lim = limits();
        lim.inside_tolerance = 1e-7;
        let scene = Scene {
            points: vec![[lim.radius + 0.02, 0.0]],
            movers: Vec::new(),
        };
        let turn = Twist {
            v: 0.0,
            omega: 0.016,
        };
        assert!(admissible(turn, Twist::default(), &scene, &lim));
        lim.response = Some(Response::from_gains([0.8, 1.0], 0.115));
        assert!(!admissible(turn, Twist::default(), &scene, &lim));
        // Turning the other way backs it off: admissible.
        let back = Twist {
            v: 0.0,
            omega: -0.016,
        };
        assert!(admissible(back, Twist::default(), &scene, &lim));
        // A response of exactly nominal gains is the nominal model.
        lim.response = Some(Response::from_gains([1.0, 1.0], 0.115));
        assert!(admissible(turn, Twist::default(), &scene, &lim));
    }

    #[test]
    fn free_space_returns_the_command_bit_for_bit() {
        let lim = limits();
        let scene = Scene {
            points: vec![[5.0, 0.0]],
            movers: vec![],
        };
        let mut scratch = Scratch::default();
        for (v, omega) in [
            (0.7, 3.5),
            (0.3, -0.123_456_789),
            (-0.2, 0.1),
            (1e-300, 0.0),
        ] {
            let w = Twist { v, omega };
            let d = choose(&mut scratch, &scene, Twist::default(), w, &lim);
            assert!(!d.intervened);
            assert_eq!(
                (d.cmd.v.to_bits(), d.cmd.omega.to_bits()),
                (v.to_bits(), omega.to_bits())
            );
        }
    }

    #[test]
    fn never_nan() {
        let lim = limits();
        let scenes = [
            Scene::default(),
            Scene {
                points: vec![[0.0, 0.0], [0.1, 0.0], [0.3, 0.0]],
                movers: vec![],
            },
            Scene {
                points: vec![],
                movers: vec![Mover {
                    p: [0.0, 0.0],
                    v: [0.0, 0.0],
                    radius: 0.2,
                    speed_sigma: 0.0,
                }],
            },
        ];
        let mut scratch = Scratch::default();
        for scene in &scenes {
            for w in [
                Twist {
                    v: f64::NAN,
                    omega: 0.0,
                },
                Twist {
                    v: f64::INFINITY,
                    omega: f64::NEG_INFINITY,
                },
                Twist { v: 0.5, omega: 0.0 },
            ] {
                let d = choose(&mut scratch, scene, Twist { v: 0.4, omega: 0.0 }, w, &lim);
                assert!(d.cmd.v.is_finite() && d.cmd.omega.is_finite(), "{d:?}");
            }
        }
    }

    #[test]
    fn arc_point_is_continuous_at_small_curvature() {
        let a = arc_point(0.0, 1.5);
        let b = arc_point(2.0 * KAPPA_STRAIGHT, 1.5);
        assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-3);
    }
}
