//! e^x for x ≤ 0 as a scalar function written for loops the compiler
//! vectorises: called on every element of a block of values in a plain
//! loop, it becomes one vector of exponentials per iteration, eight lanes
//! under AVX-512, four under AVX2, two on baseline x86-64, in the callers'
//! multiversioned bodies.
//!
//! Unlike [`super::fast_exp`] (two lanes, a 64-entry table), this version
//! has no table: a per-lane table lookup is a scalar load per lane, which
//! across eight lanes costs more than the longer polynomial it saves.
//! x = n ln 2 + r with n = round(x / ln 2) and |r| ≤ ln 2 / 2, so
//! e^x = 2^n · e^r; e^r from its degree-13 Taylor polynomial (truncation
//! error below 1e−17 relative on that interval) and 2^n written straight
//! into the exponent bits. ln 2 is split in two parts (Cody–Waite) so that
//! n · hi is exact. Written lane by lane on fixed arrays instead, the same
//! code was left partly scalar by the compiler (measured).
//!
//! Shared by GMR's batch ([`crate::gmr`]); EM may use it too.

/// Inputs below this give 0: such a term is below 1e−307 of the largest
/// one and cannot change a sum that contains 1. Above it 2^n stays a
/// normal number (n ≥ −1022).
const LOWEST: f64 = -708.0;

/// a · b + c, fused when `F` (the caller's body was compiled with FMA),
/// else as two operations: without the FMA instruction `mul_add` is a
/// slow library call.
#[inline(always)]
pub(crate) fn madd<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

/// e^x for x ≤ 0 (−∞ → 0), within 2 ε relative of `f64::exp` (tested).
/// A NaN input gives NaN.
#[inline(always)]
pub(crate) fn exp_nonpositive<const F: bool>(x: f64) -> f64 {
    // ln 2 in two parts; HI has 32 significant bits, so n · HI is exact
    // for |n| < 2²¹ (|n| ≤ 1022 here).
    const HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    // Adding 1.5·2⁵² rounds to an integer n that sits in the low mantissa
    // bits, without leaving the vector registers.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // 1/j! for j = 13 down to 2 (Horner from the highest degree).
    const C: [f64; 12] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ];
    let xc = if x < LOWEST { LOWEST } else { x };
    let big = madd::<F>(xc, std::f64::consts::LOG2_E, SHIFT);
    let n = big - SHIFT;
    let r = madd::<F>(-n, LO, madd::<F>(-n, HI, xc));
    let mut p = C[0];
    for c in &C[1..] {
        p = madd::<F>(p, r, *c);
    }
    // The coefficients 1/1! and 1/0!.
    p = madd::<F>(p, r, 1.0);
    p = madd::<F>(p, r, 1.0);
    // The low bits of `big` hold n (two's complement); n + 1023 in
    // 1..=1023 shifted into the exponent field is 2^n.
    let scale = f64::from_bits(big.to_bits().wrapping_add(1023) << 52);
    if x < LOWEST { 0.0 } else { p * scale }
}

#[cfg(test)]
mod tests {
    use super::exp_nonpositive;

    #[test]
    fn matches_libm_within_two_epsilon_fused_or_not() {
        for fused in [false, true] {
            let e = |x: f64| {
                if fused {
                    exp_nonpositive::<true>(x)
                } else {
                    exp_nonpositive::<false>(x)
                }
            };
            let mut worst = 0.0f64;
            for i in 0..200_000 {
                let x = -750.0 * (i as f64 / 200_000.0).powi(3);
                let (a, b) = (e(x), x.exp());
                if x >= -708.0 {
                    worst = worst.max(((a - b) / b).abs());
                } else {
                    assert_eq!(a, 0.0, "at {x}");
                }
            }
            assert!(
                worst <= 2.0 * f64::EPSILON,
                "fused {fused}: worst {worst:e}"
            );
            assert_eq!(e(0.0), 1.0);
            assert_eq!(e(f64::NEG_INFINITY), 0.0);
            assert_eq!(e(-800.0), 0.0);
            assert!(e(f64::NAN).is_nan());
            assert!((e(-std::f64::consts::LN_2) - 0.5).abs() <= f64::EPSILON);
        }
    }

    #[test]
    fn a_vectorised_loop_gives_the_scalar_values() {
        // The loop form the callers use, against one call at a time.
        let xs: Vec<f64> = (0..4_096).map(|i| -(i as f64) * 0.173).collect();
        let mut v = xs.clone();
        for x in v.iter_mut() {
            *x = exp_nonpositive::<false>(*x);
        }
        for (a, x) in v.iter().zip(&xs) {
            assert_eq!(
                a.to_bits(),
                std::hint::black_box(exp_nonpositive::<false>(*x)).to_bits()
            );
        }
    }
}
