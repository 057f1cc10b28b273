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
    let n = v.len();
    out.fill(0.0);
    // Four rows per pass over `out`: a quarter of its loads and stores.
    let mut blocks = m.chunks_exact(4 * n);
    let mut vs = v.chunks_exact(4);
    for (blk, v4) in (&mut blocks).zip(&mut vs) {
        let (r0, rest) = blk.split_at(n);
        let (r1, rest) = rest.split_at(n);
        let (r2, r3) = rest.split_at(n);
        for ((((o, a), b), c), d) in out.iter_mut().zip(r0).zip(r1).zip(r2).zip(r3) {
            *o += (v4[0] * a + v4[1] * b) + (v4[2] * c + v4[3] * d);
        }
    }
    for (row, vk) in blocks.remainder().chunks_exact(n).zip(vs.remainder()) {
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
        // Sizes with and without whole blocks of four rows.
        for n in 1..11 {
            let m: Vec<f64> = (0..n * n)
                .map(|k| {
                    let (i, j) = (k / n, k % n);
                    1.0 / (1.0 + i as f64 + j as f64)
                })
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
}
