//! Small dense linear algebra for the EM loop: a Cholesky factorisation
//! that refuses numerically singular matrices, and the inverse of its
//! lower factor (the "precision Cholesky" the E-step multiplies by).

/// Lower Cholesky factor of a symmetric D×D matrix given row-major, or
/// `None` when it is not positive definite *to working precision*.
///
/// nalgebra's `Cholesky::new` accepts any positive pivot, so a covariance
/// of a constant column (a variance of pure rounding noise, ~1e-32)
/// passes and later yields absurd densities. Here a pivot must exceed
/// both `REL_PIVOT` times its diagonal entry (rules out collinear
/// columns) and `floor[j]` (rules out variances at the rounding-noise
/// level of that data column).
pub(crate) fn cholesky_checked(a: &[f64], d: usize, floor: &[f64]) -> Option<Vec<f64>> {
    /// A pivot this small relative to its diagonal means a condition
    /// number beyond ~1e13: the factor would carry no correct digits.
    const REL_PIVOT: f64 = 1e-13;
    let mut l = vec![0.0; d * d];
    for j in 0..d {
        let ajj = a[j * d + j];
        if !(ajj.is_finite() && ajj > floor[j]) {
            return None;
        }
        let mut s = ajj;
        for p in 0..j {
            s -= l[j * d + p] * l[j * d + p];
        }
        if s.is_nan() || s <= REL_PIVOT * ajj {
            return None;
        }
        let ljj = s.sqrt();
        l[j * d + j] = ljj;
        for i in (j + 1)..d {
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= l[i * d + p] * l[j * d + p];
            }
            l[i * d + j] = s / ljj;
        }
    }
    Some(l)
}

/// Inverse of a lower-triangular row-major D×D matrix with a positive
/// diagonal, by forward substitution column by column. The result is lower
/// triangular too.
pub(crate) fn invert_lower(l: &[f64], d: usize) -> Vec<f64> {
    let mut m = vec![0.0; d * d];
    for c in 0..d {
        m[c * d + c] = 1.0 / l[c * d + c];
        for i in (c + 1)..d {
            let mut s = 0.0;
            for p in c..i {
                s += l[i * d + p] * m[p * d + c];
            }
            m[i * d + c] = -s / l[i * d + i];
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_inverse_reproduce_the_matrix() {
        let a = [4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0];
        let l = cholesky_checked(&a, 3, &[0.0; 3]).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..3).map(|p| l[i * 3 + p] * l[j * 3 + p]).sum();
                assert!((s - a[i * 3 + j]).abs() < 1e-14);
            }
        }
        let m = invert_lower(&l, 3);
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..3).map(|p| m[i * 3 + p] * l[p * 3 + j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn refuses_collinear_and_noise_level_matrices() {
        // Two identical columns: singular.
        assert!(cholesky_checked(&[1.0, 1.0, 1.0, 1.0], 2, &[0.0; 2]).is_none());
        // A variance below the column's rounding-noise floor.
        assert!(cholesky_checked(&[1e-32], 1, &[1e-30]).is_none());
        assert!(cholesky_checked(&[f64::NAN], 1, &[0.0]).is_none());
    }
}
