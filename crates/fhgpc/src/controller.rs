//! The adaptive controller of the seed's Fig 4.1, one sample at a time: the
//! composition of its components and the data flow of one sample.

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, InverseSettings};
use gpc_toeplitz::QpStatus;
use std::time::{Duration, Instant};
use ts_fuzzy::Partition;

use crate::actuation::{Actuation, Move};
use crate::config::refused;
use crate::fallback::Fallback;
use crate::identification::Identification;
use crate::measurement::{is_finite_bits, is_nan_bits, is_within};
use crate::model::{predict, Models, Prior};
use crate::monitor::Monitor;
use crate::regulator::Regulator;
use crate::signals::Signals;
use crate::supervisor::probe::{DirectionProbe, ProbeAction, ProbeInput, ProbePlan};
use crate::supervisor::{Observation, Supervisor};
use crate::{
    flags, Config, ConfigError, Diagnostics, InputError, Mode, Quality, StepInput, StepOutput,
    StepStatus, Tuning, MAX_MAGNITUDE,
};

/// The fuzzy Hammerstein GPC (Fig 4.1 of the seed), whole: identification,
/// adaptive inverse, constrained GPC, actuator handling and the safety
/// layer of the C contract.
///
/// Everything is allocated in [`Controller::new`]; [`Controller::step_ex`]
/// and the other per-sample calls allocate nothing and never panic, also on
/// a controller made by [`Controller::load`] or `clone`.
///
/// ```
/// use fhgpc::{Config, Controller};
/// let cfg = Config { nd: 3, hp: 10, hc: 2, dv_max: 0.1, ..Config::default() };
/// let mut c = Controller::new(cfg).unwrap();
/// let out = c.step(0.5, 0.0).unwrap();
/// assert!(out.u >= cfg.u_min && out.u <= cfg.u_max);
/// ```
#[derive(Debug, Clone)]
pub struct Controller {
    pub(crate) cfg: Config,
    pub(crate) tuning: Tuning,
    pub(crate) partition: Partition,
    /// What the plant got, the GPC's `v`, the measured output.
    pub(crate) signals: Signals,
    pub(crate) supervisor: Supervisor,
    pub(crate) identification: Identification,
    /// Rule 5 of the supervisor, which acts on the loop itself.
    pub(crate) probe: DirectionProbe,
    pub(crate) probe_plan: ProbePlan,
    /// The model in use and its fallback, handed to the inverse and the GPC.
    pub(crate) models: Models,
    pub(crate) inverse: AdaptiveInverse,
    pub(crate) regulator: Regulator,
    pub(crate) fallback: Fallback,
    pub(crate) actuation: Actuation,
    /// The loop performance monitor (sustained oscillation in AUTO).
    pub(crate) monitor: Monitor,
    /// The last output, and the prediction of the next measurement.
    pub(crate) last: StepOutput,
    pub(crate) y_pred_next: f64,
    pub(crate) diag: Diagnostics,
}

impl Controller {
    /// A controller with the default [`Tuning`].
    pub fn new(config: Config) -> Result<Self, ConfigError> {
        Self::with_tuning(config, Tuning::default())
    }

    /// Validates everything once and allocates every buffer; an
    /// [`ND_UNKNOWN`](crate::ND_UNKNOWN) bound is resolved here, once
    /// ([`Config::resolved`]), and the controller runs with (and saves and
    /// reports) the number.
    pub fn with_tuning(config: Config, tuning: Tuning) -> Result<Self, ConfigError> {
        config.validate()?;
        tuning.validate()?;
        let cfg = config.resolved();
        let partition = Partition::uniform(cfg.u_min, cfg.u_max, cfg.n_sets)
            .map_err(refused("u_max", "far enough above u_min for n_sets cores"))?;
        let nd_max = cfg.nd_max.max(cfg.nd);
        let prior = Prior::new(&cfg, &tuning, &partition)?;
        let identification = Identification::new(&cfg, &tuning, &partition, &prior)?;
        let probe_plan = ProbePlan::new(&cfg, &tuning);
        let models = Models::new(&prior, cfg.nd)?;
        let inverse = AdaptiveInverse::new(
            partition
                .try_clone()
                .map_err(refused("n_sets", "allocated"))?,
            &prior.d,
            AdaptiveSettings {
                xi: cfg.xi,
                inverse: InverseSettings::default(),
                ..AdaptiveSettings::default()
            },
        )
        .map_err(refused("xi", "in [0, 2)"))?;
        let regulator = Regulator::new(&cfg, &tuning, &models.active)?;
        let actuation = Actuation::new(&cfg, &tuning)?;

        let n_v = nd_max + cfg.nb + cfg.na + 2;
        // The simulation test of rule 3 reaches a window further back.
        let n_io = n_v + tuning.accept_window;
        let v0 = inverse.forward_model().forward(cfg.u_init).unwrap_or(0.0);
        let signals = Signals::new(n_io, n_v, cfg.u_init, v0, &partition)?;
        let mut c = Controller {
            tuning,
            partition,
            signals,
            supervisor: Supervisor::new(&cfg, &tuning)?,
            identification,
            probe: DirectionProbe::new(&probe_plan),
            probe_plan,
            models,
            inverse,
            regulator,
            fallback: Fallback::new(cfg.hc)?,
            actuation,
            monitor: Monitor::new(tuning.oscillation_monitor, cfg.hp, nd_max, cfg.lambda),
            last: StepOutput {
                u: cfg.u_init,
                fallback_level: 0,
                flags: 0,
                status: StepStatus::Ok,
            },
            y_pred_next: f64::NAN,
            diag: Diagnostics {
                steps: 0,
                w: 0.0,
                v: v0,
                dv: 0.0,
                u: cfg.u_init,
                y_pred: 0.0,
                prediction_error: 0.0,
                nd_estimate: cfg.nd,
                qp_iterations: 0,
                mip_nodes: 0,
                flags: 0,
                oscillations: 0,
            },
            cfg,
        };
        c.refresh_model();
        Ok(c)
    }

    /// The configuration it was built with, resolved ([`Config::resolved`]).
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The tuning it was built with.
    pub fn tuning(&self) -> &Tuning {
        &self.tuning
    }

    /// One sample with GOOD quality, AUTO mode and the input as commanded:
    /// `y = y(k)`, `setpoint = r(k)`; returns `u(k)`.
    pub fn step(&mut self, setpoint: f64, y: f64) -> Result<StepOutput, InputError> {
        self.step_ex(&StepInput {
            setpoint,
            y,
            ..StepInput::default()
        })
    }

    /// A call rejected before anything is done: the last output held, the
    /// state kept, and the diagnostics describe this call (`flag` alone,
    /// with SATURATED when the held output sits at a limit).
    fn reject(&mut self, reason: &'static str, flag: u32) -> InputError {
        let held = StepOutput {
            u: self.last.u,
            fallback_level: 0,
            flags: flag | (self.last.flags & flags::SATURATED),
            status: StepStatus::Ok,
        };
        self.diag.flags = held.flags;
        self.diag.u = held.u;
        InputError { reason, held }
    }

    /// A call the host got wrong in a way the typed [`StepInput`] cannot
    /// express (an unknown mode or quality code from C): rejected with
    /// [`flags::INPUT_REJECT`], the last output held, the state kept.
    pub fn reject_input(&mut self, reason: &'static str) -> InputError {
        self.reject(reason, flags::INPUT_REJECT)
    }

    /// One sample (the C contract's "DCS-grade step"). The data flow, in
    /// order:
    ///
    /// 1. Validate the inputs by their bits (no floating-point exception on
    ///    any value), quality before value: an applied input outside the
    ///    actuator range → [`InputError`] ([`flags::INPUT_REJECT`]), state
    ///    unchanged. With BAD/UNCERTAIN quality `y` is not inspected. A
    ///    NaN/inf/`|x| > 1e12` set point, or such a `y` with GOOD quality:
    ///    in AUTO with GOOD quality → [`InputError`]
    ///    ([`flags::MEASUREMENT_REJECT`]), state unchanged, last output
    ///    held; otherwise (the measurement already BAD, or MANUAL/TRACK,
    ///    where the set point is not used) the sample runs, with an
    ///    unusable `y` as a BAD one, so time does not slip and `u_applied`
    ///    is tracked; its output comes back as the [`InputError`]'s.
    /// 2. Actuation: what the plant got over the last sample (`u_applied`,
    ///    or the command when NaN in AUTO, through the backlash model);
    ///    the signal histories record it.
    /// 3. The measurement: BAD/UNCERTAIN quality is replaced by the model's
    ///    prediction, and learning is frozen until that synthetic sample has
    ///    left the regressor. A good one whose one-step error is beyond
    ///    4.9 robust deviations of the model's recent errors, and jumps
    ///    from the last error by √2 times that, is held
    ///    ([`flags::OUTLIER`]): the prediction takes its place in every
    ///    history and it is not learned; when the next sample is predicted
    ///    at least as well with it as without it, it was real (a load step,
    ///    a changed plant) and goes back into the history
    ///    ([`crate::supervisor`]'s outlier test).
    /// 4. Supervisor (rules 1, 4), identification, supervisor (rules 2, 3,
    ///    5), the model in use handed to the inverse and the GPC.
    /// 5. AUTO: the regulator's constrained move on `Δv` under the
    ///    actuator's limits mapped into the v-domain (4.84–4.86), the
    ///    fallback ladder, the actuation of `v` (inverse, backlash,
    ///    clipping), the inverse's learning; MANUAL/TRACK: track the applied
    ///    input.
    pub fn step_ex(&mut self, input: &StepInput) -> Result<StepOutput, InputError> {
        // the clock is read only with a budget (Tuning::time_budget_us)
        if self.tuning.time_budget_us > 0 {
            let budget = Duration::from_micros(u64::from(self.tuning.time_budget_us));
            let deadline = Some(Instant::now() + budget);
            self.regulator.set_deadline(deadline);
            self.actuation.set_deadline(deadline);
        }
        let applied = if is_nan_bits(input.u_applied) {
            None
        } else if !is_finite_bits(input.u_applied)
            || !(self.cfg.u_min..=self.cfg.u_max).contains(&input.u_applied)
        {
            return Err(self.reject(
                "u_applied is infinite or outside [u_min, u_max]",
                flags::INPUT_REJECT,
            ));
        } else {
            Some(input.u_applied)
        };
        let auto = input.mode == Mode::Auto;
        let quality_good = input.quality == Quality::Good;
        let y_invalid = quality_good && !is_within(input.y, MAX_MAGNITUDE);
        let invalid = if !is_within(input.setpoint, MAX_MAGNITUDE) {
            Some("set point is NaN, infinite or beyond 1e12")
        } else if y_invalid {
            Some("measurement is NaN, infinite or beyond 1e12")
        } else {
            None
        };
        if let (Some(reason), true) = (invalid, auto && quality_good) {
            return Err(self.reject(reason, flags::MEASUREMENT_REJECT));
        }
        // Outside AUTO the set point is not used, and with BAD quality the
        // output is held: the sample runs, on the model's prediction where
        // y is unusable.
        let out = self.sample(input, applied, auto, quality_good && !y_invalid);
        match invalid {
            Some(reason) => {
                self.last.flags |= flags::MEASUREMENT_REJECT;
                self.diag.flags = self.last.flags;
                Err(InputError {
                    reason,
                    held: self.last,
                })
            }
            None => Ok(out),
        }
    }

    /// One sample of validated inputs; `good` is false for a measurement
    /// that is not to be used (BAD/UNCERTAIN quality or an invalid value).
    fn sample(
        &mut self,
        input: &StepInput,
        applied: Option<f64>,
        auto: bool,
        good: bool,
    ) -> StepOutput {
        // The command of the last sample is known in AUTO; outside AUTO an
        // unknown applied input is held as the last output but not learned.
        let input_known = applied.is_some() || auto;
        let (u_plant_prev, overridden) = self
            .actuation
            .apply(applied.unwrap_or(self.actuation.command()));
        // The GPC's history is rebuilt from what the plant really got.
        let v_of_u = (overridden || !auto).then(|| {
            self.inverse
                .forward_model()
                .forward(u_plant_prev)
                .unwrap_or(self.signals.v.get(0))
        });
        self.signals
            .record_input(u_plant_prev, v_of_u, &self.partition);

        let first = good && self.signals.start_at(input.y);
        let mut out_flags = 0;
        let mut y_pred_active = self
            .models
            .active
            .predict(&self.signals.mu, &self.signals.y);
        let held = if good {
            let (held, y_pred) = self.screen_measurement(input.y, y_pred_active);
            y_pred_active = y_pred;
            held
        } else {
            self.supervisor.screen_interrupted();
            false
        };
        let y = if !good {
            out_flags |= flags::MEASUREMENT_REJECT | flags::ADAPTATION_FROZEN;
            // Time advances with the model's own prediction.
            let m = &self.models.active;
            self.supervisor.freeze(m.nd + self.cfg.nb + self.cfg.na + 1);
            y_pred_active
        } else if held {
            out_flags |= flags::OUTLIER;
            y_pred_active
        } else {
            input.y
        };
        // No prediction before the first sample: y_pred = y, error 0, so
        // every diagnostic is a finite number a DCS tag can hold. A held
        // outlier's error is reported as measured.
        self.diag.prediction_error = if is_nan_bits(self.y_pred_next) {
            0.0
        } else if good {
            input.y - self.y_pred_next
        } else {
            y - self.y_pred_next
        };

        let cand = self.identification.current();
        let y_pred_cand = predict(
            cand.a(),
            cand.b(),
            cand.d(),
            cand.structure().nd,
            &self.signals.mu,
            &self.signals.y,
        );
        let verdict = self.supervisor.observe(&Observation {
            y,
            good: good && !held,
            first,
            input_known,
            e_active: y - y_pred_active,
            e_candidate: y - y_pred_cand,
        });
        if verdict.learn {
            let p = self.tuning.covariance_max.max(self.cfg.p0);
            let restart = verdict.plant_changed || self.monitor.take_reidentify();
            self.identification.learn(u_plant_prev, y, restart, p);
            self.adopt_if_acceptable();
        } else {
            out_flags |= flags::ADAPTATION_FROZEN;
            self.identification.observe(u_plant_prev, y);
        }
        self.signals.push_output(y);
        if !(auto && good) {
            self.probe.abort();
        }

        let result = if !auto {
            self.track(applied.unwrap_or(self.last.u), out_flags)
        } else if !good {
            self.hold(out_flags)
        } else {
            self.auto_move(input.setpoint, out_flags)
        };
        self.y_pred_next = self.models.active.predict_ahead(
            &self.partition,
            &self.signals.mu,
            &self.signals.y,
            self.actuation.target(),
        );
        self.diag.y_pred = self.y_pred_next;
        self.diag.nd_estimate = self.models.active.nd;
        self.diag.steps += 1;
        self.diag.flags = result.flags;
        self.diag.u = result.u;
        self.last = result;
        result
    }

    /// The outlier test on a good measurement `y` with the active model's
    /// prediction `y_pred` ([`crate::supervisor`]): a sample held at the last
    /// step is judged first (the history with it against the one with its
    /// stand-in, whichever predicts `y` better is kept), then `y` itself is
    /// screened. Returns whether `y` is held and the prediction from the
    /// history kept.
    fn screen_measurement(&mut self, y: f64, y_pred: f64) -> (bool, f64) {
        let mut y_pred = y_pred;
        if let Some(measured) = self.supervisor.held_sample() {
            let stand_in = self.signals.y.get(0);
            self.signals.y.set_newest(measured);
            let with = self
                .models
                .active
                .predict(&self.signals.mu, &self.signals.y);
            if self.supervisor.judge_held(y - with, y - y_pred) {
                // The identifier's regressor took the stand-in: it learns
                // again once that has left (y(k−1) … y(k−na)).
                self.supervisor.freeze(self.cfg.na);
                y_pred = with;
            } else {
                self.signals.y.set_newest(stand_in);
            }
        }
        let held = self.supervisor.screen(y, y - y_pred, &self.models.active.a);
        (held, y_pred)
    }

    /// The identifier's candidate replaces the model in use if the
    /// supervisor accepts it (rules 2 and 3); rule 5's sign is confirmed by
    /// a model accepted on data that show it.
    fn adopt_if_acceptable(&mut self) {
        let cand = self.identification.current();
        if !self
            .supervisor
            .accepts(cand, &self.models.active, &self.signals)
        {
            return;
        }
        self.models
            .replace(cand.a(), cand.b(), cand.d(), cand.structure().nd);
        self.supervisor.adopt_candidate(&self.models.active);
        if self.monitor.model_adopted() {
            let _ = self.regulator.detune(self.monitor.lambda(1.0));
        }
        let adopted = self.refresh_model();
        if self.supervisor.direction_shown(
            &self.models.active,
            adopted,
            &self.partition,
            &self.signals.u,
        ) {
            self.probe.confirm();
        }
    }

    /// Hands the active model to the inverse and the GPC; false when they
    /// refused it and the previous one is back in use.
    pub(crate) fn refresh_model(&mut self) -> bool {
        if self.inverse.set_forward(&self.models.active.d).is_err()
            || self.regulator.set_model(&self.models.active).is_err()
        {
            // The active model was checked finite and stable; should the
            // inverse or the GPC still refuse it, go back to the previous one.
            self.models.revert();
            let _ = self.inverse.set_forward(&self.models.active.d);
            let _ = self.regulator.set_model(&self.models.active);
            return false;
        }
        true
    }

    /// AUTO with a good measurement: reference, probe, constrained move,
    /// fallback, actuation.
    fn auto_move(&mut self, setpoint: f64, out_flags: u32) -> StepOutput {
        let y = self.signals.y.get(0);
        let mut out_flags = out_flags;
        let attention = self.watch(setpoint - y, &mut out_flags);
        let (w, w_gpc) =
            self.regulator
                .reference(setpoint, self.supervisor.excited(), self.models.active.nd);
        self.diag.w = w;
        let probe_input = ProbeInput {
            at_limit: self.actuation.at_limit(),
            moving: self.supervisor.moving(),
            error: w - y,
            y,
            threshold: self.supervisor.response_threshold(),
            model_sign: self.models.active.gain_sign(),
        };
        match self.probe.step(&self.probe_plan, &probe_input) {
            ProbeAction::Hold(u) => return self.probe_move(u, out_flags),
            ProbeAction::Reverse => self.reverse_direction(),
            ProbeAction::None => {}
        }
        let v_prev = self.signals.v.get(0);
        let mut limits = self.actuation.v_limits(
            &self.inverse,
            self.signals.u.get(0),
            v_prev,
            self.cfg.y_min,
            self.cfg.y_max,
        );
        // The detuned rate bound never below the step back into the range:
        // a `v` left outside it by a new model must be able to return.
        let outside = (limits.limits.v_min - v_prev).max(v_prev - limits.limits.v_max);
        limits.limits.dv_max = (limits.limits.dv_max * self.monitor.rate_scale())
            .max(outside.min(limits.limits.dv_max));
        if let Some([(u_lo, v_lo), (u_hi, v_hi)]) = limits.ends {
            self.regulator
                .weigh_actuator_move(limits.slope, (v_hi - v_lo) / (u_hi - u_lo));
        }
        let l = limits.limits;
        let outcome = self.regulator.constrained_move(&self.signals, w_gpc, &l);
        let (dv, level, status) = match outcome {
            Ok(o) if o.status == QpStatus::Optimal => {
                self.diag.qp_iterations = o.iterations as u32;
                if o.slack_active() {
                    out_flags |= flags::OUTPUT_SOFTENED;
                }
                self.fallback.planned(self.regulator.gpc().plan());
                (o.dv, 0, StepStatus::Ok)
            }
            other => {
                if let Ok(o) = other {
                    self.diag.qp_iterations = o.iterations as u32;
                }
                out_flags |= flags::FALLBACK;
                let (dv, level) = self
                    .fallback
                    .failed_move(v_prev, l.dv_max, l.v_min, l.v_max);
                (dv, level, StepStatus::Numerical)
            }
        };
        if dv.abs() >= l.dv_max * (1.0 - 1e-9) {
            out_flags |= flags::RATE_LIMITED;
        }
        let mv = Move {
            v: v_prev + dv,
            v_prev,
            w_gpc,
            limits,
            level,
            status,
            flags: out_flags,
        };
        let c = self.actuation.command_for(
            &mv,
            &self.inverse,
            self.regulator.gpc(),
            &mut self.fallback,
        );
        self.diag.mip_nodes = c.nodes;
        if c.flags & flags::FALLBACK == 0 {
            self.fallback.solved();
        }
        let _ = self.inverse.adapt(c.v, c.u_plant, c.v_plant);
        self.record_move(c.u, c.u_plant, c.v);
        StepOutput {
            u: c.u,
            fallback_level: if attention { 3 } else { c.level },
            flags: c.flags,
            status: c.status,
        }
    }

    /// The loop monitor on the control error `e = r − y`: flags an
    /// oscillation and applies its detuning. True when it requests
    /// attention (every detuning step spent, still oscillating).
    fn watch(&mut self, e: f64, out_flags: &mut u32) -> bool {
        let d = &self.models.active.d;
        let range = d.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x))
            - d.iter().fold(f64::INFINITY, |m, &x| m.min(x));
        let act = self
            .monitor
            .observe(e, self.supervisor.noise_level(), range);
        if act.oscillating {
            *out_flags |= flags::OSCILLATION;
        }
        self.diag.oscillations = self.monitor.detections();
        if act.lambda_factor != 1.0 {
            // A λ the GPC refuses (it cannot for a larger finite one) keeps
            // the old one; the rate bound still tightens.
            let _ = self.regulator.detune(self.monitor.lambda(1.0));
        }
        act.attention
    }

    /// The sample's move, in every mode: the command, the actuator output
    /// it gives, and the `v` the GPC's history continues from.
    fn record_move(&mut self, u: f64, u_plant: f64, v: f64) {
        self.diag.dv = v - self.signals.v.get(0);
        self.diag.v = v;
        self.signals.push_v(v);
        self.actuation.commit(u, u_plant);
    }

    /// The direction probe's sample: the command held at the probe's input
    /// (within the rate limit), the GPC's history following what the plant
    /// gets, as in TRACK.
    fn probe_move(&mut self, u_probe: f64, out_flags: u32) -> StepOutput {
        let mut out_flags = out_flags | flags::PROBING;
        // Towards the probe's input no faster than |Δv| <= dv_max allows
        // through the model's local slope (4.85): the probe is an
        // experiment, not an exemption from the limits.
        let v_prev = self.signals.v.get(0);
        let dv_max = self.cfg.dv_max;
        let f = self.inverse.forward_model();
        let k = f.local_gain(self.actuation.target()).unwrap_or(1.0).abs();
        let u_cmd = self.actuation.command();
        let du = if k * (u_probe - u_cmd).abs() <= dv_max {
            f64::INFINITY
        } else {
            dv_max / k
        };
        let u_step = u_cmd + (u_probe - u_cmd).clamp(-du, du);
        let u = self.actuation.clip(u_step, &mut out_flags);
        let u_plant = self.actuation.plant_input(u);
        let v_plant = f.forward(u_plant).unwrap_or(v_prev);
        self.record_move(
            u,
            u_plant,
            v_prev + (v_plant - v_prev).clamp(-dv_max, dv_max),
        );
        self.diag.qp_iterations = 0;
        self.diag.mip_nodes = 0;
        StepOutput {
            u,
            fallback_level: 0,
            flags: out_flags,
            status: StepStatus::Ok,
        }
    }

    /// Rule 5's verdict "reverse acting": identification restarts from the
    /// mirrored prior, which becomes the model in use. Learning waits until
    /// the new identifier's regressor holds real data again.
    fn reverse_direction(&mut self) {
        if !self.identification.reverse() {
            return;
        }
        // No data-learned model was accepted (else the direction would be
        // known): the active model is the prior; mirror its map.
        self.models.active.d.reverse();
        self.models.previous.assign(&self.models.active);
        self.refresh_model();
        let c = &self.cfg;
        self.supervisor
            .restart(c.nd_max.max(c.nd) + c.nb + c.na + 1);
    }

    /// A rejected measurement: the last output again, the plan kept.
    fn hold(&mut self, out_flags: u32) -> StepOutput {
        self.signals.push_v(self.signals.v.get(0));
        self.diag.dv = 0.0;
        StepOutput {
            u: self.last.u,
            fallback_level: 0,
            flags: out_flags | (self.last.flags & (flags::SATURATED)),
            status: StepStatus::Ok,
        }
    }

    /// MANUAL/TRACK: the output is the applied input; the GPC's history and
    /// the reference filter follow the plant so the return to AUTO is
    /// bumpless.
    fn track(&mut self, u_applied: f64, mut out_flags: u32) -> StepOutput {
        let y = self.signals.y.get(0);
        self.regulator.track(y);
        self.diag.w = y;
        let u = self.actuation.clamp(u_applied, &mut out_flags);
        let u_plant = self.actuation.plant_input(u);
        let v = self
            .inverse
            .forward_model()
            .forward(u_plant)
            .unwrap_or(self.signals.v.get(0));
        self.record_move(u, u_plant, v);
        self.fallback.reset();
        self.actuation.forget_plan();
        StepOutput {
            u,
            fallback_level: 0,
            flags: out_flags,
            status: StepStatus::Ok,
        }
    }

    /// Bumpless transfer: the input actually applied since the last step
    /// (manual mode, override). NaN means "as commanded"; outside
    /// `[u_min, u_max]` or infinite is rejected with the state unchanged.
    pub fn set_applied_input(&mut self, u_applied: f64) -> Result<(), InputError> {
        if is_nan_bits(u_applied) {
            return Ok(());
        }
        if !is_finite_bits(u_applied) || !(self.cfg.u_min..=self.cfg.u_max).contains(&u_applied) {
            return Err(InputError {
                reason: "u_applied is infinite or outside [u_min, u_max]",
                held: self.last,
            });
        }
        self.actuation.set_command(u_applied);
        self.last.u = u_applied;
        Ok(())
    }

    /// The model in use: `a` (na), `b` (nb, `Σb = 1 − Σa`), `d` (n_sets).
    pub fn model(&self) -> (&[f64], &[f64], &[f64]) {
        let m = &self.models.active;
        (&m.a, &m.b, &m.d)
    }

    /// The cores of the fuzzy sets, evenly spaced over `[u_min, u_max]`.
    pub fn cores(&self) -> &[f64] {
        self.partition.cores()
    }

    /// The diagnostics of the last sample.
    pub fn diagnostics(&self) -> Diagnostics {
        self.diag
    }

    /// Forgets everything learned and starts again from the prior, with the
    /// input at `u_init` (the configuration is kept).
    pub fn reset(&mut self) {
        if let Ok(fresh) = Controller::with_tuning(self.cfg, self.tuning) {
            *self = fresh;
        }
    }
}
