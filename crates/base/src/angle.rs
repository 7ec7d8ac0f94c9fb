//! Angles.

use std::f64::consts::{PI, TAU};

/// Wraps an angle (rad) to (−π, π], the ROS convention of a heading.
///
/// An angle already in (−π, π) comes back unchanged, bit for bit: the
/// number of turns is found first and only a whole number of turns is
/// subtracted, rather than shifting by π and back (which would round a
/// small angle to the precision of π).
pub fn wrap_angle(a: f64) -> f64 {
    let w = a - TAU * ((a + PI) / TAU).floor();
    // floor puts exactly -π at -π; the convention keeps +π instead.
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_in_the_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(3.0 * PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(-7.0) - (-7.0 + TAU)).abs() < 1e-15);
        for i in -2000..=2000 {
            let w = wrap_angle(f64::from(i) * 0.01);
            assert!(w > -PI && w <= PI, "{i}: {w}");
        }
    }

    #[test]
    fn leaves_an_angle_in_range_unchanged() {
        for a in [0.0, 0.25, -0.5, 1e-17, -1e-300, 3.0, -3.1] {
            assert_eq!(wrap_angle(a).to_bits(), a.to_bits(), "{a}");
        }
    }
}
