//! What the safety layer remembers beyond its perception's memory: where
//! each mover was (so that its trail is never taken for a static obstacle,
//! also after its track dies or loses its flag). Filled once per control
//! step by [`super::SafetyLayer`]; the rule is in [`super`]'s module docs
//! ("The scene").

use std::collections::BTreeMap;

/// One recorded state of a mover (odometry frame).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample {
    t: f64,
    p: [f64; 2],
    v: [f64; 2],
    radius: f64,
}

/// The recorded states of the tracks while they were movers in the scene,
/// by track id, kept for a while after the track dies.
#[derive(Debug, Clone, Default)]
pub struct Trails {
    by_track: BTreeMap<u64, Vec<Sample>>,
}

impl Trails {
    /// Forgets everything.
    pub fn clear(&mut self) {
        self.by_track.clear();
    }

    /// Records that track `id` was a mover at time `t`, centred at `p` with
    /// velocity `v`, its trail within `radius`.
    pub fn push(&mut self, id: u64, t: f64, p: [f64; 2], v: [f64; 2], radius: f64) {
        let s = self.by_track.entry(id).or_default();
        if s.last().is_some_and(|l| t < l.t) {
            s.clear();
        }
        s.push(Sample { t, p, v, radius });
    }

    /// Drops the samples older than `oldest` (s), and the tracks left empty.
    pub fn prune(&mut self, oldest: f64) {
        self.by_track.retain(|_, s| {
            let drop = s.partition_point(|x| x.t < oldest);
            s.drain(..drop);
            !s.is_empty()
        });
    }

    /// Whether a return seen at `p` at time `t` is where a mover was then:
    /// within the radius of the track's recorded state nearest in time,
    /// moved at its velocity to `t`. A return stamped more than `gap`
    /// seconds after a track's last sample is not explained by it (the
    /// object may have slowed or stopped there).
    pub fn explains(&self, p: [f64; 2], t: f64, gap: f64) -> bool {
        self.by_track.values().any(|s| {
            let Some(last) = s.last() else {
                return false;
            };
            if t > last.t + gap {
                return false;
            }
            let i = s.partition_point(|x| x.t <= t);
            let near = match (i.checked_sub(1).map(|j| s[j]), s.get(i).copied()) {
                (Some(a), Some(b)) => {
                    if t - a.t <= b.t - t {
                        a
                    } else {
                        b
                    }
                }
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (None, None) => return false,
            };
            let dt = t - near.t;
            let (dx, dy) = (
                near.p[0] + near.v[0] * dt - p[0],
                near.p[1] + near.v[1] * dt - p[1],
            );
            // Plain sqrt: hypot is a libm call, and this runs for every
            // remembered point each step.
            (dx * dx + dy * dy).sqrt() <= near.radius
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dead_movers_trail_stays_explained_but_not_what_came_after() {
        let mut tr = Trails::default();
        // A mover at 0.3 m/s along y, sure from t = 1 to t = 2 s, then lost.
        for k in 20..=40 {
            let t = f64::from(k) * 0.05;
            tr.push(5, t, [1.0, 0.3 * t], [0.0, 0.3], 0.15);
        }
        // Where it was at 1.5 s, and (extrapolated back) at 0.5 s.
        assert!(tr.explains([1.05, 0.45], 1.5, 0.1));
        assert!(tr.explains([1.0, 0.15], 0.5, 0.1));
        // Not elsewhere at that time, and not a return seen after it was
        // lost (the object may have stopped).
        assert!(!tr.explains([1.0, 0.8], 1.5, 0.1));
        assert!(!tr.explains([1.0, 0.9], 3.0, 0.1));
        tr.prune(2.5);
        assert!(!tr.explains([1.05, 0.45], 1.5, 0.1));
    }
}
