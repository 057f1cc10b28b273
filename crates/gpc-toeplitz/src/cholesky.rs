//! The definiteness test of the GPC's Cholesky factorisations (the hc × hc
//! Hessian and its small principal blocks); the factorisation itself is the
//! shared [`dense_kernels::cholesky_in_place`].

/// Overwrites the lower triangle of the symmetric `s` (`n × n`,
/// column-major) with `L`, `s = L Lᵀ`. Returns `false` (leaving `s` partly
/// overwritten) if `s` is not positive definite to working precision: a
/// pivot `≤ n·ε·max diag`, or NaN.
pub(crate) fn factor_mut(s: &mut [f64], n: usize) -> bool {
    let scale = (0..n).map(|i| s[i + i * n].abs()).fold(0.0, f64::max);
    let tol = (n as f64) * f64::EPSILON * scale;
    // NaN pivots fail too.
    dense_kernels::cholesky_in_place(s, n, |d| !d.is_nan() && d > tol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dense_kernels::cholesky_solve_in_place as solve_mut;
    use nalgebra::DMatrix;

    #[test]
    fn factor_and_solve_match_nalgebra() {
        let m = DMatrix::from_fn(5, 5, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let s = &m * m.transpose() + DMatrix::identity(5, 5) * 0.5;
        let mut l = s.clone();
        assert!(factor_mut(l.as_mut_slice(), 5));
        let mut x = [1.0, -2.0, 0.5, 3.0, 0.0];
        let rhs = nalgebra::DVector::from_column_slice(&x);
        solve_mut(l.as_slice(), 5, &mut x);
        let want = s.lu().solve(&rhs).unwrap();
        for (a, b) in x.iter().zip(want.iter()) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn singular_matrix_is_reported() {
        let mut s = [1.0, 1.0, 1.0, 1.0];
        assert!(!factor_mut(&mut s, 2));
        let mut z = [0.0; 9];
        assert!(!factor_mut(&mut z, 3));
    }
}
