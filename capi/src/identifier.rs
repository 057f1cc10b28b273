//! `fhgpc_identifier_*`: the online fuzzy Hammerstein identifier on its own
//! (`hammerstein_rls::FhIdentifier`, Algorithm 3.1 of the seed): RLS on the
//! generalised regressor (3.19-3.22), projection onto the Hammerstein
//! structure (3.24-3.29) and extraction at unity gain, for the model
//! `y(k) = sum_i a_i y(k-i) + sum_j b_j v(k-nd-j)`, `v = sum_s d_s mu_s(u)`,
//! `sum b = 1 - sum a`.
//!
//! Handles are not shared between threads without external locking;
//! different handles may be used from different threads at once.

use hammerstein_rls::{
    CovarianceBound, Error, FhIdentifier, IdentifierSettings, RlsSettings, Structure,
};

use crate::ffi::{checked, copy_out, is_bounded};
use crate::fuzzy::{onto_cores, partition_from_c};
use crate::panic::{construct, free, with_mut, with_ref, Opaque};
use crate::status::{
    constructor_error, fail, invalid_config, FhgpcStatus, FHGPC_STATUS_INVALID_INPUT,
    FHGPC_STATUS_NULL_POINTER, FHGPC_STATUS_NUMERICAL, FHGPC_STATUS_OK,
};

/// An online fuzzy Hammerstein identifier (opaque).
pub struct FhgpcIdentifier {
    _private: [u8; 0],
}

impl Opaque for FhgpcIdentifier {
    type Inner = FhIdentifier;
}

/// Creates an identifier for `na` output lags, `nb` input lags and dead time
/// `nd`, over the fuzzy sets with the `n_sets` strictly increasing `cores`
/// (copied), with RLS forgetting factor `forgetting` and initial covariance
/// `P(0) = p0 I`; the diagonal of the covariance is capped at `p0` (so an
/// unexcited direction cannot wind up under forgetting). The model starts at
/// `a = 0`, `b = (1, 0, ...)`, `d = 0`. On success `*out` is a new handle
/// (free it with `fhgpc_identifier_free`), on failure NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`out` or `cores`);
/// `INVALID_CONFIG` (`na` or `nb` not in `1..=8`, `nd > 255`, `n_sets` not
/// in `2..=64`, cores not numbers within `1e12` increasing by at least
/// `1e-12`, `forgetting` not in `[0.9, 1]`, `p0` not in `[1e-12, 1e12]`: the
/// last-error message says which); `OUT_OF_MEMORY` (a
/// copy or a buffer could not be allocated: nothing created); `INTERNAL`.
///
/// Not real-time safe: allocates every workspace.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_identifier_new(
    na: u32,
    nb: u32,
    nd: u32,
    cores: *const f64,
    n_sets: usize,
    forgetting: f64,
    p0: f64,
    out: *mut *mut FhgpcIdentifier,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        construct(out, || {
            const WHAT: &str = "identifier_new";
            if cores.is_null() {
                return Err(fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "identifier_new: cores is NULL",
                ));
            }
            let (na, nb, nd) = (na as usize, nb as usize, nd as usize);
            if !(1..=8).contains(&na) || !(1..=8).contains(&nb) || nd > 255 {
                return Err(invalid_config(
                    WHAT,
                    "na and nb must be in 1..=8 and nd at most 255",
                ));
            }
            if !(2..=64).contains(&n_sets) {
                return Err(invalid_config(WHAT, "n_sets must be in 2..=64"));
            }
            let partition = partition_from_c(cores, n_sets, WHAT)?;
            if !is_bounded(forgetting) || !is_bounded(p0) || checked(p0) < 1e-12 {
                return Err(invalid_config(
                    WHAT,
                    "forgetting must be in [0.9, 1] and p0 in [1e-12, 1e12]",
                ));
            }
            let settings = IdentifierSettings {
                rls: RlsSettings {
                    lambda: forgetting,
                    p0,
                    covariance_bound: CovarianceBound::Diagonal { p_max: p0 },
                    variable_forgetting: None,
                },
                ..IdentifierSettings::default()
            };
            FhIdentifier::new(partition, Structure { na, nb, nd }, settings)
                .map_err(|e| constructor_error(WHAT, e))
        })
    }
}

/// Frees an identifier; NULL is a no-op.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_identifier_free(id: *mut FhgpcIdentifier) {
    // SAFETY: forwarded caller contract.
    unsafe { free(id) }
}

/// One sample: `u` is the input `u(k-1)` applied during the last sample, `y`
/// the measurement `y(k)`. Updates the estimate (once the history holds
/// `max(na, nd + nb)` samples) and the extracted model.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`u` or `y` NaN, infinite or
/// beyond `1e12`; nothing changed); `NUMERICAL` (the update overflowed;
/// nothing changed); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation (even on failure); time
/// `O((na + nb n_sets)^2)`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_identifier_update(
    id: *mut FhgpcIdentifier,
    u: f64,
    y: f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(id, |ident| {
            if !is_bounded(u) || !is_bounded(y) {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "identifier_update: u or y is NaN, infinite or beyond 1e12",
                );
            }
            // Beyond the outer cores the memberships are those at them.
            let u = onto_cores(ident.partition(), u);
            match ident.update(u, y) {
                Ok(_) => FHGPC_STATUS_OK,
                Err(Error::Overflow) => fail(
                    FHGPC_STATUS_NUMERICAL,
                    "identifier_update: the update overflowed; nothing changed",
                ),
                Err(_) => fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "identifier_update: u or y rejected",
                ),
            }
        })
    }
}

/// Copies the identified model into `a[na]`, `b[nb]` (`sum b = 1 - sum a`)
/// and `d[n_sets]` (consequents at the cores); the `*_len` are the buffers'
/// lengths.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (nothing written);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_identifier_model(
    id: *const FhgpcIdentifier,
    a: *mut f64,
    a_len: usize,
    b: *mut f64,
    b_len: usize,
    d: *mut f64,
    d_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(id, |ident| {
            copy_out(
                [
                    (ident.a(), a, a_len),
                    (ident.b(), b, b_len),
                    (ident.d(), d, d_len),
                ],
                "identifier_model: a, b or d is NULL",
                "identifier_model: a buffer is shorter than na, nb or n_sets",
            )
        })
    }
}

/// Copies the unconstrained estimate of the generalised model (3.20),
/// `theta = (a_1 .. a_na, c_11 .. c_1N, .., c_nb1 .. c_nbN)` with
/// `c_js ~ b_j d_s`, `na + nb n_sets` values, into `theta[0 .. len]`. With
/// forgetting 1 it is the least-squares fit of `y(k)` on the regressor
/// `(y(k-1) .. y(k-na), mu(u(k-nd-1)), .., mu(u(k-nd-nb)))`, regularised by
/// `1/p0`.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (nothing written);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_identifier_theta(
    id: *const FhgpcIdentifier,
    theta: *mut f64,
    len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(id, |ident| {
            copy_out(
                [(ident.theta_gfh(), theta, len)],
                "identifier_theta: theta is NULL",
                "identifier_theta: len < na + nb n_sets",
            )
        })
    }
}

/// The one-step prediction `y_hat(k+1)` of the identified model after the
/// update at sample `k`, given `u_now = u(k)` (it matters only when
/// `nd = 0`), into `*y_next`.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`u_now` NaN, infinite or
/// beyond `1e12`); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_identifier_predict(
    id: *const FhgpcIdentifier,
    u_now: f64,
    y_next: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(id, |ident| {
            if y_next.is_null() {
                return fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "identifier_predict: y_next is NULL",
                );
            }
            if !is_bounded(u_now) {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "identifier_predict: u_now is NaN, infinite or beyond 1e12",
                );
            }
            match ident.predict_next(onto_cores(ident.partition(), u_now)) {
                Ok(y) => {
                    y_next.write(y);
                    FHGPC_STATUS_OK
                }
                Err(_) => fail(
                    FHGPC_STATUS_NUMERICAL,
                    "identifier_predict: prediction failed",
                ),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ts_fuzzy::Partition;

    #[test]
    fn clamped_inputs_give_the_same_regressor() {
        let p = Partition::uniform(0.0, 1.0, 5).unwrap();
        for u in [-3.0, 1.5, 1e6] {
            assert_eq!(p.membership(onto_cores(&p, u)), p.membership(u));
        }
    }
}
