//! What goes into and comes out of one sample.

use core::fmt;

/// Quality of the measurement (`FHGPC_QUALITY_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quality {
    /// The measurement is valid.
    Good = 0,
    /// Treated as [`Quality::Bad`].
    Uncertain = 1,
    /// The measurement is not to be used (a failed transmitter); its value
    /// is replaced by the model's prediction.
    Bad = 2,
}

impl TryFrom<u32> for Quality {
    type Error = ();
    fn try_from(v: u32) -> Result<Self, ()> {
        match v {
            0 => Ok(Quality::Good),
            1 => Ok(Quality::Uncertain),
            2 => Ok(Quality::Bad),
            _ => Err(()),
        }
    }
}

/// Operating mode (`FHGPC_MODE_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The controller computes `u`.
    Auto = 0,
    /// The operator sets `u`; the controller tracks it.
    Manual = 1,
    /// `u` is forced from outside (cascade, interlock); tracked.
    Track = 2,
}

impl TryFrom<u32> for Mode {
    type Error = ();
    fn try_from(v: u32) -> Result<Self, ()> {
        match v {
            0 => Ok(Mode::Auto),
            1 => Ok(Mode::Manual),
            2 => Ok(Mode::Track),
            _ => Err(()),
        }
    }
}

/// One sample's input (`FhgpcStepInput`).
///
/// ```
/// use fhgpc::{Mode, Quality, StepInput};
/// let input = StepInput { setpoint: 0.5, y: 0.1, ..StepInput::default() };
/// assert_eq!(input.quality, Quality::Good);
/// assert_eq!(input.mode, Mode::Auto);
/// assert!(input.u_applied.is_nan());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInput {
    /// Set point `r(k)`.
    pub setpoint: f64,
    /// Measurement `y(k)`.
    pub y: f64,
    /// Quality of `y`.
    pub quality: Quality,
    /// Operating mode of this sample.
    pub mode: Mode,
    /// Input actually applied during the last sample; NaN = as commanded.
    pub u_applied: f64,
}

impl Default for StepInput {
    fn default() -> Self {
        StepInput {
            setpoint: 0.0,
            y: 0.0,
            quality: Quality::Good,
            mode: Mode::Auto,
            u_applied: f64::NAN,
        }
    }
}

/// The `FHGPC_FLAG_*` bits of [`StepOutput::flags`] and the diagnostics.
pub mod flags {
    /// `u` at `u_min` or `u_max`.
    pub const SATURATED: u32 = 1;
    /// `|u - u_prev|` at `du_max` or `|Δv|` at `dv_max`.
    pub const RATE_LIMITED: u32 = 2;
    /// `y` or the set point not used: BAD/UNCERTAIN quality, or NaN, inf
    /// or beyond 1e12 (in AUTO the last output held).
    pub const MEASUREMENT_REJECT: u32 = 4;
    /// The optimiser failed; a fallback move was used.
    pub const FALLBACK: u32 = 8;
    /// An output limit was relaxed (slack > 0).
    pub const OUTPUT_SOFTENED: u32 = 16;
    /// `v` outside the model's reachable range.
    pub const INVERSE_CLIPPED: u32 = 32;
    /// Learning was frozen at this sample (bad data, unknown input, too
    /// little excitation, or a new model rejected by the supervisor).
    pub const ADAPTATION_FROZEN: u32 = 64;
    /// The direction probe holds the input (supervisor rule 5).
    pub const PROBING: u32 = 128;
    /// A per-call input other than the measurement and the set point was
    /// rejected (`u_applied` out of range, an unknown mode or quality
    /// code); last output held, state kept.
    pub const INPUT_REJECT: u32 = 256;
    /// The backlash MIQP found no plan: `u` is the exact backlash inverse
    /// of this sample's verified GPC move (`fallback_level` 0, with
    /// [`FALLBACK`]).
    pub const BACKLASH_UNPLANNED: u32 = 512;
    /// The loop performance monitor sees a sustained oscillation of the
    /// control error in AUTO: ten lobes (half periods between zero
    /// crossings of `r − y`) each of mean `|r − y|` above
    /// `max(3σ, 0.5 % of the model's output range)` within
    /// `20 (hp + nd_max)` samples, so it is raised five periods after the
    /// oscillation starts at the latest and held while it lasts. The
    /// controller first restarts identification (covariance reset); if the
    /// loop still oscillates a window later it detunes (each step: move
    /// penalty × 4, rate bound / 2; three single steps, then half the steps
    /// left per detection, up to the first with `λ ≥ hp (hp + nd_max)`,
    /// where the detuned loop's gain is below 1 at every frequency the
    /// detector counts), and with every step spent
    /// requests attention (fallback level 3) while the flag is up. A new
    /// model adopted after four quiet windows undoes a step: if the
    /// oscillation comes back, the detuning is held for good.
    pub const OSCILLATION: u32 = 1024;
    /// The measurement was held as an outlier: its one-step prediction
    /// error is beyond 4.9 robust deviations of the model's recent errors
    /// (`1.4826 · median|e|` over `accept_window` samples, floored at what
    /// the noise level gives; the normal tail of 4.9 deviations is 1e-6),
    /// and so is its jump from the last sample's error (`√2 · 4.9`), so a
    /// misfit that grows over samples is learned as it comes.
    /// The model's prediction was used in its place, for control and
    /// learning, and it was not learned ([`ADAPTATION_FROZEN`]). When the
    /// next sample is predicted at least as well with it in the history as
    /// without it (a load step, a changed plant), it was real: it is put
    /// back and learning resumes `na` samples later; a spike stays
    /// replaced. Raised on the held sample only (latency: one sample).
    pub const OUTLIER: u32 = 2048;
}

/// How the optimiser's outcome turned into the output (docs/ABI.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StepStatus {
    /// Solved (or not in AUTO: nothing to solve).
    Ok,
    /// Iteration or node limit; the best feasible point found was used.
    TimeLimit,
    /// No feasible point in time or a numerical failure; fallback used.
    Numerical,
    /// Hard limits could not all be met; the admissible input nearest the plan.
    Infeasible,
}

/// One sample's output (`FhgpcStepOutput` plus the status).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// Input to apply now (the tracked input outside AUTO).
    pub u: f64,
    /// 0 none, 1 shifted previous plan, 2 hold last u, 3 request manual.
    pub fallback_level: u32,
    /// [`flags`] bits.
    pub flags: u32,
    /// How the optimiser's outcome became `u`.
    pub status: StepStatus,
}

/// A per-call input was rejected (NaN, infinite or out of range): the
/// controller kept its learned state and histories and holds its last output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputError {
    /// Static description, safe to report from a real-time context.
    pub reason: &'static str,
    /// The output held (the last one).
    pub held: StepOutput,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.reason)
    }
}

impl std::error::Error for InputError {}

/// The controller's view of its last sample (`FhgpcDiagnostics`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnostics {
    /// Samples that produced a computed or fallback `u`.
    pub steps: u64,
    /// Filtered set point used at the last step.
    pub w: f64,
    /// Virtual control action (GPC output).
    pub v: f64,
    /// Its increment.
    pub dv: f64,
    /// Input returned at the last step.
    pub u: f64,
    /// One-step-ahead prediction made at the last step (0 before the first
    /// step).
    pub y_pred: f64,
    /// `y(k) − ŷ(k|k−1)`; 0 at the first sample (no prediction yet) and
    /// before it. Every diagnostic is finite.
    pub prediction_error: f64,
    /// Dead time in use.
    pub nd_estimate: usize,
    /// Active-set iterations of the last QP.
    pub qp_iterations: u32,
    /// Branch-and-bound nodes; 0 without backlash.
    pub mip_nodes: u32,
    /// [`flags`] bits.
    pub flags: u32,
    /// Oscillation episodes the loop monitor has detected
    /// ([`flags::OSCILLATION`] raised after a sample without it; each
    /// detuning step is judged afresh, so each counts).
    pub oscillations: u32,
}
