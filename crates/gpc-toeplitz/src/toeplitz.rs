//! Toeplitz and Hankel matrices of a polynomial (seed 4.34–4.41).
//!
//! A polynomial `v(q⁻¹) = v₀ + v₁q⁻¹ + … + v_n q⁻ⁿ` is the slice `[v₀, …, v_n]`;
//! coefficients past the slice are zero. Indices below are 1-based as in the
//! seed; the code is 0-based.

use nalgebra::{DMatrix, Dim, Matrix, StorageMut, U1};

use crate::Error;

#[inline]
fn coeff(v: &[f64], i: isize) -> f64 {
    if i < 0 {
        0.0
    } else {
        v.get(i as usize).copied().unwrap_or(0.0)
    }
}

/// Fills `out` with the Toeplitz matrix `C_v(i, j) = v_{i−j}` (4.35), of
/// whatever shape `out` has: square for `C_v`, `deg v` more rows than
/// columns for the trimmed `Γ_v`. `C_v e` is the product `v·e` (4.37–4.38).
///
/// ```
/// use gpc_toeplitz::toeplitz::toeplitz_to;
/// let mut c = nalgebra::DMatrix::zeros(3, 3);
/// toeplitz_to(&[1.0, -1.0], &mut c); // C_Δ of (4.39)
/// let want = [1.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0, -1.0, 1.0];
/// assert_eq!(c, nalgebra::DMatrix::from_row_slice(3, 3, &want));
/// ```
pub fn toeplitz_to<R: Dim, C: Dim, S: StorageMut<f64, R, C, RStride = U1>>(
    v: &[f64],
    out: &mut Matrix<f64, R, C, S>,
) {
    for j in 0..out.ncols() {
        let mut col = out.column_mut(j);
        for (i, o) in col.as_mut_slice().iter_mut().enumerate() {
            *o = coeff(v, i as isize - j as isize);
        }
    }
}

/// The tall trimmed Toeplitz matrix `Γ_v` with `cols` columns and
/// `deg v = v.len() − 1` more rows (4.35), so that `Γ_v e` holds every
/// coefficient of `v·e` for `e` of degree `cols − 1`. Allocates; the
/// per-sample code uses [`toeplitz_to`].
///
/// ```
/// use gpc_toeplitz::toeplitz::gamma;
/// let g = gamma(&[1.0, 2.0, 3.0], 2);
/// let e = nalgebra::DVector::from_column_slice(&[1.0, 1.0]);
/// assert_eq!((g * e).as_slice(), &[1.0, 3.0, 5.0, 3.0]); // (1+2q⁻¹+3q⁻²)(1+q⁻¹)
/// ```
pub fn gamma(v: &[f64], cols: usize) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(cols + v.len().saturating_sub(1), cols);
    toeplitz_to(v, &mut g);
    g
}

/// Fills `out` with the Hankel matrix `H_v(i, j) = v_{i+j−1}` (4.36 as
/// corrected in DESIGN.md: zero past the degree), of whatever shape `out`
/// has. `H_v` maps the past `(e₋₁, e₋₂, …)` newest first onto the part of
/// `v·e` that falls on samples `0, 1, …`.
///
/// ```
/// use gpc_toeplitz::toeplitz::hankel_to;
/// let mut h = nalgebra::DMatrix::zeros(3, 2);
/// hankel_to(&[1.0, 2.0, 3.0], &mut h);
/// assert_eq!(h, nalgebra::DMatrix::from_row_slice(3, 2, &[2.0, 3.0, 3.0, 0.0, 0.0, 0.0]));
/// ```
pub fn hankel_to<R: Dim, C: Dim, S: StorageMut<f64, R, C, RStride = U1>>(
    v: &[f64],
    out: &mut Matrix<f64, R, C, S>,
) {
    for j in 0..out.ncols() {
        let mut col = out.column_mut(j);
        for (i, o) in col.as_mut_slice().iter_mut().enumerate() {
            *o = coeff(v, (i + j + 1) as isize);
        }
    }
}

/// The first `out.len()` coefficients of the power series `num / den`:
/// the first column of `C_den⁻¹ C_num = C_{num/den}` (4.40–4.41), which is
/// how a Toeplitz inverse saves work — one column determines the matrix.
///
/// Fails with [`Error::ZeroLeadingCoefficient`] if `den` is empty or
/// `den[0] = 0`.
///
/// ```
/// use gpc_toeplitz::toeplitz::series_div_to;
/// let mut s = [0.0; 4];
/// series_div_to(&[1.0], &[1.0, -1.0], &mut s).unwrap(); // 1/Δ, (4.40)
/// assert_eq!(s, [1.0; 4]);
/// ```
pub fn series_div_to(num: &[f64], den: &[f64], out: &mut [f64]) -> Result<(), Error> {
    let d0 = match den.first() {
        Some(&d) if d != 0.0 => d,
        _ => return Err(Error::ZeroLeadingCoefficient),
    };
    let inv = 1.0 / d0;
    let d = den.len() - 1;
    for i in 0..out.len() {
        let mut acc = num.get(i).copied().unwrap_or(0.0);
        let (done, rest) = out.split_at_mut(i);
        let k = d.min(i);
        // den_m · out_{i−m} for m = 1..=k, newest output first.
        for (dm, o) in den[1..=k].iter().zip(done[i - k..].iter().rev()) {
            acc -= dm * o;
        }
        rest[0] = acc * inv;
    }
    Ok(())
}

/// Overwrites `x` with `C_v⁻¹ x` (square `C_v` of size `x.nrows()`) by
/// forward substitution along the band of `v`: `O(rows · deg v · cols)`
/// instead of forming the dense inverse `C_{1/v}` of (4.40).
///
/// Fails with [`Error::ZeroLeadingCoefficient`] if `v[0] = 0`; `x` is then
/// unchanged.
///
/// ```
/// use gpc_toeplitz::toeplitz::{toeplitz_solve_mut, toeplitz_to};
/// let v = [2.0, 1.0, -0.5];
/// let mut c = nalgebra::DMatrix::zeros(4, 4);
/// toeplitz_to(&v, &mut c);
/// let mut x = c.clone();
/// toeplitz_solve_mut(&v, &mut x).unwrap();
/// assert!((x - nalgebra::DMatrix::<f64>::identity(4, 4)).norm() < 1e-15);
/// ```
pub fn toeplitz_solve_mut<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
    v: &[f64],
    x: &mut Matrix<f64, R, C, S>,
) -> Result<(), Error> {
    let v0 = match v.first() {
        Some(&d) if d != 0.0 => d,
        _ => return Err(Error::ZeroLeadingCoefficient),
    };
    // Row by row across the columns: each column is a serial recursion,
    // so interleaving the independent columns hides its latency.
    let inv = 1.0 / v0;
    let (rows, cols) = x.shape();
    for i in 0..rows {
        for j in 0..cols {
            let mut acc = x[(i, j)];
            for (m, &vm) in v.iter().enumerate().skip(1).take(i) {
                acc -= vm * x[(i - m, j)];
            }
            x[(i, j)] = acc * inv;
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Tiny deterministic generator for the seeded identity checks.
    pub(crate) fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
        let mut c = vec![0.0; a.len() + b.len() - 1];
        for (i, &x) in a.iter().enumerate() {
            for (j, &y) in b.iter().enumerate() {
                c[i + j] += x * y;
            }
        }
        c
    }

    #[test]
    fn gamma_times_vector_is_polynomial_product() {
        let mut s = 7;
        for deg_v in 0..5 {
            for deg_e in 0..6 {
                let v: Vec<f64> = (0..=deg_v).map(|_| lcg(&mut s)).collect();
                let e: Vec<f64> = (0..=deg_e).map(|_| lcg(&mut s)).collect();
                let prod = gamma(&v, e.len()) * nalgebra::DVector::from_column_slice(&e);
                let want = poly_mul(&v, &e);
                assert_eq!(prod.len(), want.len());
                for (p, w) in prod.iter().zip(&want) {
                    assert!((p - w).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn toeplitz_plus_hankel_split_past_and_future() {
        // (v·e)(t) for t = 0..n splits into C_v e_future + H_v e_past.
        let mut s = 11;
        let v: Vec<f64> = (0..4).map(|_| lcg(&mut s)).collect();
        let n = 6;
        let past: Vec<f64> = (0..3).map(|_| lcg(&mut s)).collect(); // e(−1), e(−2), e(−3)
        let fut: Vec<f64> = (0..n).map(|_| lcg(&mut s)).collect(); // e(0) .. e(n−1)
        let e_at = |t: isize| -> f64 {
            if t >= 0 {
                fut[t as usize]
            } else {
                past.get((-t - 1) as usize).copied().unwrap_or(0.0)
            }
        };
        let mut c = DMatrix::zeros(n, n);
        let mut h = DMatrix::zeros(n, past.len());
        toeplitz_to(&v, &mut c);
        hankel_to(&v, &mut h);
        let got = c * nalgebra::DVector::from_column_slice(&fut)
            + h * nalgebra::DVector::from_column_slice(&past);
        for t in 0..n {
            let want: f64 = (0..v.len())
                .map(|m| v[m] * e_at(t as isize - m as isize))
                .sum();
            assert!((got[t] - want).abs() < 1e-14);
        }
    }

    #[test]
    fn inverse_toeplitz_is_toeplitz_of_the_series() {
        let mut s = 3;
        for deg in 0..5 {
            let mut v: Vec<f64> = (0..=deg).map(|_| lcg(&mut s)).collect();
            v[0] = 1.0 + v[0].abs();
            let n = 9;
            let mut c = DMatrix::zeros(n, n);
            toeplitz_to(&v, &mut c);
            let inv = c.clone().try_inverse().unwrap();
            let mut series = vec![0.0; n];
            series_div_to(&[1.0], &v, &mut series).unwrap();
            let mut c_inv = DMatrix::zeros(n, n);
            toeplitz_to(&series, &mut c_inv);
            assert!((inv - &c_inv).norm() < 1e-10 * c_inv.norm().max(1.0));
            let mut x = DMatrix::identity(n, n);
            toeplitz_solve_mut(&v, &mut x).unwrap();
            assert!((x - c_inv).norm() < 1e-10);
        }
    }

    #[test]
    fn zero_leading_coefficient_is_an_error() {
        let mut out = [0.0; 3];
        assert_eq!(
            series_div_to(&[1.0], &[0.0, 1.0], &mut out),
            Err(Error::ZeroLeadingCoefficient)
        );
        assert_eq!(
            series_div_to(&[1.0], &[], &mut out),
            Err(Error::ZeroLeadingCoefficient)
        );
        let mut x = DMatrix::from_element(2, 2, 5.0);
        assert_eq!(
            toeplitz_solve_mut(&[0.0], &mut x),
            Err(Error::ZeroLeadingCoefficient)
        );
        assert_eq!(x, DMatrix::from_element(2, 2, 5.0));
    }
}
