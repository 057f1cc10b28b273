//! The few dense vector kernels of the per-sample path, written over slices
//! so that the compiler drops the bounds checks (the vectors are short: a
//! fuzzy set count, a parameter count).

/// `aᵀb` over the common length, summed in order.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |s, (x, y)| s + x * y)
}

/// `y ← y + α x` over the common length.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `out = M v` for `M` row-major with `v.len()` columns.
#[inline]
pub(crate) fn matvec(m: &[f64], v: &[f64], out: &mut [f64]) {
    for (row, o) in m.chunks_exact(v.len()).zip(out.iter_mut()) {
        *o = dot(row, v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_plain_loops() {
        for len in 0..11 {
            let a: Vec<f64> = (0..len).map(|i| 0.3 * i as f64 - 1.0).collect();
            let b: Vec<f64> = (0..len).map(|i| 1.0 / (1.0 + i as f64)).collect();
            let plain: f64 = (0..len).map(|i| a[i] * b[i]).sum();
            assert!((dot(&a, &b) - plain).abs() < 1e-14);
            let mut y = b.clone();
            axpy(2.0, &a, &mut y);
            for i in 0..len {
                assert_eq!(y[i], b[i] + 2.0 * a[i]);
            }
        }
        let m = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let mut out = [0.0; 2];
        matvec(&m, &[1.0, 0.0, -1.0], &mut out);
        assert_eq!(out, [-2.0, -2.0]);
    }
}
