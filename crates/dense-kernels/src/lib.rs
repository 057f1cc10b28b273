//! The dense kernels of the per-sample paths, shared by `hammerstein-rls`,
//! `gpc-toeplitz` and `miqp-actuator` so each is written once.
//!
//! One argument order throughout, that of BLAS: scalars first, then the
//! inputs, the output last (`axpy(α, x, y)`: `y ← y + α x`). Vectors are
//! slices (so the compiler knows they do not alias and vectorises the loops
//! without per-element bounds checks); matrices are column-major `n × n`
//! slices. Nothing allocates, except the fallible constructors' helpers of
//! [`try_filled`] and its kin, which every constructor of the workspace
//! allocates through.
//!
//! The two dot products differ only in where the remainder of a length not
//! divisible by four is added; each caller keeps the summation order it
//! had, so every result is bit for bit what it was before the kernels were
//! shared.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod alloc;
pub use alloc::{
    try_copy, try_copy_matrix, try_filled, try_size, try_take, try_with_capacity, try_zeros,
    try_zeros_vector, AllocError,
};

/// `xᵀy` over the common length: four interleaved partial sums over the
/// whole blocks of four (which the compiler keeps in vector registers; one
/// running sum cannot be vectorised without reassociating it), the
/// remainder summed on its own, then
/// `((s₀ + s₂) + (s₁ + s₃)) + Σ_tail x_i y_i`.
///
/// ```
/// let x = [1.0, 2.0, 3.0, 4.0, 5.0];
/// assert_eq!(dense_kernels::dot(&x, &x), 55.0);
/// ```
#[inline]
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    let (lanes, xr, yr) = lanes(x, y);
    let tail = xr.iter().zip(yr).fold(0.0, |s, (a, b)| s + a * b);
    lanes + tail
}

/// `xᵀy` as [`dot`], except that the remainder is added term by term onto
/// the lanes' sum: `(((s₀ + s₂) + (s₁ + s₃)) + x_t y_t) + …` (the order of the
/// QP solver's kernels; the two differ only in rounding).
///
/// ```
/// let x = [1.0, 2.0, 3.0, 4.0, 5.0];
/// assert_eq!(dense_kernels::dot_serial_tail(&x, &x), 55.0);
/// ```
#[inline]
pub fn dot_serial_tail(x: &[f64], y: &[f64]) -> f64 {
    let (lanes, xr, yr) = lanes(x, y);
    xr.iter().zip(yr).fold(lanes, |s, (a, b)| s + a * b)
}

/// `(s₀ + s₂) + (s₁ + s₃)` over the whole blocks of four of the common
/// length, and the remainders of `x` and `y`.
#[inline]
fn lanes<'a>(x: &'a [f64], y: &'a [f64]) -> (f64, &'a [f64], &'a [f64]) {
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
    ((s[0] + s[2]) + (s[1] + s[3]), xr, yr)
}

/// `y ← y + α x` over the common length.
#[inline]
pub fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `y ← x₀ + α x` over the common length.
#[inline]
pub fn axpy_to(alpha: f64, x: &[f64], x0: &[f64], y: &mut [f64]) {
    for ((yi, x0i), xi) in y.iter_mut().zip(x0).zip(x) {
        *yi = x0i + alpha * xi;
    }
}

/// `y = M v` for `M` symmetric (`v.len()` columns, so rows and columns are
/// interchangeable), as the combination `Σ_k v_k M_k,:` of its rows
/// (contiguous, so it vectorises), four rows per pass over `y`.
#[inline]
pub fn symv(m: &[f64], v: &[f64], y: &mut [f64]) {
    let n = v.len();
    y.fill(0.0);
    // Four rows per pass over `y`: a quarter of its loads and stores.
    let mut blocks = m.chunks_exact(4 * n);
    let mut vs = v.chunks_exact(4);
    for (blk, v4) in (&mut blocks).zip(&mut vs) {
        let (r0, rest) = blk.split_at(n);
        let (r1, rest) = rest.split_at(n);
        let (r2, r3) = rest.split_at(n);
        for ((((o, a), b), c), d) in y.iter_mut().zip(r0).zip(r1).zip(r2).zip(r3) {
            *o += (v4[0] * a + v4[1] * b) + (v4[2] * c + v4[3] * d);
        }
    }
    for (row, vk) in blocks.remainder().chunks_exact(n).zip(vs.remainder()) {
        axpy(*vk, row, y);
    }
}

/// Overwrites the lower triangle of the symmetric `s` (`n × n`,
/// column-major; the strict upper triangle is neither read nor written) with
/// the Cholesky factor `L`, `s = L Lᵀ`. Returns `false` at the first pivot
/// (before its square root) that `accept` refuses, leaving `s` partly
/// overwritten; the caller's `accept` holds its definiteness tolerance and
/// its treatment of NaN.
///
/// Left-looking: column `j` of `L` from the columns before it, each update
/// running down a contiguous column, `s_ij − Σ_{k<j} L_ik L_jk` summed in the
/// order of `k`.
///
/// ```
/// let mut s = [4.0, 2.0, 2.0, 5.0];
/// assert!(dense_kernels::cholesky_in_place(&mut s, 2, |d| d > 0.0));
/// assert_eq!([s[0], s[1], s[3]], [2.0, 1.0, 2.0]);
/// ```
#[inline]
pub fn cholesky_in_place(s: &mut [f64], n: usize, mut accept: impl FnMut(f64) -> bool) -> bool {
    let s = &mut s[..n * n];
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
        if !accept(d) {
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

/// Solves `L Lᵀ x = b` in place (`x` holds `b` on entry) with the factor
/// from [`cholesky_in_place`]; both triangular solves run down the columns
/// of `L` (contiguous storage).
///
/// ```
/// let mut s = [4.0, 2.0, 2.0, 5.0];
/// assert!(dense_kernels::cholesky_in_place(&mut s, 2, |d| d > 0.0));
/// let mut x = [6.0, 7.0];
/// dense_kernels::cholesky_solve_in_place(&s, 2, &mut x);
/// assert_eq!(x, [1.0, 1.0]);
/// ```
pub fn cholesky_solve_in_place(l: &[f64], n: usize, x: &mut [f64]) {
    let (l, x) = (&l[..n * n], &mut x[..n]);
    // L y = b: y_k = b_k / L_kk, then b_i −= L_ik y_k below.
    // Columns by index, not `chunks_exact` (a division per call).
    for k in 0..n {
        let col = &l[k * n..(k + 1) * n];
        let (head, below) = x.split_at_mut(k + 1);
        let yk = head[k] / col[k];
        head[k] = yk;
        for (xi, &lik) in below.iter_mut().zip(&col[k + 1..]) {
            *xi -= lik * yk;
        }
    }
    // Lᵀ x = y: x_i = (y_i − Σ_{k>i} L_ki x_k) / L_ii.
    for i in (0..n).rev() {
        let col = &l[i * n..(i + 1) * n];
        let (head, after) = x.split_at_mut(i + 1);
        let mut v = head[i];
        for (&xk, &lki) in after.iter().zip(&col[i + 1..]) {
            v -= lki * xk;
        }
        head[i] = v / col[i];
    }
}
