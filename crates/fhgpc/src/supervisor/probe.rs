//! Supervisor rule 5: the direction of the plant, found by a probing step
//! when the data cannot tell it.
//!
//! The start-up prior is increasing (`f(u) = u`). On a reverse-acting plant
//! (a cooling valve, a drain) the GPC then drives the input the wrong way,
//! to a limit, where nothing moves: the loop is still, learning is frozen
//! (rule 1), and no data will ever correct the sign. The same stillness at a
//! limit also happens on a plant of the right sign whose set point is out of
//! reach; only an experiment tells the two apart.
//!
//! So, while no model learned from data has been accepted (the direction is
//! still the prior's guess), a command held at an actuator limit for
//! `patience` samples with the output not moving and away from the set point
//! starts a probe: the input steps `amplitude` of the actuator range into
//! the interior (as fast as `|Δv| <= dv_max` allows through the model in
//! use) and is held for
//! `hold` samples (the dead time and about three prior time constants), with
//! learning running. The output's response then decides:
//! - it moved against the model's static gain: the plant is reverse acting,
//!   and the controller restarts identification from the mirrored prior
//!   (`f` decreasing over the same range);
//! - it moved with it: the direction is confirmed (the set point was out of
//!   reach);
//! - it did not move beyond the excitation threshold: the probe is repeated
//!   later with twice the amplitude (a dead zone may hide the response),
//!   up to the whole range.
//!
//! A probe costs one excursion of the output, once, and only where the
//! controller cannot know better; `Tuning::probe_amplitude = 0` turns it off.

use crate::{Config, Tuning};

/// What the probe asks of the current sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ProbeAction {
    /// The GPC decides.
    None,
    /// Command this input (the probe is running).
    Hold(f64),
    /// The probe ended and the plant's static gain has the sign opposite
    /// to the model's: restart from the mirrored prior.
    Reverse,
}

/// What the controller tells the probe about the current sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ProbeInput {
    /// The last command sat at (within 1 % of the range of) `u_min`
    /// (`Some(false)`) or `u_max` (`Some(true)`).
    pub at_limit: Option<bool>,
    /// The output moved beyond the noise over the supervisor's window.
    pub moving: bool,
    /// Tracking error `w − y`: a loop resting at its set point is not stuck,
    /// whatever its input.
    pub error: f64,
    pub y: f64,
    /// Smallest output change that is a response (noise-based).
    pub threshold: f64,
    /// Sign of the active model's static gain (`+1` or `−1`).
    pub model_sign: f64,
}

/// The probe's state; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DirectionProbe {
    known: bool,
    stuck_for: usize,
    /// Samples of the running probe left; 0 = none running.
    left: usize,
    amplitude: f64,
    u_probe: f64,
    u_start: f64,
    y_start: f64,
}

/// Timing and size of a probe, from the configuration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ProbePlan {
    pub patience: usize,
    pub hold: usize,
    /// Initial amplitude as a fraction of the range; 0 = probing off.
    pub amplitude: f64,
    pub u_min: f64,
    pub u_max: f64,
}

impl ProbePlan {
    /// Patience: the acceptance window, the dead time and the horizon (a
    /// loop that has had the time to respond); hold: the dead time and
    /// three prior time constants, at least the horizon and the window.
    pub(crate) fn new(cfg: &Config, tuning: &Tuning) -> Self {
        let nd_max = cfg.nd_max.max(cfg.nd);
        // Three prior time constants in samples, capped at 10⁴ without the
        // division overflowing (a subnormal sample time would raise
        // FE_OVERFLOW).
        let three_tau = 3.0 * tuning.prior_time_constant;
        let settle = if three_tau < 1e4 * cfg.sample_time {
            (three_tau / cfg.sample_time).ceil()
        } else {
            1e4
        };
        ProbePlan {
            patience: tuning.accept_window + nd_max + cfg.hp,
            hold: nd_max
                + (settle.min(10_000.0) as usize)
                    .max(cfg.hp)
                    .max(tuning.accept_window),
            amplitude: tuning.probe_amplitude,
            u_min: cfg.u_min,
            u_max: cfg.u_max,
        }
    }
}

impl DirectionProbe {
    pub(crate) fn new(plan: &ProbePlan) -> Self {
        DirectionProbe {
            known: plan.amplitude <= 0.0,
            stuck_for: 0,
            left: 0,
            amplitude: plan.amplitude,
            u_probe: plan.u_min,
            u_start: plan.u_min,
            y_start: 0.0,
        }
    }

    /// A model learned from data was accepted: its sign is the data's.
    pub(crate) fn confirm(&mut self) {
        if self.left == 0 {
            self.known = true;
        }
    }

    /// A sample not in AUTO or with a bad measurement: a probe is an
    /// experiment on the loop as the controller drives it, anything else
    /// voids it.
    pub(crate) fn abort(&mut self) {
        self.left = 0;
        self.stuck_for = 0;
    }

    /// One sample in AUTO with a good measurement.
    pub(crate) fn step(&mut self, plan: &ProbePlan, s: &ProbeInput) -> ProbeAction {
        if self.known {
            return ProbeAction::None;
        }
        if self.left > 0 {
            self.left -= 1;
            if self.left > 0 {
                return ProbeAction::Hold(self.u_probe);
            }
            let dy = s.y - self.y_start;
            if dy.abs() <= s.threshold {
                self.amplitude = (2.0 * self.amplitude).min(1.0);
                return ProbeAction::None;
            }
            self.known = true;
            let plant_sign = (dy * (self.u_probe - self.u_start)).signum();
            return if plant_sign == s.model_sign {
                ProbeAction::None
            } else {
                ProbeAction::Reverse
            };
        }
        match s.at_limit {
            Some(_) if !s.moving && s.error.abs() > s.threshold => self.stuck_for += 1,
            _ => {
                self.stuck_for = 0;
                return ProbeAction::None;
            }
        }
        if self.stuck_for < plan.patience {
            return ProbeAction::None;
        }
        let high = s.at_limit == Some(true);
        let range = plan.u_max - plan.u_min;
        self.stuck_for = 0;
        self.left = plan.hold;
        self.u_start = if high { plan.u_max } else { plan.u_min };
        self.u_probe = if high {
            plan.u_max - self.amplitude * range
        } else {
            plan.u_min + self.amplitude * range
        };
        self.y_start = s.y;
        ProbeAction::Hold(self.u_probe)
    }

    pub(crate) fn words(&self) -> [f64; 7] {
        [
            if self.known { 1.0 } else { 0.0 },
            self.stuck_for as f64,
            self.left as f64,
            self.amplitude,
            self.u_probe,
            self.u_start,
            self.y_start,
        ]
    }

    /// The state from [`DirectionProbe::words`]; `None` if out of range.
    pub(crate) fn from_words(w: [f64; 7], plan: &ProbePlan) -> Option<Self> {
        let count = |x: f64, max: usize| {
            (x >= 0.0 && x <= max as f64 && x.fract() == 0.0).then_some(x as usize)
        };
        let in_u = |u: f64| (plan.u_min..=plan.u_max).contains(&u);
        let p = DirectionProbe {
            known: count(w[0], 1)? == 1,
            stuck_for: count(w[1], plan.patience)?,
            left: count(w[2], plan.hold)?,
            amplitude: w[3],
            u_probe: w[4],
            u_start: w[5],
            y_start: w[6],
        };
        (w[3].is_finite()
            && (0.0..=1.0).contains(&w[3])
            && in_u(p.u_probe)
            && in_u(p.u_start)
            && w[6].is_finite())
        .then_some(p)
    }
}
