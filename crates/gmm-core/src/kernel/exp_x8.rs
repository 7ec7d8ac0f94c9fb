//! e^x for x ≤ 0 on the eight lanes of one AVX-512 register, for the
//! log-sum-exp of the AVX-512 EM pass (`quadratic::simd`).
//!
//! The same algorithm as [`super::fast_exp::exp_nonpositive_x2`], operation
//! for operation (separate multiplies and adds, no fused forms, the same
//! constants and table), so every lane is bit-identical to the two-lane
//! version: switching the E-step body changes no exponential. The table
//! lookup is one gather of eight entries.
//!
//! A shared SIMD helper in its own file, so that other AVX-512 kernels
//! (GMR's batches) can use it without touching the EM code.

#![allow(unsafe_code)]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

#[cfg(target_arch = "x86_64")]
use super::fast_exp::{EXP2_J_64, LOWEST};

/// e^x for x ≤ 0 on every lane (−∞ → 0), within 2 ε relative of
/// `f64::exp` and bit-identical to [`super::fast_exp::exp_nonpositive_x2`]
/// lane by lane. A NaN lane gives a meaningless finite value, as there.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn exp_nonpositive_x8(x: __m512d) -> __m512d {
    const HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000) / 64.0;
    const LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76) / 64.0;
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    const SHIFT_BITS: i64 = 0x4338_0000_0000_0000;
    let s = _mm512_set1_pd;
    let lo = s(LOWEST);
    let xc = _mm512_max_pd(x, lo);
    let big = _mm512_add_pd(
        _mm512_mul_pd(xc, s(64.0 * std::f64::consts::LOG2_E)),
        s(SHIFT),
    );
    let n = _mm512_sub_pd(big, s(SHIFT));
    let r = _mm512_sub_pd(
        _mm512_sub_pd(xc, _mm512_mul_pd(n, s(HI))),
        _mm512_mul_pd(n, s(LO)),
    );
    let r2 = _mm512_mul_pd(r, r);
    let mul = _mm512_mul_pd;
    let add = _mm512_add_pd;
    let p = add(
        add(s(1.0), r),
        mul(
            r2,
            add(
                add(s(0.5), mul(s(1.0 / 6.0), r)),
                mul(r2, add(s(1.0 / 24.0), mul(s(1.0 / 120.0), r))),
            ),
        ),
    );
    // n as an integer from the low mantissa bits of `big`; the table
    // entry for n mod 64 with ⌊n/64⌋ added to its exponent.
    let ni = _mm512_sub_epi64(_mm512_castpd_si512(big), _mm512_set1_epi64(SHIFT_BITS));
    let idx = _mm512_and_si512(ni, _mm512_set1_epi64(63));
    // SAFETY: every index is in 0..64, inside the 64-entry table, and the
    // gather reads 8-byte elements (scale 8) of it.
    let t = unsafe { _mm512_i64gather_epi64::<8>(idx, EXP2_J_64.as_ptr().cast()) };
    let scale = _mm512_add_epi64(t, _mm512_slli_epi64::<52>(_mm512_srai_epi64::<6>(ni)));
    let below = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(x, lo);
    _mm512_maskz_mov_pd(!below, mul(p, _mm512_castsi512_pd(scale)))
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::kernel::fast_exp::exp_nonpositive_x2;
    use wide::f64x2;

    #[test]
    fn every_lane_is_bit_identical_to_the_two_lane_version() {
        if !is_x86_feature_detected!("avx512f") {
            eprintln!("no AVX-512 on this CPU: the eight-lane exp is not exercised");
            return;
        }
        let mut xs: Vec<f64> = (0..80_000)
            .map(|i| -750.0 * (i as f64 / 80_000.0).powi(3))
            .collect();
        xs.extend([0.0, -0.0, f64::NEG_INFINITY, -708.0, -707.999, -1e-300]);
        while !xs.len().is_multiple_of(8) {
            xs.push(-1.0);
        }
        for c in xs.chunks_exact(8) {
            // SAFETY: AVX-512F was detected above.
            let got: [f64; 8] = unsafe {
                let v = exp_nonpositive_x8(_mm512_loadu_pd(c.as_ptr()));
                let mut o = [0.0; 8];
                _mm512_storeu_pd(o.as_mut_ptr(), v);
                o
            };
            for (q, (&g, &x)) in got.iter().zip(c).enumerate() {
                let want = exp_nonpositive_x2(f64x2::splat(x)).to_array()[0];
                assert_eq!(g.to_bits(), want.to_bits(), "lane {q} at {x}");
            }
        }
    }
}
