//! Dense Cholesky factorisation in caller storage (the hc × hc Hessian and
//! its small principal blocks), column-major `n × n` slices.

/// Overwrites the lower triangle of the symmetric `s` (`n × n`) with `L`,
/// `s = L Lᵀ`. Returns `false` (leaving `s` partly overwritten) if `s` is not
/// positive definite to working precision: a pivot `≤ n·ε·max diag`.
pub(crate) fn factor_mut(s: &mut [f64], n: usize) -> bool {
    let s = &mut s[..n * n];
    let scale = (0..n).map(|i| s[i + i * n].abs()).fold(0.0, f64::max);
    let tol = (n as f64) * f64::EPSILON * scale;
    // Column j of L from the columns before it (left-looking): each update
    // runs down a contiguous column; the sums are taken in the order of k.
    for j in 0..n {
        let (done, rest) = s.split_at_mut(j * n);
        let col = &mut rest[j..n];
        for k in 0..j {
            let lk = &done[k * n + j..(k + 1) * n];
            let ljk = lk[0];
            for (c, &l) in col.iter_mut().zip(lk) {
                *c -= l * ljk;
            }
        }
        let d = col[0];
        // NaN pivots fail too.
        if d.is_nan() || d <= tol {
            return false;
        }
        let d = d.sqrt();
        col[0] = d;
        for c in &mut col[1..] {
            *c /= d;
        }
    }
    true
}

/// Solves `L Lᵀ x = x` in place with the factor from [`factor_mut`]; both
/// triangular solves run down the columns of `L` (contiguous storage).
pub(crate) fn solve_mut(l: &[f64], n: usize, x: &mut [f64]) {
    let ls = &l[..n * n];
    let x = &mut x[..n];
    // L y = x: y_k = x_k / L_kk, then x_i −= L_ik y_k below.
    for k in 0..n {
        let yk = x[k] / ls[k * n + k];
        x[k] = yk;
        for i in k + 1..n {
            x[i] -= ls[k * n + i] * yk;
        }
    }
    // Lᵀ x = y: x_i = (y_i − Σ_{k>i} L_ki x_k) / L_ii.
    for i in (0..n).rev() {
        let mut v = x[i];
        for k in i + 1..n {
            v -= ls[i * n + k] * x[k];
        }
        x[i] = v / ls[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
