//! `fhgpc_inverse_*`: the adaptive inverse of the static nonlinearity on its
//! own (`fuzzy_inverse::AdaptiveInverse`, seed 4.6-4.6.1.3, Fig 4.10-4.13).
//!
//! For the forward model `f(u) = sum_j mu_j(u) d_j` on the cores
//! `c_1 < ... < c_n`, the exact inverse is piecewise linear through the knots
//! `(d_j, c_j)` (non-monotone consequents are first projected onto the
//! nearest monotone ones); the adaptive inverse is
//! `u = sat(g_theta(v) + z)` with consequents `theta` learned by RLS and a
//! feedback correction `z` integrated with gain `xi`. It starts at the exact
//! inverse (`theta_j = c_j`, `z = 0`).
//!
//! Handles are not shared between threads without external locking;
//! different handles may be used from different threads at once.

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, Error, Inversion};

use crate::ffi::{checked, copy_out, is_bounded};
use crate::fuzzy::{consequents_from_c, new_consequents, partition_from_c};
use crate::panic::{construct, free, with_mut, with_ref, Opaque};
use crate::status::{
    constructor_error, fail, invalid_config, try_status, FhgpcStatus, FHGPC_STATUS_INVALID_INPUT,
    FHGPC_STATUS_NULL_POINTER, FHGPC_STATUS_OK,
};

/// An adaptive fuzzy inverse (opaque).
pub struct FhgpcInverse {
    _private: [u8; 0],
}

impl Opaque for FhgpcInverse {
    type Inner = AdaptiveInverse;
}

/// Creates the inverse of the forward model with the `n_sets` strictly
/// increasing `cores` and the `consequents` (both copied), with feedback
/// error gain `xi`. On success `*out` is a new handle (free it with
/// `fhgpc_inverse_free`), on failure NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`out`, `cores` or
/// `consequents`); `INVALID_CONFIG` (`n_sets` not in `2..=64`, a value NaN,
/// infinite or beyond `1e12`, cores not increasing by at least `1e-12`,
/// `xi` not in `[0, 2)`: the last-error message says which); `OUT_OF_MEMORY` (a
/// copy or a buffer could not be allocated: nothing created); `INTERNAL`.
///
/// Not real-time safe: allocates.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_new(
    cores: *const f64,
    consequents: *const f64,
    n_sets: usize,
    xi: f64,
    out: *mut *mut FhgpcInverse,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        construct(out, || {
            const WHAT: &str = "inverse_new";
            if cores.is_null() || consequents.is_null() {
                return Err(fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "inverse_new: cores or consequents is NULL",
                ));
            }
            if !(2..=64).contains(&n_sets) {
                return Err(invalid_config(WHAT, "n_sets must be in 2..=64"));
            }
            let partition = partition_from_c(cores, n_sets, WHAT)?;
            let d = consequents_from_c(consequents, n_sets, WHAT)?;
            if !is_bounded(xi) || !(0.0..2.0).contains(&checked(xi)) {
                return Err(invalid_config(WHAT, "xi must be in [0, 2)"));
            }
            let settings = AdaptiveSettings {
                xi,
                ..AdaptiveSettings::default()
            };
            AdaptiveInverse::new(partition, d, settings).map_err(|e| constructor_error(WHAT, e))
        })
    }
}

/// Frees an inverse; NULL is a no-op.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_free(inverse: *mut FhgpcInverse) {
    // SAFETY: forwarded caller contract.
    unsafe { free(inverse) }
}

/// The body of `fhgpc_inverse_invert` and `_invert_exact`: `map` is the
/// inversion they differ by; the messages name the call.
///
/// # Safety
/// As for `fhgpc_inverse_invert`.
unsafe fn invert_with(
    inverse: *const FhgpcInverse,
    v: f64,
    u_out: *mut f64,
    clipped: *mut u32,
    map: impl FnOnce(&AdaptiveInverse, f64) -> Result<Inversion, Error>,
    [null_msg, bad_msg]: [&'static str; 2],
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(inverse, |inv| {
            if u_out.is_null() {
                return fail(FHGPC_STATUS_NULL_POINTER, null_msg);
            }
            if !is_bounded(v) {
                return fail(FHGPC_STATUS_INVALID_INPUT, bad_msg);
            }
            let Ok(r) = map(inv, checked(v)) else {
                return fail(FHGPC_STATUS_INVALID_INPUT, bad_msg);
            };
            u_out.write(r.u);
            if !clipped.is_null() {
                clipped.write(u32::from(r.clipped));
            }
            FHGPC_STATUS_OK
        })
    }
}

/// The adaptive inverse `u = sat(g_theta(v) + z)`, saturated to
/// `[c_1, c_n]`, into `*u_out`; `*clipped` (when not NULL) is 1 when `v` is
/// outside the reachable range or `u` saturated, else 0.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`v` NaN, infinite or beyond
/// `1e12`; nothing written); `NULL_POINTER` (`inverse` or `u_out`);
/// `INTERNAL`.
///
/// Real-time safe: no allocation, `O(log n_sets)`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_invert(
    inverse: *const FhgpcInverse,
    v: f64,
    u_out: *mut f64,
    clipped: *mut u32,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        invert_with(
            inverse,
            v,
            u_out,
            clipped,
            |inv, v| inv.invert(v),
            [
                "inverse_invert: u_out is NULL",
                "inverse_invert: v is NaN, infinite or beyond 1e12",
            ],
        )
    }
}

/// The exact inverse of the current forward consequents (projected onto
/// monotone ones when they are not), without the learned consequents and the
/// correction: `u` on the knots `(d_j, c_j)`, clipped to the extreme core
/// outside the reachable range. Arguments and statuses as for
/// `fhgpc_inverse_invert`.
///
/// Real-time safe: no allocation, `O(log n_sets)`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_invert_exact(
    inverse: *const FhgpcInverse,
    v: f64,
    u_out: *mut f64,
    clipped: *mut u32,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        invert_with(
            inverse,
            v,
            u_out,
            clipped,
            |inv, v| inv.forward_model().invert(v),
            [
                "inverse_invert_exact: u_out is NULL",
                "inverse_invert_exact: v is NaN, infinite or beyond 1e12",
            ],
        )
    }
}

/// One adaptation step after the input `u_applied` (what the actuator really
/// did, in `[c_1, c_n]`) was applied for the demand `v`, with
/// `v_model = f(u_applied)` from the forward model: RLS on
/// `(mu~(v_model), u_applied)`, then `z <- z + xi (v - v_model) / K(u_applied)`
/// (held while `v` is unreachable or `u_applied` sits at a bound the step
/// would push past), `K` the floored local gain.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (a value NaN, infinite or
/// beyond `1e12`, or `u_applied` outside `[c_1, c_n]`; nothing changed);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, `O(n_sets^2)`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_adapt(
    inverse: *mut FhgpcInverse,
    v: f64,
    u_applied: f64,
    v_model: f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(inverse, |inv| {
            if !is_bounded(v) || !is_bounded(u_applied) || !is_bounded(v_model) {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "inverse_adapt: a value is NaN, infinite or beyond 1e12",
                );
            }
            let c = inv.forward_model().partition().cores();
            if !(c[0]..=c[c.len() - 1]).contains(&checked(u_applied)) {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "inverse_adapt: u_applied outside [c_1, c_n]",
                );
            }
            match inv.adapt(v, u_applied, v_model) {
                Ok(_) => FHGPC_STATUS_OK,
                Err(_) => fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "inverse_adapt: rejected by the inverse; nothing changed",
                ),
            }
        })
    }
}

/// Moves the inverse's antecedent sets to new forward consequents
/// `d[0 .. n_sets]` (every sample, from the identifier). The correction is
/// kept, and so is every learned consequent whose set has not moved since
/// it was last anchored; a set whose core moved (by more than the
/// re-anchoring tolerance, 0 by default) is re-anchored: its consequent
/// becomes its forward core `c_j`, the exact inverse of the new model, and
/// its covariance restarts, since what was learned belongs to the old core.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`len != n_sets`, a value
/// NaN, infinite or beyond `1e12`; nothing changed); `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation, `O(n_sets)` plus `O(n_sets)` per
/// re-anchored set.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_set_forward(
    inverse: *mut FhgpcInverse,
    d: *const f64,
    len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(inverse, |inv| {
            let d = try_status!(new_consequents(
                d,
                len,
                inv.consequents().len(),
                "inverse_set_forward: d is NULL",
                "inverse_set_forward: len != n_sets, or a value NaN, infinite or beyond 1e12",
            ));
            match inv.set_forward(d) {
                Ok(_) => FHGPC_STATUS_OK,
                Err(_) => fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "inverse_set_forward: rejected by the inverse; nothing changed",
                ),
            }
        })
    }
}

/// Copies the applied inverse consequents `theta_j` (`n_sets` values, in the
/// core order of the forward model: the learned estimate, projected onto
/// non-decreasing values within the input range, so equal to it unless it
/// is out of order or out of range) into `theta[0 .. len]` and, when
/// `z_out` is not NULL, the feedback correction `z` into `*z_out`.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (nothing written);
/// `NULL_POINTER` (`inverse` or `theta`); `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_inverse_state(
    inverse: *const FhgpcInverse,
    theta: *mut f64,
    len: usize,
    z_out: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(inverse, |inv| {
            let status = copy_out(
                [(inv.consequents(), theta, len)],
                "inverse_state: theta is NULL",
                "inverse_state: len < n_sets",
            );
            if status == FHGPC_STATUS_OK && !z_out.is_null() {
                z_out.write(inv.correction());
            }
            status
        })
    }
}
