//! `fhgpc_qp_*` and `fhgpc_miqp_*`: the dense convex QP solver (dual active
//! set) and the MIQP branch-and-bound over it (`miqp-actuator`), each a
//! workspace handle sized at construction:
//!
//! ```text
//! minimise    1/2 x' H x + f' x
//! subject to  A_eq x = b_eq,   A x <= b,   lb <= x <= ub,   x_i in {0, 1} for i in B (MIQP)
//! ```
//!
//! (seed (4.67)-(4.80)). Problems cross as `FhgpcQpProblem`, a borrowed view
//! of column-major arrays with explicit sizes; nothing is copied or kept
//! beyond the call except the solver's factorisation cache (reused while `H`,
//! `A`, `A_eq` are bitwise unchanged).
//!
//! Multipliers and certificates use one numbering: `0 .. m_eq` the
//! equalities, `m_eq .. m_eq+m` the rows of `A x <= b`, then the `n` lower
//! bounds and the `n` upper bounds; the KKT conditions read
//! `H x + f + A_eq' y_eq + A' y_A - y_lb + y_ub = 0` with `y >= 0` on every
//! inequality.
//!
//! Handles are not shared between threads without external locking;
//! different handles may be used from different threads at once.

use miqp_actuator::{
    MiqpError, MiqpSettings, MiqpSolver, MiqpStatus, QpBackend, QpError, QpProblem, QpSettings,
    QpSolver, QpStatus, WarmStart, MAX_BINARIES,
};

use crate::ffi::{all_admissible, check_struct, copy_out, slice, slice_mut, to_u32, Infinity};
use crate::panic::{construct, free, with_mut, with_ref, Opaque};
use crate::status::{
    constructor_error, fail, invalid_config, try_filled, try_status, AllocFailure, FhgpcStatus,
    FHGPC_STATUS_BUFFER_TOO_SMALL, FHGPC_STATUS_INFEASIBLE, FHGPC_STATUS_INVALID_INPUT,
    FHGPC_STATUS_NULL_POINTER, FHGPC_STATUS_NUMERICAL, FHGPC_STATUS_OK, FHGPC_STATUS_TIME_LIMIT,
};

/// The largest workspace a handle may be created for: `n_max` variables and
/// `m_max` rows each at most this. The workspace is about
/// `4 n_max^2 + 3 (m_max + 2 n_max) n_max` doubles (some 10 GB at the cap),
/// allocated fallibly: `OUT_OF_MEMORY` when the host cannot provide it.
pub const FHGPC_QP_MAX_DIM: usize = 10_000;

/// A QP or MIQP, borrowed from the caller for the duration of one call.
/// Set `struct_size = sizeof(FhgpcQpProblem)`. Every finite value must lie
/// within `±1e12`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcQpProblem {
    /// `sizeof(FhgpcQpProblem)`.
    pub struct_size: u32,
    /// Variables, `1 <= n <= n_max` of the handle.
    pub n: usize,
    /// Rows of `A x <= b`; `m + m_eq <= m_max` of the handle.
    pub m: usize,
    /// Rows of `A_eq x = b_eq`.
    pub m_eq: usize,
    /// `H`, `n x n` column-major, symmetric positive definite; finite.
    pub h: *const f64,
    /// `f`, length `n`; finite.
    pub f: *const f64,
    /// `A`, `m x n` column-major; finite. May be NULL when `m == 0`.
    pub a: *const f64,
    /// `b`, length `m`; `+INFINITY` makes a row inactive. NULL when `m == 0`.
    pub b: *const f64,
    /// `A_eq`, `m_eq x n` column-major; finite. NULL when `m_eq == 0`.
    pub a_eq: *const f64,
    /// `b_eq`, length `m_eq`; finite. NULL when `m_eq == 0`.
    pub b_eq: *const f64,
    /// Lower bounds, length `n`, `-INFINITY` allowed; NULL = none.
    pub lb: *const f64,
    /// Upper bounds, length `n`, `+INFINITY` allowed; NULL = none.
    pub ub: *const f64,
}

/// Dense QP workspace (opaque).
pub struct FhgpcQp {
    _private: [u8; 0],
}

/// MIQP workspace (opaque).
pub struct FhgpcMiqp {
    _private: [u8; 0],
}

/// A solver and its capacity.
pub(crate) struct Workspace<S> {
    solver: S,
    capacity: Capacity,
}

/// The sizes a workspace was made for, with `±INFINITY` arrays that stand in
/// for absent bounds without a per-call allocation.
struct Capacity {
    n_max: usize,
    m_max: usize,
    minus_inf: Vec<f64>,
    plus_inf: Vec<f64>,
}

impl<S> Workspace<S> {
    /// Fallible (`OUT_OF_MEMORY`), like the solver it wraps.
    fn new(solver: S, n_max: usize, m_max: usize) -> Result<Self, FhgpcStatus> {
        Ok(Workspace {
            solver,
            capacity: Capacity {
                n_max,
                m_max,
                minus_inf: try_filled(n_max, f64::NEG_INFINITY)?,
                plus_inf: try_filled(n_max, f64::INFINITY)?,
            },
        })
    }
}

impl Opaque for FhgpcQp {
    type Inner = Workspace<QpSolver>;
}

impl Opaque for FhgpcMiqp {
    type Inner = Workspace<MiqpSolver>;
}

/// The caller's problem as a `QpProblem`, after every check that needs no
/// floating-point comparison: struct size, NULL pointers, dimensions within
/// the capacity, and each value a number within `±1e12` or an allowed
/// infinity (by bits, so that no NaN ever reaches the solver's comparisons).
/// A failure has its message recorded.
///
/// # Safety
/// `p` is NULL or a valid `FhgpcQpProblem` whose non-NULL arrays have the
/// lengths it declares.
unsafe fn borrow<'a>(
    p: *const FhgpcQpProblem,
    ws: &'a Capacity,
) -> Result<QpProblem<'a>, FhgpcStatus> {
    use FHGPC_STATUS_INVALID_INPUT as INVALID;
    // SAFETY: the caller's contract.
    unsafe {
        check_struct(
            p,
            INVALID,
            "problem is NULL",
            "problem->struct_size is not sizeof(FhgpcQpProblem)",
        )
    }?;
    // SAFETY: non-NULL and of the size this library knows.
    let p = unsafe { &*p };
    if p.n == 0 || p.n > ws.n_max {
        return Err(fail(INVALID, "n is 0 or above the handle's n_max"));
    }
    if !matches!(p.m.checked_add(p.m_eq), Some(rows) if rows <= ws.m_max) {
        return Err(fail(INVALID, "m + m_eq is above the handle's m_max"));
    }
    let n = p.n;
    // Within the capacity, so no product overflows.
    let arr = |ptr: *const f64, len: usize, what: &'static str, inf: Infinity| {
        // SAFETY: the caller's contract on the declared lengths.
        let s = unsafe { slice(ptr, len) }.ok_or_else(|| fail(FHGPC_STATUS_NULL_POINTER, what))?;
        if all_admissible(s, inf) {
            Ok(s)
        } else {
            Err(fail(INVALID, what))
        }
    };
    let h = arr(
        p.h,
        n * n,
        "h: NULL, NaN, infinite or beyond 1e12",
        Infinity::None,
    )?;
    let f = arr(
        p.f,
        n,
        "f: NULL, NaN, infinite or beyond 1e12",
        Infinity::None,
    )?;
    let a = arr(
        p.a,
        p.m * n,
        "a: NULL, NaN, infinite or beyond 1e12",
        Infinity::None,
    )?;
    let b = arr(
        p.b,
        p.m,
        "b: NULL, NaN, -INFINITY or beyond 1e12",
        Infinity::Plus,
    )?;
    let a_eq = arr(
        p.a_eq,
        p.m_eq * n,
        "a_eq: NULL, NaN, infinite or beyond 1e12",
        Infinity::None,
    )?;
    let b_eq = arr(
        p.b_eq,
        p.m_eq,
        "b_eq: NULL, NaN, infinite or beyond 1e12",
        Infinity::None,
    )?;
    let lb = if p.lb.is_null() {
        &ws.minus_inf[..n]
    } else {
        arr(
            p.lb,
            n,
            "lb: NaN, +INFINITY or beyond 1e12",
            Infinity::Minus,
        )?
    };
    let ub = if p.ub.is_null() {
        &ws.plus_inf[..n]
    } else {
        arr(p.ub, n, "ub: NaN, -INFINITY or beyond 1e12", Infinity::Plus)?
    };
    Ok(QpProblem::new(h, f)
        .with_inequalities(a, b)
        .with_equalities(a_eq, b_eq)
        .with_bounds(lb, ub))
}

/// A static description of invalid use the solver itself detected (after the
/// boundary's checks: asymmetric `H`, mostly).
fn qp_error_message(e: &QpError) -> &'static str {
    match e {
        QpError::NotSymmetric { .. } => "H is not symmetric",
        QpError::Dimension { .. } | QpError::Capacity { .. } | QpError::Empty => {
            "a dimension does not fit the problem or the handle"
        }
        QpError::NonFinite { .. } => "a NaN or misplaced infinity in the problem",
        QpError::WarmStartIndex { .. } => "warm-start index out of range",
        QpError::InvalidSettings { .. } => "invalid solver setting",
        QpError::OutOfMemory => "the workspace could not be allocated",
        // (the boundary's 1e12 leaves only too small a Hessian or row here)
        QpError::OutOfRange { .. } => "H or a nonzero row below 1e-50 (the solver's data domain)",
        // An error added to miqp-actuator after this layer was written.
        _ => "the problem was refused",
    }
}

/// The body of `fhgpc_qp_new` and `fhgpc_miqp_new`: checks the sizes and
/// wraps the solver `make` builds in a workspace handle.
///
/// # Safety
/// `out` is NULL or writable.
unsafe fn new_workspace<O, S, E>(
    out: *mut *mut O,
    n_max: usize,
    m_max: usize,
    what: &str,
    make: impl FnOnce() -> Result<S, E>,
) -> FhgpcStatus
where
    O: Opaque<Inner = Workspace<S>>,
    E: core::fmt::Display + AllocFailure,
{
    // SAFETY: forwarded caller contract.
    unsafe {
        construct(out, || {
            if n_max == 0 || n_max > FHGPC_QP_MAX_DIM || m_max > FHGPC_QP_MAX_DIM {
                return Err(invalid_config(
                    what,
                    format_args!(
                        "n_max must be in 1..={FHGPC_QP_MAX_DIM} and m_max at most {FHGPC_QP_MAX_DIM}"
                    ),
                ));
            }
            let solver = make().map_err(|e| constructor_error(what, e))?;
            Workspace::new(solver, n_max, m_max)
        })
    }
}

/// The arguments both solves share: the problem, checked against the
/// workspace, and the caller's buffer `x` of at least `n` values. A failure
/// has its message recorded.
///
/// # Safety
/// As [`borrow`]; `x` is NULL or points to `x_len` writable values.
unsafe fn solve_args<'a, 'x>(
    problem: *const FhgpcQpProblem,
    ws: &'a Capacity,
    x: *mut f64,
    x_len: usize,
) -> Result<(QpProblem<'a>, &'x mut [f64]), FhgpcStatus> {
    if x.is_null() {
        return Err(fail(FHGPC_STATUS_NULL_POINTER, "x is NULL"));
    }
    // SAFETY: forwarded caller contract.
    let p = unsafe { borrow(problem, ws) }?;
    let n = p.n();
    // SAFETY: the caller's buffer of x_len values.
    match unsafe { slice_mut(x, x_len) } {
        Some(x) if x.len() >= n => Ok((p, &mut x[..n])),
        _ => Err(fail(FHGPC_STATUS_BUFFER_TOO_SMALL, "x_len < n")),
    }
}

/// Creates a QP workspace for problems of up to `n_max` variables and
/// `m_max` rows (inequality plus equality rows; bounds come on top), with an
/// iteration limit of `max_iter` per solve (each constraint added to or
/// dropped from the working set is one iteration; 0 = the default 1000). On
/// success `*out` is a new handle (free it with `fhgpc_qp_free`), on failure
/// NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`out` NULL);
/// `INVALID_CONFIG` (`n_max` 0 or above `FHGPC_QP_MAX_DIM`, `m_max` above
/// it); `OUT_OF_MEMORY` (the workspace, about
/// `8 (4 n_max^2 + 3 (m_max + 2 n_max) n_max)` bytes, could not be
/// allocated; nothing created, the host unharmed); `INTERNAL`.
///
/// Not real-time safe: allocates the whole workspace, fallibly.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_qp_new(
    n_max: usize,
    m_max: usize,
    max_iter: u32,
    out: *mut *mut FhgpcQp,
) -> FhgpcStatus {
    let mut settings = QpSettings::default();
    if max_iter > 0 {
        settings.max_iter = max_iter as usize;
    }
    // SAFETY: forwarded caller contract.
    unsafe {
        new_workspace(out, n_max, m_max, "qp_new", || {
            QpSolver::new(n_max, m_max, settings)
        })
    }
}

/// Frees a QP workspace; NULL is a no-op.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_qp_free(qp: *mut FhgpcQp) {
    // SAFETY: forwarded caller contract.
    unsafe { free(qp) }
}

/// Solves `*problem` from a cold start and writes the minimiser into
/// `x[0 .. n]` (`x_len` is the buffer's length) and, when `iterations` is not
/// NULL, the iterations used into `*iterations`.
///
/// Returns `FHGPC_STATUS_OK` (KKT conditions verified; `x` written;
/// `fhgpc_qp_multipliers` has the multipliers); `INFEASIBLE` (no point
/// meets the constraints; `x` not written; `fhgpc_qp_certificate` has a
/// Farkas certificate); `NUMERICAL` (the iteration limit was reached before
/// optimality was verified, or the point failed the check of every optimum:
/// each equality, row and bound met to `1e-6` of its scale `1 + |b_j| +
/// Σ|a_ji x_i|`; `x` not written — the dual method has no feasible iterate
/// before it ends); `INVALID_INPUT` (unknown struct size, `n` or rows beyond
/// the handle's capacity, a NaN, a misplaced infinity or a value beyond
/// `1e12`, `H` not symmetric, the largest diagonal entry of `H` or the
/// largest entry of a nonzero row below `1e-50`: nothing changed; or `H`
/// found not positive definite by the factorisation: no result);
/// `BUFFER_TOO_SMALL` (`x_len < n`; nothing changed); `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation (even on failure); time bounded by the
/// iteration limit.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_qp_solve(
    qp: *mut FhgpcQp,
    problem: *const FhgpcQpProblem,
    x: *mut f64,
    x_len: usize,
    iterations: *mut u32,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(qp, |ws| {
            let (p, x) = try_status!(solve_args(problem, &ws.capacity, x, x_len));
            let status = match ws.solver.solve(&p, WarmStart::Cold) {
                Ok(s) => s,
                Err(e) => return fail(FHGPC_STATUS_INVALID_INPUT, qp_error_message(&e)),
            };
            if !iterations.is_null() {
                iterations.write(to_u32(ws.solver.iterations()));
            }
            match status {
                QpStatus::Optimal => match ws.solver.solution() {
                    Some(sol) => {
                        x.copy_from_slice(sol);
                        FHGPC_STATUS_OK
                    }
                    None => fail(
                        FHGPC_STATUS_NUMERICAL,
                        "qp_solve: optimal but no solution stored",
                    ),
                },
                QpStatus::PrimalInfeasible => fail(
                    FHGPC_STATUS_INFEASIBLE,
                    "qp_solve: the constraints are infeasible",
                ),
                // (no deadline is set on this solver)
                QpStatus::IterationLimit | QpStatus::TimeLimit => fail(
                    FHGPC_STATUS_NUMERICAL,
                    "qp_solve: iteration limit before optimality",
                ),
                QpStatus::NotConvex => fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "qp_solve: H is not positive definite",
                ),
                QpStatus::NumericalFailure => fail(
                    FHGPC_STATUS_NUMERICAL,
                    "qp_solve: the point failed the feasibility check (ill-conditioned data)",
                ),
                // A status added to miqp-actuator after this layer was
                // written: nothing vouches for the point, so none is given.
                _ => fail(FHGPC_STATUS_NUMERICAL, "qp_solve: no verified solution"),
            }
        })
    }
}

/// Copies a result vector of the last solve, in the numbering of the module
/// documentation, into the caller's buffer; `missing` is the message when
/// the last solve did not produce it.
unsafe fn copy_result(
    src: Option<&[f64]>,
    y: *mut f64,
    y_len: usize,
    missing: &'static str,
) -> FhgpcStatus {
    const NULL: &str = "y is NULL";
    match src {
        // SAFETY: the caller's buffer of y_len values.
        Some(src) => unsafe { copy_out([(src, y, y_len)], NULL, "y_len < m_eq + m + 2 n") },
        None if y.is_null() => fail(FHGPC_STATUS_NULL_POINTER, NULL),
        None => fail(FHGPC_STATUS_INVALID_INPUT, missing),
    }
}

/// After a solve that returned OK: copies the `m_eq + m + 2 n` multipliers
/// (numbering in the module documentation) into `y`.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (the last solve was not OK);
/// `BUFFER_TOO_SMALL` (`y_len` too short; nothing written); `NULL_POINTER`;
/// `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_qp_multipliers(
    qp: *const FhgpcQp,
    y: *mut f64,
    y_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(qp, |ws| {
            copy_result(
                ws.solver.multipliers(),
                y,
                y_len,
                "qp_multipliers: the last solve was not optimal",
            )
        })
    }
}

/// After a solve that returned INFEASIBLE: copies the Farkas certificate
/// `y` (`m_eq + m + 2 n` values, numbering in the module documentation) with
/// `y >= 0` on the inequalities, `A_eq' y_eq + A' y_A - y_lb + y_ub = 0` and
/// `b_eq' y_eq + b' y_A - lb' y_lb + ub' y_ub = -1` (up to rounding; the
/// entries of absent bounds are 0).
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (the last solve was not
/// INFEASIBLE); `BUFFER_TOO_SMALL`; `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_qp_certificate(
    qp: *const FhgpcQp,
    y: *mut f64,
    y_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(qp, |ws| {
            copy_result(
                ws.solver.farkas_certificate(),
                y,
                y_len,
                "qp_certificate: the last solve was not infeasible",
            )
        })
    }
}

/// Creates a MIQP workspace for up to `n_max` variables and `m_max` rows,
/// with a limit of `max_nodes` QP relaxations per solve (0 = the default
/// 1000) and `qp_max_iter` iterations per relaxation (0 = the default 1000).
/// On success `*out` is a new handle (free it with `fhgpc_miqp_free`), on
/// failure NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER`; `INVALID_CONFIG` (sizes as for
/// `fhgpc_qp_new`); `OUT_OF_MEMORY` (as for `fhgpc_qp_new`, plus
/// `8 (max_nodes + 1) (n_max + 1)` bytes of node storage); `INTERNAL`.
///
/// Not real-time safe: allocates the workspace and the node storage,
/// fallibly.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_miqp_new(
    n_max: usize,
    m_max: usize,
    max_nodes: u32,
    qp_max_iter: u32,
    out: *mut *mut FhgpcMiqp,
) -> FhgpcStatus {
    let mut settings = MiqpSettings::default();
    if max_nodes > 0 {
        settings.max_nodes = max_nodes as usize;
    }
    if qp_max_iter > 0 {
        settings.qp.max_iter = qp_max_iter as usize;
    }
    // SAFETY: forwarded caller contract.
    unsafe {
        new_workspace(out, n_max, m_max, "miqp_new", || {
            MiqpSolver::new(n_max, m_max, settings)
        })
    }
}

/// Frees a MIQP workspace; NULL is a no-op.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_miqp_free(miqp: *mut FhgpcMiqp) {
    // SAFETY: forwarded caller contract.
    unsafe { free(miqp) }
}

fn miqp_error_message(e: &MiqpError) -> &'static str {
    match e {
        MiqpError::Qp(q) => qp_error_message(q),
        MiqpError::BinaryIndex { .. } => "a binary index is not below n",
        MiqpError::DuplicateBinary { .. } => "a binary index is repeated",
        MiqpError::TooManyBinaries { .. } => "more than 64 binaries",
        MiqpError::Incumbent => "the incumbent has a NaN or infinite entry",
        MiqpError::InvalidSettings { .. } => "invalid solver setting",
        // An error added to miqp-actuator after this layer was written.
        _ => "the problem was refused",
    }
}

/// Solves `*problem` with the variables `binaries[0 .. n_binaries]`
/// (0-based, distinct, at most 64) restricted to {0, 1}, by branch-and-bound
/// over QP relaxations. `incumbent` (length `n`, or NULL) is a candidate
/// such as the previous sample's shifted solution: its binaries are rounded
/// and fixed and one QP gives the continuous part. Writes the best point into
/// `x[0 .. n]` and, when `nodes` is not NULL, the relaxations solved into
/// `*nodes`.
///
/// Returns `FHGPC_STATUS_OK` (proven optimal to the gap tolerance 1e-9;
/// `x` written); `TIME_LIMIT` (the node limit stopped the search; `x` is the
/// best feasible point found, not proven optimal; also when relaxations the
/// QP could not resolve were left open); `NUMERICAL` (a limit or such
/// relaxations stopped the search before any feasible point; `x` not
/// written);
/// `INFEASIBLE` (no assignment of the binaries is feasible; `x` not
/// written); `INVALID_INPUT` (as for `fhgpc_qp_solve`, plus bad binary
/// indices or a NaN, infinite or huge incumbent; nothing changed);
/// `BUFFER_TOO_SMALL` (`x_len < n`); `NULL_POINTER` (`miqp`, `problem`,
/// `x`, or `binaries` with `n_binaries > 0`); `INTERNAL`.
///
/// Real-time safe: no allocation (even on failure); time bounded by the node
/// and iteration limits.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_miqp_solve(
    miqp: *mut FhgpcMiqp,
    problem: *const FhgpcQpProblem,
    binaries: *const usize,
    n_binaries: usize,
    incumbent: *const f64,
    x: *mut f64,
    x_len: usize,
    nodes: *mut u32,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(miqp, |ws| {
            let (p, x) = try_status!(solve_args(problem, &ws.capacity, x, x_len));
            if n_binaries > MAX_BINARIES {
                return fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "miqp_solve: more than 64 binaries",
                );
            }
            let Some(bin) = slice(binaries, n_binaries) else {
                return fail(FHGPC_STATUS_NULL_POINTER, "miqp_solve: binaries is NULL");
            };
            let inc = if incumbent.is_null() {
                None
            } else {
                let s = core::slice::from_raw_parts(incumbent, x.len());
                if !all_admissible(s, Infinity::None) {
                    return fail(
                        FHGPC_STATUS_INVALID_INPUT,
                        "miqp_solve: incumbent NaN, infinite or beyond 1e12",
                    );
                }
                Some(s)
            };
            let status = match ws.solver.solve(&p, bin, inc) {
                Ok(s) => s,
                Err(e) => return fail(FHGPC_STATUS_INVALID_INPUT, miqp_error_message(&e)),
            };
            if !nodes.is_null() {
                nodes.write(to_u32(ws.solver.nodes()));
            }
            if let Some(sol) = ws.solver.solution() {
                x.copy_from_slice(sol);
            }
            match status {
                MiqpStatus::Optimal => FHGPC_STATUS_OK,
                MiqpStatus::Feasible => fail(
                    FHGPC_STATUS_TIME_LIMIT,
                    "miqp_solve: node limit; best feasible point returned",
                ),
                MiqpStatus::LimitNoSolution => fail(
                    FHGPC_STATUS_NUMERICAL,
                    "miqp_solve: limit reached before any feasible point",
                ),
                MiqpStatus::Infeasible => fail(
                    FHGPC_STATUS_INFEASIBLE,
                    "miqp_solve: no assignment of the binaries is feasible",
                ),
                MiqpStatus::NotConvex => fail(
                    FHGPC_STATUS_INVALID_INPUT,
                    "miqp_solve: H is not positive definite",
                ),
                // A status added to miqp-actuator after this layer was
                // written: nothing vouches for the point.
                _ => fail(FHGPC_STATUS_NUMERICAL, "miqp_solve: no verified solution"),
            }
        })
    }
}
