//! The per-sample structs of the controller (`FhgpcStepInput`,
//! `FhgpcStepOutput`, `FhgpcDiagnostics`), the `FHGPC_FLAG_`, `QUALITY_` and
//! `MODE_` constants, and their conversion to the `fhgpc` types.

use fhgpc::{flags, Diagnostics, Mode, Quality, StepInput, StepOutput};

use crate::ffi::{fill_default, quiet, size_u32, to_u32};
use crate::status::{FhgpcStatus, FHGPC_STATUS_INVALID_INPUT};

/// `u` at `u_min` or `u_max`.
pub const FHGPC_FLAG_SATURATED: u32 = 1u32;
/// `|u - u_prev|` at `du_max` or `|dv|` at `dv_max`.
pub const FHGPC_FLAG_RATE_LIMITED: u32 = 2u32;
/// `y` or the set point not used: BAD/UNCERTAIN quality, or NaN, infinite
/// or beyond `1e12` (in AUTO the last output held).
pub const FHGPC_FLAG_MEASUREMENT_REJECT: u32 = 4u32;
/// The optimiser failed; a fallback move was used.
pub const FHGPC_FLAG_FALLBACK: u32 = 8u32;
/// An output limit was relaxed (slack > 0).
pub const FHGPC_FLAG_OUTPUT_SOFTENED: u32 = 16u32;
/// `v` outside the model's reachable range.
pub const FHGPC_FLAG_INVERSE_CLIPPED: u32 = 32u32;
/// Learning was frozen at this sample (bad data, unknown input, too little
/// excitation, or a new model rejected by the supervisor).
pub const FHGPC_FLAG_ADAPTATION_FROZEN: u32 = 64u32;
/// The direction probe holds the input: the sign of the plant is being
/// learned (see `FhgpcTuning::probe_amplitude`).
pub const FHGPC_FLAG_PROBING: u32 = 128u32;
/// A per-call input other than `y` and the set point was rejected
/// (`u_applied` out of range, an unknown quality or mode code): status
/// INVALID_INPUT, the last output held, the state kept.
pub const FHGPC_FLAG_INPUT_REJECT: u32 = 256u32;
/// The backlash MIQP found no plan: `u` is the exact backlash inverse of
/// this sample's verified GPC move (`fallback_level` 0, with
/// `FHGPC_FLAG_FALLBACK` and status NUMERICAL).
pub const FHGPC_FLAG_BACKLASH_UNPLANNED: u32 = 512u32;
/// The loop performance monitor sees a sustained oscillation of the control
/// error in AUTO (see `FhgpcTuning::oscillation_monitor`): ten half periods
/// between zero crossings of `r - y`, each of mean `|r - y|` above
/// `max(3 sigma, 0.5 % of the model's output range)` (sigma: the noise
/// level), within `20 (hp + nd_max)` samples. Latency: at most five periods of the
/// oscillation; held while it lasts. The controller first restarts
/// identification (covariance reset); if the loop still oscillates a window
/// later it detunes: each step multiplies the move penalty by 4 and halves
/// the rate bound; the first three steps are taken one per detection, above
/// them each detection takes half the steps left (rounded up) to the top,
/// the first with `lambda >= hp (hp + nd_max)`, where the detuned loop's gain
/// is below 1 at every frequency the detector counts. With every step spent
/// it sets `fallback_level = 3` (request attention) while the flag is up.
/// A new model adopted after four quiet windows undoes a step; if the
/// oscillation returns, the detuning is held for good.
pub const FHGPC_FLAG_OSCILLATION: u32 = 1024u32;
/// The measurement was held as an outlier: its one-step prediction error is
/// beyond 4.9 robust deviations of the model's recent errors
/// (`1.4826 median|e|` over `accept_window` samples, floored at what the
/// noise level gives; 4.9 is the normal tail of 1e-6), and so is its jump
/// from the last sample's error (`sqrt(2) 4.9`), so a misfit that grows over
/// samples is learned as it comes. The model's
/// prediction was used in its place, for control and learning, and it was
/// not learned (with `FHGPC_FLAG_ADAPTATION_FROZEN`). When the next sample
/// is predicted at least as well with it in the history as without it (a
/// load step, a changed plant), it was real: it goes back and learning
/// resumes `na` samples later; a spike stays replaced. Raised on the held
/// sample only (latency: one sample).
pub const FHGPC_FLAG_OUTLIER: u32 = 2048u32;

/// Measurement quality: good.
pub const FHGPC_QUALITY_GOOD: u32 = 0u32;
/// Measurement quality: uncertain, treated as BAD.
pub const FHGPC_QUALITY_UNCERTAIN: u32 = 1u32;
/// Measurement quality: bad; the sample is not used.
pub const FHGPC_QUALITY_BAD: u32 = 2u32;

/// The controller computes `u`.
pub const FHGPC_MODE_AUTO: u32 = 0u32;
/// The operator sets `u`; the controller tracks it.
pub const FHGPC_MODE_MANUAL: u32 = 1u32;
/// `u` is forced from outside (cascade, interlock); tracked.
pub const FHGPC_MODE_TRACK: u32 = 2u32;

/// Consecutive fallback samples after which `fallback_level` becomes 3 (the
/// host should move the loop to MANUAL).
pub const FHGPC_FALLBACK_MANUAL_AFTER: u32 = 10u32;

/// Largest magnitude of `y`, the set point and every finite config value.
pub const FHGPC_MAX_MAGNITUDE: f64 = 1e12;

// The C constants are literals (cbindgen cannot evaluate paths into other
// crates); these pin them to the Rust definitions at compile time.
const _: () = {
    assert!(FHGPC_FLAG_SATURATED == flags::SATURATED);
    assert!(FHGPC_FLAG_RATE_LIMITED == flags::RATE_LIMITED);
    assert!(FHGPC_FLAG_MEASUREMENT_REJECT == flags::MEASUREMENT_REJECT);
    assert!(FHGPC_FLAG_FALLBACK == flags::FALLBACK);
    assert!(FHGPC_FLAG_OUTPUT_SOFTENED == flags::OUTPUT_SOFTENED);
    assert!(FHGPC_FLAG_INVERSE_CLIPPED == flags::INVERSE_CLIPPED);
    assert!(FHGPC_FLAG_ADAPTATION_FROZEN == flags::ADAPTATION_FROZEN);
    assert!(FHGPC_FLAG_PROBING == flags::PROBING);
    assert!(FHGPC_FLAG_INPUT_REJECT == flags::INPUT_REJECT);
    assert!(FHGPC_FLAG_BACKLASH_UNPLANNED == flags::BACKLASH_UNPLANNED);
    assert!(FHGPC_FLAG_OSCILLATION == flags::OSCILLATION);
    assert!(FHGPC_FLAG_OUTLIER == flags::OUTLIER);
    assert!(FHGPC_QUALITY_GOOD == Quality::Good as u32);
    assert!(FHGPC_QUALITY_UNCERTAIN == Quality::Uncertain as u32);
    assert!(FHGPC_QUALITY_BAD == Quality::Bad as u32);
    assert!(FHGPC_MODE_AUTO == Mode::Auto as u32);
    assert!(FHGPC_MODE_MANUAL == Mode::Manual as u32);
    assert!(FHGPC_MODE_TRACK == Mode::Track as u32);
    assert!(FHGPC_MAX_MAGNITUDE == fhgpc::MAX_MAGNITUDE);
};

/// One sample's input for `fhgpc_controller_step_ex`. Set
/// `struct_size = sizeof(FhgpcStepInput)` and call `fhgpc_step_input_default`
/// first.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcStepInput {
    /// `sizeof(FhgpcStepInput)`.
    pub struct_size: u32,
    /// Set point `r(k)`, `|r| <= 1e12`. Default 0.
    pub setpoint: f64,
    /// Measurement `y(k)`, `|y| <= 1e12`. Default 0.
    pub y: f64,
    /// `FHGPC_QUALITY_*`. Default GOOD.
    pub y_quality: u32,
    /// `FHGPC_MODE_*`. Default AUTO.
    pub mode: u32,
    /// Input actually applied during the last sample, in `[u_min, u_max]`;
    /// NaN = as commanded. Default NaN.
    pub u_applied: f64,
}

/// One sample's result of `fhgpc_controller_step_ex`. Set
/// `struct_size = sizeof(FhgpcStepOutput)` before the call.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcStepOutput {
    /// `sizeof(FhgpcStepOutput)`.
    pub struct_size: u32,
    /// Input to apply now (equals the tracked input outside AUTO).
    pub u: f64,
    /// 0 none (also when the backlash plan failed after a verified GPC move:
    /// `FHGPC_FLAG_BACKLASH_UNPLANNED`), 1 shifted previous plan, 2 hold
    /// last u, 3 request manual (the output is the level-2 one: last u held).
    pub fallback_level: u32,
    /// `FHGPC_FLAG_*` bits.
    pub flags: u32,
}

/// The controller's view of its last sample. Set
/// `struct_size = sizeof(FhgpcDiagnostics)` before
/// `fhgpc_controller_diagnostics`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FhgpcDiagnostics {
    /// `sizeof(FhgpcDiagnostics)`.
    pub struct_size: u32,
    /// Samples processed (statuses OK, NUMERICAL, INFEASIBLE, TIME_LIMIT).
    pub steps: u64,
    /// Filtered set point used at the last step.
    pub w: f64,
    /// Virtual control action (GPC output).
    pub v: f64,
    /// Its increment.
    pub dv: f64,
    /// Input returned at the last step.
    pub u: f64,
    /// One-step-ahead prediction made at the last step; 0 before the first
    /// step.
    pub y_pred: f64,
    /// `y(k) - y_pred(k|k-1)`; 0 at the first sample (no prediction yet)
    /// and before it. Every diagnostic is a finite number.
    pub prediction_error: f64,
    /// Dead time in use.
    pub nd_estimate: u32,
    /// QP iterations of the last step.
    pub qp_iterations: u32,
    /// Branch-and-bound nodes of the last step; 0 without backlash.
    pub mip_nodes: u32,
    /// `FHGPC_FLAG_*` bits.
    pub flags: u32,
    /// Oscillation episodes the loop monitor has detected
    /// (`FHGPC_FLAG_OSCILLATION` raised after a sample without it).
    pub oscillations: u32,
}

/// Why a well-sized `FhgpcStepInput` cannot become a `StepInput` (a static
/// message for the per-sample path).
pub(crate) fn to_step_input(i: &FhgpcStepInput) -> Result<StepInput, &'static str> {
    let quality =
        Quality::try_from(i.y_quality).map_err(|()| "step_ex: unknown y_quality value")?;
    let mode = Mode::try_from(i.mode).map_err(|()| "step_ex: unknown mode value")?;
    Ok(StepInput {
        setpoint: quiet(i.setpoint),
        y: quiet(i.y),
        quality,
        mode,
        u_applied: quiet(i.u_applied),
    })
}

impl From<&StepOutput> for FhgpcStepOutput {
    fn from(o: &StepOutput) -> Self {
        FhgpcStepOutput {
            struct_size: size_u32::<FhgpcStepOutput>(),
            u: o.u,
            fallback_level: o.fallback_level,
            flags: o.flags,
        }
    }
}

impl From<&Diagnostics> for FhgpcDiagnostics {
    fn from(d: &Diagnostics) -> Self {
        FhgpcDiagnostics {
            struct_size: size_u32::<FhgpcDiagnostics>(),
            steps: d.steps,
            w: d.w,
            v: d.v,
            dv: d.dv,
            u: d.u,
            y_pred: d.y_pred,
            prediction_error: d.prediction_error,
            nd_estimate: to_u32(d.nd_estimate),
            qp_iterations: d.qp_iterations,
            mip_nodes: d.mip_nodes,
            flags: d.flags,
            oscillations: d.oscillations,
        }
    }
}

/// Fills `*input` with the defaults: set point 0, `y` 0, GOOD, AUTO,
/// `u_applied` NaN. The caller sets `input->struct_size` first.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` if `input` is NULL;
/// `INVALID_INPUT` if `input->struct_size` is not
/// `sizeof(FhgpcStepInput)` (nothing written).
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_step_input_default(input: *mut FhgpcStepInput) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        fill_default(
            input,
            FHGPC_STATUS_INVALID_INPUT,
            "fhgpc_step_input_default: input is NULL",
            "fhgpc_step_input_default: struct_size is not sizeof(FhgpcStepInput)",
            || {
                let d = StepInput::default();
                FhgpcStepInput {
                    struct_size: size_u32::<FhgpcStepInput>(),
                    setpoint: d.setpoint,
                    y: d.y,
                    y_quality: d.quality as u32,
                    mode: d.mode as u32,
                    u_applied: d.u_applied,
                }
            },
        )
    }
}

/// Fills `*output` with zeros (`u` 0, `fallback_level` 0, no flags) and
/// the right `struct_size`. The caller sets `output->struct_size` first.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` if `output` is NULL;
/// `INVALID_INPUT` if `output->struct_size` is not
/// `sizeof(FhgpcStepOutput)` (nothing written).
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_step_output_default(output: *mut FhgpcStepOutput) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        fill_default(
            output,
            FHGPC_STATUS_INVALID_INPUT,
            "fhgpc_step_output_default: output is NULL",
            "fhgpc_step_output_default: struct_size is not sizeof(FhgpcStepOutput)",
            || FhgpcStepOutput {
                struct_size: size_u32::<FhgpcStepOutput>(),
                u: 0.0,
                fallback_level: 0,
                flags: 0,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_quality_and_mode_are_rejected() {
        let mut i = FhgpcStepInput {
            struct_size: size_u32::<FhgpcStepInput>(),
            setpoint: 0.0,
            y: 0.0,
            y_quality: 3,
            mode: 0,
            u_applied: f64::NAN,
        };
        assert!(to_step_input(&i).is_err());
        i.y_quality = FHGPC_QUALITY_UNCERTAIN;
        i.mode = u32::MAX;
        assert!(to_step_input(&i).is_err());
        i.mode = FHGPC_MODE_TRACK;
        let s = to_step_input(&i).unwrap();
        assert_eq!((s.quality, s.mode), (Quality::Uncertain, Mode::Track));
    }

    #[test]
    fn signalling_nan_becomes_quiet() {
        let snan = f64::from_bits(0x7ff0_0000_0000_0001);
        let i = FhgpcStepInput {
            struct_size: size_u32::<FhgpcStepInput>(),
            setpoint: snan,
            y: -snan,
            y_quality: 0,
            mode: 0,
            u_applied: snan,
        };
        let s = to_step_input(&i).unwrap();
        for x in [s.setpoint, s.y, s.u_applied] {
            assert_eq!(x.to_bits(), f64::NAN.to_bits());
        }
    }
}
