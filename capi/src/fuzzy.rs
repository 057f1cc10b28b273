//! `fhgpc_fuzzy_*`: the 0th-order Takagi-Sugeno model of the static
//! nonlinearity on its own (`ts_fuzzy::SingletonModel`):
//! `f(u) = sum_j mu_j(u) d_j` over a triangular Ruspini partition with cores
//! `c_1 < ... < c_n` (seed 3.10, 3.12).
//!
//! Handles are not shared between threads without external locking;
//! different handles may be used from different threads at once.

use ts_fuzzy::{Partition, SingletonModel};

use crate::ffi::{checked, copy_out, first_unbounded, is_nan_bits, slice, slice_mut};
use crate::panic::{construct, free, with_mut, with_ref, Opaque};
use crate::status::{
    constructor_error, fail, invalid_config, try_copy, try_status, FhgpcStatus,
    FHGPC_STATUS_BUFFER_TOO_SMALL, FHGPC_STATUS_INVALID_INPUT, FHGPC_STATUS_NULL_POINTER,
    FHGPC_STATUS_OK,
};

/// A singleton fuzzy model (opaque).
pub struct FhgpcFuzzy {
    _private: [u8; 0],
}

impl Opaque for FhgpcFuzzy {
    type Inner = SingletonModel;
}

/// The smallest distance between neighbouring cores: with every value within
/// `±1e12` it keeps every slope `(d_{j+1} - d_j) / (c_{j+1} - c_j)` finite,
/// so no evaluation can overflow.
pub(crate) const MIN_CORE_SPACING: f64 = 1e-12;

/// Checks cores from C before they reach `ts_fuzzy`: every value a number
/// within `±1e12`, cores at least `MIN_CORE_SPACING` apart.
fn check_cores(cores: &[f64]) -> Result<(), String> {
    if let Some(i) = first_unbounded(cores) {
        return Err(format!("cores[{i}] is NaN, infinite or beyond 1e12"));
    }
    if let Some(i) = cores
        .windows(2)
        .position(|w| w[1] - w[0] < MIN_CORE_SPACING)
    {
        return Err(format!(
            "cores[{}] is not at least 1e-12 above cores[{i}]",
            i + 1
        ));
    }
    Ok(())
}

/// The partition over the caller's `n_sets` cores (copied), checked by
/// [`check_cores`] first; a failure is `INVALID_CONFIG` with the message
/// `"{what}: ..."` naming the index (construction time: allocates).
///
/// # Safety
/// `cores` points to `n_sets` readable values.
pub(crate) unsafe fn partition_from_c(
    cores: *const f64,
    n_sets: usize,
    what: &str,
) -> Result<Partition, FhgpcStatus> {
    // SAFETY: the caller's contract.
    let c = unsafe { core::slice::from_raw_parts(cores, n_sets) };
    check_cores(c).map_err(|m| invalid_config(what, m))?;
    Partition::new(try_copy(c)?).map_err(|e| constructor_error(what, e))
}

/// The caller's `n` consequents, each a number within `±1e12`; otherwise
/// `INVALID_CONFIG` with the message naming the index (construction time).
///
/// # Safety
/// `d` points to `n` readable values that stay unchanged during the call.
pub(crate) unsafe fn consequents_from_c<'a>(
    d: *const f64,
    n: usize,
    what: &str,
) -> Result<&'a [f64], FhgpcStatus> {
    // SAFETY: the caller's contract.
    let d = unsafe { core::slice::from_raw_parts(d, n) };
    match first_unbounded(d) {
        Some(i) => Err(invalid_config(
            what,
            format_args!("consequents[{i}] is NaN, infinite or beyond 1e12"),
        )),
        None => Ok(d),
    }
}

/// The per-sample replacement of a model's `n` consequents by the caller's
/// `d[0 .. len]`: NULL `d` is `NULL_POINTER` (message `null_msg`), a length
/// other than `n` or a value NaN, infinite or beyond `1e12` is
/// `INVALID_INPUT` (message `bad_msg`).
///
/// # Safety
/// A non-NULL `d` points to `len` readable values that stay unchanged
/// during the call.
pub(crate) unsafe fn new_consequents<'a>(
    d: *const f64,
    len: usize,
    n: usize,
    null_msg: &'static str,
    bad_msg: &'static str,
) -> Result<&'a [f64], FhgpcStatus> {
    if d.is_null() {
        return Err(fail(FHGPC_STATUS_NULL_POINTER, null_msg));
    }
    // SAFETY: non-NULL; the caller's contract.
    match unsafe { slice(d, len) } {
        Some(d) if d.len() == n && first_unbounded(d).is_none() => Ok(d),
        _ => Err(fail(FHGPC_STATUS_INVALID_INPUT, bad_msg)),
    }
}

/// `u` moved onto `[c_1, c_n]`: the memberships, value and slope beyond the
/// outer cores equal those at them (flat shoulders, outer segment slope), and
/// the lookup then never converts an out-of-range float to an integer (which
/// would raise FE_INVALID).
pub(crate) fn onto_cores(p: &Partition, u: f64) -> f64 {
    let c = p.cores();
    checked(u).clamp(c[0], c[c.len() - 1])
}

/// Creates a model from `n_sets` strictly increasing `cores` and one
/// consequent per core (both arrays of length `n_sets`, copied); on success
/// `*out` is a new handle (free it with `fhgpc_fuzzy_free`), on failure NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`out`, `cores` or
/// `consequents` NULL); `INVALID_CONFIG` (`n_sets < 2`, a value NaN,
/// infinite or beyond `1e12`, cores not increasing by at least `1e-12`: the
/// last-error message names the index); `OUT_OF_MEMORY` (a
/// copy or a buffer could not be allocated: nothing created); `INTERNAL`.
///
/// Not real-time safe: allocates.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_new(
    cores: *const f64,
    consequents: *const f64,
    n_sets: usize,
    out: *mut *mut FhgpcFuzzy,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        construct(out, || {
            if cores.is_null() || consequents.is_null() {
                return Err(fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "fuzzy_new: cores or consequents is NULL",
                ));
            }
            // SAFETY: non-NULL caller arrays of n_sets values.
            let partition = partition_from_c(cores, n_sets, "fuzzy_new")?;
            let d = consequents_from_c(consequents, n_sets, "fuzzy_new")?;
            SingletonModel::new(partition, try_copy(d)?)
                .map_err(|e| constructor_error("fuzzy_new", e))
        })
    }
}

/// Frees a model; NULL is a no-op.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_free(fuzzy: *mut FhgpcFuzzy) {
    // SAFETY: forwarded caller contract.
    unsafe { free(fuzzy) }
}

/// Writes the number of fuzzy sets into `*n_sets_out`.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_n_sets(
    fuzzy: *const FhgpcFuzzy,
    n_sets_out: *mut usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(fuzzy, |m| {
            if n_sets_out.is_null() {
                return fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "fuzzy_n_sets: n_sets_out is NULL",
                );
            }
            n_sets_out.write(m.partition().len());
            FHGPC_STATUS_OK
        })
    }
}

/// Checks a per-call `u`: NaN (by bits) is rejected; infinities and huge
/// values are fine (they sit on a shoulder).
fn check_u(u: f64, msg: &'static str) -> Result<(), FhgpcStatus> {
    if is_nan_bits(u) {
        return Err(fail(FHGPC_STATUS_INVALID_INPUT, msg));
    }
    Ok(())
}

/// Writes the dense membership vector `mu_1(u) .. mu_n(u)` (3.10) into
/// `mu[0 .. n_sets]`; `mu_len` is the buffer's length. At most two entries are
/// non-zero and they sum to 1; beyond the outer cores the outer set has
/// membership 1.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`u` NaN; nothing written);
/// `BUFFER_TOO_SMALL` (`mu_len < n_sets`; nothing written); `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation, time linear in `n_sets`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_memberships(
    fuzzy: *const FhgpcFuzzy,
    u: f64,
    mu: *mut f64,
    mu_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(fuzzy, |m| {
            if mu.is_null() {
                return fail(FHGPC_STATUS_NULL_POINTER, "fuzzy_memberships: mu is NULL");
            }
            try_status!(check_u(u, "fuzzy_memberships: u is NaN"));
            let p = m.partition();
            let n = p.len();
            let short = "fuzzy_memberships: mu_len < n_sets";
            let Some(mu) = slice_mut(mu, mu_len).filter(|b| b.len() >= n) else {
                return fail(FHGPC_STATUS_BUFFER_TOO_SMALL, short);
            };
            match p.memberships_into(onto_cores(p, u), &mut mu[..n]) {
                Ok(()) => FHGPC_STATUS_OK,
                Err(_) => fail(FHGPC_STATUS_BUFFER_TOO_SMALL, short),
            }
        })
    }
}

/// Writes `f(u) = sum_j mu_j(u) d_j` (3.12) into `*value_out`: exactly
/// `d_j` at core `c_j`, `d_1` / `d_n` beyond the outer cores.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`u` NaN; nothing written);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, constant time for evenly spaced cores
/// (logarithmic in `n_sets` otherwise).
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_eval(
    fuzzy: *const FhgpcFuzzy,
    u: f64,
    value_out: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(fuzzy, |m| {
            if value_out.is_null() {
                return fail(FHGPC_STATUS_NULL_POINTER, "fuzzy_eval: value_out is NULL");
            }
            try_status!(check_u(u, "fuzzy_eval: u is NaN"));
            value_out.write(m.eval(onto_cores(m.partition(), u)));
            FHGPC_STATUS_OK
        })
    }
}

/// Writes the local slope `f'(u)` into `*slope_out`: on `[c_j, c_{j+1})`
/// it is `(d_{j+1} - d_j) / (c_{j+1} - c_j)` (the right derivative at an
/// inner core); before the first core and from the last core on, the slope
/// of the outer segment (not the 0 of the flat shoulder).
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`u` NaN; nothing written);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, constant time for evenly spaced cores.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_slope(
    fuzzy: *const FhgpcFuzzy,
    u: f64,
    slope_out: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(fuzzy, |m| {
            if slope_out.is_null() {
                return fail(FHGPC_STATUS_NULL_POINTER, "fuzzy_slope: slope_out is NULL");
            }
            try_status!(check_u(u, "fuzzy_slope: u is NaN"));
            slope_out.write(m.slope(onto_cores(m.partition(), u)));
            FHGPC_STATUS_OK
        })
    }
}

/// Replaces the consequents by `d[0 .. d_len]` (`d_len == n_sets`) in place.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`d_len != n_sets`, or a value
/// NaN, infinite or beyond `1e12`; the model is unchanged); `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation, time linear in `n_sets`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_set_consequents(
    fuzzy: *mut FhgpcFuzzy,
    d: *const f64,
    d_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(fuzzy, |m| {
            let d = try_status!(new_consequents(
                d,
                d_len,
                m.partition().len(),
                "fuzzy_set_consequents: d is NULL",
                "fuzzy_set_consequents: d_len != n_sets, or a value NaN, infinite or beyond 1e12",
            ));
            match m.set_consequents(d) {
                Ok(()) => FHGPC_STATUS_OK,
                Err(_) => fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "fuzzy_set_consequents: rejected by the model",
                ),
            }
        })
    }
}

/// Copies the consequents into `d[0 .. n_sets]` (`d_len` is the buffer's
/// length).
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (`d_len < n_sets`, nothing
/// written); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, time linear in `n_sets`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_fuzzy_consequents(
    fuzzy: *const FhgpcFuzzy,
    d: *mut f64,
    d_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(fuzzy, |m| {
            copy_out(
                [(m.consequents(), d, d_len)],
                "fuzzy_consequents: d is NULL",
                "fuzzy_consequents: d_len < n_sets",
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cores_are_checked_before_ts_fuzzy() {
        assert!(check_cores(&[0.0, 0.5, 1.0]).is_ok());
        assert!(check_cores(&[0.0, f64::from_bits(0x7ff0_0000_0000_0001)]).is_err());
        assert!(check_cores(&[0.0, 2e12]).is_err());
        assert!(check_cores(&[0.0, 1e-13]).is_err());
        assert!(check_cores(&[1.0, 0.0]).is_err());
    }

    #[test]
    fn clamping_onto_the_cores_keeps_value_and_slope() {
        let p = Partition::new(vec![0.0, 1.0, 3.0]).unwrap();
        let m = SingletonModel::new(p.clone(), vec![2.0, 4.0, 0.0]).unwrap();
        for u in [-1e300, -5.0, 7.0, 1e300] {
            let c = onto_cores(&p, u);
            assert_eq!(m.eval(c), m.eval(u));
            assert_eq!(m.slope(c), m.slope(u));
        }
        assert_eq!(onto_cores(&p, f64::INFINITY), 3.0);
        assert_eq!(onto_cores(&p, f64::NEG_INFINITY), 0.0);
    }
}
