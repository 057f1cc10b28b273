//! `FhgpcConfig` and `FhgpcTuning`: the controller's settings as C sees them,
//! and their conversion to `fhgpc::Config` and `fhgpc::Tuning`.

use fhgpc::{BacklashCompensation, Config, ConfigError, Tuning, ND_UNKNOWN};

use crate::ffi::{
    fill_default, fill_prefix, is_nan_bits, prefix_layouts, size_u32, to_u32, to_usize,
};
use crate::status::{
    fail, set_last_error, FhgpcStatus, FHGPC_STATUS_INVALID_CONFIG, FHGPC_STATUS_INVALID_INPUT,
    FHGPC_STATUS_OUT_OF_MEMORY,
};

/// `FhgpcConfig::nd_max` for a dead time nobody knows: the controller
/// estimates it in `[nd, max(nd, hp)]` with the dead-time bank (one RLS per
/// candidate each sample, `max(nd, hp) - nd + 1` of them). A dead time at or
/// past the prediction horizon leaves no predicted output the moves reach,
/// so a bank past `hp` cannot help. Resolved once, by
/// `fhgpc_controller_new`/`_new_ex`/`_state_size`, within the limits of a
/// told `nd_max` (`max(nd, hp) <= 255` and the identifiers' size, else
/// `INVALID_CONFIG` naming `nd_max`); the controller runs with and saves
/// the number. `fhgpc_controller_retune` resolves it the same way, so with a
/// new `hp` it changes the bound and is refused: pass the running number
/// instead. `fhgpc_config_default` does not set it (its `nd_max` is 0: the
/// dead time `nd`, told).
pub const FHGPC_ND_UNKNOWN: u32 = 0xFFFF_FFFFu32;

/// Configuration of the adaptive controller (docs/ABI.md, fixed within ABI
/// version 1). Set `struct_size = sizeof(FhgpcConfig)` and call
/// `fhgpc_config_default` before changing single fields.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcConfig {
    /// `sizeof(FhgpcConfig)`.
    pub struct_size: u32,
    /// Sample time in seconds, `> 0`. Default 1.
    pub sample_time: f64,
    /// Fuzzy sets of the static nonlinearity (0th-order TS model, triangular
    /// Ruspini partition), `2..=64`; cores evenly spaced over
    /// `[u_min, u_max]`. Default 6.
    pub n_sets: u32,
    /// Actuator lower limit (saturation). Default 0.
    pub u_min: f64,
    /// Actuator upper limit (saturation), `> u_min`. Default 1.
    pub u_max: f64,
    /// Actuator rate limit per sample, `> 0`; `INFINITY` = none. Default
    /// `INFINITY`.
    pub du_max: f64,
    /// Output lags, `1..=8`. Default 1.
    pub na: u32,
    /// Input lags, `1..=8`. Default 2.
    pub nb: u32,
    /// Known dead time in samples (the minimum when estimating), `<= 255`.
    /// Default 0.
    pub nd: u32,
    /// `> nd`: estimate the dead time in `[nd, nd_max]` (one identifier per
    /// candidate: `(nd_max - nd + 1) (na + nb n_sets)^2 <= 1048576`, the
    /// cap that bounds the controller's memory); `<= nd`: fixed;
    /// `<= 255`; `FHGPC_ND_UNKNOWN`: not known, estimated in
    /// `[nd, max(nd, hp)]`. Default 0.
    pub nd_max: u32,
    /// RLS forgetting factor, in `[0.9, 1]`. Default 0.995.
    pub forgetting: f64,
    /// Initial covariance `P(0) = p0 I`, `> 0`. Default 100.
    pub p0: f64,
    /// Prediction horizon beyond the dead time, `y(k+nd+1) .. y(k+nd+hp)`,
    /// `1..=1000`. Default 15.
    pub hp: u32,
    /// Control horizon, `1 <= hc <= min(hp, 100)`. Default 2.
    pub hc: u32,
    /// Weight on `(delta v)^2`, `>= 0`. Default 0.1.
    pub lambda: f64,
    /// Bound on `|delta v|` per sample, `> 0`; `INFINITY` = none. Default
    /// `INFINITY`.
    pub dv_max: f64,
    /// Soft output lower limit; `-INFINITY` = none. Default `-INFINITY`.
    pub y_min: f64,
    /// Soft output upper limit, `>= y_min`; `INFINITY` = none. Default
    /// `INFINITY`.
    pub y_max: f64,
    /// Feedback error gain of the adaptive inverse, in `[0, 2)` (the
    /// feedback-error loop contracts the inverse's error by `1 - xi` per
    /// sample). Default 0.
    pub xi: f64,
    /// Reference filter pole `p` in `[0, 1)`: `w(k) = p w(k-1) + (1-p) r(k)`;
    /// 0 = none. Default 0.
    pub ref_filter_pole: f64,
    /// Actuator backlash (dead-band width), in `[0, u_max - u_min)`; 0 =
    /// none, `> 0` = MIQP compensation. Default 0.
    pub backlash: f64,
    /// Input applied before the first step, in `[u_min, u_max]`. Default 0.
    pub u_init: f64,
}

/// Settings beyond `FhgpcConfig` v1 (adaptation supervisor, start-up prior,
/// optimiser limits), for `fhgpc_controller_new_ex`. Set
/// `struct_size = sizeof(FhgpcTuning)` and call `fhgpc_tuning_default` first.
/// This struct grows only at its end, with a new `struct_size`; a caller
/// built against an older, shorter layout stays accepted: the library reads
/// its `struct_size` bytes and the fields it lacks take their defaults
/// (docs/ABI.md, "Versioned structs").
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcTuning {
    /// `sizeof(FhgpcTuning)`.
    pub struct_size: u32,
    /// Penalty on the slack of the soft output limits, `> 0`. Default 1e4.
    pub output_penalty: f64,
    /// Iteration limit of each QP solve, `1..=10000`. Default 100.
    pub qp_max_iter: u32,
    /// Node limit of the backlash MIQP (plans beyond 4 moves), `1..=4096`.
    /// Default 512.
    pub mip_max_nodes: u32,
    /// Time constant (seconds) of the start-up prior for the linear part,
    /// `a = exp(-sample_time / tau)` on the first lag, `> 0`. Default 30.
    pub prior_time_constant: f64,
    /// Upper bound on each diagonal element of the RLS covariance, `> 0`.
    /// Default 1e3.
    pub covariance_max: f64,
    /// Upper limit of the variable forgetting factor, in `[forgetting, 1]`;
    /// equal to `forgetting` disables the variation. Default 0.9995.
    pub forgetting_max: f64,
    /// Expected standard deviation of the measurement noise, in output units,
    /// `> 0`: prediction errors below it count as noise for the variable
    /// forgetting factor. Default 0.002.
    pub noise_std: f64,
    /// Learning is frozen while the range of `y` over the last
    /// `accept_window` samples is below this many noise standard deviations,
    /// `>= 0`. Default 6.
    pub excitation_threshold: f64,
    /// Samples over which a new model must predict no worse than the current
    /// one to be accepted, `1..=10000`. Default 50.
    pub accept_window: u32,
    /// Amplitude of an exciting dither added to `v` while the loop is settled
    /// and the model unconfirmed, `>= 0`; 0 = off. Default 0.
    pub dither_amplitude: f64,
    /// The direction probe: while no model learned from data has been
    /// accepted, a command stuck at an actuator limit with the output still
    /// steps this fraction of the actuator range into the interior to learn
    /// the sign of the plant (flag `FHGPC_FLAG_PROBING`), in `[0, 1]`; 0 =
    /// off (the plant is then assumed increasing). Default 0.25.
    pub probe_amplitude: f64,
    /// The loop performance monitor, 1 = on, 0 = off: a sustained
    /// oscillation of the control error in AUTO raises
    /// `FHGPC_FLAG_OSCILLATION`, detunes the loop and, if it persists,
    /// requests attention (fallback level 3). Default 1.
    pub oscillation_monitor: u32,
    /// 1: weigh the actuator's move instead of the GPC's, `λ` on `Δu²`:
    /// the GPC works in `v = f(u)` and its cost `λ Σ Δv²` penalises `Δu` by
    /// `λ f'(u)²`; with 1 its weight each sample is
    /// `λ_v = λ / f̂'²` (`f̂'` the identified map's secant over the
    /// actuator's reach in one sample, `u(k-1) ± du_max` within the range,
    /// or its local slope when `du_max` is infinite; floored at 1 % of its
    /// mean slope; a new weight only when it moves by more than 2 %).
    /// `|Δu| <= du_max` holds through the same slope in either
    /// case; `dv_max` still bounds `Δv` (`INFINITY` for limits on the
    /// actuator only). 0: `λ` on `Δv²` as (4.81). 0 or 1. Default 0.
    pub actuator_move_penalty: u32,
    /// How a known backlash (`backlash > 0` in `FhgpcConfig`) is
    /// compensated: 0 off (the dead band ignored, as with `backlash = 0`);
    /// 1 the exact inverse of an unlimited command rate, `u_a* ± w/2` in the
    /// direction of motion, then the rate limit; 2 under a finite `du_max`
    /// (and no output limits) the mixed-integer plan of the command over
    /// `hc + ceil(w / du_max)` moves, the inverse otherwise and as its
    /// fallback. 0, 1 or 2. Default 2.
    pub backlash_compensation: u32,
    /// Time budget of one sample in microseconds, measured from the start
    /// of `fhgpc_controller_step`/`_step_ex` on CLOCK_MONOTONIC (Rust's
    /// `std::time::Instant`); 0 = off. At the budget the GPC's QP stops
    /// (clock read every 4 iterations) without a verified move: the fallback
    /// ladder, flag `FHGPC_FLAG_FALLBACK`, status `NUMERICAL`; the backlash
    /// MIQP stops (clock read before every node and every 8 mode sequences)
    /// and returns the best limit-respecting plan found, status
    /// `TIME_LIMIT`, `fallback_level` 0 (its incumbent, one QP, is always
    /// solved), or the exact inverse (`FALLBACK`, `NUMERICAL`) when no plan
    /// is feasible. The identification and the acceptance test are not
    /// interrupted, so a sample can exceed the budget by their cost plus
    /// one QP. Default 0.
    pub time_budget_us: u32,
}

/// The `struct_size` values of every `FhgpcTuning` layout accepted: this
/// one and each shorter prefix ending after a field (0 marks a prefix that
/// is no layout).
pub(crate) const TUNING_LAYOUTS: [usize; 15] = {
    use core::mem::{offset_of, size_of};
    type T = FhgpcTuning;
    let (f, u) = (size_of::<f64>(), size_of::<u32>());
    prefix_layouts::<T, 15>([
        (offset_of!(T, output_penalty), f),
        (offset_of!(T, qp_max_iter), u),
        (offset_of!(T, mip_max_nodes), u),
        (offset_of!(T, prior_time_constant), f),
        (offset_of!(T, covariance_max), f),
        (offset_of!(T, forgetting_max), f),
        (offset_of!(T, noise_std), f),
        (offset_of!(T, excitation_threshold), f),
        (offset_of!(T, accept_window), u),
        (offset_of!(T, dither_amplitude), f),
        (offset_of!(T, probe_amplitude), f),
        (offset_of!(T, oscillation_monitor), u),
        (offset_of!(T, actuator_move_penalty), u),
        (offset_of!(T, backlash_compensation), u),
        (offset_of!(T, time_budget_us), u),
    ])
};

const _: () = assert!(TUNING_LAYOUTS[14] == core::mem::size_of::<FhgpcTuning>());

impl From<&Config> for FhgpcConfig {
    fn from(c: &Config) -> Self {
        FhgpcConfig {
            struct_size: size_u32::<FhgpcConfig>(),
            sample_time: c.sample_time,
            n_sets: to_u32(c.n_sets),
            u_min: c.u_min,
            u_max: c.u_max,
            du_max: c.du_max,
            na: to_u32(c.na),
            nb: to_u32(c.nb),
            nd: to_u32(c.nd),
            nd_max: to_u32(c.nd_max),
            forgetting: c.forgetting,
            p0: c.p0,
            hp: to_u32(c.hp),
            hc: to_u32(c.hc),
            lambda: c.lambda,
            dv_max: c.dv_max,
            y_min: c.y_min,
            y_max: c.y_max,
            xi: c.xi,
            ref_filter_pole: c.ref_filter_pole,
            backlash: c.backlash,
            u_init: c.u_init,
        }
    }
}

impl From<&Tuning> for FhgpcTuning {
    fn from(t: &Tuning) -> Self {
        FhgpcTuning {
            struct_size: size_u32::<FhgpcTuning>(),
            output_penalty: t.output_penalty,
            qp_max_iter: to_u32(t.qp_max_iter),
            mip_max_nodes: to_u32(t.mip_max_nodes),
            prior_time_constant: t.prior_time_constant,
            covariance_max: t.covariance_max,
            forgetting_max: t.forgetting_max,
            noise_std: t.noise_std,
            excitation_threshold: t.excitation_threshold,
            accept_window: to_u32(t.accept_window),
            dither_amplitude: t.dither_amplitude,
            probe_amplitude: t.probe_amplitude,
            oscillation_monitor: u32::from(t.oscillation_monitor),
            actuator_move_penalty: u32::from(t.actuator_move_penalty),
            backlash_compensation: t.backlash_compensation.code(),
            time_budget_us: t.time_budget_us,
        }
    }
}

/// A NaN field, found from the bits before `validate` compares anything (a
/// signalling NaN must not reach a comparison, which would raise FE_INVALID).
fn first_nan(fields: &[(&'static str, f64)]) -> Result<(), ConfigError> {
    match fields.iter().find(|(_, x)| is_nan_bits(*x)) {
        Some(&(field, _)) => Err(ConfigError::new(field, "a number (not NaN)")),
        None => Ok(()),
    }
}

fn size_field(field: &'static str, x: u32) -> Result<usize, ConfigError> {
    to_usize(x).ok_or(ConfigError::new(
        field,
        "representable as a size on this platform",
    ))
}

impl FhgpcConfig {
    /// The validated `fhgpc::Config`, or the first offending field.
    pub(crate) fn validated(&self) -> Result<Config, ConfigError> {
        first_nan(&[
            ("sample_time", self.sample_time),
            ("u_min", self.u_min),
            ("u_max", self.u_max),
            ("du_max", self.du_max),
            ("forgetting", self.forgetting),
            ("p0", self.p0),
            ("lambda", self.lambda),
            ("dv_max", self.dv_max),
            ("y_min", self.y_min),
            ("y_max", self.y_max),
            ("xi", self.xi),
            ("ref_filter_pole", self.ref_filter_pole),
            ("backlash", self.backlash),
            ("u_init", self.u_init),
        ])?;
        let c = Config {
            sample_time: self.sample_time,
            n_sets: size_field("n_sets", self.n_sets)?,
            u_min: self.u_min,
            u_max: self.u_max,
            du_max: self.du_max,
            na: size_field("na", self.na)?,
            nb: size_field("nb", self.nb)?,
            nd: size_field("nd", self.nd)?,
            nd_max: if self.nd_max == FHGPC_ND_UNKNOWN {
                ND_UNKNOWN
            } else {
                size_field("nd_max", self.nd_max)?
            },
            forgetting: self.forgetting,
            p0: self.p0,
            hp: size_field("hp", self.hp)?,
            hc: size_field("hc", self.hc)?,
            lambda: self.lambda,
            dv_max: self.dv_max,
            y_min: self.y_min,
            y_max: self.y_max,
            xi: self.xi,
            ref_filter_pole: self.ref_filter_pole,
            backlash: self.backlash,
            u_init: self.u_init,
        };
        c.validate()?;
        Ok(c)
    }
}

impl FhgpcTuning {
    /// The validated `fhgpc::Tuning`, or the first offending field.
    pub(crate) fn validated(&self) -> Result<Tuning, ConfigError> {
        first_nan(&[
            ("output_penalty", self.output_penalty),
            ("prior_time_constant", self.prior_time_constant),
            ("covariance_max", self.covariance_max),
            ("forgetting_max", self.forgetting_max),
            ("noise_std", self.noise_std),
            ("excitation_threshold", self.excitation_threshold),
            ("dither_amplitude", self.dither_amplitude),
            ("probe_amplitude", self.probe_amplitude),
        ])?;
        let t = Tuning {
            output_penalty: self.output_penalty,
            qp_max_iter: size_field("qp_max_iter", self.qp_max_iter)?,
            mip_max_nodes: size_field("mip_max_nodes", self.mip_max_nodes)?,
            prior_time_constant: self.prior_time_constant,
            covariance_max: self.covariance_max,
            forgetting_max: self.forgetting_max,
            noise_std: self.noise_std,
            excitation_threshold: self.excitation_threshold,
            accept_window: size_field("accept_window", self.accept_window)?,
            dither_amplitude: self.dither_amplitude,
            probe_amplitude: self.probe_amplitude,
            oscillation_monitor: match self.oscillation_monitor {
                0 => false,
                1 => true,
                _ => return Err(ConfigError::new("oscillation_monitor", "0 or 1")),
            },
            actuator_move_penalty: match self.actuator_move_penalty {
                0 => false,
                1 => true,
                _ => return Err(ConfigError::new("actuator_move_penalty", "0 or 1")),
            },
            backlash_compensation: BacklashCompensation::from_code(self.backlash_compensation)
                .ok_or(ConfigError::new("backlash_compensation", "0, 1 or 2"))?,
            time_budget_us: self.time_budget_us,
        };
        t.validate()?;
        Ok(t)
    }
}

/// Records `e` as the thread's last error (construction time: allocates)
/// and returns `INVALID_CONFIG`; a buffer that could not be allocated is
/// `OUT_OF_MEMORY`, with a static message (formatting one would allocate).
pub(crate) fn report_config_error(e: &ConfigError) -> FhgpcStatus {
    if e.is_out_of_memory() {
        return fail(
            FHGPC_STATUS_OUT_OF_MEMORY,
            "a buffer the configuration's sizes need could not be allocated",
        );
    }
    set_last_error(&e.to_string());
    FHGPC_STATUS_INVALID_CONFIG
}

/// Fills `*cfg` with the documented defaults. The caller sets
/// `cfg->struct_size = sizeof(FhgpcConfig)` first.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` if `cfg` is NULL;
/// `INVALID_CONFIG` if `cfg->struct_size` is not a size this library knows
/// (nothing written).
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_config_default(cfg: *mut FhgpcConfig) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        fill_default(
            cfg,
            FHGPC_STATUS_INVALID_CONFIG,
            "fhgpc_config_default: cfg is NULL",
            "fhgpc_config_default: cfg->struct_size is not sizeof(FhgpcConfig)",
            || FhgpcConfig::from(&Config::default()),
        )
    }
}

/// Fills `*tuning` with the documented defaults. The caller sets
/// `tuning->struct_size` first: `sizeof(FhgpcTuning)`, or the size of an
/// older, shorter layout, of which only that many bytes are written.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` if `tuning` is NULL;
/// `INVALID_INPUT` if `tuning->struct_size` is not the size of an
/// `FhgpcTuning` layout (nothing written).
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_tuning_default(tuning: *mut FhgpcTuning) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        fill_prefix(
            tuning,
            &TUNING_LAYOUTS,
            FHGPC_STATUS_INVALID_INPUT,
            "fhgpc_tuning_default: tuning is NULL",
            "fhgpc_tuning_default: tuning->struct_size is not the size of an FhgpcTuning layout",
            || FhgpcTuning::from(&Tuning::default()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_config() -> FhgpcConfig {
        FhgpcConfig::from(&Config::default())
    }

    #[test]
    fn default_round_trips_through_the_c_struct() {
        let c = default_config().validated().expect("defaults are valid");
        assert_eq!(c, Config::default());
        let t = FhgpcTuning::from(&Tuning::default())
            .validated()
            .expect("defaults are valid");
        assert_eq!(t, Tuning::default());
    }

    #[test]
    fn signalling_nan_is_rejected_by_bits_naming_the_field() {
        let mut c = default_config();
        c.lambda = f64::from_bits(0x7ff0_0000_0000_0001);
        let e = c.validated().unwrap_err();
        assert_eq!(e.field, "lambda");
    }

    /// The state size and the saved state of a fresh controller built from
    /// `cfg`, through the C functions.
    fn built(cfg: &FhgpcConfig) -> Result<(usize, Vec<u8>), FhgpcStatus> {
        use crate::controller::{
            fhgpc_controller_free, fhgpc_controller_new, fhgpc_controller_save,
            fhgpc_controller_state_size,
        };
        let (mut size, mut ctrl) = (0usize, core::ptr::null_mut());
        // SAFETY: a valid config, writable out-pointers.
        let status = unsafe { fhgpc_controller_state_size(cfg, core::ptr::null(), &mut size) };
        // SAFETY: as above.
        let built = unsafe { fhgpc_controller_new(cfg, &mut ctrl) };
        assert_eq!(status, built, "_state_size and _new disagree");
        if status != crate::status::FHGPC_STATUS_OK {
            assert!(ctrl.is_null());
            return Err(status);
        }
        let mut state = vec![0u8; size];
        let mut written = 0usize;
        // SAFETY: a live handle and a buffer of `size` bytes.
        let saved = unsafe { fhgpc_controller_save(ctrl, state.as_mut_ptr(), size, &mut written) };
        // SAFETY: the handle `_new` returned, freed once.
        unsafe { fhgpc_controller_free(ctrl) };
        assert_eq!((saved, written), (crate::status::FHGPC_STATUS_OK, size));
        Ok((size, state))
    }

    #[test]
    fn the_unknown_dead_time_is_the_bank_over_the_horizon() {
        let mut unknown = default_config();
        (unknown.nd, unknown.hp, unknown.nd_max) = (2, 20, FHGPC_ND_UNKNOWN);
        let resolved = FhgpcConfig {
            nd_max: 20,
            ..unknown
        };
        let told = FhgpcConfig {
            nd_max: 2,
            ..unknown
        };
        let (size, state) = built(&unknown).expect("the bank over 2..=20 fits");
        // The same controller as the resolved number, saved byte for byte,
        // and not the told dead time's.
        assert_eq!((size, state), built(&resolved).unwrap());
        assert!(built(&told).unwrap().0 < size);

        // Past the bounds of a told nd_max: the typed error, naming it.
        let mut long = unknown;
        long.hp = 300;
        assert_eq!(long.validated().unwrap_err().field, "nd_max");
        assert_eq!(built(&long), Err(FHGPC_STATUS_INVALID_CONFIG));
        // Any other number past 255 stays invalid.
        let wrong = FhgpcConfig {
            nd_max: FHGPC_ND_UNKNOWN - 1,
            ..unknown
        };
        assert_eq!(wrong.validated().unwrap_err().field, "nd_max");
    }

    #[test]
    fn out_of_range_size_names_the_field() {
        let mut c = default_config();
        c.hc = 0;
        assert_eq!(c.validated().unwrap_err().field, "hc");
        let mut c = default_config();
        c.n_sets = u32::MAX;
        assert_eq!(c.validated().unwrap_err().field, "n_sets");
    }
}
