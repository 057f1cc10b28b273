//! The loop performance monitor: a sustained oscillation of the control
//! error in AUTO is detected, flagged and acted on (detune, re-identify,
//! then hold the detuned setting and request attention).

use crate::persist::Words;
use crate::LoadError;

/// Lobes of the error (half periods between zero crossings) that must fall
/// within the window for an oscillation: Hägglund's `n_lim = 10` (five
/// periods), which a damped response to a set-point step or a load never
/// reaches (it crosses zero a few times and decays below the limit).
pub const OSCILLATION_LOBES: usize = 10;

/// A lobe shorter than this many samples is noise, not a half period: a
/// limit cycle through a sampled loop with any lag lasts longer.
const MIN_LOBE: u64 = 3;

/// Hägglund's oscillation detector (Automatica 31, 1995), with the limit
/// taken from the signal itself rather than an ultimate frequency:
///
/// ```text
/// lobe:  e(k) keeps its sign for h ≥ 3 samples between two zero crossings,
/// load:  IAE = Σ|e| over the lobe ≥ a · h      (mean |e| ≥ a),
/// oscillating  ⇔  the last 10 loads all ended within the last `window` samples,
/// ```
///
/// `a` is given per sample, so the caller ties it to the noise level and the
/// range (an oscillation of amplitude `A` has mean `|e| = 2A/π` per lobe).
/// Latency: ten lobes, i.e. five periods of the oscillation after it
/// reaches the limit. Fixed storage, no allocation.
///
/// ```
/// use fhgpc::OscillationDetector;
/// let mut d = OscillationDetector::new(400);
/// let mut hit = None;
/// for k in 0..400u64 {
///     // A sine of amplitude 0.1 and period 40 samples.
///     let e = 0.1 * (2.0 * std::f64::consts::PI * k as f64 / 40.0).sin();
///     if d.push(e, 0.02) && hit.is_none() {
///         hit = Some(k);
///     }
/// }
/// assert!(hit.unwrap() >= 200 && hit.unwrap() < 225); // ten lobes of 20
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscillationDetector {
    window: u64,
    k: u64,
    /// Sign of the current lobe (0 before the first nonzero error).
    sign: f64,
    lobe_len: u64,
    lobe_iae: f64,
    /// End samples of the last loads, a ring with `head` the next slot.
    ends: [u64; OSCILLATION_LOBES],
    head: usize,
    loads: usize,
}

impl OscillationDetector {
    /// A detector that counts loads over the last `window` samples (≥ 1).
    pub fn new(window: usize) -> Self {
        OscillationDetector {
            window: window.max(1) as u64,
            k: 0,
            sign: 0.0,
            lobe_len: 0,
            lobe_iae: 0.0,
            ends: [0; OSCILLATION_LOBES],
            head: 0,
            loads: 0,
        }
    }

    /// One sample of the error `e` with the mean-|e| limit `a` of a load;
    /// true while the loop oscillates. A non-finite `e` or `a` is skipped.
    pub fn push(&mut self, e: f64, a: f64) -> bool {
        if e.is_finite() && a.is_finite() {
            let s = if e > 0.0 {
                1.0
            } else if e < 0.0 {
                -1.0
            } else {
                self.sign
            };
            if s != self.sign {
                if self.lobe_len >= MIN_LOBE && self.lobe_iae >= a * self.lobe_len as f64 {
                    self.ends[self.head] = self.k;
                    self.head = (self.head + 1) % OSCILLATION_LOBES;
                    self.loads = (self.loads + 1).min(OSCILLATION_LOBES);
                }
                self.sign = s;
                self.lobe_len = 0;
                self.lobe_iae = 0.0;
            }
            self.lobe_len += 1;
            self.lobe_iae += e.abs();
        }
        self.k += 1;
        self.oscillating()
    }

    /// Whether the last [`OSCILLATION_LOBES`] loads all ended within the
    /// window.
    pub fn oscillating(&self) -> bool {
        // With the ring full, `head` is the oldest of the last loads.
        self.loads == OSCILLATION_LOBES && self.k - self.ends[self.head] <= self.window
    }

    /// Forgets the loads counted (after an action, which the next window
    /// judges afresh).
    pub fn clear(&mut self) {
        self.loads = 0;
    }

    fn save(&self, w: &mut impl Extend<f64>) {
        w.extend([
            self.k as f64,
            self.sign,
            self.lobe_len as f64,
            self.lobe_iae,
            self.head as f64,
            self.loads as f64,
        ]);
        w.extend(self.ends.iter().map(|&e| e as f64));
    }

    fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        self.k = r.count(1 << 53)?;
        let s = r.finite()?;
        self.sign = if s > 0.0 {
            1.0
        } else if s < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.lobe_len = r.count(1 << 53)?;
        self.lobe_iae = r.finite()?.max(0.0);
        self.head = r.size(OSCILLATION_LOBES - 1)?;
        self.loads = r.size(OSCILLATION_LOBES)?;
        for e in self.ends.iter_mut() {
            *e = r.count(self.k)?;
        }
        Ok(())
    }
}

/// Each rung of the detuning ladder multiplies the move penalty by
/// [`DETUNE_LAMBDA`] and halves the rate bound: a limit cycle of a
/// rate-saturated loop scales with the bound, one of a loop whose gain is
/// too high stops once the gain is low enough. The ladder has at least
/// three rungs (λ × 64 and `dv_max / 8`, slower than any loop the defaults
/// are meant for) and goes on to the small-gain bound of [`Monitor::new`];
/// above the first three rungs the monitor bisects it ([`Monitor::climb`]).
const DETUNE_STEPS_MIN: u32 = 3;
/// The most steps: `4^s` stays finite.
const DETUNE_STEPS_MAX: u32 = 511;
const DETUNE_LAMBDA: f64 = 4.0;

/// Windows of quiet after which a detuning step the model caused is undone,
/// when a new model is adopted: the model that oscillated, retried at the
/// faster tuning on the same plant, would only oscillate again.
const RELAX_AFTER: u64 = 4;

/// What the controller does this sample on the monitor's word.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MonitorAction {
    /// The loop oscillates (flag `OSCILLATION`).
    pub(crate) oscillating: bool,
    /// The detuning changed: the move penalty is multiplied by this (1:
    /// unchanged).
    pub(crate) lambda_factor: f64,
    /// Every detuning step is spent and the loop still oscillates: request
    /// attention (fallback level 3).
    pub(crate) attention: bool,
}

/// The monitor's state: the detector, the detuning reached and the count
/// of detections.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Monitor {
    enabled: bool,
    detector: OscillationDetector,
    steps: u32,
    /// The steps of the ladder (from the configuration, not state).
    max_steps: u32,
    /// Episodes detected so far (`Diagnostics::oscillations`): a detection
    /// after a sample without one, so each detuning step's judgement counts.
    detections: u32,
    oscillating: bool,
    /// An episode is open: its first detection restarted identification.
    episode: bool,
    /// A detuning step was undone once: should the loop oscillate again,
    /// the oscillation is the tuning's and the detuning is held for good.
    relaxed: bool,
    held: bool,
    /// Samples without a detection since the last step (or undo).
    quiet: u64,
    /// A restart of identification waits for the next sample that learns.
    reidentify: bool,
}

impl Monitor {
    /// The window: ten lobes of the slowest oscillation the loop can
    /// sustain, whose half period is the dead time plus the prediction
    /// window (beyond it the GPC sees the whole response and damps it);
    /// 2·10·(nd_max + hp) samples.
    ///
    /// The ladder ends where the detuned loop can no longer sustain an
    /// oscillation the detector counts. With a move penalty `λ` well above
    /// the error weight the GPC's move is an integrator,
    /// `Δv ≈ (Σᵢ gᵢ / λ)(w − ŷ)`, of gain `K ≤ hp / λ` for a step response
    /// `gᵢ` (unit static gain) within its final value; its frequency
    /// response `K / (2 sin(ω/2))` stays below 1, so the loop through a
    /// plant of gain at most 1 has a loop gain below 1 (small gain: no
    /// sustained oscillation), at every `ω ≥ π/P` once `K ≤ 2/P`
    /// (`sin x ≥ 2x/π`). The detector counts half periods up to
    /// `P = window / 10 = 2 (hp + nd_max)`, so the ladder climbs while
    /// `λ0 · 4^steps < hp · P / 2`: an oscillation that outlasts it is not
    /// the tuning's, and the monitor asks for attention.
    pub(crate) fn new(enabled: bool, hp: usize, nd_max: usize, lambda0: f64) -> Self {
        let half_period = 2 * (hp + nd_max);
        let small_gain = (hp * half_period) as f64 / 2.0;
        // Counted by multiplying, never dividing by λ0: a host may trap the
        // division by zero or the overflow of λ0 = 0 or a subnormal λ0
        // (C++ test_fenv_config); ×4 of a subnormal is exact.
        let mut max_steps = 0;
        let mut lambda = lambda0;
        if lambda0 > 0.0 {
            while lambda < small_gain && max_steps < DETUNE_STEPS_MAX {
                lambda *= DETUNE_LAMBDA;
                max_steps += 1;
            }
        }
        // (λ0 = 0: the factor cannot detune; the rate bound still halves.)
        let max_steps = max_steps.max(DETUNE_STEPS_MIN);
        Monitor {
            enabled,
            detector: OscillationDetector::new(OSCILLATION_LOBES * half_period),
            max_steps,
            steps: 0,
            detections: 0,
            oscillating: false,
            episode: false,
            relaxed: false,
            held: false,
            quiet: 0,
            reidentify: false,
        }
    }

    /// The rungs one detection climbs. The first [`DETUNE_STEPS_MIN`]
    /// rungs (λ × 64, `dv_max / 8`: the detuning a loop the defaults are
    /// meant for may need) one at a time: there more detuning is not
    /// always less oscillation (a rate bound cut too far starts a
    /// rate-limited cycle of its own, and a loop detuned past the need
    /// stops exciting the identifier: the `faults` test
    /// `a_plant_gain_change_is_learned` keeps the old map when the first
    /// detection jumps three rungs). Above them the top rung is the
    /// small-gain bound, where no counted oscillation survives: the
    /// detuning that stops the oscillation lies between the rung reached
    /// and the top, and halving the rungs left (rounded up) reaches the
    /// top in `⌈log₂(left + 1)⌉` judgements instead of `left`, each
    /// costing ten lobes of an oscillation the loop keeps up meanwhile.
    /// Undoing goes down one rung at a time ([`Monitor::model_adopted`]).
    fn climb(&self) -> u32 {
        if self.steps < DETUNE_STEPS_MIN {
            1
        } else {
            (self.max_steps - self.steps).div_ceil(2)
        }
    }

    /// Whether identification is to restart now (once per request).
    pub(crate) fn take_reidentify(&mut self) -> bool {
        std::mem::take(&mut self.reidentify)
    }

    /// Detections so far.
    pub(crate) fn detections(&self) -> u32 {
        self.detections
    }

    /// The rate-bound factor of the detuning reached: `2^-steps`.
    pub(crate) fn rate_scale(&self) -> f64 {
        0.5f64.powi(self.steps as i32)
    }

    /// One AUTO sample with a good measurement: the error `e = r − y`, the
    /// noise standard deviation and the reachable output range. The
    /// episode's first detection restarts identification; each further one
    /// (the loop still oscillates a window later) climbs the detuning
    /// ladder ([`Monitor::climb`]); at its top ([`Monitor::new`]), attention. A load is a lobe of mean `|e|` above `max(3σ, 0.5 % range)`:
    /// noise alone gives lobes of 3 samples above 3σ with a probability
    /// near 1e-4, and below half a percent of the range an oscillation
    /// does not matter.
    pub(crate) fn observe(&mut self, e: f64, noise_std: f64, range: f64) -> MonitorAction {
        let mut act = MonitorAction {
            oscillating: false,
            lambda_factor: 1.0,
            attention: false,
        };
        if !self.enabled {
            return act;
        }
        let a = (3.0 * noise_std).max(0.005 * range);
        act.oscillating = self.detector.push(e, a);
        let onset = act.oscillating && !self.oscillating;
        self.oscillating = act.oscillating;
        if onset {
            self.detections = self.detections.saturating_add(1);
        }
        self.quiet = if act.oscillating { 0 } else { self.quiet + 1 };
        if self.episode && self.steps == 0 && self.quiet >= RELAX_AFTER * self.detector.window {
            // Quiet for long with the configured tuning: the episode is over.
            self.quiet = 0;
            self.episode = false;
        }
        if act.oscillating {
            self.held |= self.relaxed;
            if !self.episode {
                // Adaptation after a change of the plant oscillates until
                // the model is right again, and the configured tuning
                // suits the right model: identify again first.
                self.episode = true;
                self.reidentify = true;
                self.detector.clear();
            } else if self.steps < self.max_steps {
                let climb = self.climb();
                self.steps += climb;
                act.lambda_factor = DETUNE_LAMBDA.powi(climb as i32);
                // The next window judges the detuned loop afresh.
                self.detector.clear();
            } else {
                act.attention = true;
            }
        }
        act
    }

    /// A new model was adopted: after four quiet windows it undoes a
    /// detuning step (true when it did).
    pub(crate) fn model_adopted(&mut self) -> bool {
        if !(self.enabled && self.episode && !self.held && self.steps > 0)
            || self.quiet < RELAX_AFTER * self.detector.window
        {
            return false;
        }
        self.quiet = 0;
        self.steps -= 1;
        self.relaxed = true;
        true
    }

    /// The move penalty of the detuning reached, from the configured one.
    pub(crate) fn lambda(&self, lambda0: f64) -> f64 {
        lambda0 * DETUNE_LAMBDA.powi(self.steps as i32)
    }

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        self.detector.save(w);
        w.extend([f64::from(self.steps)]);
        w.extend([f64::from(self.detections)]);
        w.extend([f64::from(u8::from(self.oscillating))]);
        w.extend([f64::from(u8::from(self.episode))]);
        w.extend([f64::from(u8::from(self.relaxed))]);
        w.extend([f64::from(u8::from(self.held))]);
        w.extend([self.quiet as f64]);
        w.extend([f64::from(u8::from(self.reidentify))]);
    }

    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        self.detector.load(r)?;
        self.steps = r.size(self.max_steps as usize)? as u32;
        self.detections = r.count(u64::from(u32::MAX))? as u32;
        self.oscillating = r.flag()?;
        self.episode = r.flag()?;
        self.relaxed = r.flag()?;
        self.held = r.flag()?;
        self.quiet = r.count(1 << 53)?;
        self.reidentify = r.flag()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// White noise never makes an oscillation; a sine of 4σ amplitude in it
    /// does, within five periods and a half.
    #[test]
    fn noise_is_not_an_oscillation_a_sine_is() {
        let mut seed = 12345u64;
        let mut gauss = || {
            // Box–Muller on xorshift draws.
            let mut next = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (u1, u2) = (next(), next());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        };
        let sigma = 0.01;
        let mut d = OscillationDetector::new(600);
        for _ in 0..100_000 {
            assert!(!d.push(sigma * gauss(), 3.0 * sigma));
        }
        let mut d = OscillationDetector::new(600);
        let mut first = None;
        for k in 0..2000u64 {
            let e = 5.0 * sigma * (2.0 * std::f64::consts::PI * k as f64 / 50.0).sin()
                + sigma * gauss();
            if d.push(e, 3.0 * sigma) && first.is_none() {
                first = Some(k);
            }
        }
        let k = first.expect("the sine is detected");
        assert!(k < 5 * 50 + 50, "detected at {k}");
    }

    /// A decaying response (damping 0.3) to a step crosses zero a few
    /// times and is not an oscillation.
    #[test]
    fn a_damped_response_is_not_an_oscillation() {
        let mut d = OscillationDetector::new(600);
        for k in 0..3000 {
            let t = k as f64;
            let e = (-0.3 * 0.2 * t).exp() * (0.2 * t).cos();
            assert!(!d.push(e, 0.005));
        }
    }

    /// The ladder climbs until `λ ≥ hp (hp + nd_max)`, by at least three
    /// steps: hp 22 without dead time from λ 0.1 needs λ × 4^7 ≥ 484.
    #[test]
    fn the_ladder_ends_at_the_small_gain_bound() {
        assert_eq!(Monitor::new(true, 22, 0, 0.1).max_steps, 7);
        assert_eq!(Monitor::new(true, 5, 0, 0.1).max_steps, 4);
        assert_eq!(Monitor::new(true, 5, 0, 1e6).max_steps, DETUNE_STEPS_MIN);
        assert_eq!(Monitor::new(true, 5, 0, 0.0).max_steps, DETUNE_STEPS_MIN);
    }

    /// A detuning step stays while the model that oscillated is in use; a
    /// model adopted after four quiet windows undoes it.
    #[test]
    fn a_step_is_undone_only_by_a_new_model() {
        let mut m = Monitor::new(true, 5, 0, 0.1);
        let window = m.detector.window;
        let mut k = 0u64;
        // A sine of period 20 until the second detection: one step.
        while m.steps == 0 {
            let e = (2.0 * std::f64::consts::PI * k as f64 / 20.0).sin();
            m.observe(e, 0.0, 1.0);
            k += 1;
        }
        assert!(m.episode);
        let climbed = m.steps;
        for _ in 0..RELAX_AFTER * window - 1 {
            m.observe(0.0, 0.0, 1.0);
        }
        assert!(!m.model_adopted(), "adopted before four quiet windows");
        for _ in 0..10 * RELAX_AFTER * window {
            m.observe(0.0, 0.0, 1.0);
        }
        assert_eq!(m.steps, climbed, "undone without a new model");
        assert!(m.model_adopted());
        assert_eq!(m.steps, climbed - 1, "one rung undone");
        assert!(m.relaxed);
    }

    /// An oscillation that no detuning stops climbs the ladder's first
    /// three rungs one at a time and the rest by bisection: hp 22 without
    /// dead time (seven rungs) in 1, 1, 1, 2, 1, 1 rungs (six judgements,
    /// seven rung by rung), hp 60 with dead time 20 (eight rungs from λ
    /// 0.1: λ ≥ 4800) in 1, 1, 1, 3, 1, 1; the move penalty reaches the
    /// small-gain bound, and a further detection requests attention.
    #[test]
    fn the_ladder_is_climbed_by_bisection() {
        for (hp, nd, climbs_expected) in [
            (22, 0, vec![1, 1, 1, 2, 1, 1]),
            (60, 20, vec![1, 1, 1, 3, 1, 1]),
            (5, 0, vec![1, 1, 1, 1]),
        ] {
            let lambda0 = 0.1;
            let mut m = Monitor::new(true, hp, nd, lambda0);
            assert_eq!(m.max_steps, climbs_expected.iter().sum::<u32>());
            let mut climbs = Vec::new();
            let mut k = 0u64;
            while m.steps < m.max_steps {
                let before = m.steps;
                let e = (2.0 * std::f64::consts::PI * k as f64 / 20.0).sin();
                let act = m.observe(e, 0.0, 1.0);
                if m.steps != before {
                    climbs.push(m.steps - before);
                    let factor = DETUNE_LAMBDA.powi((m.steps - before) as i32);
                    assert_eq!(act.lambda_factor, factor);
                }
                k += 1;
                assert!(k < 100_000, "the ladder's top is reached");
            }
            assert_eq!(climbs, climbs_expected, "hp {hp}, nd {nd}");
            assert!(
                m.lambda(lambda0) >= (hp * (hp + nd)) as f64,
                "the small-gain bound"
            );
            // At the top a further detection requests attention.
            let mut attention = false;
            for _ in 0..100_000 {
                let e = (2.0 * std::f64::consts::PI * k as f64 / 20.0).sin();
                k += 1;
                if m.observe(e, 0.0, 1.0).attention {
                    attention = true;
                    break;
                }
            }
            assert!(attention);
        }
    }

    #[test]
    fn state_round_trips() {
        let mut d = OscillationDetector::new(100);
        for k in 0..77 {
            d.push((k as f64 * 0.4).sin(), 0.1);
        }
        let mut w = Vec::new();
        d.save(&mut w);
        let mut back = OscillationDetector::new(100);
        back.load(&mut Words::new(&w)).unwrap();
        assert_eq!(back, d);
    }
}
