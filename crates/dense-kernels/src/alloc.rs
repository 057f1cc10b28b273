//! Fallible allocation for constructors: every buffer a constructor of the
//! workspace allocates goes through these, so a refused allocation comes
//! back as [`AllocError`] (mapped by each crate to its `OutOfMemory`)
//! instead of the abort of `vec!`, `Vec::clone` or `DMatrix::zeros`.

use nalgebra::{DMatrix, DVector};

/// An allocation was refused, or a requested size overflows `usize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AllocError;

impl core::fmt::Display for AllocError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("a buffer could not be allocated")
    }
}

impl std::error::Error for AllocError {}

/// An empty vector with room for exactly `n` elements (`try_reserve_exact`).
///
/// ```
/// let v: Vec<u8> = dense_kernels::try_with_capacity(3).unwrap();
/// assert!(v.is_empty() && v.capacity() >= 3);
/// assert!(dense_kernels::try_with_capacity::<u64>(usize::MAX).is_err());
/// ```
pub fn try_with_capacity<T>(n: usize) -> Result<Vec<T>, AllocError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| AllocError)?;
    Ok(v)
}

/// `n` copies of `value` (the fallible `vec![value; n]`).
///
/// ```
/// assert_eq!(dense_kernels::try_filled(3, 0.5).unwrap(), vec![0.5; 3]);
/// ```
pub fn try_filled<T: Clone>(n: usize, value: T) -> Result<Vec<T>, AllocError> {
    let mut v = try_with_capacity(n)?;
    v.resize(n, value);
    Ok(v)
}

/// A copy of `x` (the fallible `x.to_vec()` and `Vec::clone`).
///
/// ```
/// assert_eq!(dense_kernels::try_copy(&[1.0, 2.0]).unwrap(), vec![1.0, 2.0]);
/// ```
pub fn try_copy<T: Clone>(x: &[T]) -> Result<Vec<T>, AllocError> {
    let mut v = try_with_capacity(x.len())?;
    v.extend_from_slice(x);
    Ok(v)
}

/// The next `n` items of `items`, fewer if it ends first, in a vector
/// reserved fallibly for `n` (the fallible `items.take(n).collect()`): how a
/// `load_state` stages the words it checks before it changes anything.
///
/// ```
/// let mut words = [1.0, 2.0, 3.0].into_iter();
/// assert_eq!(dense_kernels::try_take(&mut words, 2).unwrap(), vec![1.0, 2.0]);
/// assert_eq!(dense_kernels::try_take(&mut words, 2).unwrap(), vec![3.0]);
/// ```
pub fn try_take<T>(items: impl Iterator<Item = T>, n: usize) -> Result<Vec<T>, AllocError> {
    let mut v = try_with_capacity(n)?;
    // at most `n` items: the reserved room, so `extend` never reallocates
    v.extend(items.take(n));
    Ok(v)
}

/// `a · b`, the element count of a buffer; [`AllocError`] on overflow.
///
/// ```
/// assert_eq!(dense_kernels::try_size(3, 4), Ok(12));
/// assert!(dense_kernels::try_size(usize::MAX, 2).is_err());
/// ```
pub fn try_size(a: usize, b: usize) -> Result<usize, AllocError> {
    a.checked_mul(b).ok_or(AllocError)
}

/// A zero `rows × cols` matrix (the fallible `DMatrix::zeros`): the storage
/// is a vector reserved as above, which `DMatrix::from_vec` takes over
/// without copying.
///
/// ```
/// let m = dense_kernels::try_zeros(2, 3).unwrap();
/// assert_eq!(m, nalgebra::DMatrix::<f64>::zeros(2, 3));
/// ```
pub fn try_zeros(rows: usize, cols: usize) -> Result<DMatrix<f64>, AllocError> {
    Ok(DMatrix::from_vec(
        rows,
        cols,
        try_filled(try_size(rows, cols)?, 0.0)?,
    ))
}

/// A copy of `m` (the fallible `DMatrix::clone`).
pub fn try_copy_matrix(m: &DMatrix<f64>) -> Result<DMatrix<f64>, AllocError> {
    Ok(DMatrix::from_vec(
        m.nrows(),
        m.ncols(),
        try_copy(m.as_slice())?,
    ))
}

/// A zero vector of length `n` (the fallible `DVector::zeros`).
pub fn try_zeros_vector(n: usize) -> Result<DVector<f64>, AllocError> {
    Ok(DVector::from_vec(try_filled(n, 0.0)?))
}
