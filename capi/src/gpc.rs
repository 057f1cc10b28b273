//! `fhgpc_gpc_*`: Generalized Predictive Control on its own
//! (`gpc_toeplitz::Gpc`), for the model
//! `y(k) = sum_i a_i y(k-i) + sum_j b_j v(k-nd-j)` (CARIMA with
//! `A(q^-1) = 1 - sum a_i q^-i`), cost
//! `J = |w - y_hat|^2 + lambda |dv_f|^2` over `y_hat(k+nd+1) .. y_hat(k+nd+hp)`
//! and the moves `dv(k) .. dv(k+hc-1)` (seed 4.50-4.66).
//!
//! Predictions are `y_hat = H dv_f + P dv_p + Q y_p` with `H` (`hp x hc`),
//! `P` (`hp x (nd + nb - 1)`), `Q` (`hp x (na + 1)`), all column-major, and
//! the past vectors newest first: `dv_p = (dv(k-1), dv(k-2), ...)`,
//! `y_p = (y(k), y(k-1), ..., y(k-na))`.
//!
//! Handles are not shared between threads without external locking;
//! different handles may be used from different threads at once.

use gpc_toeplitz::{
    Error, Gpc, GpcSettings, HessianStatus, Horizons, Limits, ModelDims, Past, QpStatus, Reference,
};

use crate::ffi::{
    all_admissible, check_struct, checked, copy_out, fill_default, is_bounded, size_u32, slice,
    Infinity,
};
use crate::panic::{construct, free, with_mut, with_ref, Opaque};
use crate::status::{
    constructor_error, fail, invalid_config, try_status, FhgpcStatus, FHGPC_STATUS_INFEASIBLE,
    FHGPC_STATUS_INVALID_INPUT, FHGPC_STATUS_NULL_POINTER, FHGPC_STATUS_NUMERICAL, FHGPC_STATUS_OK,
};

/// Most `a` or `b` coefficients of a GPC model (as for the controller).
pub const FHGPC_GPC_MAX_ORDER: usize = 8;

/// Largest impulse-response magnitude of `1/A` over the horizon a model may
/// have: below it every entry of `H`, `P`, `Q`, of `H'H` and of the QP stays
/// far from overflow; above it the model is rejected (its predictions would
/// be meaningless anyway).
const MAX_RESPONSE: f64 = 1e50;

/// Limits of the constrained move, in the `v` domain (4.60-4.66). Set
/// `struct_size = sizeof(FhgpcGpcLimits)` and call `fhgpc_gpc_limits_default`
/// (no limits) first. Rate and amplitude limits are hard; the output limits
/// are soft (one slack variable with an exact penalty).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcGpcLimits {
    /// `sizeof(FhgpcGpcLimits)`.
    pub struct_size: u32,
    /// Lower limit on `v(k+i)`, `i < hc`; `-INFINITY` = none. Default none.
    pub v_min: f64,
    /// Upper limit on `v(k+i)`, `>= v_min`; `INFINITY` = none. Default none.
    pub v_max: f64,
    /// Bound on `|dv(k+i)|`, `> 0`; `INFINITY` = none. Default none.
    pub dv_max: f64,
    /// Soft lower limit on the predictions; `-INFINITY` = none. Default none.
    pub y_min: f64,
    /// Soft upper limit on the predictions, `>= y_min`; `INFINITY` = none.
    /// Default none.
    pub y_max: f64,
}

/// A GPC with its limits (opaque).
pub struct FhgpcGpc {
    _private: [u8; 0],
}

pub(crate) struct GpcBlock {
    gpc: Gpc,
    limits: Limits,
}

impl Opaque for FhgpcGpc {
    type Inner = GpcBlock;
}

fn error_message(e: &Error) -> &'static str {
    match e {
        Error::NonFinite { .. } => "a value is NaN or infinite",
        Error::DimensionMismatch { .. } => "an array has the wrong length",
        Error::InvalidHorizon { .. } => "hp, hc out of range",
        Error::InvalidWeight { .. } => "lambda must be >= 0",
        Error::InvalidLimits { .. } => "limits describe an empty set",
        Error::DeadTimeTooLarge { .. } => "dead time above the capacity",
        Error::ZeroLeadingCoefficient => "a polynomial has a zero leading coefficient",
        // An error added to gpc-toeplitz after this layer was written.
        _ => "the input was refused",
    }
}

/// Whether the impulse response of `1/A` stays within `MAX_RESPONSE` over
/// `n` samples, computed without overflow: every term is at most
/// `1e12 * MAX_RESPONSE`, and the recursion stops at the first value beyond.
fn response_bounded(a: &[f64], n: usize) -> bool {
    let mut h = [0.0f64; FHGPC_GPC_MAX_ORDER];
    // h[0] is the newest value: the response is 1 at k = 0.
    h[0] = 1.0;
    for _ in 0..n {
        let next: f64 = a.iter().zip(&h).map(|(ai, hi)| ai * hi).sum();
        if next.abs() > MAX_RESPONSE {
            return false;
        }
        h.copy_within(0..FHGPC_GPC_MAX_ORDER - 1, 1);
        h[0] = next;
    }
    true
}

/// Checks a model from C: lengths within `FHGPC_GPC_MAX_ORDER`, values
/// within `±1e12` (by bits), a bounded response over the horizon.
fn check_model(a: &[f64], b: &[f64], horizon: usize) -> Result<(), &'static str> {
    if a.len() > FHGPC_GPC_MAX_ORDER || b.is_empty() || b.len() > FHGPC_GPC_MAX_ORDER {
        return Err("na must be in 0..=8 and nb in 1..=8");
    }
    if !all_admissible(a, Infinity::None) || !all_admissible(b, Infinity::None) {
        return Err("a or b has a NaN, infinite or beyond-1e12 value");
    }
    if !response_bounded(a, horizon) {
        return Err("the model's response grows beyond 1e50 over the horizon");
    }
    Ok(())
}

/// Whether `lambda` is a number in `[0, 1e12]` (NaN rejected by bits first).
fn valid_lambda(lambda: f64) -> bool {
    is_bounded(lambda) && checked(lambda) >= 0.0
}

/// Samples over which the predictor's responses are formed.
fn horizon_of(gpc: &Gpc) -> usize {
    let p = gpc.prediction();
    let d = p.dims();
    p.window().1 + d.nb + d.na + 1
}

/// Creates a GPC for the model `a[0 .. na]`, `b[0 .. nb]` (copied) with dead
/// time `nd`, prediction horizon `hp` (`y_hat(k+nd+1) .. y_hat(k+nd+hp)`),
/// control horizon `hc` and move weight `lambda`, without limits. On success
/// `*out` is a new handle (free it with `fhgpc_gpc_free`), on failure NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`out`, or `a` with `na > 0`,
/// or `b`); `INVALID_CONFIG` (`na > 8`, `nb` not in `1..=8`, `nd > 255`,
/// `hp` not in `1..=1000`, `hc` not in `1..=min(hp, 100)`, `lambda` negative
/// or not a number within `1e12`, a coefficient NaN, infinite or beyond
/// `1e12`, or a model whose response exceeds `1e50` over the horizon: the
/// last-error message says which); `OUT_OF_MEMORY` (a
/// copy or a buffer could not be allocated: nothing created); `INTERNAL`.
///
/// Not real-time safe: allocates every workspace.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_new(
    a: *const f64,
    na: usize,
    b: *const f64,
    nb: usize,
    nd: u32,
    hp: u32,
    hc: u32,
    lambda: f64,
    out: *mut *mut FhgpcGpc,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        construct(out, || {
            const WHAT: &str = "gpc_new";
            let (Some(a), Some(b)) = (slice(a, na), slice(b, nb).filter(|_| !b.is_null())) else {
                return Err(fail(FHGPC_STATUS_NULL_POINTER, "gpc_new: a or b is NULL"));
            };
            let (nd, hp, hc) = (nd as usize, hp as usize, hc as usize);
            if nd > 255 || !(1..=1000).contains(&hp) || !(1..=hp.min(100)).contains(&hc) {
                return Err(invalid_config(
                    WHAT,
                    "nd <= 255, 1 <= hp <= 1000 and 1 <= hc <= min(hp, 100) required",
                ));
            }
            if !valid_lambda(lambda) {
                return Err(invalid_config(WHAT, "lambda must be a number in [0, 1e12]"));
            }
            check_model(a, b, nd + hp + nb + na + 1).map_err(|m| invalid_config(WHAT, m))?;
            let dims = ModelDims { na, nb, nd_max: nd };
            let settings = GpcSettings {
                lambda,
                ..GpcSettings::default()
            };
            let mut gpc = Gpc::new(dims, Horizons::after_dead_time(hp, hc), settings)
                .map_err(|e| constructor_error(WHAT, e))?;
            gpc.update_model_and_dead_time(a, b, nd)
                .map_err(|e| invalid_config(WHAT, e))?;
            Ok(GpcBlock {
                gpc,
                limits: Limits::NONE,
            })
        })
    }
}

/// Frees a GPC; NULL is a no-op.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_free(gpc: *mut FhgpcGpc) {
    // SAFETY: forwarded caller contract.
    unsafe { free(gpc) }
}

/// Writes the sizes of the matrices and past vectors: `*hp` rows and `*hc`
/// columns of `H`, `*n_dv_past = nd + nb - 1` entries of `dv_p` (columns of
/// `P`), `*n_y_past = na + 1` entries of `y_p` (columns of `Q`). Any of the
/// out-pointers may be NULL (not written).
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`gpc` NULL); `INTERNAL`.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_sizes(
    gpc: *const FhgpcGpc,
    hp: *mut usize,
    hc: *mut usize,
    n_dv_past: *mut usize,
    n_y_past: *mut usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(gpc, |g| {
            let p = g.gpc.prediction();
            let (h, d) = (p.horizons(), p.dims());
            for (ptr, v) in [
                (hp, h.hp()),
                (hc, h.hc),
                (n_dv_past, d.n_dv_past()),
                (n_y_past, d.n_y_past()),
            ] {
                if !ptr.is_null() {
                    ptr.write(v);
                }
            }
            FHGPC_STATUS_OK
        })
    }
}

/// Copies the prediction matrices, column-major: `H` into `h` (`hp * hc`
/// values), `P` into `p` (`hp * n_dv_past`), `Q` into `q` (`hp * n_y_past`);
/// the `*_len` are the buffers' lengths.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (a buffer too short;
/// nothing written); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, time linear in the matrix sizes.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_matrices(
    gpc: *const FhgpcGpc,
    h: *mut f64,
    h_len: usize,
    p: *mut f64,
    p_len: usize,
    q: *mut f64,
    q_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(gpc, |g| {
            let pred = g.gpc.prediction();
            copy_out(
                [
                    (pred.h().as_slice(), h, h_len),
                    (pred.p().as_slice(), p, p_len),
                    (pred.q().as_slice(), q, q_len),
                ],
                "gpc_matrices: h, p or q is NULL",
                "gpc_matrices: a buffer is shorter than its matrix",
            )
        })
    }
}

/// Replaces the model by `a[0 .. na]`, `b[0 .. nb]` (the lengths given at
/// construction), keeping the dead time; rebuilds `H`, `P`, `Q` and the gain
/// in place.
///
/// Returns `FHGPC_STATUS_OK`; `NUMERICAL` (accepted, but `H'H + lambda I` is
/// singular, e.g. `b = 0` with `lambda = 0`: the moves are 0);
/// `INVALID_INPUT` (wrong lengths, a value NaN, infinite or beyond `1e12`,
/// or a response beyond `1e50` over the horizon; nothing changed);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation; time polynomial in the horizons.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_set_model(
    gpc: *mut FhgpcGpc,
    a: *const f64,
    na: usize,
    b: *const f64,
    nb: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(gpc, |g| {
            let (Some(a), Some(b)) = (slice(a, na), slice(b, nb).filter(|_| !b.is_null())) else {
                return fail(FHGPC_STATUS_NULL_POINTER, "gpc_set_model: a or b is NULL");
            };
            let d = g.gpc.prediction().dims();
            if na != d.na || nb != d.nb {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "gpc_set_model: na or nb differs from construction",
                );
            }
            if let Err(msg) = check_model(a, b, horizon_of(&g.gpc)) {
                return fail(FHGPC_STATUS_INVALID_INPUT, msg);
            }
            gain_status(g.gpc.update_model(a, b))
        })
    }
}

fn gain_status(r: Result<HessianStatus, Error>) -> FhgpcStatus {
    match r {
        Ok(HessianStatus::Ok) => FHGPC_STATUS_OK,
        Ok(HessianStatus::SingularHessian) => fail(
            FHGPC_STATUS_NUMERICAL,
            "H'H + lambda I is singular: the moves are 0",
        ),
        // A status added to gpc-toeplitz after this layer was written.
        Ok(_) => fail(FHGPC_STATUS_NUMERICAL, "the gain could not be verified"),
        Err(e) => fail(FHGPC_STATUS_INVALID_INPUT, error_message(&e)),
    }
}

/// Changes the move weight `lambda` (a number in `[0, 1e12]`) and recomputes
/// the gain.
///
/// Returns `FHGPC_STATUS_OK`; `NUMERICAL` (singular Hessian, see
/// `fhgpc_gpc_set_model`); `INVALID_INPUT` (nothing changed);
/// `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation; time polynomial in the horizons.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_set_lambda(gpc: *mut FhgpcGpc, lambda: f64) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(gpc, |g| {
            if !valid_lambda(lambda) {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "gpc_set_lambda: lambda must be a number in [0, 1e12]",
                );
            }
            gain_status(g.gpc.set_lambda(lambda))
        })
    }
}

/// Fills `*limits` with "no limits" (every bound infinite). The caller sets
/// `limits->struct_size` first.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER`; `INVALID_INPUT` (unknown
/// struct size; nothing written).
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_limits_default(limits: *mut FhgpcGpcLimits) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        fill_default(
            limits,
            FHGPC_STATUS_INVALID_INPUT,
            "gpc_limits_default: limits is NULL",
            "gpc_limits_default: struct_size is not sizeof(FhgpcGpcLimits)",
            || {
                let l = Limits::NONE;
                FhgpcGpcLimits {
                    struct_size: size_u32::<FhgpcGpcLimits>(),
                    v_min: l.v_min,
                    v_max: l.v_max,
                    dv_max: l.dv_max,
                    y_min: l.y_min,
                    y_max: l.y_max,
                }
            },
        )
    }
}

/// Sets the limits used by `fhgpc_gpc_move`.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (unknown struct size, a NaN,
/// a finite value beyond `1e12`, a wrongly signed infinity, `v_min > v_max`,
/// `y_min > y_max`, `dv_max <= 0`; nothing changed); `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_set_limits(
    gpc: *mut FhgpcGpc,
    limits: *const FhgpcGpcLimits,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(gpc, |g| {
            try_status!(check_struct(
                limits,
                FHGPC_STATUS_INVALID_INPUT,
                "gpc_set_limits: limits is NULL",
                "gpc_set_limits: struct_size is not sizeof(FhgpcGpcLimits)",
            ));
            let l = &*limits;
            let bad = "gpc_set_limits: NaN, misplaced infinity, huge value or empty set";
            if !all_admissible(&[l.v_min, l.y_min], Infinity::Minus)
                || !all_admissible(&[l.v_max, l.dv_max, l.y_max], Infinity::Plus)
            {
                return fail(FHGPC_STATUS_INVALID_INPUT, bad);
            }
            let candidate = checked(Limits {
                v_min: l.v_min,
                v_max: l.v_max,
                dv_max: l.dv_max,
                y_min: l.y_min,
                y_max: l.y_max,
            });
            if candidate.validate().is_err() {
                return fail(FHGPC_STATUS_INVALID_INPUT, bad);
            }
            g.limits = candidate;
            FHGPC_STATUS_OK
        })
    }
}

/// A C array: pointer and length.
type Array = (*const f64, usize);

/// The caller's past and reference, checked (lengths, values by bits). A
/// failure has its message recorded.
unsafe fn borrow_past<'a>(
    gpc: &Gpc,
    dv_past: Array,
    y_past: Array,
    v_prev: f64,
    w: Array,
) -> Result<(Past<'a>, Reference<'a>), FhgpcStatus> {
    let d = gpc.prediction().dims();
    let hp = gpc.prediction().horizons().hp();
    // SAFETY: the caller's arrays of the declared lengths.
    let (Some(dv), Some(y), Some(w)) = (
        unsafe { slice(dv_past.0, dv_past.1) },
        unsafe { slice(y_past.0, y_past.1) },
        unsafe { slice(w.0, w.1) },
    ) else {
        return Err(fail(
            FHGPC_STATUS_NULL_POINTER,
            "gpc: dv_past, y_past or w is NULL",
        ));
    };
    if dv.len() != d.n_dv_past() || y.len() != d.n_y_past() || !(w.len() == 1 || w.len() == hp) {
        return Err(fail(
            FHGPC_STATUS_INVALID_INPUT,
            "gpc: dv_past, y_past or w has the wrong length",
        ));
    }
    if !all_admissible(dv, Infinity::None)
        || !all_admissible(y, Infinity::None)
        || !all_admissible(w, Infinity::None)
        || !is_bounded(v_prev)
    {
        return Err(fail(
            FHGPC_STATUS_INVALID_INPUT,
            "gpc: a past value or the reference is NaN, infinite or beyond 1e12",
        ));
    }
    let reference = if w.len() == 1 {
        Reference::Constant(w[0])
    } else {
        Reference::Profile(w)
    };
    Ok((Past { dv, y, v: v_prev }, reference))
}

/// One constrained move with the limits of `fhgpc_gpc_set_limits`: the QP
/// (4.59-4.66) over `dv_f` (and the slack of the soft output limits),
/// warm-started from the previous active set. Inputs: the past increments
/// `dv_past[0 .. n_dv_past]` and outputs `y_past[0 .. n_y_past]` (newest
/// first, lengths from `fhgpc_gpc_sizes`), the last virtual input `v_prev`,
/// and the reference `w[0 .. w_len]`: one value (constant over the window)
/// or `hp` values (a known profile). Writes `dv(k)` into `*dv_out`;
/// `fhgpc_gpc_plan` then has all `hc` moves.
///
/// Returns `FHGPC_STATUS_OK` (QP solved; `*dv_out` optimal); `INFEASIBLE`
/// (the hard rate and amplitude limits conflict, e.g. `v_prev` farther than
/// `dv_max` outside `[v_min, v_max]`) or `NUMERICAL` (iteration limit or a
/// numerical failure): in both `*dv_out` is the previous plan's next move
/// (0 once it is used up), which may violate the new limits;
/// `INVALID_INPUT` (wrong lengths, a value NaN, infinite or beyond `1e12`;
/// nothing changed); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation (even on failure); time bounded by the QP
/// iteration limit (100).
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_move(
    gpc: *mut FhgpcGpc,
    dv_past: *const f64,
    n_dv_past: usize,
    y_past: *const f64,
    n_y_past: usize,
    v_prev: f64,
    w: *const f64,
    w_len: usize,
    dv_out: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(gpc, |g| {
            if dv_out.is_null() {
                return fail(FHGPC_STATUS_NULL_POINTER, "gpc_move: dv_out is NULL");
            }
            let (past, reference) = try_status!(borrow_past(
                &g.gpc,
                (dv_past, n_dv_past),
                (y_past, n_y_past),
                v_prev,
                (w, w_len),
            ));
            let limits = g.limits;
            match g.gpc.constrained_move(&past, reference, &limits) {
                Ok(o) => {
                    dv_out.write(o.dv);
                    match o.status {
                        QpStatus::Optimal => FHGPC_STATUS_OK,
                        QpStatus::PrimalInfeasible => fail(
                            FHGPC_STATUS_INFEASIBLE,
                            "gpc_move: the hard limits conflict",
                        ),
                        // Also a status added to miqp-actuator after this
                        // layer was written: no verified move.
                        _ => fail(
                            FHGPC_STATUS_NUMERICAL,
                            "gpc_move: the QP failed; previous plan shifted",
                        ),
                    }
                }
                Err(e) => fail(FHGPC_STATUS_INVALID_INPUT, error_message(&e)),
            }
        })
    }
}

/// The unconstrained move (4.56) from the precomputed gain, ignoring the
/// limits: `dv(k) = k'(w - P dv_p - Q y_p)`. Arguments as for
/// `fhgpc_gpc_move` (no `v_prev`).
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT`; `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, time linear in `hp + nd + nb + na`.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_unconstrained_move(
    gpc: *const FhgpcGpc,
    dv_past: *const f64,
    n_dv_past: usize,
    y_past: *const f64,
    n_y_past: usize,
    w: *const f64,
    w_len: usize,
    dv_out: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(gpc, |g| {
            if dv_out.is_null() {
                return fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "gpc_unconstrained_move: dv_out is NULL",
                );
            }
            let (past, reference) = try_status!(borrow_past(
                &g.gpc,
                (dv_past, n_dv_past),
                (y_past, n_y_past),
                0.0,
                (w, w_len),
            ));
            match g.gpc.unconstrained_move(&past, reference) {
                Ok(dv) => {
                    dv_out.write(dv);
                    FHGPC_STATUS_OK
                }
                Err(e) => fail(FHGPC_STATUS_INVALID_INPUT, error_message(&e)),
            }
        })
    }
}

/// Copies the planned moves `dv(k) .. dv(k+hc-1)` of the last
/// `fhgpc_gpc_move` into `plan[0 .. hc]`.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (`len < hc`; nothing
/// written); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_plan(
    gpc: *const FhgpcGpc,
    plan: *mut f64,
    len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(gpc, |g| {
            copy_out(
                [(g.gpc.plan(), plan, len)],
                "gpc_plan: plan is NULL",
                "gpc_plan: len < hc",
            )
        })
    }
}

/// Copies the free response `f = P dv_p + Q y_p` (`hp` values) of the last
/// `fhgpc_gpc_move` into `f[0 .. hp]`.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL`; `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_gpc_free_response(
    gpc: *const FhgpcGpc,
    f: *mut f64,
    len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(gpc, |g| {
            copy_out(
                [(g.gpc.free_response(), f, len)],
                "gpc_free_response: f is NULL",
                "gpc_free_response: len < hp",
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn response_bound_accepts_stable_and_rejects_explosive_models() {
        assert!(response_bounded(&[0.9], 1000));
        assert!(response_bounded(&[1.8, -0.81], 1000)); // double pole at 0.9
        assert!(response_bounded(&[1.0], 1000)); // integrator: response 1
        assert!(!response_bounded(&[1.2], 1000)); // 1.2^1000 ~ 1e79
        assert!(response_bounded(&[1.2], 100)); // 1.2^100 ~ 8e7
        assert!(!response_bounded(&[1e12], 5));
        assert!(response_bounded(&[], 1000));
    }
}
