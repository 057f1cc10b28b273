//! Status codes, their static descriptions and the thread-local last error.
//!
//! The bottom of capi's imports: the panic boundary records its messages here,
//! and the exported reader of the message (`status_message.rs`) runs inside
//! that boundary, so this module imports neither.

use std::cell::{Cell, RefCell};

/// The result of every fallible call (`int32_t`). See the `FHGPC_STATUS_*`
/// constants; `fhgpc_status_str` describes any value.
pub type FhgpcStatus = i32;

/// Success.
pub const FHGPC_STATUS_OK: FhgpcStatus = 0;
/// A required pointer was NULL.
pub const FHGPC_STATUS_NULL_POINTER: FhgpcStatus = 1;
/// A configuration value is out of range or inconsistent.
pub const FHGPC_STATUS_INVALID_CONFIG: FhgpcStatus = 2;
/// A per-call input is NaN, infinite or out of range; the controller kept its
/// state and returned its last safe output.
pub const FHGPC_STATUS_INVALID_INPUT: FhgpcStatus = 3;
/// A numerical failure was detected and handled by the fallback (the output
/// is still safe and within limits).
pub const FHGPC_STATUS_NUMERICAL: FhgpcStatus = 4;
/// Hard constraints could not all be met; the returned output is the safest
/// admissible one.
pub const FHGPC_STATUS_INFEASIBLE: FhgpcStatus = 5;
/// An output buffer is shorter than needed; nothing was written.
pub const FHGPC_STATUS_BUFFER_TOO_SMALL: FhgpcStatus = 6;
/// The optimiser hit its iteration/node limit; the best feasible output found
/// is returned.
pub const FHGPC_STATUS_TIME_LIMIT: FhgpcStatus = 7;
/// An internal error (caught panic); the object must be freed.
pub const FHGPC_STATUS_INTERNAL: FhgpcStatus = 8;
/// A constructor could not allocate its memory; nothing was created and
/// `*out` is NULL (the host keeps running: allocations are fallible).
pub const FHGPC_STATUS_OUT_OF_MEMORY: FhgpcStatus = 9;
/// A lock-free read found a publication in progress at every attempt;
/// nothing was written, the call may be repeated.
pub const FHGPC_STATUS_BUSY: FhgpcStatus = 10;

static STATUS_STR: [&[u8]; 11] = [
    b"FHGPC_STATUS_OK: success\0",
    b"FHGPC_STATUS_NULL_POINTER: a required pointer was NULL\0",
    b"FHGPC_STATUS_INVALID_CONFIG: a configuration value is out of range or inconsistent\0",
    b"FHGPC_STATUS_INVALID_INPUT: a per-call input is NaN, infinite or out of range\0",
    b"FHGPC_STATUS_NUMERICAL: a numerical failure was handled by the fallback\0",
    b"FHGPC_STATUS_INFEASIBLE: hard constraints could not all be met\0",
    b"FHGPC_STATUS_BUFFER_TOO_SMALL: an output buffer is too short; nothing was written\0",
    b"FHGPC_STATUS_TIME_LIMIT: the optimiser hit its iteration or node limit\0",
    b"FHGPC_STATUS_INTERNAL: internal error; the object must be freed\0",
    b"FHGPC_STATUS_OUT_OF_MEMORY: a constructor could not allocate its memory\0",
    b"FHGPC_STATUS_BUSY: a publication overlapped every read attempt; nothing was written\0",
];
static UNKNOWN_STATUS: &[u8] = b"FHGPC_STATUS_UNKNOWN: not a status of this library\0";

/// A static, NUL-terminated description of `status`, never NULL, for every
/// value including unknown ones. The caller must not free it.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub extern "C" fn fhgpc_status_str(status: FhgpcStatus) -> *const libc::c_char {
    let s = usize::try_from(status)
        .ok()
        .and_then(|i| STATUS_STR.get(i))
        .copied()
        .unwrap_or(UNKNOWN_STATUS);
    s.as_ptr().cast()
}

thread_local! {
    /// The last message set by a construction-time failure (may allocate).
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
    /// The last message set by a call that must not allocate. No destructor,
    /// so touching it never registers a thread-exit hook (which allocates).
    static LAST_STATIC: Cell<&'static str> = const { Cell::new("") };
    /// Which of the two holds the latest message.
    static LATEST_IS_STATIC: Cell<bool> = const { Cell::new(true) };
}

/// Records the calling thread's last error message (construction-time
/// failures: it may allocate).
pub(crate) fn set_last_error(msg: &str) {
    LAST_ERROR.with(|e| {
        // A panic inside this very function must not double-panic in the hook.
        if let Ok(mut e) = e.try_borrow_mut() {
            e.clear();
            e.push_str(msg);
            LATEST_IS_STATIC.with(|l| l.set(false));
        }
    });
}

/// Records a static message without allocating or freeing anything (the
/// per-sample paths).
pub(crate) fn set_static_error(msg: &'static str) {
    LAST_STATIC.with(|s| s.set(msg));
    LATEST_IS_STATIC.with(|l| l.set(true));
}

/// Fails a call: records the static message `msg` (no allocation) and
/// returns `status`.
pub(crate) fn fail(status: FhgpcStatus, msg: &'static str) -> FhgpcStatus {
    set_static_error(msg);
    status
}

/// Fails a constructor with `INVALID_CONFIG` and the message
/// `"{what}: {why}"` (construction time: allocates).
pub(crate) fn invalid_config(what: &str, why: impl core::fmt::Display) -> FhgpcStatus {
    set_last_error(&format!("{what}: {why}"));
    FHGPC_STATUS_INVALID_CONFIG
}

/// A constructor could not allocate; a static message, as formatting one
/// would allocate too.
pub(crate) fn out_of_memory() -> FhgpcStatus {
    fail(
        FHGPC_STATUS_OUT_OF_MEMORY,
        "the workspace could not be allocated (see the size caps in docs/ABI.md)",
    )
}

/// Whether a constructor's error is a failed allocation (then
/// `OUT_OF_MEMORY`, not `INVALID_CONFIG`: the sizes were within the caps).
pub(crate) trait AllocFailure {
    fn out_of_memory(&self) -> bool;
}

macro_rules! alloc_failure_is {
    ($($error:ty => $oom:pat),* $(,)?) => {$(
        impl AllocFailure for $error {
            fn out_of_memory(&self) -> bool {
                matches!(self, $oom)
            }
        }
    )*};
}

alloc_failure_is!(
    ts_fuzzy::Error => ts_fuzzy::Error::OutOfMemory,
    fuzzy_inverse::Error => fuzzy_inverse::Error::OutOfMemory,
    hammerstein_rls::Error => hammerstein_rls::Error::OutOfMemory,
    gpc_toeplitz::Error => gpc_toeplitz::Error::OutOfMemory,
    miqp_actuator::QpError => miqp_actuator::QpError::OutOfMemory,
    miqp_actuator::MiqpError => miqp_actuator::MiqpError::Qp(miqp_actuator::QpError::OutOfMemory),
);

/// A building block's constructor error: `OUT_OF_MEMORY` (static message,
/// no allocation) for a failed allocation, else `INVALID_CONFIG` with
/// `"{what}: {e}"`.
pub(crate) fn constructor_error<E: core::fmt::Display + AllocFailure>(
    what: &str,
    e: E,
) -> FhgpcStatus {
    if e.out_of_memory() {
        out_of_memory()
    } else {
        invalid_config(what, e)
    }
}

/// A copy of the caller's `values`, allocated fallibly (`OUT_OF_MEMORY`).
pub(crate) fn try_copy(values: &[f64]) -> Result<Vec<f64>, FhgpcStatus> {
    dense_kernels::try_copy(values).map_err(|_| out_of_memory())
}

/// `n` copies of `value`, allocated fallibly (`OUT_OF_MEMORY`).
pub(crate) fn try_filled(n: usize, value: f64) -> Result<Vec<f64>, FhgpcStatus> {
    dense_kernels::try_filled(n, value).map_err(|_| out_of_memory())
}

/// The value of a `Result<T, FhgpcStatus>`, or returns its failure status
/// (whose message is already recorded) from the enclosing function, as
/// rustls-ffi's `try_*` macros do.
macro_rules! try_status {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(status) => return status,
        }
    };
}
pub(crate) use try_status;

/// Copies `bytes` into the caller's buffer as described for
/// `fhgpc_last_error_message`.
unsafe fn copy_message(bytes: &[u8], buf: *mut libc::c_char, len: usize) -> usize {
    if !buf.is_null() && len > 0 {
        let n = bytes.len().min(len - 1);
        // SAFETY: the caller promises `buf` holds `len` bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
            *buf.add(n) = 0;
        }
    }
    bytes.len()
}

/// Copies the calling thread's last error message into `buf` as described
/// for `fhgpc_last_error_message` and returns its full length.
///
/// # Safety
/// `buf` is NULL or holds `len` writable bytes.
pub(crate) unsafe fn copy_last_error(buf: *mut libc::c_char, len: usize) -> usize {
    if LATEST_IS_STATIC.with(Cell::get) {
        let s = LAST_STATIC.with(Cell::get);
        // SAFETY: forwarded caller contract.
        unsafe { copy_message(s.as_bytes(), buf, len) }
    } else {
        LAST_ERROR.with(|e| match e.try_borrow() {
            // SAFETY: forwarded caller contract.
            Ok(e) => unsafe { copy_message(e.as_bytes(), buf, len) },
            Err(_) => 0,
        })
    }
}
