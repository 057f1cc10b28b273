//! Each kernel against the plain loop it stands for: the dot products bit
//! for bit against the summation order they document, the rest against
//! scalar loops.

use dense_kernels::{
    axpy, axpy_to, cholesky_in_place, cholesky_solve_in_place, dot, dot_serial_tail, symv,
};

fn vectors(len: usize) -> (Vec<f64>, Vec<f64>) {
    let x = (0..len).map(|i| 0.3 * i as f64 - 1.0).collect();
    let y = (0..len).map(|i| 1.0 / (1.0 + i as f64)).collect();
    (x, y)
}

/// The four lane sums `s_l = Σ_{i ≡ l mod 4, i < 4⌊len/4⌋} x_i y_i`, combined
/// as `(s₀ + s₂) + (s₁ + s₃)`, and the start of the tail.
fn lane_sum(x: &[f64], y: &[f64]) -> (f64, usize) {
    let whole = x.len() / 4 * 4;
    let mut s = [0.0; 4];
    for i in 0..whole {
        s[i % 4] += x[i] * y[i];
    }
    ((s[0] + s[2]) + (s[1] + s[3]), whole)
}

#[test]
fn the_dot_products_sum_in_their_documented_orders() {
    for len in 0..13 {
        let (x, y) = vectors(len);
        let (lanes, whole) = lane_sum(&x, &y);
        let mut tail = 0.0;
        let mut serial = lanes;
        for i in whole..len {
            tail += x[i] * y[i];
            serial += x[i] * y[i];
        }
        assert_eq!(dot(&x, &y).to_bits(), (lanes + tail).to_bits(), "len {len}");
        assert_eq!(
            dot_serial_tail(&x, &y).to_bits(),
            serial.to_bits(),
            "len {len}"
        );
        let plain: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        assert!((dot(&x, &y) - plain).abs() < 1e-14);
        // Over the common length only.
        assert_eq!(dot(&x, &y[..len / 2]), dot(&x[..len / 2], &y[..len / 2]));
    }
    // The two orders do differ in rounding: 1 + 2⁻⁵³ + 2⁻⁵³ is 1 summed term
    // by term, and 1 + 2⁻⁵² when the tail is summed first.
    let e = f64::EPSILON / 2.0;
    let x = [1.0, 0.0, 0.0, 0.0, e, e];
    let ones = [1.0; 6];
    assert_eq!(dot_serial_tail(&x, &ones), 1.0);
    assert_eq!(dot(&x, &ones), 1.0 + f64::EPSILON);
}

#[test]
fn axpy_and_axpy_to_are_the_scalar_updates() {
    for len in 0..11 {
        let (x, y) = vectors(len);
        let mut z = y.clone();
        axpy(2.0, &x, &mut z);
        let mut w = vec![0.0; len];
        axpy_to(2.0, &x, &y, &mut w);
        for i in 0..len {
            assert_eq!(z[i], y[i] + 2.0 * x[i]);
            assert_eq!(w[i], z[i]);
        }
    }
}

#[test]
fn symv_is_the_matrix_vector_product() {
    let m = [2.0, 1.0, 3.0, 1.0, 5.0, 6.0, 3.0, 6.0, -1.0];
    let mut out = [0.0; 3];
    symv(&m, &[1.0, 0.0, -1.0], &mut out);
    assert_eq!(out, [-1.0, -5.0, 4.0]);
    // Sizes with and without whole blocks of four rows.
    for n in 1..11 {
        let m: Vec<f64> = (0..n * n)
            .map(|k| 1.0 / (1.0 + (k / n) as f64 + (k % n) as f64))
            .collect();
        let v: Vec<f64> = (0..n).map(|i| 0.5 - i as f64).collect();
        let mut out = vec![0.0; n];
        symv(&m, &v, &mut out);
        for i in 0..n {
            let plain: f64 = (0..n).map(|j| m[i * n + j] * v[j]).sum();
            assert!((out[i] - plain).abs() < 1e-13, "n = {n}");
        }
    }
}

#[test]
fn cholesky_reproduces_the_matrix_and_solves() {
    for n in 1..8 {
        // S = B Bᵀ + I/2, column-major.
        let b = |i: usize, j: usize| ((i * 7 + j * 3) % 5) as f64 - 2.0;
        let s: Vec<f64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                (0..n).map(|t| b(i, t) * b(j, t)).sum::<f64>() + if i == j { 0.5 } else { 0.0 }
            })
            .collect();
        let mut l = s.clone();
        // The strict upper triangle is neither read nor written.
        for j in 0..n {
            for i in 0..j {
                l[i + j * n] = f64::NAN;
            }
        }
        assert!(cholesky_in_place(&mut l, n, |d| d > 0.0));
        for j in 0..n {
            for i in j..n {
                let llt: f64 = (0..=j).map(|k| l[i + k * n] * l[j + k * n]).sum();
                assert!((llt - s[i + j * n]).abs() < 1e-12 * (1.0 + s[i + j * n].abs()));
            }
            for i in 0..j {
                assert!(l[i + j * n].is_nan());
            }
        }
        let rhs: Vec<f64> = (0..n).map(|i| 1.0 - 0.5 * i as f64).collect();
        let mut x = rhs.clone();
        cholesky_solve_in_place(&l, n, &mut x);
        for i in 0..n {
            let sx: f64 = (0..n).map(|j| s[i + j * n] * x[j]).sum();
            assert!((sx - rhs[i]).abs() < 1e-10, "n = {n}");
        }
    }
}

#[test]
fn cholesky_stops_at_the_first_refused_pivot() {
    // [[1, 1], [1, 1]]: the second pivot is 0.
    let mut s = [1.0, 1.0, 1.0, 1.0];
    let mut seen = Vec::new();
    assert!(!cholesky_in_place(&mut s, 2, |d| {
        seen.push(d);
        d > 0.0
    }));
    assert_eq!(seen, [1.0, 0.0]);
}
