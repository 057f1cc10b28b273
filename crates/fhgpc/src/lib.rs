//! Fuzzy Hammerstein model based GPC with actuator constraints: the whole loop.
//!
//! Composes identification (`hammerstein-rls`), inversion (`fuzzy-inverse`),
//! prediction and optimisation (`gpc-toeplitz`, `miqp-actuator`) into the
//! controller of the seed's Fig 4.1, with measurement validation, fallbacks,
//! bumpless transfer and state persistence; the `fhgpc-sim` crate runs it
//! against plants.
//!
//! # One sample ([`Controller::step_ex`])
//!
//! 1. The set point and measurement are classified by their bits (NaN,
//!    infinite or beyond 1e12 is rejected with the last output held, before
//!    any arithmetic that could raise a floating-point exception).
//! 2. The identifier is updated with the pair `(u(k−1−nd), y(k))`, where `u`
//!    is the input the plant really received: the command (clipped by the
//!    controller itself, so known even at a limit) or the applied input
//!    reported by the host, through the backlash model when there is one.
//! 3. The supervisor decides whether the new model replaces the one in use.
//! 4. The constrained GPC computes `Δv` under the limits mapped into the
//!    v-domain: `v ∈ [f(u_min), f(u_max)]`, `|Δv| ≤ min(dv_max, f'(u)·du_max)`
//!    (4.84–4.86 with the local slope, as DESIGN.md corrects; `f'` the
//!    secant over `u ± du_max`, the move the actuator can make in a sample).
//! 5. The adaptive inverse turns `v` into the plant-side input; the backlash
//!    inverse turns that into a command; the command is clipped to the
//!    amplitude and rate limits.
//!
//! # Adaptation supervisor
//!
//! - Learning uses the input actually applied and is frozen (flag
//!   `ADAPTATION_FROZEN`) while the measurement is BAD or UNCERTAIN (and for
//!   the `na + nb + nd + 1` samples after, whose regressor holds the model's
//!   prediction instead of a measurement), while the applied input is unknown
//!   (MANUAL/TRACK without `u_applied`), and while the output moved by less
//!   than `excitation_threshold` noise standard deviations over the last
//!   `accept_window` samples (the noise level estimated online from `Δ²y`)
//!   unless the model in use mispredicts that still output persistently (its
//!   mean one-step error beyond `excitation_threshold` standard errors).
//! - A new model is accepted only if it is finite, strictly stable (Jury
//!   test), has a non-degenerate static map that is monotone up to a tenth
//!   of its range and input taps that do not nearly cancel
//!   (`Σ|bⱼ| ≤ 41 |Σbⱼ|`, from an undershoot of at most 20 times the final
//!   response, [`MAX_UNDERSHOOT_RATIO`]), and simulates the last `accept_window` samples (output
//!   error: driven by the measured inputs alone, from the outputs before the
//!   window and from rest on its own static map) no worse than the current
//!   one — four times better if its static
//!   gain has the other sign; the replaced model is kept as the fallback.
//! - The sign of the static gain is fixed by the first model accepted on a
//!   whole window of moving data that shows it (its map mirrored about its
//!   value at the window's mean input simulates at least four times worse);
//!   after that no candidate of the other sign is accepted. A process gain
//!   does not reverse in operation; a closed-loop fit of a slow plant under
//!   noise can, and a loop turned round by it rests at a limit for good.
//! - Direction probe: while no model learned from data has been accepted, a
//!   command stuck at an actuator limit with the output still steps
//!   `probe_amplitude` of the range into the interior for the dead time and
//!   three prior time constants (flag `PROBING`); a response against the
//!   model's sign restarts identification from the mirrored (decreasing)
//!   prior. Reverse-acting plants need no configuration.
//! - The output histories start at the first good measurement (the plant is
//!   taken to be at rest there).
//! - Flat ends: when the GPC's `v` has sat at an end of the reachable range
//!   for `hp + nd_max` samples and the map is flat up to that end (a
//!   non-monotone end pooled by the projection), the input goes to the end
//!   of its range instead of the flat segment's start: the model says it
//!   costs nothing, and it is the only input that shows whether the flat
//!   end is true.
//! - The covariance is bounded per parameter (never by scaling its trace:
//!   unvisited fuzzy sets must not starve the visited ones) and the
//!   forgetting factor rises from `forgetting` towards `forgetting_max` while
//!   the prediction error is at the noise level.
//!
//! # Start-up prior
//!
//! A first-order lag with time constant `prior_time_constant`, unity gain on
//! the first input tap, and the static map `f(u) = u` over the actuator range:
//! safe from the first sample for an increasing plant, and replaced by the
//! data as they come (the seed's behaviour, learning in closed loop from
//! `t = 0`, is this with any prior).
//!
//! ```
//! use fhgpc::{Config, Controller};
//! // A first-order plant with a dead time of 3 samples and f(u) = u².
//! let cfg = Config { nd: 3, hp: 10, hc: 2, lambda: 0.1, dv_max: 0.1, ..Config::default() };
//! let mut c = Controller::new(cfg).unwrap();
//! let (mut y, mut line) = (0.0, [0.0f64; 4]);
//! for _ in 0..1500 {
//!     let u = c.step(0.5, y).unwrap().u;
//!     line.rotate_right(1);
//!     line[0] = u;
//!     y = 0.95 * y + 0.05 * line[3] * line[3];
//! }
//! assert!((y - 0.5).abs() < 1e-3);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

// The data flow of one sample, in the order of the components:
// measurement → signals → supervisor → identification → model → regulator
// → fallback → actuation (controller composes them; persist saves them).
mod actuation;
mod config;
mod controller;
mod fallback;
mod identification;
mod measurement;
mod model;
mod monitor;
mod persist;
mod regulator;
mod retune;
mod ring;
mod signals;
mod step;
mod supervisor;

pub use config::{
    BacklashCompensation, BlockError, Config, ConfigError, Tuning, MAX_IDENTIFICATION_SIZE,
    MAX_MAGNITUDE, ND_UNKNOWN,
};
pub use controller::Controller;
pub use fallback::FALLBACK_MANUAL_AFTER;
pub use monitor::{OscillationDetector, OSCILLATION_LOBES};

/// The largest undershoot of a real inverse-response process, as a
/// multiple of its final response (the numerator `[−ρ, 1 + ρ]`): 20. The
/// supervisor's plausibility rule follows from it: a candidate's input
/// taps may sum in magnitude to at most `1 + 2·20 = 41` times their sum.
pub const MAX_UNDERSHOOT_RATIO: f64 = 20.0;
pub use persist::LoadError;
pub use regulator::actuator_move_weight;
pub use step::{flags, Diagnostics, InputError, Mode, Quality, StepInput, StepOutput, StepStatus};
