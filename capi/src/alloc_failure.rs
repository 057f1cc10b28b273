//! Every allocating call under a refused allocation: the building blocks'
//! constructors, the controller's (`_new`, `_new_ex`, `_state_size`), its
//! load from a saved state, its retune and the snapshot's constructor. For
//! each n, the n-th allocation of the call is refused
//! (`alloc_count::failing_at`, this test binary's global allocator is the
//! counting one). Code that allocated infallibly would abort the test
//! process; here every call must return `OUT_OF_MEMORY` with `*out` NULL
//! (or, for the retune, the controller unchanged), or `OK` once n is past
//! the call's last allocation.

use crate::config::{fhgpc_config_default, fhgpc_tuning_default, FhgpcConfig, FhgpcTuning};
use crate::controller::{
    fhgpc_controller_free, fhgpc_controller_load, fhgpc_controller_new, fhgpc_controller_new_ex,
    fhgpc_controller_save, fhgpc_controller_state_size, fhgpc_controller_step, FhgpcController,
};
use crate::fuzzy::{fhgpc_fuzzy_free, fhgpc_fuzzy_new};
use crate::gpc::{fhgpc_gpc_free, fhgpc_gpc_new};
use crate::identifier::{fhgpc_identifier_free, fhgpc_identifier_new};
use crate::inverse::{fhgpc_inverse_free, fhgpc_inverse_new};
use crate::qp::{fhgpc_miqp_free, fhgpc_miqp_new, fhgpc_qp_free, fhgpc_qp_new};
use crate::retune::fhgpc_controller_retune;
use crate::snapshot::{fhgpc_snapshot_free, fhgpc_snapshot_new};
use crate::status::{FhgpcStatus, FHGPC_STATUS_OK, FHGPC_STATUS_OUT_OF_MEMORY};

/// Refuses the n-th allocation of `new` for n = 1, 2, … until it succeeds;
/// returns how many allocations it needed. Each failure must be
/// OUT_OF_MEMORY with no handle; the handle of the success is freed.
fn refuse_each<T>(
    what: &str,
    new: impl Fn(*mut *mut T) -> FhgpcStatus,
    free: impl Fn(*mut T),
) -> usize {
    for n in 1..10_000 {
        let mut out: *mut T = core::ptr::null_mut();
        let status = alloc_count::failing_at(n, || new(&mut out));
        if status == FHGPC_STATUS_OK {
            assert!(!out.is_null(), "{what}: OK without a handle");
            free(out);
            return n - 1;
        }
        assert_eq!(
            status, FHGPC_STATUS_OUT_OF_MEMORY,
            "{what}: allocation {n} refused"
        );
        assert!(out.is_null(), "{what}: a handle after a failure");
    }
    panic!("{what}: still failing after 10 000 refusals");
}

const CORES: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];
const D: [f64; 5] = [0.0, 0.2, 0.45, 0.7, 1.0];

#[test]
fn building_block_constructors_report_out_of_memory() {
    // SAFETY (every closure): valid arrays of the stated lengths, `out` writable.
    let counts = [
        refuse_each(
            "fuzzy_new",
            |out| unsafe { fhgpc_fuzzy_new(CORES.as_ptr(), D.as_ptr(), 5, out) },
            |h| unsafe { fhgpc_fuzzy_free(h) },
        ),
        refuse_each(
            "inverse_new",
            |out| unsafe { fhgpc_inverse_new(CORES.as_ptr(), D.as_ptr(), 5, 0.5, out) },
            |h| unsafe { fhgpc_inverse_free(h) },
        ),
        refuse_each(
            "identifier_new",
            |out| unsafe { fhgpc_identifier_new(2, 2, 1, CORES.as_ptr(), 5, 0.99, 1e4, out) },
            |h| unsafe { fhgpc_identifier_free(h) },
        ),
        refuse_each(
            "gpc_new",
            |out| unsafe {
                let (a, b) = ([-1.5, 0.56], [0.1, 0.05]);
                fhgpc_gpc_new(a.as_ptr(), 2, b.as_ptr(), 2, 1, 10, 2, 0.1, out)
            },
            |h| unsafe { fhgpc_gpc_free(h) },
        ),
        refuse_each(
            "qp_new",
            |out| unsafe { fhgpc_qp_new(8, 16, 0, out) },
            |h| unsafe { fhgpc_qp_free(h) },
        ),
        refuse_each(
            "miqp_new",
            |out| unsafe { fhgpc_miqp_new(8, 16, 0, 0, out) },
            |h| unsafe { fhgpc_miqp_free(h) },
        ),
    ];
    // each constructor allocates (the handle at least), so each was tested
    assert!(counts.iter().all(|&n| n >= 1), "{counts:?}");
}

/// A state saved mid-run, past a set-point step (something learned), with a
/// dead-time bank and the backlash plan (the most the load rebuilds): the
/// load must give `OUT_OF_MEMORY` for each of its allocations refused.
#[test]
fn controller_load_reports_out_of_memory() {
    let cfg = fhgpc::Config {
        nd: 2,
        nd_max: 4,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.02,
        backlash: 0.04,
        lambda: 0.2,
        ..fhgpc::Config::default()
    };
    let mut c = fhgpc::Controller::new(cfg).unwrap();
    // y(k+1) = 0.9 y(k) + 0.1 f(u(k − 2)), f(u) = u² + 0.5u
    let (mut y, mut line) = (0.0, [0.0; 3]);
    for k in 0..150 {
        let u = c.step(if k < 100 { 0.3 } else { 0.6 }, y).unwrap().u;
        y = 0.9 * y + 0.1 * (line[1] * line[1] + 0.5 * line[1]);
        line = [u, line[0], line[1]];
    }
    let mut buf = vec![0u8; c.save_len()];
    let len = c.save_into(&mut buf).unwrap();
    let allocations = refuse_each(
        "controller_load",
        // SAFETY: `buf` holds `len` bytes, `out` is writable.
        |out: *mut *mut FhgpcController| unsafe { fhgpc_controller_load(buf.as_ptr(), len, out) },
        |h| unsafe { fhgpc_controller_free(h) },
    );
    // the controller's buffers and the decoded words at least
    assert!(allocations > 10, "{allocations}");
}

/// The configuration that allocates the most at construction: a dead-time
/// bank, output limits and the backlash plan.
fn bank_and_backlash() -> (FhgpcConfig, FhgpcTuning) {
    // SAFETY: zeroed plain-old-data structs, filled by the defaults.
    let (mut cfg, mut tuning): (FhgpcConfig, FhgpcTuning) =
        unsafe { (core::mem::zeroed(), core::mem::zeroed()) };
    cfg.struct_size = core::mem::size_of::<FhgpcConfig>() as u32;
    tuning.struct_size = core::mem::size_of::<FhgpcTuning>() as u32;
    // SAFETY: valid, writable structs with their sizes set.
    unsafe {
        assert_eq!(fhgpc_config_default(&mut cfg), FHGPC_STATUS_OK);
        assert_eq!(fhgpc_tuning_default(&mut tuning), FHGPC_STATUS_OK);
    }
    cfg.nd = 2;
    cfg.nd_max = 6;
    cfg.hp = 12;
    cfg.hc = 2;
    cfg.dv_max = 0.1;
    cfg.du_max = 0.02;
    cfg.backlash = 0.04;
    cfg.y_min = -0.1;
    cfg.y_max = 1.1;
    tuning.time_budget_us = 500;
    (cfg, tuning)
}

#[test]
fn controller_constructors_and_state_size_report_out_of_memory() {
    let (cfg, tuning) = bank_and_backlash();
    let new = refuse_each(
        "controller_new",
        // SAFETY: valid config, writable `out`.
        |out| unsafe { fhgpc_controller_new(&cfg, out) },
        |h| unsafe { fhgpc_controller_free(h) },
    );
    let new_ex = refuse_each(
        "controller_new_ex",
        // SAFETY: valid config and tuning, writable `out`.
        |out| unsafe { fhgpc_controller_new_ex(&cfg, &tuning, out) },
        |h| unsafe { fhgpc_controller_free(h) },
    );
    assert!(new > 10 && new_ex > 10, "{new} {new_ex}");

    let mut expected = 0usize;
    // SAFETY: valid config and tuning, writable size.
    assert_eq!(
        unsafe { fhgpc_controller_state_size(&cfg, &tuning, &mut expected) },
        FHGPC_STATUS_OK
    );
    for n in 1..10_000 {
        let mut size = usize::MAX;
        // SAFETY: as above.
        let status = alloc_count::failing_at(n, || unsafe {
            fhgpc_controller_state_size(&cfg, &tuning, &mut size)
        });
        if status == FHGPC_STATUS_OK {
            assert_eq!(size, expected);
            assert!(n > 10, "state_size allocated only {} times", n - 1);
            return;
        }
        assert_eq!(
            status, FHGPC_STATUS_OUT_OF_MEMORY,
            "state_size: allocation {n}"
        );
        assert_eq!(size, usize::MAX, "state_size wrote a size after a failure");
    }
    panic!("state_size: still failing after 10 000 refusals");
}

/// The retune to longer horizons allocates the new workspaces: each refusal
/// must leave the running controller exactly as it was (its saved state
/// byte for byte) and still usable; the retune that succeeds changes it.
#[test]
fn retune_reports_out_of_memory_and_changes_nothing() {
    let (cfg, tuning) = bank_and_backlash();
    let mut ctrl: *mut FhgpcController = core::ptr::null_mut();
    // SAFETY: valid settings, writable `out`.
    assert_eq!(
        unsafe { fhgpc_controller_new_ex(&cfg, &tuning, &mut ctrl) },
        FHGPC_STATUS_OK
    );
    let saved = |ctrl: *const FhgpcController| {
        let mut buf = vec![0u8; 1 << 16];
        let mut written = 0usize;
        // SAFETY: a live handle, a buffer of `buf.len()` bytes.
        let status =
            unsafe { fhgpc_controller_save(ctrl, buf.as_mut_ptr(), buf.len(), &mut written) };
        assert_eq!(status, FHGPC_STATUS_OK);
        buf.truncate(written);
        buf
    };
    // y(k+1) = 0.9 y(k) + 0.1 f(u(k − 2)), f(u) = u² + 0.5u: something learned
    let (mut y, mut line) = (0.0, [0.0; 3]);
    let mut step = |ctrl: *mut FhgpcController, k: usize| {
        let mut u = 0.0;
        // SAFETY: a live handle, writable `u`.
        let status =
            unsafe { fhgpc_controller_step(ctrl, if k < 100 { 0.3 } else { 0.6 }, y, &mut u) };
        assert_eq!(status, FHGPC_STATUS_OK);
        y = 0.9 * y + 0.1 * (line[1] * line[1] + 0.5 * line[1]);
        line = [u, line[0], line[1]];
    };
    for k in 0..150 {
        step(ctrl, k);
    }
    let before = saved(ctrl);
    let longer = FhgpcConfig {
        hp: 30,
        hc: 4,
        ..cfg
    };
    for n in 1..10_000 {
        // SAFETY: a live handle, valid settings.
        let status = alloc_count::failing_at(n, || unsafe {
            fhgpc_controller_retune(ctrl, &longer, &tuning)
        });
        if status == FHGPC_STATUS_OK {
            assert!(n > 1, "the retune allocated nothing");
            assert_ne!(saved(ctrl), before, "the successful retune changed nothing");
            step(ctrl, 150);
            // SAFETY: the handle from `_new_ex`, freed once.
            unsafe { fhgpc_controller_free(ctrl) };
            return;
        }
        assert_eq!(status, FHGPC_STATUS_OUT_OF_MEMORY, "retune: allocation {n}");
        assert_eq!(
            saved(ctrl),
            before,
            "retune: allocation {n} refused, state changed"
        );
    }
    panic!("retune: still failing after 10 000 refusals");
}

#[test]
fn snapshot_new_reports_out_of_memory() {
    let n = refuse_each(
        "snapshot_new",
        // SAFETY: writable `out`.
        |out| unsafe { fhgpc_snapshot_new(out) },
        |h| unsafe { fhgpc_snapshot_free(h) },
    );
    assert!(n >= 1, "{n}");
}
