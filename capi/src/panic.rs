//! The panic boundary: no unwind ever crosses into C, and a handle whose call
//! panicked is poisoned.
//!
//! Every exported function runs its body through [`guard`], [`with_ref`] or
//! [`with_mut`]. A panic is a bug of this library; it becomes
//! `FHGPC_STATUS_INTERNAL`, the handle it happened on refuses every later call
//! (its state may be half updated) and the panic message goes to the calling
//! thread's last-error message instead of stderr (the library never prints).

use std::alloc::{alloc, Layout};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

use crate::status::{
    fail, set_last_error, FhgpcStatus, FHGPC_STATUS_INTERNAL, FHGPC_STATUS_NULL_POINTER,
    FHGPC_STATUS_OK, FHGPC_STATUS_OUT_OF_MEMORY,
};

/// An opaque C handle type (a `[u8; 0]` struct, as rustls-ffi does) and the
/// Rust object a pointer to it really points to.
pub(crate) trait Opaque {
    type Inner;
}

/// What an opaque pointer points to: the object and its poison flag.
struct Handle<T> {
    inner: T,
    poisoned: AtomicBool,
}

/// Boxes `inner` and hands its pointer to C as the opaque type `O` (freed by
/// [`free`]); `OUT_OF_MEMORY` when the box cannot be allocated (`Box::new`
/// would abort the host).
fn into_raw<O: Opaque>(inner: O::Inner) -> Result<*mut O, FhgpcStatus> {
    let layout = Layout::new::<Handle<O::Inner>>();
    // SAFETY: `Handle` holds an `AtomicBool`, so the layout is not zero-sized.
    let p = unsafe { alloc(layout) }.cast::<Handle<O::Inner>>();
    if p.is_null() {
        return Err(fail(
            FHGPC_STATUS_OUT_OF_MEMORY,
            "the handle could not be allocated",
        ));
    }
    // SAFETY: `p` is fresh, aligned and sized for a `Handle`; the global
    // allocator and this layout are what `Box::from_raw` in `free` expects.
    unsafe {
        p.write(Handle {
            inner,
            poisoned: AtomicBool::new(false),
        })
    };
    Ok(p.cast())
}

static HOOK: Once = Once::new();

/// Replaces the default panic hook (which prints to stderr) by one that
/// records the message as the thread's last error. Runs once, on the first
/// guarded call; the library links its own copy of std, so the hook is the
/// library's alone.
fn install_hook() {
    HOOK.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let what = if let Some(s) = info.payload().downcast_ref::<&str>() {
                s
            } else if let Some(s) = info.payload().downcast_ref::<String>() {
                s.as_str()
            } else {
                "(no message)"
            };
            let place = info
                .location()
                .map(|l| format!(" at {}:{}", l.file(), l.line()))
                .unwrap_or_default();
            set_last_error(&format!("internal error (panic): {what}{place}"));
        }));
    });
}

#[cfg(feature = "test-panic")]
mod force {
    use std::cell::Cell;

    thread_local! {
        static ARMED: Cell<bool> = const { Cell::new(false) };
    }

    /// Makes the next guarded call on this thread panic inside its boundary.
    /// Exists only in a library built with the cargo feature `test-panic`
    /// (never shipped) and is not declared in `fhgpc.h`.
    #[no_mangle]
    pub extern "C" fn fhgpc_test_panic_next_call() {
        ARMED.with(|a| a.set(true));
    }

    pub(super) fn maybe_panic() {
        if ARMED.with(|a| a.replace(false)) {
            panic!("forced by fhgpc_test_panic_next_call");
        }
    }
}

/// Runs `f` inside the panic boundary (with the forced panic of the
/// `test-panic` build, when armed).
fn catch<R>(f: impl FnOnce() -> R) -> Result<R, ()> {
    install_hook();
    catch_unwind(AssertUnwindSafe(|| {
        #[cfg(feature = "test-panic")]
        force::maybe_panic();
        f()
    }))
    .map_err(|_| ())
}

/// Runs `f`, turning a panic into `fallback`.
pub(crate) fn guard_value<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch(f).unwrap_or(fallback)
}

/// Runs a call that involves no existing handle (constructors, stateless
/// functions); a panic becomes `FHGPC_STATUS_INTERNAL`.
pub(crate) fn guard(f: impl FnOnce() -> FhgpcStatus) -> FhgpcStatus {
    catch(f).unwrap_or(FHGPC_STATUS_INTERNAL)
}

/// Runs a constructor: `*out` becomes NULL first, so it is NULL after every
/// failure (a panic included), and the new handle on success.
///
/// # Safety
/// `out` is NULL or writable.
pub(crate) unsafe fn construct<O: Opaque>(
    out: *mut *mut O,
    f: impl FnOnce() -> Result<O::Inner, FhgpcStatus>,
) -> FhgpcStatus {
    if out.is_null() {
        return fail(FHGPC_STATUS_NULL_POINTER, "out is NULL");
    }
    // SAFETY: non-NULL out-pointer from the caller.
    unsafe { out.write(core::ptr::null_mut()) };
    match catch(|| f().and_then(into_raw::<O>)) {
        Ok(Ok(h)) => {
            // SAFETY: as above.
            unsafe { out.write(h) };
            FHGPC_STATUS_OK
        }
        Ok(Err(status)) => status,
        Err(()) => FHGPC_STATUS_INTERNAL,
    }
}

/// Runs `f` on the object behind `h`: NULL gives `NULL_POINTER`, a poisoned
/// handle `INTERNAL`, and a panic in `f` poisons the handle.
///
/// # Safety
/// `h` is NULL or a live pointer from [`into_raw`], not used by another
/// thread during the call.
pub(crate) unsafe fn with_mut<O: Opaque>(
    h: *mut O,
    f: impl FnOnce(&mut O::Inner) -> FhgpcStatus,
) -> FhgpcStatus {
    // SAFETY: the caller's contract; `into_raw` made `h` from a Handle.
    let Some(h) = (unsafe { h.cast::<Handle<O::Inner>>().as_mut() }) else {
        return null_handle();
    };
    if h.poisoned.load(Ordering::Relaxed) {
        return poisoned();
    }
    let poison = &h.poisoned;
    let inner = &mut h.inner;
    catch(|| f(inner)).unwrap_or_else(|()| {
        poison.store(true, Ordering::Relaxed);
        FHGPC_STATUS_INTERNAL
    })
}

/// [`with_mut`] for the calls that only read the object.
///
/// # Safety
/// `h` is NULL or a live pointer from [`into_raw`], not mutated by another
/// thread during the call.
pub(crate) unsafe fn with_ref<O: Opaque>(
    h: *const O,
    f: impl FnOnce(&O::Inner) -> FhgpcStatus,
) -> FhgpcStatus {
    // SAFETY: the caller's contract; `into_raw` made `h` from a Handle.
    let Some(h) = (unsafe { h.cast::<Handle<O::Inner>>().as_ref() }) else {
        return null_handle();
    };
    if h.poisoned.load(Ordering::Relaxed) {
        return poisoned();
    }
    catch(|| f(&h.inner)).unwrap_or_else(|()| {
        h.poisoned.store(true, Ordering::Relaxed);
        FHGPC_STATUS_INTERNAL
    })
}

/// Frees a handle; NULL is a no-op, and so is a panic in a destructor (the
/// memory is then leaked rather than unwound into C).
///
/// # Safety
/// `h` is NULL or a live pointer from [`into_raw`], not used again.
pub(crate) unsafe fn free<O: Opaque>(h: *mut O) {
    if h.is_null() {
        return;
    }
    // SAFETY: the caller's contract; ownership returns to Rust here.
    let boxed = unsafe { Box::from_raw(h.cast::<Handle<O::Inner>>()) };
    let _ = catch(move || drop(boxed));
}

fn null_handle() -> FhgpcStatus {
    fail(FHGPC_STATUS_NULL_POINTER, "NULL handle")
}

fn poisoned() -> FhgpcStatus {
    fail(
        FHGPC_STATUS_INTERNAL,
        "the handle is poisoned by an earlier internal error; free it",
    )
}
