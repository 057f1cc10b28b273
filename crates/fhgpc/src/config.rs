//! The controller's configuration: the fields of the C ABI's `FhgpcConfig`
//! (fixed within ABI version 1) and the [`Tuning`] beyond them.

use core::fmt;

/// Cap on [`Config::identification_size`]: with every size at its own cap
/// (64 sets, 8 lags, 255 candidate dead times) a controller would take
/// 2.4 GB and 431 s to build (measured, release build). Near this cap,
/// 811 200 entries (3 candidates of 520 parameters) with `hp` 1000, `hc`
/// 100 and backlash took 40 MB and 4.0 s; memory and time grow about
/// linearly in the entries (16 candidates, 4.3e6 entries: 157 MB, 18.8 s).
pub const MAX_IDENTIFICATION_SIZE: usize = 1 << 20;

/// Largest magnitude any finite configuration value may have (docs/ABI.md).
pub const MAX_MAGNITUDE: f64 = 1e12;

/// [`Config::nd_max`] for a dead time nobody knows: the controller
/// estimates it in `[nd, max(nd, hp)]` with the dead-time bank. A dead time
/// at or past the prediction horizon leaves no predicted output
/// `ŷ(k+nd+1) … ŷ(k+nd+hp)` that the moves reach, so a bank past `hp`
/// cannot help. Resolved once, at construction ([`Config::resolved`]): the
/// controller runs with, saves and reports the number. Outside the range of
/// a told `nd_max` (`<= 255`), so no valid number changes meaning.
pub const ND_UNKNOWN: usize = usize::MAX;

/// Configuration of the adaptive controller, one field per `FhgpcConfig`
/// field of the C ABI, with the same meaning and ranges.
///
/// ```
/// use fhgpc::Config;
/// let cfg = Config { hp: 15, hc: 2, lambda: 0.4, dv_max: 0.1, nd: 10, ..Config::default() };
/// assert!(cfg.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Sample time in seconds, `> 0`. Default 1.
    pub sample_time: f64,
    /// Fuzzy sets of the static nonlinearity, `2 ..= 64`; cores evenly spaced
    /// over `[u_min, u_max]`. Default 6.
    pub n_sets: usize,
    /// Actuator lower limit (saturation). Default 0.
    pub u_min: f64,
    /// Actuator upper limit, above `u_min` by more than `1e-9` of their
    /// scale. Default 1.
    pub u_max: f64,
    /// Actuator rate limit per sample, `> 0` or `INFINITY` (none). Default `INFINITY`.
    pub du_max: f64,
    /// Output lags, `1 ..= 8`. Default 1.
    pub na: usize,
    /// Input lags, `1 ..= 8`. Default 2.
    pub nb: usize,
    /// Known dead time in samples (the minimum when estimating), `<= 255`. Default 0.
    pub nd: usize,
    /// `> nd`: estimate the dead time in `[nd, nd_max]`; `<= nd`: fixed;
    /// [`ND_UNKNOWN`]: not known, estimated in `[nd, max(nd, hp)]`. Default
    /// 0 (a dead time of `nd`, told).
    pub nd_max: usize,
    /// RLS forgetting factor, in `[0.9, 1]`. Default 0.995.
    pub forgetting: f64,
    /// Initial covariance `P(0) = p0 I`, in `[1e-12, 1e12]`. Default 100.
    pub p0: f64,
    /// Prediction horizon beyond the dead time, `ŷ(k+nd+1) … ŷ(k+nd+hp)`,
    /// `1 ..= 1000`. Default 15.
    pub hp: usize,
    /// Control horizon, `1 <= hc <= min(hp, 100)`. Default 2.
    pub hc: usize,
    /// Weight λ' on `Δv²` (4.81–4.83), `>= 0`; below 1e-300 it counts as 0
    /// (a subnormal weight is numerically no weight). Default 0.1.
    pub lambda: f64,
    /// Bound on `|Δv|` per sample, `> 0` or `INFINITY`. Default `INFINITY`.
    pub dv_max: f64,
    /// Soft output lower limit, `-INFINITY` = none. Default `-INFINITY`.
    pub y_min: f64,
    /// Soft output upper limit, `INFINITY` = none, `>= y_min`. Default `INFINITY`.
    pub y_max: f64,
    /// Feedback error gain ξ of the adaptive inverse, in `[0, 2)`: the
    /// feedback-error loop contracts the inverse's error by `1 − ξ` per
    /// sample, so `ξ >= 2` would diverge. Default 0.
    pub xi: f64,
    /// Reference filter pole `p` in `[0, 1)`: `w(k) = p w(k-1) + (1-p) r(k)`
    /// (section 4.4.1); 0 = none. Default 0.
    pub ref_filter_pole: f64,
    /// Actuator backlash (dead-band width), `>= 0`; `> 0` enables the MIQP
    /// compensation. Default 0.
    pub backlash: f64,
    /// Input applied before the first step, in `[u_min, u_max]`. Default 0.
    pub u_init: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            sample_time: 1.0,
            n_sets: 6,
            u_min: 0.0,
            u_max: 1.0,
            du_max: f64::INFINITY,
            na: 1,
            nb: 2,
            nd: 0,
            nd_max: 0,
            forgetting: 0.995,
            p0: 100.0,
            hp: 15,
            hc: 2,
            lambda: 0.1,
            dv_max: f64::INFINITY,
            y_min: f64::NEG_INFINITY,
            y_max: f64::INFINITY,
            xi: 0.0,
            ref_filter_pole: 0.0,
            backlash: 0.0,
            u_init: 0.0,
        }
    }
}

/// A configuration value out of range; names the field.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// The field, as named in `FhgpcConfig`/`FhgpcTuning`.
    pub field: &'static str,
    /// What the field must satisfy.
    pub requirement: &'static str,
    /// The building block that refused the value, when one did.
    cause: Option<BlockError>,
}

impl ConfigError {
    /// `field` must satisfy `requirement`.
    pub const fn new(field: &'static str, requirement: &'static str) -> Self {
        ConfigError {
            field,
            requirement,
            cause: None,
        }
    }

    /// The building block's own error, when a building block refused the
    /// value (also [`std::error::Error::source`]).
    pub fn cause(&self) -> Option<&BlockError> {
        self.cause.as_ref()
    }

    /// A buffer the configuration's sizes need could not be allocated (the
    /// C status `OUT_OF_MEMORY`): the constructor returns this instead of
    /// aborting the host.
    pub const fn out_of_memory() -> Self {
        ConfigError {
            field: "memory",
            requirement: "available for the buffers the sizes need",
            cause: Some(BlockError::OutOfMemory),
        }
    }

    /// Whether this is [`ConfigError::out_of_memory`].
    pub fn is_out_of_memory(&self) -> bool {
        self.cause == Some(BlockError::OutOfMemory)
    }
}

impl From<dense_kernels::AllocError> for ConfigError {
    fn from(_: dense_kernels::AllocError) -> Self {
        ConfigError::out_of_memory()
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "invalid config: {} must be {}",
            self.field, self.requirement
        )
    }
}

impl std::error::Error for ConfigError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.cause.as_ref().map(|e| e as _)
    }
}

/// The error of the building block that refused a configuration, kept as
/// the cause of a [`ConfigError`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum BlockError {
    /// The fuzzy partition of the input range (`ts-fuzzy`).
    Partition(ts_fuzzy::Error),
    /// The identifier (`hammerstein-rls`).
    Identifier(hammerstein_rls::Error),
    /// The adaptive inverse (`fuzzy-inverse`).
    Inverse(fuzzy_inverse::Error),
    /// The GPC or its reference filter (`gpc-toeplitz`).
    Gpc(gpc_toeplitz::Error),
    /// The actuator model (`miqp-actuator`).
    Actuator(miqp_actuator::ActuatorError),
    /// A constructor (of a building block or of the controller) could not
    /// allocate its buffers.
    OutOfMemory,
}

impl BlockError {
    /// Whether the block refused for want of memory, not for the value.
    pub(crate) fn is_out_of_memory(&self) -> bool {
        matches!(
            self,
            BlockError::OutOfMemory
                | BlockError::Partition(ts_fuzzy::Error::OutOfMemory)
                | BlockError::Identifier(hammerstein_rls::Error::OutOfMemory)
                | BlockError::Inverse(fuzzy_inverse::Error::OutOfMemory)
                | BlockError::Gpc(gpc_toeplitz::Error::OutOfMemory)
        )
    }
}

impl fmt::Display for BlockError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BlockError::Partition(e) => write!(f, "fuzzy partition: {e}"),
            BlockError::Identifier(e) => write!(f, "identifier: {e}"),
            BlockError::Inverse(e) => write!(f, "inverse: {e}"),
            BlockError::Gpc(e) => write!(f, "GPC: {e}"),
            BlockError::Actuator(e) => write!(f, "actuator: {e}"),
            BlockError::OutOfMemory => write!(f, "a buffer could not be allocated"),
        }
    }
}

impl std::error::Error for BlockError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(match self {
            BlockError::Partition(e) => e,
            BlockError::Identifier(e) => e,
            BlockError::Inverse(e) => e,
            BlockError::Gpc(e) => e,
            BlockError::Actuator(e) => e,
            BlockError::OutOfMemory => return None,
        })
    }
}

macro_rules! block_error_from {
    ($($variant:ident($ty:ty)),*) => {$(
        impl From<$ty> for BlockError {
            fn from(e: $ty) -> Self {
                BlockError::$variant(e)
            }
        }
    )*};
}
block_error_from!(
    Partition(ts_fuzzy::Error),
    Identifier(hammerstein_rls::Error),
    Inverse(fuzzy_inverse::Error),
    Gpc(gpc_toeplitz::Error),
    Actuator(miqp_actuator::ActuatorError)
);

/// The `map_err` of a building block's constructor: `field` must satisfy
/// `requirement`, and the block's error is kept as the cause; a block that
/// could not allocate gives [`ConfigError::out_of_memory`], whatever the
/// field.
pub(crate) fn refused<E: Into<BlockError>>(
    field: &'static str,
    requirement: &'static str,
) -> impl FnOnce(E) -> ConfigError {
    move |e| {
        let cause = e.into();
        if cause.is_out_of_memory() {
            return ConfigError::out_of_memory();
        }
        ConfigError {
            field,
            requirement,
            cause: Some(cause),
        }
    }
}

fn err(field: &'static str, requirement: &'static str) -> Result<(), ConfigError> {
    Err(ConfigError::new(field, requirement))
}

/// `x` is finite and within ±1e12, or is the infinity `inf_ok` allows.
fn check_f64(field: &'static str, x: f64, inf_ok: Option<f64>) -> Result<(), ConfigError> {
    if x.is_nan() {
        return err(field, "a number (not NaN)");
    }
    if x.is_infinite() {
        return if inf_ok == Some(x) {
            Ok(())
        } else {
            err(field, "finite here")
        };
    }
    if x.abs() > MAX_MAGNITUDE {
        return err(field, "within +-1e12");
    }
    Ok(())
}

impl Config {
    /// Checks every range of docs/ABI.md ("Ranges and semantics"), naming the first
    /// offending field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let inf = Some(f64::INFINITY);
        check_f64("sample_time", self.sample_time, None)?;
        if self.sample_time <= 0.0 {
            return err("sample_time", "> 0");
        }
        if !(2..=64).contains(&self.n_sets) {
            return err("n_sets", "in 2..=64");
        }
        check_f64("u_min", self.u_min, None)?;
        check_f64("u_max", self.u_max, None)?;
        // A range too narrow to hold n_sets distinct cores (down to
        // subnormal widths, whose reciprocal overflows) is no actuator.
        if self.u_max - self.u_min <= 1e-9 * (1.0 + self.u_min.abs().max(self.u_max.abs())) {
            return err("u_max", "> u_min by more than 1e-9 of their scale");
        }
        check_f64("du_max", self.du_max, inf)?;
        if self.du_max <= 0.0 {
            return err("du_max", "> 0 or INFINITY");
        }
        if !(1..=8).contains(&self.na) {
            return err("na", "in 1..=8");
        }
        if !(1..=8).contains(&self.nb) {
            return err("nb", "in 1..=8");
        }
        if self.nd > 255 {
            return err("nd", "<= 255");
        }
        if self.nd_max > 255 && self.nd_max != ND_UNKNOWN {
            return err("nd_max", "<= 255 or ND_UNKNOWN");
        }
        check_f64("forgetting", self.forgetting, None)?;
        if !(0.9..=1.0).contains(&self.forgetting) {
            return err("forgetting", "in [0.9, 1]");
        }
        check_f64("p0", self.p0, None)?;
        // Below 1e-12 the prior would be frozen (and 1/p0 overflows for
        // subnormal p0).
        if self.p0 < 1e-12 {
            return err("p0", ">= 1e-12");
        }
        if !(1..=1000).contains(&self.hp) {
            return err("hp", "in 1..=1000");
        }
        if self.hc < 1 || self.hc > self.hp || self.hc > 100 {
            return err("hc", "in 1..=min(hp, 100)");
        }
        if self.resolved().nd_max > 255 {
            return err("nd_max", "ND_UNKNOWN only with max(nd, hp) <= 255");
        }
        check_f64("lambda", self.lambda, None)?;
        if self.lambda < 0.0 {
            return err("lambda", ">= 0");
        }
        check_f64("dv_max", self.dv_max, inf)?;
        if self.dv_max <= 0.0 {
            return err("dv_max", "> 0 or INFINITY");
        }
        check_f64("y_min", self.y_min, Some(f64::NEG_INFINITY))?;
        check_f64("y_max", self.y_max, inf)?;
        if self.y_min > self.y_max {
            return err("y_max", ">= y_min");
        }
        check_f64("xi", self.xi, None)?;
        if !(0.0..2.0).contains(&self.xi) {
            return err("xi", "in [0, 2)");
        }
        check_f64("ref_filter_pole", self.ref_filter_pole, None)?;
        if !(0.0..1.0).contains(&self.ref_filter_pole) {
            return err("ref_filter_pole", "in [0, 1)");
        }
        check_f64("backlash", self.backlash, None)?;
        if self.backlash < 0.0 || self.backlash >= self.u_max - self.u_min {
            return err("backlash", "in [0, u_max - u_min)");
        }
        check_f64("u_init", self.u_init, None)?;
        if !(self.u_min..=self.u_max).contains(&self.u_init) {
            return err("u_init", "in [u_min, u_max]");
        }
        if self.identification_size() > MAX_IDENTIFICATION_SIZE {
            return err(
                "nd_max",
                "(nd_max - nd + 1) (na + nb n_sets)^2 <= 1048576 (the identifiers' size)",
            );
        }
        Ok(())
    }

    /// `(nd_max − nd + 1) (na + nb n_sets)²`: the covariance entries of the
    /// identifiers, one per candidate dead time, which dominate the
    /// controller's memory and construction time.
    pub fn identification_size(&self) -> usize {
        let p = self.na + self.nb * self.n_sets;
        (self.resolved().nd_max.max(self.nd) - self.nd + 1) * p * p
    }

    /// Whether the dead time is estimated (`nd_max > nd` once resolved).
    pub fn estimates_dead_time(&self) -> bool {
        self.resolved().nd_max > self.nd
    }

    /// The configuration the controller runs with: [`ND_UNKNOWN`] becomes
    /// `nd_max = max(nd, hp)`; any other configuration is returned as is.
    pub fn resolved(&self) -> Config {
        let nd_max = if self.nd_max == ND_UNKNOWN {
            self.nd.max(self.hp)
        } else {
            self.nd_max
        };
        Config { nd_max, ..*self }
    }
}

/// Settings beyond `FhgpcConfig` v1 (the C ABI's `FhgpcTuning`): the
/// adaptation supervisor, the start-up prior and the optimiser limits. Every
/// default suits a plant normalised to its actuator range; none is tuned to a
/// particular scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// Linear (exact) penalty on the slack of the soft output limits: above
    /// the output constraint's multiplier, the limit holds whenever the hard
    /// limits allow. Default 1e4.
    pub output_penalty: f64,
    /// Iteration limit of each QP solve. Default 100.
    pub qp_max_iter: usize,
    /// Node limit of the backlash MIQP (plans longer than the mode search's
    /// 4 moves). Default 512: the branch-and-bound of a 6-move plan
    /// (`system_a_backlash_rate`) needs 29 nodes on average and 64 stopped
    /// it on 978 of 8000 samples (iae_late 566.3 instead of 546.9).
    pub mip_max_nodes: usize,
    /// Time constant (seconds) of the start-up prior for the linear part:
    /// `a = exp(-sample_time / τ)` on the first lag. Default 30.
    pub prior_time_constant: f64,
    /// Upper bound on each diagonal element of the RLS covariance (bounds the
    /// covariance per direction, so unvisited sets cannot starve visited
    /// ones). Default 1e3.
    pub covariance_max: f64,
    /// Upper limit of the variable forgetting factor, which rises from
    /// `forgetting` towards it while the prediction error is at the noise
    /// level; in `[0.9, 1]` like `forgetting`. At or below `forgetting` the
    /// variation is off and the factor stays `forgetting` (so `forgetting =
    /// 1` is valid with this default). Default 0.9995.
    pub forgetting_max: f64,
    /// Expected standard deviation of the measurement noise, in output
    /// units: the level below which prediction errors count as noise for
    /// the variable forgetting factor. Default 0.002.
    pub noise_std: f64,
    /// Learning is frozen while the range of `y` over the last
    /// `accept_window` samples is below this many noise standard deviations
    /// (the data carry too little information). Default 6.
    pub excitation_threshold: f64,
    /// Samples over which a new model must predict no worse than the current
    /// one to be accepted. Default 50.
    pub accept_window: usize,
    /// The optional exciting policy: while the loop is settled (the
    /// excitation test fails), the GPC tracks the set point ± this amplitude
    /// as a square wave of half period `2 (nd + hp)` samples, for plants
    /// where the set point alone excites too little; 0 = off. Default 0.
    pub dither_amplitude: f64,
    /// The direction probe (supervisor rule 5): while no model learned from
    /// data has been accepted, a command stuck at an actuator limit with
    /// the output still steps this fraction of the actuator range into the
    /// interior to learn the sign of the plant. In `[0, 1]`; 0 = off (the
    /// plant is then assumed increasing, as the prior). Default 0.25.
    pub probe_amplitude: f64,
    /// The loop performance monitor (flag `OSCILLATION`): detects a
    /// sustained oscillation of the control error in AUTO and detunes the
    /// loop. Default on.
    pub oscillation_monitor: bool,
    /// Weigh the actuator's move instead of the GPC's: the GPC works in
    /// `v = f(u)`, so its cost `Σ (w − ŷ)² + λ Σ Δv²` (4.81–4.83) penalises
    /// `Δu` by `λ f'(u)²`, heavier where the map is steep. With this set,
    /// each sample the GPC's weight is `λ_v = λ / f̂'²`, `f̂'` the slope of
    /// the model in use for the move from `u(k−1)` (as the v-limits
    /// linearise the rate limit, 4.85: the secant over the actuator's reach
    /// in one sample, `u(k−1) ± du_max` within the range; the local slope
    /// when `du_max` is infinite), so that `λ_v Δv² ≈ λ Δu²`; `|f̂'|` is floored at 1 % of the
    /// mean slope of the reachable range, and `λ_v` is only handed to the
    /// GPC when it moves by more than 2 % (a new weight refactors the
    /// Hessian). `|Δu| <= du_max` holds through the same slope in every mode
    /// (`|Δv| <= |f̂'| du_max`, then the clip on `u`); `dv_max` still bounds
    /// `Δv` (`INFINITY` for limits on the actuator only). Default false.
    pub actuator_move_penalty: bool,
    /// How a known backlash (`Config::backlash > 0`) is compensated; see
    /// [`BacklashCompensation`]. Default [`BacklashCompensation::Plan`].
    pub backlash_compensation: BacklashCompensation,
    /// Time budget of one sample in microseconds, from the start of
    /// `step_ex` on the monotonic clock (`std::time::Instant`,
    /// `CLOCK_MONOTONIC` on Linux); 0 = off. At the budget the GPC's QP
    /// stops (the clock is read every 4 iterations) and gives no verified
    /// move: the fallback ladder (previous plan shifted or hold, flag
    /// `FALLBACK`, status `Numerical`); the backlash MIQP stops (read before
    /// every node and every 8 mode sequences) and returns the best
    /// limit-respecting plan found, status `TimeLimit`, its incumbent (the
    /// previous plan's modes shifted, one QP) always solved, or the exact
    /// inverse (`FALLBACK`, `Numerical`) when that is infeasible. The
    /// identification and the acceptance test are not interrupted. Default 0.
    pub time_budget_us: u32,
}

/// How the controller compensates the actuator's backlash (dead band `w =
/// Config::backlash`). Without backlash (`w = 0`) every choice is the same.
///
/// ```
/// use fhgpc::{BacklashCompensation, Tuning};
/// assert_eq!(Tuning::default().backlash_compensation, BacklashCompensation::Plan);
/// assert_eq!(BacklashCompensation::from_code(1), Some(BacklashCompensation::Inverse));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BacklashCompensation {
    /// None: the controller ignores the dead band (as if `w = 0`); the loop's
    /// integral action removes what the band leaves. C code 0.
    Off,
    /// The exact inverse of an unlimited command rate: command `u_a* ± w/2`
    /// in the direction of motion, keep the command inside the band to hold
    /// (DESIGN.md), then the clip to the rate limit. C code 1.
    Inverse,
    /// Under a finite command rate limit (and without output limits), the
    /// mixed-integer plan of the command over `hc + ⌈w/du_max⌉` moves
    /// (DESIGN.md "Backlash compensation as a mixed-integer QP"), whose
    /// fallback is the inverse; otherwise the inverse. C code 2.
    Plan,
}

impl BacklashCompensation {
    /// The C ABI's code (`FhgpcTuning::backlash_compensation`).
    pub fn code(self) -> u32 {
        match self {
            Self::Off => 0,
            Self::Inverse => 1,
            Self::Plan => 2,
        }
    }

    /// The choice of a C ABI code, `None` for an unknown one.
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(Self::Off),
            1 => Some(Self::Inverse),
            2 => Some(Self::Plan),
            _ => None,
        }
    }
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            output_penalty: 1e4,
            qp_max_iter: 100,
            mip_max_nodes: 512,
            prior_time_constant: 30.0,
            covariance_max: 1e3,
            forgetting_max: 0.9995,
            noise_std: 0.002,
            excitation_threshold: 6.0,
            accept_window: 50,
            dither_amplitude: 0.0,
            probe_amplitude: 0.25,
            oscillation_monitor: true,
            actuator_move_penalty: false,
            backlash_compensation: BacklashCompensation::Plan,
            time_budget_us: 0,
        }
    }
}

impl Tuning {
    /// Checks every range, naming the first offending field; each field is
    /// judged on its own range, so a default of one never makes a valid
    /// value of another invalid.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_f64("output_penalty", self.output_penalty, None)?;
        if self.output_penalty <= 0.0 {
            return err("output_penalty", "> 0");
        }
        if !(1..=10_000).contains(&self.qp_max_iter) {
            return err("qp_max_iter", "in 1..=10000");
        }
        if !(1..=4096).contains(&self.mip_max_nodes) {
            return err("mip_max_nodes", "in 1..=4096");
        }
        check_f64("prior_time_constant", self.prior_time_constant, None)?;
        if self.prior_time_constant <= 0.0 {
            return err("prior_time_constant", "> 0");
        }
        check_f64("covariance_max", self.covariance_max, None)?;
        if self.covariance_max <= 0.0 {
            return err("covariance_max", "> 0");
        }
        check_f64("forgetting_max", self.forgetting_max, None)?;
        // Judged on its own range: a default below a valid `forgetting`
        // only switches the variation off (identification.rs).
        if !(0.9..=1.0).contains(&self.forgetting_max) {
            return err("forgetting_max", "in [0.9, 1]");
        }
        check_f64("noise_std", self.noise_std, None)?;
        if self.noise_std <= 0.0 {
            return err("noise_std", "> 0");
        }
        check_f64("excitation_threshold", self.excitation_threshold, None)?;
        if self.excitation_threshold < 0.0 {
            return err("excitation_threshold", ">= 0");
        }
        if !(1..=10_000).contains(&self.accept_window) {
            return err("accept_window", "in 1..=10000");
        }
        check_f64("dither_amplitude", self.dither_amplitude, None)?;
        if self.dither_amplitude < 0.0 {
            return err("dither_amplitude", ">= 0");
        }
        check_f64("probe_amplitude", self.probe_amplitude, None)?;
        if !(0.0..=1.0).contains(&self.probe_amplitude) {
            return err("probe_amplitude", "in [0, 1]");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    /// A building block's refusal keeps its error as the source, down to
    /// the block's own message.
    #[test]
    fn a_refused_value_keeps_the_building_blocks_error_as_its_source() {
        let e = refused("xi", "in [0, 2)")(fuzzy_inverse::Error::InvalidSetting { name: "xi" });
        assert_eq!((e.field, e.requirement), ("xi", "in [0, 2)"));
        let block = e.source().expect("the cause is kept");
        assert!(matches!(e.cause(), Some(BlockError::Inverse(_))));
        let inner = block.source().expect("the block's own error");
        assert_eq!(
            inner.to_string(),
            fuzzy_inverse::Error::InvalidSetting { name: "xi" }.to_string()
        );
        assert!(ConfigError::new("hp", "at least 1").source().is_none());
    }
}
