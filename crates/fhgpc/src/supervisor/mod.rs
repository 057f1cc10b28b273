//! The adaptation supervisor: when to learn, and when a newly identified
//! model may replace the one the controller uses.
//!
//! Rules (each also stated in the crate docs):
//! 1. **Excitation.** Learning runs only while the output moved by more than
//!    `excitation_threshold` noise standard deviations over the last
//!    `accept_window` samples, or while the model in use mispredicts a still
//!    output persistently (the mean of its one-step errors over the window
//!    beyond `excitation_threshold` standard errors of that mean): a model
//!    whose static map disagrees with where the plant rests would otherwise
//!    hold the loop there for ever, since nothing moves. The noise level is estimated online from the
//!    second difference of `y` (for white noise `E[(Δ²y)²] = 6σ²`; a smooth
//!    plant adds little to it), so a settled loop, which carries no
//!    information about the plant, does not wind the estimator up.
//! 2. **Plausibility.** A candidate model must be finite, strictly stable
//!    (Jury test on `A(z)`), have a non-degenerate static map (its
//!    consequents span more than a millionth of their scale) that is
//!    monotone up to a tenth of its range (its least-squares monotone
//!    projection is that close), input taps that do not nearly cancel
//!    (`Σ|bⱼ| ≤ 41 |Σbⱼ|`, from the largest undershoot of real processes,
//!    20 times the final response) ([`plausibility`]).
//! 3. **No worse.** Over the last `accept_window` samples the candidate,
//!    simulated from the measured inputs alone (output error), must fit the
//!    measured outputs (in squares) no worse than the current model, both
//!    started from the measured outputs before the window and started at
//!    rest on its own static map; four times better when its static gain
//!    has the other sign. One-step prediction is no test for a
//!    predictive controller: on noisy data it favours `Σa → 1` models with a
//!    vanishing input gain. The replaced model is kept as the fallback.
//! 4. **Change.** When the current model's mean square prediction error over
//!    the last `accept_window` samples stays above 10 times its own normal
//!    level (a slow average, floored at the noise variance) for more than a
//!    whole window, the plant has changed: the estimator's covariance is
//!    reset to its bound `covariance_max` (the estimate is kept), once per
//!    episode ([`ChangeDetector`]). The old information would otherwise pin
//!    the well-determined parameters (the pole) to the old plant and push
//!    the misfit into the static map.
//! 5. **Direction.** While the sign of the plant is still the prior's guess,
//!    a command stuck at a limit with the output still is probed
//!    ([`probe`]). The first model accepted on a whole window of
//!    moving data that shows its sign (the same model with its map mirrored
//!    about its value at the window's mean input simulates four times
//!    worse) fixes the sign; from then on rule 2 rejects every candidate of
//!    the other sign.
//!
//! Before the rules, **the outlier test** ([`outlier`]): a good measurement
//! whose one-step error under the model in use is beyond
//! `4.9 · max(1.4826 · median|e|, σₙ √(1 + Σ aᵢ²))` over the window (the
//! normal tail of 1e-6 on a robust scale one spike cannot inflate), and
//! jumps from the last error by √2 times that, is held:
//! the model's prediction takes its place in the histories and it is not
//! learned; it goes back when the next sample is predicted at least as well
//! with it as without it (a load step, a changed plant; a spike is not).
//!
//! [`Supervisor`] holds the rules' state; one sample calls
//! [`Supervisor::screen`] (the outlier test), [`Supervisor::observe`] (rules 1 and 4), then, when the identifier
//! learned, [`Supervisor::accepts`] (rules 2 and 3) and, for an accepted
//! model, [`Supervisor::direction_shown`] (rule 5's confirmation).

mod acceptance_window;
pub(crate) mod outlier;
pub(crate) mod plausibility;
pub(crate) mod probe;
mod statistics;

use hammerstein_rls::FhIdentifier;
use ts_fuzzy::{MonotoneWorkspace, Partition};

use self::acceptance_window::{AcceptanceWindow, SimulationStart, IN_USE};
use self::outlier::OutlierTest;
use self::plausibility::{is_schur_stable, nearly_monotone, taps_nearly_cancel};
use self::statistics::{bounds, range, ChangeDetector, NoiseEstimate, WindowedSse};
use crate::config::refused;
use crate::model::Model;
use crate::persist::Words;
use crate::ring::Ring;
use crate::signals::Signals;
use crate::{Config, ConfigError, LoadError, Tuning};

/// How many times smaller the simulation error of a candidate whose static
/// gain has the other sign must be than the active model's (rule 3): a
/// reversal turns the loop round, so noisy data that merely tolerate it are
/// not enough (early, poorly determined candidates on noisy data were seen
/// to flip a correct model and freeze the loop on the wrong branch).
const SIGN_CHANGE_EVIDENCE: f64 = 4.0;

/// The starts of rule 3's simulations, in the order they are tried.
const STARTS: [SimulationStart; 2] = [SimulationStart::Measured, SimulationStart::Steady];

/// What the supervisor sees of one sample.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Observation {
    /// `y(k)`: the measurement, or the model's prediction when it is bad.
    pub y: f64,
    /// The measurement's quality is GOOD.
    pub good: bool,
    /// This is the first good measurement (the histories start at it).
    pub first: bool,
    /// The input the plant got over the last sample is known.
    pub input_known: bool,
    /// One-step prediction errors `y(k) − ŷ(k)` of the model in use and of
    /// the identifier's candidate.
    pub e_active: f64,
    pub e_candidate: f64,
}

/// What the identifier is to do with the sample (rules 1 and 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Verdict {
    pub learn: bool,
    /// The plant changed: reset the covariance before learning.
    pub plant_changed: bool,
}

/// The adaptation supervisor's state: the statistics of rules 1 and 4, the
/// freeze after synthetic samples, the sign fixed by rule 5, and the
/// workspace of the acceptance tests; allocated once.
#[derive(Debug, Clone)]
pub(crate) struct Supervisor {
    excitation_threshold: f64,
    noise_std: f64,
    accept_window: usize,
    noise: NoiseEstimate,
    /// Recent outputs for the excitation test.
    y_window: Ring,
    sse_active: WindowedSse,
    sse_candidate: WindowedSse,
    change: ChangeDetector,
    outlier: OutlierTest,
    /// Samples left during which learning stays frozen (after a rejected
    /// measurement, whose synthetic history must leave the regressor).
    freeze_left: usize,
    /// Whether the last sample passed the excitation test.
    excited: bool,
    /// Whether the output moved beyond the noise over the window (the first
    /// half of the excitation test).
    moving: bool,
    /// Whether a model learned from moving data fixed the sign of the
    /// plant's static gain (rule 2: no later candidate may reverse it).
    direction_confirmed: bool,
    /// `y(k)` of the sample being judged.
    y: f64,
    /// Samples observed (wrapping), the acceptance window's clock.
    samples: u64,
    /// The acceptance window's data, for the output-error simulations.
    window: AcceptanceWindow,
    /// The output errors of this sample's candidate from both starts, when
    /// [`Supervisor::accepts`] simulated and accepted it.
    candidate_sse: Option<[f64; 2]>,
    /// Workspace of the monotonicity test and of the mirrored map.
    mono_out: Vec<f64>,
    mono_work: MonotoneWorkspace,
}

impl Supervisor {
    pub(crate) fn new(cfg: &Config, tuning: &Tuning) -> Result<Self, ConfigError> {
        let window = tuning.accept_window;
        Ok(Supervisor {
            excitation_threshold: tuning.excitation_threshold,
            noise_std: tuning.noise_std,
            accept_window: window,
            noise: NoiseEstimate::new(),
            y_window: Ring::new(window, 0.0)?,
            sse_active: WindowedSse::new(window)?,
            sse_candidate: WindowedSse::new(window)?,
            change: ChangeDetector::new(),
            outlier: OutlierTest::new(window)?,
            freeze_left: 0,
            excited: false,
            moving: false,
            direction_confirmed: false,
            y: 0.0,
            samples: 0,
            window: AcceptanceWindow::new(
                window,
                cfg.na,
                cfg.nb,
                cfg.n_sets,
                cfg.nd_max.max(cfg.nd),
            )?,
            candidate_sse: None,
            mono_out: dense_kernels::try_filled(cfg.n_sets, 0.0)?,
            mono_work: MonotoneWorkspace::new(cfg.n_sets)
                .map_err(refused("n_sets", "small enough to allocate"))?,
        })
    }

    /// Learning stays frozen for the next `samples` samples (or longer,
    /// when an earlier freeze has more left).
    pub(crate) fn freeze(&mut self, samples: usize) {
        self.freeze_left = self.freeze_left.max(samples);
    }

    /// The outlier test ([`outlier`]) on a good measurement `y` whose
    /// one-step error under the model in use, with output taps `a`, is `e`:
    /// true when `y` is to be held. Its noise floor is `σₙ √(1 + Σ aᵢ²)`,
    /// what measurement noise of the level of [`Supervisor::noise_level`]
    /// alone gives.
    pub(crate) fn screen(&mut self, y: f64, e: f64, a: &[f64]) -> bool {
        let gain_sq = 1.0 + a.iter().map(|x| x * x).sum::<f64>();
        let floor = self.noise_level() * gain_sq.sqrt();
        self.outlier.screen(y, e, &self.sse_active, floor)
    }

    /// The measured value of the last sample, if the outlier test held it.
    pub(crate) fn held_sample(&self) -> Option<f64> {
        self.outlier.held()
    }

    /// This sample's errors with the held value in the history and with
    /// its stand-in: true when the held value was real and goes back.
    pub(crate) fn judge_held(&mut self, e_with: f64, e_without: f64) -> bool {
        self.outlier.judge(e_with, e_without)
    }

    /// A sample without a usable measurement: any outlier episode ends.
    pub(crate) fn screen_interrupted(&mut self) {
        self.outlier.interrupt();
    }

    /// Rules 1 and 4 on one sample: whether to learn from it, and whether
    /// the plant changed.
    pub(crate) fn observe(&mut self, o: &Observation) -> Verdict {
        self.y = o.y;
        self.samples = self.samples.wrapping_add(1);
        let y = o.y;
        if o.first {
            self.y_window.restore(std::iter::repeat(y));
        }
        if o.good {
            self.noise.push(y);
            self.y_window.push(y);
            self.sse_active.push(o.e_active);
            self.sse_candidate.push(o.e_candidate);
        }
        let floor = 1e-9 * (1.0 + y.abs());
        let moved = range(&self.y_window) > self.excitation_threshold * self.noise.std() + floor;
        // Rule 1's second half: a persistent one-step bias of the model in use.
        let sigma = self.noise.std().max(self.noise_std);
        let biased = self.sse_active.is_full()
            && self.sse_active.mean().abs()
                > self.excitation_threshold * sigma / (self.accept_window as f64).sqrt() + floor;
        self.moving = moved;
        self.excited = moved || biased;
        let learn = o.good && o.input_known && self.excited && self.freeze_left == 0;
        // Rule 4: a change of the plant resets the covariance (the estimate
        // is kept), to the identifier's per-parameter bound.
        let plant_changed = learn && {
            let sigma = self.noise_std.max(self.noise.std());
            self.change.push(
                o.e_active,
                self.sse_active.sum_sq(),
                self.sse_active.is_full(),
                self.accept_window,
                sigma * sigma,
            )
        };
        self.freeze_left = self.freeze_left.saturating_sub(1);
        Verdict {
            learn,
            plant_changed,
        }
    }

    /// Rules 2 and 3: the identifier's candidate is plausible and simulates
    /// the window no worse than the model in use.
    pub(crate) fn accepts(
        &mut self,
        cand: &FhIdentifier,
        active: &Model,
        signals: &Signals,
    ) -> bool {
        self.candidate_sse = None;
        if !cand.is_identified() {
            return false;
        }
        let (a, b, d) = (cand.a(), cand.b(), cand.d());
        if !a.iter().chain(b).chain(d).all(|x| x.is_finite())
            || !is_schur_stable(a)
            || taps_nearly_cancel(b)
        {
            return false;
        }
        let (lo, hi) = bounds(d);
        if hi - lo <= 1e-6 * (1.0 + hi.abs().max(lo.abs()))
            || !nearly_monotone(d, hi - lo, &mut self.mono_out, &mut self.mono_work)
        {
            return false;
        }
        // A change of the sign of the static gain needs a map at least half
        // as pronounced as the one in use: a noisy, nearly flat map of the
        // other sign is no evidence that the plant reversed (it would turn
        // the loop round and freeze it on a wrong branch). Once a model
        // learned from moving data has fixed the sign, none may: a process
        // gain does not change sign in operation, while a closed-loop fit of
        // a slow plant under noise can, and a loop turned round by it drives
        // the input to a limit where the output rests and learning stays
        // frozen for good.
        let current = &active.d;
        let (a_first, a_last) = (current[0], current[current.len() - 1]);
        let (a_lo, a_hi) = bounds(current);
        let flips = (d[d.len() - 1] - d[0]) * (a_last - a_first) < 0.0;
        if flips && (self.direction_confirmed || hi - lo < 0.5 * (a_hi - a_lo)) {
            return false;
        }
        if !self.sse_candidate.is_full() {
            return true;
        }
        self.window.load(&signals.mu, &signals.y, self.samples);
        let needed = if flips {
            1.0 / SIGN_CHANGE_EVIDENCE
        } else {
            1.0
        };
        let (y, m, w) = (self.y, active, &mut self.window);
        w.prepare(0, b, d, cand.structure().nd, a.len());
        w.prepare_in_use(&m.b, &m.d, m.nd, m.a.len());
        // From the measured start the candidate must follow the transients;
        // from rest its static map must agree with the data (a slow model
        // started from measured outputs barely moves within the window and
        // would pass on a static map that is far off).
        let mut errors = [0.0; 2];
        let accepted = STARTS.into_iter().enumerate().all(|(i, start)| {
            errors[i] = w.sse(0, a, y, start);
            errors[i] <= needed * w.sse(IN_USE, &m.a, y, start)
        });
        self.candidate_sse = accepted.then_some(errors);
        accepted
    }

    /// The candidate was accepted and is now `adopted`, the model in use:
    /// its errors become the model in use's, and its simulation's
    /// preparation, when it was simulated, the window's model in use.
    pub(crate) fn adopt_candidate(&mut self, adopted: &Model) {
        self.sse_active.copy_from(&self.sse_candidate);
        if self.candidate_sse.is_some() {
            let m = adopted;
            self.window.adopt_trial(&m.b, &m.d, m.nd, m.a.len());
        }
    }

    /// Rule 5's confirmation, after [`Supervisor::accepts`] accepted
    /// `active` (which loaded the window with this sample's data; `adopted`:
    /// the model in use is that candidate, not the one it went back to
    /// when the inverse or the GPC refused it): whether
    /// it was accepted on a whole window of data that show a response (not
    /// by default, not from a bias at rest, which says nothing of the sign)
    /// and show its sign. Once true, no candidate of the other sign is
    /// accepted.
    ///
    /// The sign is shown when the same model with its map mirrored about its
    /// value at the window's mean input `ū` (`d_j → 2 f(ū) − d_j`: the other
    /// sign, equal at `ū`) simulates at least `SIGN_CHANGE_EVIDENCE` times
    /// worse, from both starts. A window whose input hardly moves (the
    /// output settling from its initial state, say) fits either sign; a
    /// model still close to the prior is accepted on it with the prior's
    /// guess of the sign, which must not fix the direction (rule 2 would
    /// lock it in).
    pub(crate) fn direction_shown(
        &mut self,
        active: &Model,
        adopted: bool,
        partition: &Partition,
        u_hist: &Ring,
    ) -> bool {
        if !(self.sse_candidate.is_full() && self.moving) {
            return false;
        }
        let m = active;
        let window = self.accept_window;
        let u_mean = (m.nd..m.nd + window).map(|i| u_hist.get(i)).sum::<f64>() / window as f64;
        let mu = partition.membership(u_mean);
        let level = mu.weights[0] * m.d[mu.index] + mu.weights[1] * m.d[mu.index + 1];
        for (o, d) in self.mono_out.iter_mut().zip(&m.d) {
            *o = 2.0 * level - d;
        }
        let (y, w) = (self.y, &mut self.window);
        w.prepare(0, &m.b, &self.mono_out, m.nd, m.a.len());
        // The model's own errors are the candidate's the acceptance test
        // just found (the same numbers), unless the model in use is another.
        let own = self.candidate_sse.filter(|_| adopted);
        if own.is_none() {
            w.prepare_in_use(&m.b, &m.d, m.nd, m.a.len());
        }
        let shown = STARTS.into_iter().enumerate().all(|(i, start)| {
            let mirrored = w.sse(0, &m.a, y, start);
            let own = match own {
                Some(errors) => errors[i],
                None => w.sse(IN_USE, &m.a, y, start),
            };
            mirrored >= SIGN_CHANGE_EVIDENCE * own
        });
        if shown {
            self.direction_confirmed = true;
        }
        shown
    }

    /// Identification restarted (rule 5's reversal): the error statistics
    /// describe the old estimate; learning waits `freeze` samples.
    pub(crate) fn restart(&mut self, freeze: usize) {
        self.sse_active.clear();
        self.sse_candidate.clear();
        self.freeze_left = freeze;
    }

    /// Whether the last sample passed the excitation test (rule 1).
    pub(crate) fn excited(&self) -> bool {
        self.excited
    }

    /// Whether the output moved beyond the noise over the window.
    pub(crate) fn moving(&self) -> bool {
        self.moving
    }

    /// The measurement noise standard deviation: the online estimate,
    /// floored at the configured `noise_std`.
    pub(crate) fn noise_level(&self) -> f64 {
        self.noise.std().max(self.noise_std)
    }

    /// Smallest output change that counts as a response.
    pub(crate) fn response_threshold(&self) -> f64 {
        self.excitation_threshold * self.noise.std().max(self.noise_std)
    }

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        w.extend(self.noise.words().iter().copied());
        w.extend(self.y_window.iter());
        self.sse_active.save(w);
        self.sse_candidate.save(w);
        w.extend(self.change.words().iter().copied());
        w.extend([self.freeze_left as f64]);
        w.extend([if self.direction_confirmed { 1.0 } else { 0.0 }]);
        self.outlier.save(w);
    }

    pub(crate) fn load(&mut self, r: &mut Words<'_>, max_freeze: usize) -> Result<(), LoadError> {
        self.noise =
            NoiseEstimate::from_words([r.finite()?, r.finite()?, r.finite()?, r.finite()?]);
        self.y_window.load(r)?;
        self.sse_active.load(r)?;
        self.sse_candidate.load(r)?;
        self.change = ChangeDetector::from_words([r.finite()?, r.finite()?, r.finite()?]);
        self.freeze_left = r.size(max_freeze)?;
        self.direction_confirmed = r.flag()?;
        // Format 5 had no outlier episode: nothing held, as that version
        // restored it.
        if r.version() >= 6 {
            self.outlier.load(r)?;
        }
        Ok(())
    }
}
