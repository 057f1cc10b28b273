//! The controller through its C ABI (docs/ABI.md), called in-process:
//! fuzzed `FhgpcConfig` and `FhgpcTuning` fields and struct sizes into
//! `fhgpc_controller_new`/`_new_ex`, then sequences of `_step_ex`, `_step`,
//! `_set_applied_input`, `_diagnostics`, `_model`, `_save` and `_load` with
//! arbitrary doubles, mode and quality codes, buffer lengths, struct sizes
//! and NULL pointers. Every call must return a status its documentation
//! lists, write a finite, in-range output whenever the status says one was
//! written, leave everything untouched when it says nothing was, and never
//! return INTERNAL (a caught panic). After a load, a second handle loaded
//! from the same bytes is stepped beside the first and must agree bit for
//! bit, also after the calls on the first alone that change nothing.
#![no_main]

use fhgpc_capi::*;
use fhgpc_fuzz::Bytes;
use libfuzzer_sys::fuzz_target;
use std::mem::size_of;
use std::ptr::{null, null_mut};
use std::sync::Once;

/// Every flag bit docs/ABI.md defines (1u through FHGPC_FLAG_OUTLIER).
const KNOWN_FLAGS: u32 = 2 * FHGPC_FLAG_OUTLIER - 1;

/// The library replaces the panic hook with one that records the message as
/// the last error (panic.rs), so a panic caught at the boundary would show
/// here only as INTERNAL, and an assertion of this target would abort
/// without its message. Installed once after the library's own: print, then
/// abort at the panic itself, where the stack still shows its cause.
fn abort_on_panic() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        // any guarded call installs the library's hook
        let _ = fhgpc_abi_version();
        drop(std::panic::take_hook());
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            default(info);
            std::process::abort();
        }));
    });
}

/// The thread's last-error message, for assertion messages.
fn last_error() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: a writable buffer of its length.
    let n = unsafe { fhgpc_last_error_message(buf.as_mut_ptr().cast(), buf.len()) };
    let n = n.min(buf.len() - 1);
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

/// `status` is one of `allowed`; a status other than OK left a message.
fn expect(call: &str, status: FhgpcStatus, allowed: &[FhgpcStatus]) {
    assert!(
        allowed.contains(&status),
        "{call} returned {status} ({}), not one of {allowed:?}",
        last_error()
    );
    if status != FHGPC_STATUS_OK {
        // SAFETY: a size query (NULL, 0).
        let n = unsafe { fhgpc_last_error_message(null_mut(), 0) };
        assert!(n > 0, "{call} returned {status} without a message");
    }
}

/// A struct size: right almost always, else anything up to 255.
fn struct_size<T>(b: &mut Bytes) -> u32 {
    if b.u8() == 255 {
        u32::from(b.u8())
    } else {
        size_of::<T>() as u32
    }
}

/// A count: small most of the time (every valid value of the cheap range),
/// sometimes raw bits.
fn count(b: &mut Bytes) -> u32 {
    if b.u8() % 8 == 0 {
        b.u32()
    } else {
        u32::from(b.u8() % 24)
    }
}

/// A mode or quality code: 0–3 (3 is unknown) most of the time, else raw.
fn code(b: &mut Bytes) -> u32 {
    match b.u8() % 16 {
        0 => b.u32(),
        v => u32::from(v % 4),
    }
}

fn config(b: &mut Bytes) -> FhgpcConfig {
    // SAFETY: zeroed plain numbers, then filled by the library.
    let mut c: FhgpcConfig = unsafe { std::mem::zeroed() };
    c.struct_size = size_of::<FhgpcConfig>() as u32;
    // SAFETY: a live struct with its size set.
    assert_eq!(unsafe { fhgpc_config_default(&mut c) }, FHGPC_STATUS_OK);
    (c.nd, c.hp, c.hc, c.lambda, c.dv_max) = (1, 10, 2, 0.1, 0.2);
    match b.u8() % 4 {
        0 => {}
        1 => (c.backlash, c.du_max) = (0.05, 0.1),
        2 => (c.nd_max, c.y_min, c.y_max) = (4, 0.0, 0.8),
        _ => (c.u_min, c.u_max, c.u_init, c.xi) = (-2.0, 3.0, 0.5, 0.5),
    }
    for _ in 0..b.u8() % 4 {
        match b.u8() % 22 {
            0 => c.sample_time = b.f64(),
            1 => c.n_sets = count(b),
            2 => c.u_min = b.f64(),
            3 => c.u_max = b.f64(),
            4 => c.du_max = b.f64(),
            5 => c.na = count(b),
            6 => c.nb = count(b),
            7 => c.nd = count(b),
            8 => c.nd_max = count(b),
            9 => c.forgetting = b.f64(),
            10 => c.p0 = b.f64(),
            11 => c.hp = count(b),
            12 => c.hc = count(b),
            13 => c.lambda = b.f64(),
            14 => c.dv_max = b.f64(),
            15 => c.y_min = b.f64(),
            16 => c.y_max = b.f64(),
            17 => c.xi = b.f64(),
            18 => c.ref_filter_pole = b.f64(),
            19 => c.backlash = b.f64(),
            20 => c.u_init = b.f64(),
            _ => c.struct_size = struct_size::<FhgpcConfig>(b),
        }
    }
    c
}

fn tuning(b: &mut Bytes) -> FhgpcTuning {
    // SAFETY: as in `config`.
    let mut t: FhgpcTuning = unsafe { std::mem::zeroed() };
    t.struct_size = size_of::<FhgpcTuning>() as u32;
    // SAFETY: a live struct with its size set.
    assert_eq!(unsafe { fhgpc_tuning_default(&mut t) }, FHGPC_STATUS_OK);
    for _ in 0..b.u8() % 4 {
        match b.u8() % 16 {
            0 => t.output_penalty = b.f64(),
            1 => t.qp_max_iter = count(b),
            2 => t.mip_max_nodes = count(b),
            3 => t.prior_time_constant = b.f64(),
            4 => t.covariance_max = b.f64(),
            5 => t.forgetting_max = b.f64(),
            6 => t.noise_std = b.f64(),
            7 => t.excitation_threshold = b.f64(),
            8 => t.accept_window = count(b),
            9 => t.dither_amplitude = b.f64(),
            10 => t.probe_amplitude = b.f64(),
            11 => t.oscillation_monitor = count(b),
            12 => t.actuator_move_penalty = count(b),
            13 => t.backlash_compensation = count(b),
            14 => t.time_budget_us = count(b),
            // older, shorter layouts and sizes that are none
            _ => t.struct_size = u32::from(b.u8() % 120),
        }
    }
    t
}

/// Sizes beyond which one run would take seconds: the `config` target
/// covers them (construction only); here they are skipped unbuilt.
fn too_slow(c: &FhgpcConfig, t: Option<&FhgpcTuning>) -> bool {
    let span = c.nd_max.saturating_sub(c.nd);
    c.hp > 40
        || c.hc > 8
        || c.n_sets > 16
        || span > 8
        || c.nd > 40
        || t.is_some_and(|t| t.qp_max_iter > 1000 || t.mip_max_nodes > 256)
}

/// Calls per input. A backlash crossed in more than 4 rate-limited moves
/// makes every sample a branch and bound over `hc + ceil(w / du_max)`
/// moves (60 ms of CPU a sample under the sanitizer for 7 moves, so 5 s
/// for one input of 90 samples, and the smoke run replays every corpus
/// input): such inputs get 40 calls, the others 300.
fn max_calls(c: &FhgpcConfig) -> usize {
    if c.backlash > 4.0 * c.du_max {
        40
    } else {
        300
    }
}

/// A handle, freed on drop (also when an assertion aborts the run, which
/// ends the process anyway).
struct Handle(*mut FhgpcController);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: NULL or a live handle of this target, freed once.
        unsafe { fhgpc_controller_free(self.0) };
    }
}

fn diagnostics(h: &Handle) -> FhgpcDiagnostics {
    // SAFETY: zeroed plain numbers.
    let mut d: FhgpcDiagnostics = unsafe { std::mem::zeroed() };
    d.struct_size = size_of::<FhgpcDiagnostics>() as u32;
    // SAFETY: a live handle and a sized struct.
    let s = unsafe { fhgpc_controller_diagnostics(h.0, &mut d) };
    expect("controller_diagnostics", s, &[FHGPC_STATUS_OK]);
    for (name, v) in [
        ("w", d.w),
        ("v", d.v),
        ("dv", d.dv),
        ("u", d.u),
        ("y_pred", d.y_pred),
        ("prediction_error", d.prediction_error),
    ] {
        assert!(v.is_finite(), "diagnostics {name} = {v}");
    }
    assert_eq!(d.struct_size as usize, size_of::<FhgpcDiagnostics>());
    assert_eq!(
        d.flags & !KNOWN_FLAGS,
        0,
        "unknown flag bits {:#x}",
        d.flags
    );
    d
}

/// What the target knows of the loop between calls.
struct Loop {
    cfg: FhgpcConfig,
    /// The last output (held on a rejection), or the applied input the
    /// host reported since.
    last_u: f64,
    /// `fhgpc_controller_save`'s size, fixed for the controller's life.
    state_len: usize,
    /// The plant's output (a first-order lag), when the fuzzer does not
    /// override the measurement.
    y: f64,
    /// Whether a time budget makes runs depend on the clock.
    timed: bool,
}

const STEP_STATUSES: [FhgpcStatus; 5] = [
    FHGPC_STATUS_OK,
    FHGPC_STATUS_INVALID_INPUT,
    FHGPC_STATUS_NUMERICAL,
    FHGPC_STATUS_INFEASIBLE,
    FHGPC_STATUS_TIME_LIMIT,
];

fn is_within(x: f64) -> bool {
    x.abs() <= FHGPC_MAX_MAGNITUDE
}

impl Loop {
    /// Checks one `step_ex` (or `step`, with its input spelled out) against
    /// rules 1–4 of docs/ABI.md, given the diagnostics before and after.
    fn check_step(
        &self,
        input: &FhgpcStepInput,
        status: FhgpcStatus,
        out: &FhgpcStepOutput,
        before: &FhgpcDiagnostics,
        after: &FhgpcDiagnostics,
    ) {
        let c = &self.cfg;
        let ctx = || format!("{input:?} -> {status}, {out:?} ({})", last_error());
        expect("controller_step_ex", status, &STEP_STATUSES);
        assert_eq!(out.struct_size as usize, size_of::<FhgpcStepOutput>());
        assert!(
            out.u.is_finite() && out.u >= c.u_min && out.u <= c.u_max,
            "u outside [{}, {}]: {}",
            c.u_min,
            c.u_max,
            ctx()
        );
        assert!(out.fallback_level <= 3, "{}", ctx());
        assert_eq!(out.flags & !KNOWN_FLAGS, 0, "unknown flags: {}", ctx());
        assert_eq!(out.flags, after.flags, "flags disagree: {}", ctx());
        assert_eq!(out.u.to_bits(), after.u.to_bits(), "u disagrees: {}", ctx());

        let known = input.y_quality <= FHGPC_QUALITY_BAD && input.mode <= FHGPC_MODE_TRACK;
        let applied_ok =
            input.u_applied.is_nan() || (input.u_applied >= c.u_min && input.u_applied <= c.u_max);
        let held = out.u == self.last_u;
        let counted = after.steps == before.steps + 1;
        assert!(counted || after.steps == before.steps, "{}", ctx());
        if !known || !applied_ok {
            // rule 1
            assert!(
                status == FHGPC_STATUS_INVALID_INPUT
                    && out.flags & FHGPC_FLAG_INPUT_REJECT != 0
                    && held
                    && !counted,
                "rule 1: {}",
                ctx()
            );
            return;
        }
        let auto = input.mode == FHGPC_MODE_AUTO;
        let good = input.y_quality == FHGPC_QUALITY_GOOD;
        let invalid = !is_within(input.setpoint) || (good && !is_within(input.y));
        if invalid {
            // rule 3
            assert!(
                status == FHGPC_STATUS_INVALID_INPUT
                    && out.flags & FHGPC_FLAG_MEASUREMENT_REJECT != 0
                    && counted != (auto && good),
                "rule 3: {}",
                ctx()
            );
        } else {
            assert!(status != FHGPC_STATUS_INVALID_INPUT && counted, "{}", ctx());
        }
        if !good {
            // rule 2
            assert!(
                out.flags & FHGPC_FLAG_MEASUREMENT_REJECT != 0,
                "rule 2: {}",
                ctx()
            );
        }
        if !auto {
            // rule 4: the applied input, or the last output when NaN
            let u = if input.u_applied.is_nan() {
                self.last_u
            } else {
                input.u_applied
            };
            assert!(out.u == u, "rule 4: expected {u}: {}", ctx());
        } else if !good || (invalid && good) {
            assert!(held, "AUTO with an unusable measurement holds: {}", ctx());
        } else if input.u_applied.is_nan() && c.du_max.is_finite() {
            // the hard rate limit, also on the first automatic move after
            // MANUAL/TRACK (bumpless)
            let du = (out.u - self.last_u).abs();
            let tol = 4.0 * f64::EPSILON * (self.last_u.abs() + out.u.abs() + c.du_max);
            assert!(du <= c.du_max + tol, "|du| = {du} > du_max: {}", ctx());
        }
    }
}

/// The handle that was saved, stepped beside the one restored from its
/// bytes for this many more calls: a restored controller continues bit for
/// bit as the saved one (state format 9; before format 7 the GPC's warm
/// start was not saved, before 8 the shape of its stale QP rows, and a
/// restore could land some ulps off: the findings of crates/fhgpc/tests/
/// restart_exact.rs).
struct Twin {
    handle: Handle,
    calls: u32,
}

/// Calls a twin is compared for: enough for the restored state's every
/// part to be used.
const TWIN_CALLS: u32 = 8;

/// Runs `f` on the handle and, when there is one, on its twin, and checks
/// that both return the same values (compared by their `Debug` text, which
/// is exact for doubles and skips padding).
fn both<R: std::fmt::Debug>(
    h: &Handle,
    twin: &mut Option<Twin>,
    timed: bool,
    mut f: impl FnMut(&Handle) -> R,
) -> R {
    let r = f(h);
    if let Some(t) = twin {
        let (a, b) = (format!("{r:?}"), format!("{:?}", f(&t.handle)));
        // a time budget makes both runs depend on the clock
        assert!(
            timed || a == b,
            "the restored controller diverged from the saved one: {b} vs {a}"
        );
        t.calls -= 1;
        if t.calls == 0 {
            *twin = None;
        }
    }
    r
}

fuzz_target!(|data: &[u8]| {
    abort_on_panic();
    let mut b = Bytes::new(data);
    let cfg = config(&mut b);
    let tun = (b.u8() % 4 != 0).then(|| tuning(&mut b));
    if too_slow(&cfg, tun.as_ref()) {
        return;
    }
    let tptr = tun.as_ref().map_or(null(), |t| t as *const FhgpcTuning);
    let mut raw = null_mut::<FhgpcController>();
    // SAFETY: live structs (or NULL tuning) and a writable out-pointer.
    let s = unsafe {
        if tun.is_none() && b.u8() % 2 == 0 {
            fhgpc_controller_new(&cfg, &mut raw)
        } else {
            fhgpc_controller_new_ex(&cfg, tptr, &mut raw)
        }
    };
    expect(
        "controller_new",
        s,
        &[
            FHGPC_STATUS_OK,
            FHGPC_STATUS_INVALID_CONFIG,
            FHGPC_STATUS_INVALID_INPUT,
            FHGPC_STATUS_OUT_OF_MEMORY,
        ],
    );
    assert_eq!(raw.is_null(), s != FHGPC_STATUS_OK, "*out after status {s}");
    if s != FHGPC_STATUS_OK {
        return;
    }
    let mut h = Handle(raw);
    let mut twin: Option<Twin> = None;
    let timed = tun.as_ref().is_some_and(|t| {
        // a shorter layout leaves time_budget_us at its default, 0
        t.time_budget_us != 0 && t.struct_size as usize == size_of::<FhgpcTuning>()
    });
    let mut st = Loop {
        cfg,
        last_u: cfg.u_init,
        state_len: 0,
        y: 0.0,
        timed,
    };
    {
        let mut len = 0usize;
        // SAFETY: live structs and out-pointer.
        let s = unsafe { fhgpc_controller_state_size(&cfg, tptr, &mut len) };
        expect("controller_state_size", s, &[FHGPC_STATUS_OK]);
        st.state_len = len;
    }
    let d0 = diagnostics(&h);
    assert_eq!(d0.steps, 0);
    assert_eq!(d0.u, cfg.u_init, "diagnostics before the first sample");

    let mut k = 0;
    while !b.is_empty() && k < max_calls(&cfg) {
        k += 1;
        let op = b.u8();
        match op % 16 {
            0..=9 => {
                let mut input = FhgpcStepInput {
                    struct_size: size_of::<FhgpcStepInput>() as u32,
                    setpoint: if op & 16 == 0 {
                        cfg.u_min + 0.6 * (cfg.u_max - cfg.u_min)
                    } else {
                        b.f64()
                    },
                    y: if op & 32 == 0 { st.y } else { b.f64() },
                    y_quality: FHGPC_QUALITY_GOOD,
                    mode: FHGPC_MODE_AUTO,
                    u_applied: f64::NAN,
                };
                if op & 64 != 0 {
                    input.y_quality = code(&mut b);
                    input.mode = code(&mut b);
                }
                if op & 128 != 0 {
                    input.u_applied = if b.u8() % 2 == 0 {
                        b.within(cfg.u_min, cfg.u_max)
                    } else {
                        b.f64()
                    };
                }
                let plain = op % 16 == 9;
                let in_size = if plain {
                    size_of::<FhgpcStepInput>() as u32
                } else {
                    struct_size::<FhgpcStepInput>(&mut b)
                };
                let out_size = if plain {
                    size_of::<FhgpcStepOutput>() as u32
                } else {
                    struct_size::<FhgpcStepOutput>(&mut b)
                };
                if plain {
                    (input.y_quality, input.mode, input.u_applied) =
                        (FHGPC_QUALITY_GOOD, FHGPC_MODE_AUTO, f64::NAN);
                }
                input.struct_size = in_size;
                let sized = in_size as usize == size_of::<FhgpcStepInput>()
                    && out_size as usize == size_of::<FhgpcStepOutput>();
                let before = diagnostics(&h);
                let (s, out) = both(&h, &mut twin, st.timed, |h| {
                    let mut out = FhgpcStepOutput {
                        struct_size: out_size,
                        u: -7.25,
                        fallback_level: 99,
                        flags: 0xdead,
                    };
                    let sentinel = format!("{out:?}");
                    // SAFETY: a live handle and live structs.
                    let s = unsafe {
                        if plain {
                            fhgpc_controller_step(h.0, input.setpoint, input.y, &mut out.u)
                        } else {
                            fhgpc_controller_step_ex(h.0, &input, &mut out)
                        }
                    };
                    if plain {
                        // step's one output is step_ex's u; the rest from
                        // the diagnostics, which agree with it
                        let d = diagnostics(h);
                        out.struct_size = size_of::<FhgpcStepOutput>() as u32;
                        (out.fallback_level, out.flags) = (0, d.flags);
                    } else if !sized {
                        expect("step_ex (struct size)", s, &[FHGPC_STATUS_INVALID_INPUT]);
                        assert_eq!(
                            format!("{out:?}"),
                            sentinel,
                            "a rejected struct was written"
                        );
                    }
                    (s, out)
                });
                let after = diagnostics(&h);
                if !sized {
                    assert_eq!(
                        format!("{before:?}"),
                        format!("{after:?}"),
                        "a rejected call changed state"
                    );
                    continue;
                }
                st.check_step(&input, s, &out, &before, &after);
                st.last_u = out.u;
                let u_plant = if input.mode != FHGPC_MODE_AUTO && input.u_applied.is_finite() {
                    input.u_applied
                } else {
                    out.u
                };
                st.y = 0.9 * st.y + 0.1 * u_plant;
            }
            10 => {
                let u = if b.u8() % 2 == 0 {
                    b.within(cfg.u_min, cfg.u_max)
                } else {
                    b.f64()
                };
                // SAFETY: a live handle.
                let s = both(&h, &mut twin, st.timed, |h| unsafe {
                    fhgpc_controller_set_applied_input(h.0, u)
                });
                let ok = u.is_nan() || (u >= cfg.u_min && u <= cfg.u_max);
                let want = if ok {
                    FHGPC_STATUS_OK
                } else {
                    FHGPC_STATUS_INVALID_INPUT
                };
                expect("controller_set_applied_input", s, &[want]);
                if ok && !u.is_nan() {
                    st.last_u = u;
                }
            }
            11 => {
                // a diagnostics read with a wrong size writes nothing
                // SAFETY: zeroed plain numbers.
                let mut d: FhgpcDiagnostics = unsafe { std::mem::zeroed() };
                d.struct_size = struct_size::<FhgpcDiagnostics>(&mut b);
                let sentinel = format!("{d:?}");
                // SAFETY: a live handle and struct.
                let s = unsafe { fhgpc_controller_diagnostics(h.0, &mut d) };
                if d.struct_size as usize == size_of::<FhgpcDiagnostics>() && s == FHGPC_STATUS_OK {
                    diagnostics(&h);
                } else {
                    expect("controller_diagnostics", s, &[FHGPC_STATUS_INVALID_INPUT]);
                    assert_eq!(format!("{d:?}"), sentinel);
                }
            }
            12 => {
                let lens = [b.u8() % 10, b.u8() % 10, b.u8() % 70].map(usize::from);
                let mut bufs = lens.map(|n| vec![-3.5f64; n]);
                let [a, bb, d] = &mut bufs;
                // SAFETY: buffers of the lengths given.
                let s = unsafe {
                    fhgpc_controller_model(
                        h.0,
                        a.as_mut_ptr(),
                        a.len(),
                        bb.as_mut_ptr(),
                        bb.len(),
                        d.as_mut_ptr(),
                        d.len(),
                    )
                };
                let fits = lens[0] >= cfg.na as usize
                    && lens[1] >= cfg.nb as usize
                    && lens[2] >= cfg.n_sets as usize;
                if fits {
                    expect("controller_model", s, &[FHGPC_STATUS_OK]);
                    let (a, bb) = (&a[..cfg.na as usize], &bb[..cfg.nb as usize]);
                    let d = &d[..cfg.n_sets as usize];
                    assert!(
                        a.iter().chain(bb).chain(d).all(|v| v.is_finite()),
                        "model a {a:?} b {bb:?} d {d:?}"
                    );
                    // unity static gain, sum b = 1 - sum a (docs/ABI.md)
                    let (sa, sb): (f64, f64) = (a.iter().sum(), bb.iter().sum());
                    let scale: f64 = 1.0 + a.iter().chain(bb.iter()).map(|v| v.abs()).sum::<f64>();
                    assert!(
                        (sb - (1.0 - sa)).abs() <= 1e-9 * scale,
                        "sum b = {sb}, 1 - sum a = {}",
                        1.0 - sa
                    );
                } else {
                    expect("controller_model", s, &[FHGPC_STATUS_BUFFER_TOO_SMALL]);
                    assert!(bufs.iter().flatten().all(|&v| v == -3.5), "written anyway");
                }
            }
            13 | 14 => {
                // the size query, a too short buffer, then the whole state
                let mut need = 0usize;
                // SAFETY: a size query.
                let s = unsafe { fhgpc_controller_save(h.0, null_mut(), 0, &mut need) };
                expect("controller_save", s, &[FHGPC_STATUS_BUFFER_TOO_SMALL]);
                assert_eq!(need, st.state_len, "state size changed");
                let short = need.saturating_sub(1 + usize::from(b.u8()));
                let mut buf = vec![0x5au8; need];
                let mut written = 0usize;
                // SAFETY: a buffer of at least `short` bytes.
                let s =
                    unsafe { fhgpc_controller_save(h.0, buf.as_mut_ptr(), short, &mut written) };
                expect("controller_save", s, &[FHGPC_STATUS_BUFFER_TOO_SMALL]);
                assert!(written == need && buf.iter().all(|&v| v == 0x5a));
                // SAFETY: a buffer of `need` bytes.
                let s = unsafe { fhgpc_controller_save(h.0, buf.as_mut_ptr(), need, &mut written) };
                expect("controller_save", s, &[FHGPC_STATUS_OK]);
                assert_eq!(written, need);
                let corrupt = op % 16 == 14;
                if corrupt {
                    // one altered byte anywhere: the CRC-32 detects every
                    // burst of up to 32 bits
                    let i = b.range(0, need - 1);
                    buf[i] ^= b.u8() | 1;
                }
                let len = if corrupt && b.u8() % 4 == 0 {
                    b.range(0, need - 1)
                } else {
                    need
                };
                let mut raw = null_mut();
                // SAFETY: `len <= need` bytes of `buf`.
                let s = unsafe { fhgpc_controller_load(buf.as_ptr(), len, &mut raw) };
                if corrupt {
                    expect(
                        "controller_load (altered)",
                        s,
                        &[FHGPC_STATUS_INVALID_INPUT],
                    );
                    assert!(raw.is_null());
                    continue;
                }
                expect("controller_load", s, &[FHGPC_STATUS_OK]);
                let restored = Handle(raw);
                assert_eq!(
                    format!("{:?}", diagnostics(&restored)),
                    format!("{:?}", diagnostics(&h)),
                    "the restored diagnostics differ"
                );
                // The restored handle goes on; the saved one is its twin.
                let saved = std::mem::replace(&mut h, restored);
                twin = Some(Twin {
                    handle: saved,
                    calls: TWIN_CALLS,
                });
            }
            _ => {
                // NULL pointers: NULL_POINTER, nothing changed (the twin, if
                // any, checks the state; the diagnostics here)
                let before = diagnostics(&h);
                let mut out = FhgpcStepOutput {
                    struct_size: size_of::<FhgpcStepOutput>() as u32,
                    u: 0.0,
                    fallback_level: 0,
                    flags: 0,
                };
                let input = FhgpcStepInput {
                    struct_size: size_of::<FhgpcStepInput>() as u32,
                    setpoint: 0.0,
                    y: st.y,
                    y_quality: 0,
                    mode: 0,
                    u_applied: f64::NAN,
                };
                let mut w = 0usize;
                // SAFETY: every non-NULL pointer is live.
                let statuses = unsafe {
                    [
                        fhgpc_controller_step_ex(h.0, null(), &mut out),
                        fhgpc_controller_step_ex(h.0, &input, null_mut()),
                        fhgpc_controller_step_ex(null_mut(), &input, &mut out),
                        fhgpc_controller_step(h.0, 0.0, 0.0, null_mut()),
                        fhgpc_controller_diagnostics(h.0, null_mut()),
                        fhgpc_controller_save(h.0, null_mut(), 8, &mut w),
                        fhgpc_controller_save(h.0, null_mut(), 0, null_mut()),
                        fhgpc_controller_set_applied_input(null_mut(), 0.0),
                    ]
                };
                for (i, s) in statuses.into_iter().enumerate() {
                    expect(&format!("NULL call {i}"), s, &[FHGPC_STATUS_NULL_POINTER]);
                }
                assert_eq!(format!("{before:?}"), format!("{:?}", diagnostics(&h)));
            }
        }
    }
});
