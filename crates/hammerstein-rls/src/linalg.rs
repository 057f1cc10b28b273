//! The few dense vector kernels of the per-sample path, written over slices
//! so that the compiler drops the bounds checks (the vectors are short: a
//! fuzzy set count, a parameter count).

/// `aᵀb` over the common length, in four interleaved partial sums (which
/// the compiler keeps in vector registers; a single running sum cannot be
/// vectorised without reassociating it).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut acc = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .fold(0.0, |s, (x, y)| s + x * y);
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    ((acc[0] + acc[2]) + (acc[1] + acc[3])) + tail
}

/// `y ← y + α x` over the common length.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `out = M v` for `M` symmetric, row-major with `v.len()` columns, as the
/// combination `Σ_k v_k M_k,:` of its rows (contiguous, so it vectorises).
#[inline]
pub(crate) fn symv(m: &[f64], v: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (row, vk) in m.chunks_exact(v.len()).zip(v) {
        axpy(*vk, row, out);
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
        let m = [2.0, 1.0, 3.0, 1.0, 5.0, 6.0, 3.0, 6.0, -1.0];
        let mut out = [0.0; 3];
        symv(&m, &[1.0, 0.0, -1.0], &mut out);
        assert_eq!(out, [-1.0, -5.0, 4.0]);
    }
}
