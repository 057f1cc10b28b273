//! Small conversions at the boundary: versioned structs, floating-point
//! classification by bits, borrowed arrays.

use core::mem::size_of;

use crate::status::{
    fail, try_status, FhgpcStatus, FHGPC_STATUS_BUFFER_TOO_SMALL, FHGPC_STATUS_NULL_POINTER,
    FHGPC_STATUS_OK,
};

/// Checks a versioned struct from C before it is read or written: NULL gives
/// `NULL_POINTER` (message `null_msg`), a `struct_size` other than
/// `sizeof(T)` gives `wrong_size` (message `size_msg`). Reads only the
/// leading `struct_size` field, so a shorter struct from a different version
/// is never read beyond its end.
///
/// # Safety
/// `p` is NULL or points to a struct whose first field is a `u32`.
pub(crate) unsafe fn check_struct<T>(
    p: *const T,
    wrong_size: FhgpcStatus,
    null_msg: &'static str,
    size_msg: &'static str,
) -> Result<(), FhgpcStatus> {
    if p.is_null() {
        return Err(fail(FHGPC_STATUS_NULL_POINTER, null_msg));
    }
    // SAFETY: non-NULL; every versioned struct starts with `uint32_t struct_size`.
    let declared = unsafe { p.cast::<u32>().read() };
    if usize::try_from(declared) != Ok(size_of::<T>()) {
        return Err(fail(wrong_size, size_msg));
    }
    Ok(())
}

/// The `sizeof` of every layout of a versioned struct `T` a caller may have
/// been built against: `T` itself and each older, shorter layout that ends
/// after one of `T`'s fields. `fields` are the `(offset, size)` of `T`'s
/// fields after `struct_size`, in order (structs only grow at the end). A
/// prefix whose rounding up to `T`'s alignment would cover part of the next
/// field is no layout (its `sizeof` equals that of a longer one).
pub(crate) const fn prefix_layouts<T, const N: usize>(fields: [(usize, usize); N]) -> [usize; N] {
    let align = core::mem::align_of::<T>();
    let mut out = [0; N];
    let mut i = 0;
    while i < N {
        let end = fields[i].0 + fields[i].1;
        let size = end.div_ceil(align) * align;
        let fits = i + 1 == N || size <= fields[i + 1].0;
        out[i] = if fits { size } else { 0 };
        i += 1;
    }
    out
}

/// The `struct_size` of a versioned struct that may be an older layout:
/// one of `layouts` and at most `sizeof(T)`; `NULL_POINTER` for NULL,
/// `wrong_size` otherwise.
///
/// # Safety
/// `p` is NULL or points to a struct whose first field is a `u32`.
unsafe fn layout_size<T>(
    p: *const T,
    layouts: &[usize],
    wrong_size: FhgpcStatus,
    null_msg: &'static str,
    size_msg: &'static str,
) -> Result<usize, FhgpcStatus> {
    if p.is_null() {
        return Err(fail(FHGPC_STATUS_NULL_POINTER, null_msg));
    }
    // SAFETY: non-NULL; every versioned struct starts with `uint32_t struct_size`.
    let declared = unsafe { p.cast::<u32>().read() };
    match usize::try_from(declared) {
        Ok(n) if n != 0 && layouts.contains(&n) && n <= size_of::<T>() => Ok(n),
        _ => Err(fail(wrong_size, size_msg)),
    }
}

/// Reads a versioned struct from C that may be an older, shorter layout:
/// `struct_size` must be one of `layouts` (see [`prefix_layouts`]); the
/// fields beyond it keep the values of `defaults`. NULL gives
/// `NULL_POINTER`, any other size `wrong_size`; nothing beyond
/// `struct_size` bytes is read.
///
/// # Safety
/// `p` is NULL or points to `struct_size` readable bytes, starting with
/// the `u32` `struct_size`.
pub(crate) unsafe fn read_prefix<T: Copy>(
    p: *const T,
    layouts: &[usize],
    defaults: T,
    wrong_size: FhgpcStatus,
    null_msg: &'static str,
    size_msg: &'static str,
) -> Result<T, FhgpcStatus> {
    // SAFETY: forwarded caller contract.
    let n = unsafe { layout_size(p, layouts, wrong_size, null_msg, size_msg) }?;
    let mut out = defaults;
    // SAFETY: `n <= sizeof(T)` bytes of the caller's struct onto a `T`
    // whose fields are plain numbers (any bit pattern is a value); the
    // prefix ends on a field boundary, so no field is half read.
    unsafe { core::ptr::copy_nonoverlapping(p.cast::<u8>(), (&mut out as *mut T).cast::<u8>(), n) };
    Ok(out)
}

/// The body of every `fhgpc_*_default`: checks `p` as [`check_struct`] does
/// and then writes `value()` into it, inside the panic boundary.
///
/// # Safety
/// `p` is NULL or points to a writable struct whose first field is a `u32`.
pub(crate) unsafe fn fill_default<T>(
    p: *mut T,
    wrong_size: FhgpcStatus,
    null_msg: &'static str,
    size_msg: &'static str,
    value: impl FnOnce() -> T,
) -> FhgpcStatus {
    crate::panic::guard(|| {
        // SAFETY: the caller's contract.
        try_status!(unsafe { check_struct(p, wrong_size, null_msg, size_msg) });
        // SAFETY: non-NULL and of the size this library knows.
        unsafe { p.write(value()) };
        FHGPC_STATUS_OK
    })
}

/// [`fill_default`] for a struct that may be an older, shorter layout (see
/// [`read_prefix`]): writes `value()`'s first `struct_size` bytes and keeps
/// the caller's `struct_size`.
///
/// # Safety
/// `p` is NULL or points to `struct_size` writable bytes, starting with
/// the `u32` `struct_size`.
pub(crate) unsafe fn fill_prefix<T>(
    p: *mut T,
    layouts: &[usize],
    wrong_size: FhgpcStatus,
    null_msg: &'static str,
    size_msg: &'static str,
    value: impl FnOnce() -> T,
) -> FhgpcStatus {
    crate::panic::guard(|| {
        // SAFETY: forwarded caller contract.
        let n = try_status!(unsafe { layout_size(p, layouts, wrong_size, null_msg, size_msg) });
        let v = value();
        // SAFETY: `n` bytes of a whole `T` into the caller's `n` writable
        // bytes, then its own struct_size back in place (`n` came from it).
        unsafe {
            core::ptr::copy_nonoverlapping((&v as *const T).cast::<u8>(), p.cast::<u8>(), n);
            p.cast::<u32>().write(n as u32);
        }
        FHGPC_STATUS_OK
    })
}

/// Copies each `src` into its caller buffer `(dst, len)`, all or nothing:
/// `NULL_POINTER` when a `dst` is NULL (message `null_msg`),
/// `BUFFER_TOO_SMALL` when a `len` is below its `src`'s length (message
/// `short_msg`), and nothing is written in either case. Longer buffers are
/// fine: the values beyond `src` are left alone.
///
/// # Safety
/// Each non-NULL `dst` points to `len` writable values, not aliased during
/// the call.
pub(crate) unsafe fn copy_out<const N: usize>(
    parts: [(&[f64], *mut f64, usize); N],
    null_msg: &'static str,
    short_msg: &'static str,
) -> FhgpcStatus {
    if parts.iter().any(|(_, dst, _)| dst.is_null()) {
        return fail(FHGPC_STATUS_NULL_POINTER, null_msg);
    }
    if parts.iter().any(|(src, _, len)| *len < src.len()) {
        return fail(FHGPC_STATUS_BUFFER_TOO_SMALL, short_msg);
    }
    for (src, dst, len) in parts {
        // SAFETY: non-NULL caller buffer of `len >= src.len()` values.
        if let Some(dst) = unsafe { slice_mut(dst, len) } {
            dst[..src.len()].copy_from_slice(src);
        }
    }
    FHGPC_STATUS_OK
}

/// `size_of::<T>()` as the `struct_size` field value.
pub(crate) fn size_u32<T>() -> u32 {
    to_u32(size_of::<T>())
}

/// The bits of `x`, opaque to the optimiser: without the barrier it may turn
/// an integer test of the bits back into a floating-point comparison (for
/// instance `bits == bits(-inf)` into `x == -inf`), which raises FE_INVALID
/// on a signalling NaN.
fn bits(x: f64) -> u64 {
    core::hint::black_box(x.to_bits())
}

/// Whether `x` is a NaN, quiet or signalling, decided from its bits: no
/// floating-point operation, so a signalling NaN raises no FE_INVALID.
pub(crate) fn is_nan_bits(x: f64) -> bool {
    bits(x) & !(1u64 << 63) > INFINITY_BITS
}

const INFINITY_BITS: u64 = 0x7ff0_0000_0000_0000;

/// `x`, with any NaN replaced by the canonical quiet NaN, so the numerics
/// behind the boundary never touch a signalling NaN.
pub(crate) fn quiet(x: f64) -> f64 {
    if is_nan_bits(x) {
        f64::NAN
    } else {
        x
    }
}

/// A `usize` count as C's `uint32_t`, saturating (the counts reported are far
/// below the limit; saturation keeps the conversion panic-free).
pub(crate) fn to_u32(x: usize) -> u32 {
    u32::try_from(x).unwrap_or(u32::MAX)
}

/// A C `uint32_t` size as `usize`, `None` if the platform cannot hold it.
pub(crate) fn to_usize(x: u32) -> Option<usize> {
    usize::try_from(x).ok()
}

/// The caller's array `(p, len)` as a slice; `None` for a NULL `p` with
/// `len > 0`. A NULL `p` with `len == 0` is the empty slice.
///
/// # Safety
/// A non-NULL `p` points to `len` readable, initialised values that stay
/// unchanged during the call.
pub(crate) unsafe fn slice<'a, T>(p: *const T, len: usize) -> Option<&'a [T]> {
    if p.is_null() {
        return (len == 0).then_some(&[]);
    }
    // SAFETY: the caller's contract.
    Some(unsafe { core::slice::from_raw_parts(p, len) })
}

/// The caller's writable array `(p, len)`; as [`slice`].
///
/// # Safety
/// A non-NULL `p` points to `len` writable values, not aliased during the
/// call.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, len: usize) -> Option<&'a mut [T]> {
    if p.is_null() {
        return (len == 0).then_some(&mut []);
    }
    // SAFETY: the caller's contract.
    Some(unsafe { core::slice::from_raw_parts_mut(p, len) })
}

/// The largest magnitude of any value crossing the boundary (docs/ABI.md: set
/// points, measurements, configuration values, model coefficients).
pub(crate) const MAX_MAGNITUDE: f64 = fhgpc::MAX_MAGNITUDE;

/// Whether `x` is a number within `±MAX_MAGNITUDE`, decided on the bits
/// alone: for non-negative doubles the order of the bit patterns is the order
/// of the values, and NaNs and infinities lie above every finite pattern. No
/// floating-point comparison happens (the compiler may evaluate comparisons
/// speculatively, and vector compares raise FE_INVALID even on quiet NaNs).
pub(crate) fn is_bounded(x: f64) -> bool {
    bits(x) & !(1u64 << 63) <= MAX_MAGNITUDE.to_bits()
}

/// The index of the first value that is NaN, infinite or beyond
/// `±MAX_MAGNITUDE`.
pub(crate) fn first_unbounded(xs: &[f64]) -> Option<usize> {
    xs.iter().position(|&x| !is_bounded(x))
}

/// Which infinity, if any, an array of C doubles may hold besides numbers
/// within `±MAX_MAGNITUDE`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Infinity {
    None,
    Plus,
    Minus,
}

/// Whether every value is a number within `±MAX_MAGNITUDE` or the allowed
/// infinity, decided on the bits alone (see [`is_bounded`]).
pub(crate) fn all_admissible(xs: &[f64], allowed: Infinity) -> bool {
    let inf = match allowed {
        Infinity::None => None,
        Infinity::Plus => Some(f64::INFINITY.to_bits()),
        Infinity::Minus => Some(f64::NEG_INFINITY.to_bits()),
    };
    xs.iter().all(|&x| {
        let b = bits(x);
        b & !(1u64 << 63) <= MAX_MAGNITUDE.to_bits() || Some(b) == inf
    })
}

/// `x`, opaque to the optimiser. Placed after a bit-level check, it keeps the
/// compiler from evaluating later floating-point comparisons on the value
/// before the check has rejected NaNs (it may otherwise compute both sides
/// of a `||` branch-free, and a comparison on a NaN raises FE_INVALID).
pub(crate) fn checked<T>(x: T) -> T {
    core::hint::black_box(x)
}
