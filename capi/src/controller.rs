//! The adaptive controller (Fig 4.1 of the seed, whole): `fhgpc_controller_*`.
//!
//! Ownership: `fhgpc_controller_new`, `_new_ex` and `_load` return a handle
//! the caller owns and releases with `fhgpc_controller_free`.
//!
//! Threads: a handle is not shared between threads without external locking
//! (one call at a time per handle); different handles may be used from
//! different threads at the same time.

use fhgpc::{Config, Controller, LoadError, StepInput, StepOutput, StepStatus, Tuning};

use crate::config::{report_config_error, FhgpcConfig, FhgpcTuning, TUNING_LAYOUTS};
use crate::ffi::{check_struct, copy_out, quiet, read_prefix, slice, slice_mut};
use crate::panic::{construct, free, with_mut, with_ref, Opaque};
use crate::status::{
    fail, set_last_error, try_status, FhgpcStatus, FHGPC_STATUS_BUFFER_TOO_SMALL,
    FHGPC_STATUS_INFEASIBLE, FHGPC_STATUS_INVALID_CONFIG, FHGPC_STATUS_INVALID_INPUT,
    FHGPC_STATUS_NULL_POINTER, FHGPC_STATUS_NUMERICAL, FHGPC_STATUS_OK, FHGPC_STATUS_OUT_OF_MEMORY,
    FHGPC_STATUS_TIME_LIMIT,
};
use crate::step::{to_step_input, FhgpcDiagnostics, FhgpcStepInput, FhgpcStepOutput};

/// The adaptive controller (opaque).
pub struct FhgpcController {
    _private: [u8; 0],
}

impl Opaque for FhgpcController {
    type Inner = Controller;
}

fn status_of(s: StepStatus) -> FhgpcStatus {
    match s {
        StepStatus::Ok => FHGPC_STATUS_OK,
        StepStatus::TimeLimit => fail(
            FHGPC_STATUS_TIME_LIMIT,
            "the optimiser hit its node limit; the best feasible output was used",
        ),
        StepStatus::Numerical => fail(
            FHGPC_STATUS_NUMERICAL,
            "the optimiser failed; a fallback move was used",
        ),
        StepStatus::Infeasible => fail(
            FHGPC_STATUS_INFEASIBLE,
            "hard limits could not all be met; nearest admissible input",
        ),
        // A status added to fhgpc after this layer was written: the output
        // is still the controller's, but nothing vouches for it.
        _ => fail(
            FHGPC_STATUS_NUMERICAL,
            "the controller reported a status this library does not know",
        ),
    }
}

/// Runs one sample and reports it through `write` (also on a rejected input,
/// with the held output).
fn run_step(c: &mut Controller, input: &StepInput, write: impl FnOnce(&StepOutput)) -> FhgpcStatus {
    match c.step_ex(input) {
        Ok(o) => {
            write(&o);
            status_of(o.status)
        }
        Err(e) => {
            write(&e.held);
            fail(FHGPC_STATUS_INVALID_INPUT, e.reason)
        }
    }
}

/// The messages of [`settings`] for one caller.
pub(crate) struct SettingsMessages {
    pub cfg_null: &'static str,
    pub cfg_size: &'static str,
    pub tuning_size: &'static str,
}

/// `*cfg` and `*tuning` checked and validated (NULL `tuning` = `default`):
/// the common part of `_new`, `_new_ex` and `_retune`.
pub(crate) unsafe fn settings(
    cfg: *const FhgpcConfig,
    tuning: *const FhgpcTuning,
    default: Tuning,
    msg: &SettingsMessages,
) -> Result<(Config, Tuning), FhgpcStatus> {
    // SAFETY: the caller's contract.
    unsafe { check_struct(cfg, FHGPC_STATUS_INVALID_CONFIG, msg.cfg_null, msg.cfg_size) }?;
    // SAFETY: non-NULL and of the size this library knows.
    let config = unsafe { &*cfg }
        .validated()
        .map_err(|e| report_config_error(&e))?;
    if tuning.is_null() {
        return Ok((config, default));
    }
    // SAFETY: the caller's contract (NULL was handled above); an older,
    // shorter FhgpcTuning is read up to its struct_size and the rest is
    // taken from `default`.
    let tuning = unsafe {
        read_prefix(
            tuning,
            &TUNING_LAYOUTS,
            FhgpcTuning::from(&default),
            FHGPC_STATUS_INVALID_INPUT,
            "",
            msg.tuning_size,
        )
    }?
    .validated()
    .map_err(|e| report_config_error(&e))?;
    Ok((config, tuning))
}

/// Builds a controller from `*cfg` and `tuning` (NULL = defaults); the
/// common body of `_new` and `_new_ex`.
unsafe fn build(
    cfg: *const FhgpcConfig,
    tuning: *const FhgpcTuning,
) -> Result<Controller, FhgpcStatus> {
    let msg = SettingsMessages {
        cfg_null: "controller_new: cfg is NULL",
        cfg_size: "controller_new: cfg->struct_size is not sizeof(FhgpcConfig)",
        tuning_size:
            "controller_new_ex: tuning->struct_size is not the size of an FhgpcTuning layout",
    };
    // SAFETY: forwarded caller contract.
    let (config, tuning) = unsafe { settings(cfg, tuning, Tuning::default(), &msg) }?;
    Controller::with_tuning(config, tuning).map_err(|e| report_config_error(&e))
}

/// Creates a controller from `*cfg` with the default `FhgpcTuning`; on
/// success `*out` is a new handle (free it with `fhgpc_controller_free`), on
/// failure `*out` is NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`cfg` or `out` NULL);
/// `INVALID_CONFIG` (unknown `cfg->struct_size`, or a field out of the
/// ranges of `FhgpcConfig`: the thread's last-error message names the field);
/// `OUT_OF_MEMORY` (a workspace could not be allocated: nothing created,
/// `*out` NULL); `INTERNAL`.
///
/// Not real-time safe: allocates every workspace the per-sample calls use,
/// fallibly.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_new(
    cfg: *const FhgpcConfig,
    out: *mut *mut FhgpcController,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe { construct(out, || build(cfg, core::ptr::null())) }
}

/// Creates a controller from `*cfg` and `*tuning` (NULL = the defaults of
/// `fhgpc_tuning_default`); on success `*out` is a new handle, on failure
/// `*out` is NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`cfg` or `out` NULL);
/// `INVALID_CONFIG` (unknown `cfg->struct_size`, or a field of `*cfg` or
/// `*tuning` out of range: the last-error message names the field);
/// `INVALID_INPUT` (unknown `tuning->struct_size`); `OUT_OF_MEMORY` (as
/// `fhgpc_controller_new`); `INTERNAL`.
///
/// Not real-time safe: allocates.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_new_ex(
    cfg: *const FhgpcConfig,
    tuning: *const FhgpcTuning,
    out: *mut *mut FhgpcController,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe { construct(out, || build(cfg, tuning)) }
}

/// Frees a controller. NULL is a no-op; a poisoned handle is freed too. The
/// handle must not be used afterwards.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_free(ctrl: *mut FhgpcController) {
    // SAFETY: forwarded caller contract.
    unsafe { free(ctrl) }
}

/// One sample in AUTO with a good measurement: `y` is `y(k)`, `setpoint`
/// is `r(k)`; `*u_out` is `u(k)`, to hold until the next call. The same as
/// `fhgpc_controller_step_ex` with GOOD quality, AUTO mode and
/// `u_applied = NaN`.
///
/// Returns `FHGPC_STATUS_OK`; `TIME_LIMIT`, `NUMERICAL`, `INFEASIBLE` (the
/// optimiser's outcome, see docs/ABI.md; `*u_out` is still a limit-respecting
/// input); `INVALID_INPUT` (`y` or `setpoint` NaN, infinite or beyond
/// `1e12`: the state is kept and `*u_out` is the last output, held);
/// `NULL_POINTER` (`ctrl` or `u_out` NULL, nothing changed); `INTERNAL`
/// (caught panic: the handle is poisoned, `*u_out` untouched).
///
/// Real-time safe: no allocation (even on failure; messages are static),
/// bounded time (iteration and node limits of `FhgpcTuning`).
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_step(
    ctrl: *mut FhgpcController,
    setpoint: f64,
    y: f64,
    u_out: *mut f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(ctrl, |c| {
            if u_out.is_null() {
                return fail(FHGPC_STATUS_NULL_POINTER, "controller_step: u_out is NULL");
            }
            let input = StepInput {
                setpoint: quiet(setpoint),
                y: quiet(y),
                ..StepInput::default()
            };
            // Non-NULL out-pointer from the caller.
            run_step(c, &input, |o| u_out.write(o.u))
        })
    }
}

/// One sample with signal quality, operating mode and the input actually
/// applied (docs/ABI.md, "DCS-grade step"). `in->struct_size` and
/// `out->struct_size` must be set.
///
/// Quality before value: with BAD or UNCERTAIN quality `y` is not
/// inspected; the sample advances the histories with the model's
/// prediction, learns nothing, sets `FHGPC_FLAG_MEASUREMENT_REJECT` and
/// returns OK (in AUTO the last output held). Outside AUTO `out->u` is the
/// tracked input; the return to AUTO is bumpless. `out->flags` and the
/// diagnostics describe this call alone, rejections included
/// (docs/ABI.md).
///
/// Returns `FHGPC_STATUS_OK`; `TIME_LIMIT`, `NUMERICAL`, `INFEASIBLE` (the
/// optimiser's outcome; `*out` is still limit-respecting); `INVALID_INPUT`:
/// a NaN, infinite or `|x| > 1e12` set point, or such a `y` with GOOD
/// quality, in AUTO with GOOD quality: state kept, last output held, flag
/// MEASUREMENT_REJECT; the same outside AUTO or with BAD/UNCERTAIN quality:
/// the sample still runs, an unusable `y` as a BAD one (time advances,
/// `u_applied` tracked and returned), flag MEASUREMENT_REJECT; `u_applied` out of range or an
/// unknown quality or mode code: state kept, last output held, flag
/// INPUT_REJECT; an unknown struct size: nothing written or changed;
/// `NULL_POINTER` (`ctrl`, `in` or `out` NULL, nothing changed);
/// `INTERNAL` (caught panic: the handle is poisoned).
///
/// Real-time safe: no allocation (even on failure), bounded time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_step_ex(
    ctrl: *mut FhgpcController,
    input: *const FhgpcStepInput,
    out: *mut FhgpcStepOutput,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(ctrl, |c| {
            try_status!(check_struct(
                input,
                FHGPC_STATUS_INVALID_INPUT,
                "controller_step_ex: in is NULL",
                "controller_step_ex: in->struct_size is not sizeof(FhgpcStepInput)",
            ));
            try_status!(check_struct(
                out,
                FHGPC_STATUS_INVALID_INPUT,
                "controller_step_ex: out is NULL",
                "controller_step_ex: out->struct_size is not sizeof(FhgpcStepOutput)",
            ));
            // SAFETY: non-NULL and of the size this library knows.
            let step_input = match to_step_input(&*input) {
                Ok(s) => s,
                Err(msg) => {
                    // Its own reason and flag (INPUT_REJECT), not a
                    // measurement rejection: the last output held, the
                    // state kept, the diagnostics describe this call.
                    let e = c.reject_input(msg);
                    out.write((&e.held).into());
                    return fail(FHGPC_STATUS_INVALID_INPUT, msg);
                }
            };
            // Non-NULL and of the size this library knows.
            run_step(c, &step_input, |o| out.write(o.into()))
        })
    }
}

/// Bumpless transfer: tells the controller the input actually applied since
/// the last step (manual mode, an override). NaN means "as commanded".
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (`u_applied` infinite or
/// outside `[u_min, u_max]`; nothing changed); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation (even on failure), constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_set_applied_input(
    ctrl: *mut FhgpcController,
    u_applied: f64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(ctrl, |c| match c.set_applied_input(quiet(u_applied)) {
            Ok(()) => FHGPC_STATUS_OK,
            Err(e) => fail(FHGPC_STATUS_INVALID_INPUT, e.reason),
        })
    }
}

/// Copies the identified model into `a[na]`, `b[nb]` (unity static gain,
/// `sum b = 1 - sum a`) and `d[n_sets]` (consequents at the cores), in the
/// convention `y(k) = sum a_i y(k-i) + sum b_j v(k-nd-j)`,
/// `v = sum d_s mu_s(u)`. Each `*_len` is the length of its buffer; longer
/// buffers are fine (the rest is untouched).
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (`a_len < na`,
/// `b_len < nb` or `d_len < n_sets`; nothing written); `NULL_POINTER` (any
/// pointer NULL); `INTERNAL`.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_model(
    ctrl: *const FhgpcController,
    a: *mut f64,
    a_len: usize,
    b: *mut f64,
    b_len: usize,
    d: *mut f64,
    d_len: usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(ctrl, |c| {
            let (ma, mb, md) = c.model();
            copy_out(
                [(ma, a, a_len), (mb, b, b_len), (md, d, d_len)],
                "controller_model: a, b or d is NULL",
                "controller_model: a buffer is shorter than na, nb or n_sets",
            )
        })
    }
}

/// Writes the controller's view of its last sample into `*out`
/// (`out->struct_size` must be `sizeof(FhgpcDiagnostics)`).
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (unknown struct size, nothing
/// written); `NULL_POINTER`; `INTERNAL`.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_diagnostics(
    ctrl: *const FhgpcController,
    out: *mut FhgpcDiagnostics,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(ctrl, |c| {
            try_status!(check_struct(
                out,
                FHGPC_STATUS_INVALID_INPUT,
                "controller_diagnostics: out is NULL",
                "controller_diagnostics: out->struct_size is not sizeof(FhgpcDiagnostics)",
            ));
            // SAFETY: non-NULL and of the size this library knows.
            out.write((&c.diagnostics()).into());
            FHGPC_STATUS_OK
        })
    }
}

/// The size in bytes of the state `fhgpc_controller_save` writes for a
/// controller built from `*cfg` and `tuning` (NULL = defaults), into
/// `*size`: known before the first sample, for a static retain area. The
/// size does not change while the controller runs.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`cfg` or `size` NULL);
/// `INVALID_CONFIG`, `INVALID_INPUT` and `OUT_OF_MEMORY` as
/// `fhgpc_controller_new_ex`; `INTERNAL`.
///
/// Not real-time safe: builds and frees a controller to count.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_state_size(
    cfg: *const FhgpcConfig,
    tuning: *const FhgpcTuning,
    size: *mut usize,
) -> FhgpcStatus {
    crate::panic::guard(|| {
        if size.is_null() {
            return fail(
                FHGPC_STATUS_NULL_POINTER,
                "controller_state_size: size is NULL",
            );
        }
        // SAFETY: forwarded caller contract.
        match unsafe { build(cfg, tuning) } {
            Ok(c) => {
                // SAFETY: non-NULL out-pointer from the caller.
                unsafe { size.write(c.save_len()) };
                FHGPC_STATUS_OK
            }
            Err(status) => status,
        }
    })
}

/// Saves the whole learned state into `buf[len]` for a warm restart
/// (`fhgpc_controller_load`); `*written` is the number of bytes written.
/// `fhgpc_controller_save(ctrl, NULL, 0, &written)` is a size query.
///
/// Returns `FHGPC_STATUS_OK`; `BUFFER_TOO_SMALL` (`len` shorter than
/// needed, `buf` NULL with `len == 0` included: nothing written into `buf`,
/// `*written` set to the size needed); `NULL_POINTER` (`ctrl` or `written`
/// NULL, or `buf` NULL with `len > 0`); `INTERNAL`.
///
/// Allocates nothing (the state is written straight into `buf`) and takes
/// time linear in the state size, so it may run between samples of a
/// real-time task. The library takes no lock: a save from another thread
/// than the one stepping the handle needs the caller's own exclusion
/// (docs/ABI.md, "Threads").
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_save(
    ctrl: *const FhgpcController,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(ctrl, |c| {
            if written.is_null() {
                return fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "controller_save: written is NULL",
                );
            }
            // SAFETY: the caller's buffer of `len` bytes.
            let Some(buf) = slice_mut(buf, len) else {
                return fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "controller_save: buf is NULL but len > 0",
                );
            };
            match c.save_into(buf) {
                Ok(n) => {
                    written.write(n);
                    FHGPC_STATUS_OK
                }
                Err(needed) => {
                    written.write(needed);
                    fail(
                        FHGPC_STATUS_BUFFER_TOO_SMALL,
                        "controller_save: buffer too small; *written is the size needed",
                    )
                }
            }
        })
    }
}

/// Restores a controller saved by `fhgpc_controller_save` from `buf[len]`;
/// on success `*out` is a new handle, on failure `*out` is NULL. The buffer
/// is only read and may be freed afterwards.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_INPUT` (truncated, corrupted or
/// foreign data, or another format version: the last-error message says
/// which); `NULL_POINTER` (`out` NULL, or `buf` NULL with `len > 0`);
/// `OUT_OF_MEMORY` (the controller the state describes could not be
/// allocated: nothing created, `*out` NULL); `INTERNAL`.
///
/// Not real-time safe: allocates.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_load(
    buf: *const u8,
    len: usize,
    out: *mut *mut FhgpcController,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        construct(out, || {
            // SAFETY: the caller's buffer of `len` bytes.
            let bytes = slice(buf, len).ok_or_else(|| {
                fail(
                    FHGPC_STATUS_NULL_POINTER,
                    "controller_load: buf is NULL but len > 0",
                )
            })?;
            Controller::load(bytes).map_err(|e| match e {
                LoadError::OutOfMemory => fail(
                    FHGPC_STATUS_OUT_OF_MEMORY,
                    "controller_load: the controller could not be allocated",
                ),
                e => {
                    set_last_error(&format!("controller_load: {e}"));
                    FHGPC_STATUS_INVALID_INPUT
                }
            })
        })
    }
}
