//! `floor`, `round` and the `% 2π` of an angle, bit for bit what `f64`'s
//! own give, without their library calls.
//!
//! x86-64's baseline (SSE2) has no rounding instruction, so `f64::floor`
//! and `f64::round` are calls into libm, and `%` is a call to `fmod`: in
//! the perception's per-beam and per-point loops (a grid cell per return,
//! a beam index per remembered point) those calls were about 5 % of the
//! update. These versions use a cast and a compare instead, and fall back
//! to the library where the shortcut does not hold; the tests check them
//! against the library on every kind of input.

/// `x.floor() as i64`, the same for every `x` (NaN → 0, saturating).
#[inline]
pub fn floor_i64(x: f64) -> i64 {
    // The cast truncates toward zero (saturating, NaN → 0); one below for a
    // negative non-integer. At the saturated low end `floor` saturates too.
    let t = x as i64;
    t.saturating_sub(i64::from(x < t as f64))
}

/// `x.round()` (half away from zero), the same bits for every `x`.
#[inline]
pub fn round(x: f64) -> f64 {
    // 2⁵²: from there on every f64 is an integer (and NaN, ±∞ go through).
    const INTEGRAL: f64 = 4_503_599_627_370_496.0;
    if x.is_nan() || x.abs() >= INTEGRAL {
        return x;
    }
    let t = (x as i64) as f64; // truncated, exact below 2⁵²
    let frac = x - t; // exact: x and t share the exponent range
    let r = if frac >= 0.5 {
        t + 1.0
    } else if frac <= -0.5 {
        t - 1.0
    } else {
        t
    };
    // Keep the sign of a zero result, as `round` does (−0.3 → −0).
    r.copysign(x)
}

/// `x.rem_euclid(τ)` for an angle, the same bits: for |x| < 3τ the
/// remainder `x % τ` is x less a small multiple of τ, which the
/// subtraction gives exactly (Sterbenz: the operands are within a factor
/// of two); beyond, the library's.
#[inline]
pub fn rem_euclid_tau(x: f64) -> f64 {
    use std::f64::consts::TAU;
    let a = x.abs();
    let r = if a < TAU {
        x
    } else if a < 2.0 * TAU {
        // `%` keeps the dividend's sign, also on a zero remainder.
        (x - TAU.copysign(x)).copysign(x)
    } else if a < 3.0 * TAU {
        (x - (2.0 * TAU).copysign(x)).copysign(x)
    } else {
        x % TAU
    };
    if r < 0.0 { r + TAU } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn inputs() -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut v = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            1.0 - f64::EPSILON,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9.3e18,
            -9.3e18,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            std::f64::consts::TAU,
            -std::f64::consts::TAU,
            2.0 * std::f64::consts::TAU,
            3.0 * std::f64::consts::TAU,
            std::f64::consts::PI,
        ];
        for _ in 0..200_000 {
            let scale = 10f64.powi(rng.random_range(-3..7));
            v.push(scale * (rng.random::<f64>() - 0.5));
            v.push(rng.random_range(-25.0..25.0));
            // Near halves and integers.
            let k = rng.random_range(-1000..1000) as f64;
            v.push(k + 0.5);
            v.push(k + 0.5 - 1e-12);
            v.push(k.next_up());
            v.push(k.next_down());
        }
        v
    }

    #[test]
    fn floor_round_and_rem_are_the_library_s_bits() {
        for x in inputs() {
            assert_eq!(floor_i64(x), x.floor() as i64, "floor {x:e}");
            assert_eq!(round(x).to_bits(), x.round().to_bits(), "round {x:e}");
            let want = x.rem_euclid(std::f64::consts::TAU);
            let got = rem_euclid_tau(x);
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "rem {x:e}: {got:e} vs {want:e}"
            );
        }
    }
}
