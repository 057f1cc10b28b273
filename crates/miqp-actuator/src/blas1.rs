//! Level-1 kernels for the hot loops of the dual active-set solver, written
//! over slices passed as arguments (so the compiler knows they do not alias
//! and vectorises them) and without per-element bounds checks.

/// `y ← y + a x` over the common length.
#[inline]
pub(crate) fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// `y ← x0 + a x` over the common length.
#[inline]
pub(crate) fn axpy_to(y: &mut [f64], x0: &[f64], a: f64, x: &[f64]) {
    for ((yi, x0i), xi) in y.iter_mut().zip(x0).zip(x) {
        *yi = x0i + a * xi;
    }
}

/// `xᵀy` over the common length, with four partial sums (vectorisable; the
/// summation order differs from the sequential one only in rounding).
#[inline]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let len = x.len().min(y.len());
    let (x, y) = (&x[..len], &y[..len]);
    let mut s = [0.0f64; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        s[0] += a[0] * b[0];
        s[1] += a[1] * b[1];
        s[2] += a[2] * b[2];
        s[3] += a[3] * b[3];
    }
    let mut r = (s[0] + s[2]) + (s[1] + s[3]);
    for (a, b) in xr.iter().zip(yr) {
        r += a * b;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_and_axpy_match_the_sums() {
        for len in 0..11 {
            let x: Vec<f64> = (0..len).map(|i| 1.0 + i as f64).collect();
            let y: Vec<f64> = (0..len).map(|i| 0.5 - i as f64).collect();
            let want: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
            assert_eq!(dot(&x, &y), want);
            let mut z = y.clone();
            axpy(&mut z, 2.0, &x);
            let mut w = vec![0.0; len];
            axpy_to(&mut w, &y, 2.0, &x);
            for i in 0..len {
                assert_eq!(z[i], y[i] + 2.0 * x[i]);
                assert_eq!(w[i], z[i]);
            }
        }
    }
}
