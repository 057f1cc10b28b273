//! The adaptive controller of the seed's Fig 4.1, one sample at a time.

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, InverseSettings};
use gpc_toeplitz::{
    Gpc, GpcSettings, Horizons, Limits, ModelDims, Past, QpSettings, QpStatus, Reference,
    ReferenceFilter,
};
use hammerstein_rls::{
    CovarianceBound, DeadTimeBank, DeadTimeSettings, FhIdentifier, IdentifierSettings, RlsSettings,
    Structure, UpdateReport, VariableForgetting,
};
use miqp_actuator::{Actuator, Backlash};
use ts_fuzzy::{monotone_projection_into, Direction, MonotoneWorkspace, Partition};

use crate::backlash_plan::{BacklashPlan, PlanOutcome};
use crate::history::History;
use crate::measurement::{is_finite_bits, is_nan_bits, is_within};
use crate::persist::{decode, encode, LoadError, Words};
use crate::probe::{DirectionProbe, ProbeAction, ProbeInput, ProbePlan};
use crate::supervisor::{
    is_schur_stable, range, taps_nearly_cancel, ChangeDetector, NoiseEstimate, WindowedSse,
};
use crate::window::{SimulationStart, Window};
use crate::{
    flags, Config, ConfigError, Diagnostics, InputError, Mode, Quality, StepInput, StepOutput,
    StepStatus, Tuning, MAX_MAGNITUDE,
};

/// Consecutive fallback samples after which the output requests MANUAL
/// (`FHGPC_FALLBACK_MANUAL_AFTER`).
pub const FALLBACK_MANUAL_AFTER: u32 = 10;

/// The identified model the controller uses: `a`, `b` at unity gain, the
/// consequents `d` and the dead time.
#[derive(Debug, Clone, PartialEq)]
struct Model {
    a: Vec<f64>,
    b: Vec<f64>,
    d: Vec<f64>,
    nd: usize,
}

impl Model {
    /// Copies without allocating (a derived `clone_from` would allocate).
    fn assign(&mut self, other: &Model) {
        self.copy_from(&other.a, &other.b, &other.d, other.nd);
    }

    fn copy_from(&mut self, a: &[f64], b: &[f64], d: &[f64], nd: usize) {
        self.a.copy_from_slice(a);
        self.b.copy_from_slice(b);
        self.d.copy_from_slice(d);
        self.nd = nd;
    }

    /// `ŷ(k)` from `u_hist(0) = u(k−1)` and `y_hist(0) = y(k−1)`.
    fn predict(&self, partition: &Partition, u_hist: &History, y_hist: &History) -> f64 {
        let (u, y) = (|m| u_hist.get(m), |i| y_hist.get(i));
        predict_with(&self.a, &self.b, &self.d, self.nd, partition, u, y)
    }

    /// `ŷ(k+1|k)` once `y(k)` is in `y_hist` and `u(k) = u_now` is decided
    /// (but not yet in `u_hist`).
    fn predict_ahead(
        &self,
        partition: &Partition,
        u_hist: &History,
        y_hist: &History,
        u_now: f64,
    ) -> f64 {
        let u = |m: usize| if m == 0 { u_now } else { u_hist.get(m - 1) };
        predict_with(&self.a, &self.b, &self.d, self.nd, partition, u, |i| {
            y_hist.get(i)
        })
    }
}

/// Online identification with a fixed or an estimated dead time.
#[derive(Debug, Clone)]
enum Identification {
    Fixed(Box<FhIdentifier>),
    Bank(Box<DeadTimeBank>),
}

impl Identification {
    fn current(&self) -> &FhIdentifier {
        match self {
            Identification::Fixed(id) => id,
            Identification::Bank(bank) => bank.chosen(),
        }
    }

    fn update(&mut self, u: f64, y: f64) -> Option<UpdateReport> {
        match self {
            Identification::Fixed(id) => id.update(u, y).ok(),
            Identification::Bank(bank) => bank.update(u, y).ok().map(|r| r.chosen),
        }
    }

    fn reset_covariance(&mut self, p: f64) {
        let _ = match self {
            Identification::Fixed(id) => id.reset_covariance(p),
            Identification::Bank(bank) => bank.reset_covariance(p),
        };
    }

    fn observe(&mut self, u: f64, y: f64) {
        let _ = match self {
            Identification::Fixed(id) => id.observe(u, y),
            Identification::Bank(bank) => bank.observe(u, y),
        };
    }
}

/// The fuzzy Hammerstein GPC (Fig 4.1 of the seed), whole: identification,
/// adaptive inverse, constrained GPC, actuator handling and the safety
/// layer of ABI.md.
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
    cfg: Config,
    tuning: Tuning,
    partition: Partition,
    ident: Identification,
    /// The identifier started from the mirrored (decreasing) prior, swapped
    /// in when the direction probe finds a reverse-acting plant (rule 5);
    /// `None` with the probe off.
    mirrored: Option<Box<Identification>>,
    probe: DirectionProbe,
    probe_plan: ProbePlan,
    /// The model in use and the one it replaced (the fallback model).
    active: Model,
    previous: Model,
    inverse: AdaptiveInverse,
    gpc: Gpc,
    filter: ReferenceFilter,
    backlash: Option<Backlash>,
    /// The backlash MIQP (backlash with a finite command rate limit).
    backlash_plan: Option<BacklashPlan>,
    /// Plant-side input (actuator output) `u(k−1), u(k−2), …`.
    u_hist: History,
    /// Virtual input `v(k−1), v(k−2), …`.
    v_hist: History,
    /// Output `y(k−1), y(k−2), …` (before the push of the current sample).
    y_hist: History,
    /// Recent outputs for the excitation test.
    y_window: History,
    noise: NoiseEstimate,
    sse_active: WindowedSse,
    sse_candidate: WindowedSse,
    change: ChangeDetector,
    /// Samples left during which learning stays frozen (after a rejected
    /// measurement, whose synthetic history must leave the regressor).
    freeze_left: usize,
    dv_past: Vec<f64>,
    y_past: Vec<f64>,
    /// Whether a good measurement has been seen (the histories start at it).
    started: bool,
    /// Whether the last sample passed the excitation test (for the dither).
    excited: bool,
    /// Whether the output moved beyond the noise over the window (the first
    /// half of the excitation test; recomputed every sample).
    moving: bool,
    /// Samples the loop has been settled, the dither's clock.
    settled_for: u64,
    /// Whether a model learned from moving data fixed the sign of the
    /// plant's static gain (rule 2: no later candidate may reverse it).
    direction_confirmed: bool,
    /// Consecutive samples the GPC's move has sat at one end of the
    /// reachable range (+ top, − bottom), for [`Controller::reach_end`].
    at_end_for: i64,
    /// Workspace of the monotonicity test of new static maps.
    mono_out: Vec<f64>,
    /// The acceptance window's data, for the output-error simulations.
    window: Window,
    mono_work: MonotoneWorkspace,
    /// The previous plan `Δv(k−1+i)` for the level-1 fallback.
    plan: Vec<f64>,
    plan_age: usize,
    /// Last command, the plant-side input it aimed at, last output.
    u_cmd: f64,
    u_target: f64,
    last: StepOutput,
    y_pred_next: f64,
    fallback_count: u32,
    diag: Diagnostics,
}

fn config_err(field: &'static str, requirement: &'static str) -> ConfigError {
    ConfigError { field, requirement }
}

impl Controller {
    /// A controller with the default [`Tuning`].
    pub fn new(config: Config) -> Result<Self, ConfigError> {
        Self::with_tuning(config, Tuning::default())
    }

    /// Validates everything once and allocates every buffer.
    pub fn with_tuning(config: Config, tuning: Tuning) -> Result<Self, ConfigError> {
        config.validate()?;
        tuning.validate(&config)?;
        let cfg = config;
        let partition = Partition::uniform(cfg.u_min, cfg.u_max, cfg.n_sets)
            .map_err(|_| config_err("u_max", "far enough above u_min for n_sets cores"))?;
        let nd_max = cfg.nd_max.max(cfg.nd);

        let rls = RlsSettings {
            lambda: cfg.forgetting,
            p0: cfg.p0,
            covariance_bound: CovarianceBound::Diagonal {
                p_max: tuning.covariance_max.max(cfg.p0),
            },
            variable_forgetting: (tuning.forgetting_max > cfg.forgetting).then_some(
                VariableForgetting {
                    lambda_max: tuning.forgetting_max,
                    noise_std: tuning.noise_std,
                    window: tuning.accept_window as f64,
                },
            ),
        };
        let settings = IdentifierSettings {
            rls,
            ..IdentifierSettings::default()
        };
        let prior = Prior::new(&cfg, &tuning, &partition);
        // Built afresh, not cloned: a clone keeps the lengths of the
        // identifier's workspace but not their capacity.
        let build = || -> Result<Identification, ConfigError> {
            Ok(if cfg.estimates_dead_time() {
                let dt = DeadTimeSettings {
                    nd_min: cfg.nd,
                    nd_max: cfg.nd_max,
                    ..DeadTimeSettings::default()
                };
                Identification::Bank(Box::new(
                    DeadTimeBank::new(partition.clone(), cfg.na, cfg.nb, settings, dt)
                        .map_err(|_| config_err("nd_max", "a valid dead-time range"))?,
                ))
            } else {
                Identification::Fixed(Box::new(
                    FhIdentifier::new(
                        partition.clone(),
                        Structure {
                            na: cfg.na,
                            nb: cfg.nb,
                            nd: cfg.nd,
                        },
                        settings,
                    )
                    .map_err(|_| config_err("forgetting", "accepted by the identifier"))?,
                ))
            })
        };
        let mut ident = build()?;
        let mut mirrored = if tuning.probe_amplitude > 0.0 {
            Some(Box::new(build()?))
        } else {
            None
        };
        let mirror_d: Vec<f64> = prior.d.iter().rev().copied().collect();
        for (id, d) in std::iter::once((&mut ident, &prior.d))
            .chain(mirrored.as_deref_mut().map(|m| (m, &mirror_d)))
        {
            match id {
                Identification::Fixed(id) => id.set_prior(&prior.a, &prior.b, d),
                Identification::Bank(bank) => bank.set_prior(&prior.a, &prior.b, d),
            }
            .map_err(|_| config_err("prior_time_constant", "a valid prior"))?;
        }
        // Three prior time constants in samples, capped at 10⁴ without the
        // division overflowing (a subnormal sample time would raise
        // FE_OVERFLOW).
        let three_tau = 3.0 * tuning.prior_time_constant;
        let settle = if three_tau < 1e4 * cfg.sample_time {
            (three_tau / cfg.sample_time).ceil()
        } else {
            1e4
        };
        let probe_plan = ProbePlan {
            patience: tuning.accept_window + nd_max + cfg.hp,
            hold: nd_max
                + (settle.min(10_000.0) as usize)
                    .max(cfg.hp)
                    .max(tuning.accept_window),
            amplitude: tuning.probe_amplitude,
            u_min: cfg.u_min,
            u_max: cfg.u_max,
        };

        let active = Model {
            a: prior.a.clone(),
            b: prior.b.clone(),
            d: prior.d.clone(),
            nd: cfg.nd,
        };
        let inverse = AdaptiveInverse::new(
            partition.clone(),
            &prior.d,
            AdaptiveSettings {
                xi: cfg.xi,
                inverse: InverseSettings::default(),
                ..AdaptiveSettings::default()
            },
        )
        .map_err(|_| config_err("xi", "in [0, 2)"))?;

        let gpc_settings = GpcSettings {
            lambda: if cfg.lambda < 1e-300 { 0.0 } else { cfg.lambda },
            // The quadratic part keeps the QP well conditioned; the linear
            // (exact) penalty makes the limit hold whenever it can.
            slack_linear: tuning.output_penalty,
            qp: QpSettings {
                max_iter: tuning.qp_max_iter,
                ..QpSettings::default()
            },
            ..GpcSettings::default()
        };
        let dims = ModelDims {
            na: cfg.na,
            nb: cfg.nb,
            nd_max,
        };
        let mut gpc = Gpc::new(
            dims,
            Horizons::after_dead_time(cfg.hp, cfg.hc),
            gpc_settings,
        )
        .map_err(|_| config_err("hp", "consistent with hc and the model"))?;
        gpc.update_model_and_dead_time(&active.a, &active.b, active.nd)
            .map_err(|_| config_err("prior_time_constant", "a valid prior"))?;
        let filter = ReferenceFilter::new(cfg.ref_filter_pole, 0.0)
            .map_err(|_| config_err("ref_filter_pole", "in [0, 1)"))?;
        let backlash = (cfg.backlash > 0.0)
            .then(|| {
                Backlash::new(cfg.u_min, cfg.u_max, cfg.backlash).map(|mut b| {
                    b.reset(cfg.u_init);
                    b
                })
            })
            .transpose()
            .map_err(|_| config_err("backlash", "in [0, u_max - u_min)"))?;

        let n_hist = nd_max + cfg.nb + cfg.na + 2;
        // The simulation test of rule 3 reaches a window further back.
        let n_io = n_hist + tuning.accept_window;
        let v0 = inverse.forward_model().forward(cfg.u_init).unwrap_or(0.0);
        let held = StepOutput {
            u: cfg.u_init,
            fallback_level: 0,
            flags: 0,
            status: StepStatus::Ok,
        };
        let mut c = Controller {
            tuning,
            partition,
            ident,
            mirrored,
            probe: DirectionProbe::new(&probe_plan),
            probe_plan,
            previous: active.clone(),
            active,
            inverse,
            gpc,
            filter,
            backlash_plan: BacklashPlan::new(&cfg, &tuning),
            backlash,
            u_hist: History::new(n_io, cfg.u_init),
            v_hist: History::new(n_hist, v0),
            y_hist: History::new(n_io, 0.0),
            y_window: History::new(tuning.accept_window, 0.0),
            noise: NoiseEstimate::new(),
            sse_active: WindowedSse::new(tuning.accept_window),
            sse_candidate: WindowedSse::new(tuning.accept_window),
            change: ChangeDetector::new(),
            freeze_left: 0,
            dv_past: vec![0.0; dims.n_dv_past()],
            y_past: vec![0.0; dims.n_y_past()],
            started: false,
            excited: false,
            moving: false,
            settled_for: 0,
            direction_confirmed: false,
            at_end_for: 0,
            mono_out: vec![0.0; cfg.n_sets],
            window: Window::new(tuning.accept_window, cfg.na, cfg.nb, nd_max),
            mono_work: MonotoneWorkspace::new(cfg.n_sets),
            plan: vec![0.0; cfg.hc],
            plan_age: usize::MAX,
            u_cmd: cfg.u_init,
            u_target: cfg.u_init,
            last: held,
            y_pred_next: f64::NAN,
            fallback_count: 0,
            diag: Diagnostics {
                steps: 0,
                w: 0.0,
                v: v0,
                dv: 0.0,
                u: cfg.u_init,
                y_pred: f64::NAN,
                prediction_error: f64::NAN,
                nd_estimate: cfg.nd,
                qp_iterations: 0,
                mip_nodes: 0,
                flags: 0,
            },
            cfg,
        };
        c.refresh_model();
        Ok(c)
    }

    /// The configuration it was built with.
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

    fn reject(&mut self, reason: &'static str) -> InputError {
        self.diag.flags |= flags::MEASUREMENT_REJECT;
        InputError {
            reason,
            held: self.last,
        }
    }

    /// One sample (ABI.md "DCS-grade step"). The steps, in order:
    ///
    /// 1. Validate the inputs by their bits (no floating-point exception on
    ///    any value): NaN/inf/`|x| > 1e12` set point or measurement, or an
    ///    applied input outside the actuator range → [`InputError`], state
    ///    unchanged, last output held.
    /// 2. Work out the plant-side input of the last sample: the applied one
    ///    (`u_applied`, or the command when NaN in AUTO), through the
    ///    backlash model when there is backlash.
    /// 3. BAD/UNCERTAIN quality: hold the output, advance the histories with
    ///    the model's prediction, learn nothing, freeze learning until the
    ///    synthetic sample has left the regressor.
    /// 4. Identification and supervision (see the crate docs).
    /// 5. AUTO: the constrained GPC on `Δv` with the v-domain limits
    ///    (4.84–4.86), the adaptive inverse, backlash compensation, clipping;
    ///    MANUAL/TRACK: track the applied input.
    pub fn step_ex(&mut self, input: &StepInput) -> Result<StepOutput, InputError> {
        if !is_within(input.setpoint, MAX_MAGNITUDE) {
            return Err(self.reject("set point is NaN, infinite or beyond 1e12"));
        }
        if !is_within(input.y, MAX_MAGNITUDE) {
            return Err(self.reject("measurement is NaN, infinite or beyond 1e12"));
        }
        let applied = if is_nan_bits(input.u_applied) {
            None
        } else if !is_finite_bits(input.u_applied)
            || !(self.cfg.u_min..=self.cfg.u_max).contains(&input.u_applied)
        {
            return Err(InputError {
                reason: "u_applied is infinite or outside [u_min, u_max]",
                held: self.last,
            });
        } else {
            Some(input.u_applied)
        };
        let auto = input.mode == Mode::Auto;
        // The command of the last sample is known in AUTO; outside AUTO an
        // unknown applied input is held as the last output but not learned.
        let input_known = applied.is_some() || auto;
        let u_cmd_prev = applied.unwrap_or(self.u_cmd);
        let u_plant_prev = match &mut self.backlash {
            Some(b) => b.step(u_cmd_prev),
            None => u_cmd_prev,
        };
        let mut out_flags = 0;
        self.u_hist.push(u_plant_prev);
        let overridden =
            (u_plant_prev - self.u_target).abs() > 1e-12 * (self.cfg.u_max - self.cfg.u_min);
        if overridden || !auto {
            // The GPC's history is rebuilt from what the plant really got.
            let v = self
                .inverse
                .forward_model()
                .forward(u_plant_prev)
                .unwrap_or(self.v_hist.get(0));
            self.v_hist.set_newest(v);
        }

        let good = input.quality == Quality::Good;
        if good && !self.started {
            // The plant is taken to be at rest at its first good
            // measurement: the output histories start there, not at 0 (a
            // jump from 0 would pass the excitation test and enter the
            // model's predictions; the identifier waits for real history).
            self.started = true;
            for h in [&mut self.y_hist, &mut self.y_window] {
                h.restore(std::iter::repeat(input.y));
            }
        }
        let y = if good {
            input.y
        } else {
            out_flags |= flags::MEASUREMENT_REJECT | flags::ADAPTATION_FROZEN;
            // Advance time with the model's own prediction.
            self.freeze_left = self.active.nd + self.cfg.nb + self.cfg.na + 1;
            self.active
                .predict(&self.partition, &self.u_hist, &self.y_hist)
        };

        // Supervision on the prediction errors of y(k).
        let y_pred_active = self
            .active
            .predict(&self.partition, &self.u_hist, &self.y_hist);
        let cand = self.ident.current();
        let y_pred_cand = predict_with(
            cand.a(),
            cand.b(),
            cand.d(),
            cand.structure().nd,
            &self.partition,
            |m| self.u_hist.get(m),
            |i| self.y_hist.get(i),
        );
        self.diag.prediction_error = y - self.y_pred_next;
        if good {
            self.noise.push(y);
            self.y_window.push(y);
            self.sse_active.push(y - y_pred_active);
            self.sse_candidate.push(y - y_pred_cand);
        }
        let floor = 1e-9 * (1.0 + y.abs());
        let moved =
            range(&self.y_window) > self.tuning.excitation_threshold * self.noise.std() + floor;
        // Rule 1's second half: a persistent one-step bias of the model in use.
        let sigma = self.noise.std().max(self.tuning.noise_std);
        let biased = self.sse_active.is_full()
            && self.sse_active.mean().abs()
                > self.tuning.excitation_threshold * sigma
                    / (self.tuning.accept_window as f64).sqrt()
                    + floor;
        let excited = moved || biased;
        self.moving = moved;
        self.excited = excited;
        let learn = good && input_known && excited && self.freeze_left == 0;
        if learn {
            // Rule 4: a change of the plant resets the covariance (the
            // estimate is kept), to the identifier's per-parameter bound.
            let sigma = self.tuning.noise_std.max(self.noise.std());
            if self.change.push(
                y - y_pred_active,
                self.sse_active.sum_sq(),
                self.sse_active.is_full(),
                self.tuning.accept_window,
                sigma * sigma,
            ) {
                self.ident
                    .reset_covariance(self.tuning.covariance_max.max(self.cfg.p0));
            }
            self.ident.update(u_plant_prev, y);
        } else {
            out_flags |= flags::ADAPTATION_FROZEN;
            self.ident.observe(u_plant_prev, y);
        }
        self.freeze_left = self.freeze_left.saturating_sub(1);
        if learn && self.candidate_acceptable(y) {
            let cand = self.ident.current();
            self.previous.assign(&self.active);
            self.active
                .copy_from(cand.a(), cand.b(), cand.d(), cand.structure().nd);
            self.sse_active.copy_from(&self.sse_candidate);
            self.refresh_model();
            if self.sse_candidate.is_full() && moved && self.sign_is_evident(y) {
                // Accepted on a whole window of data that show a response
                // (not by default, not from a bias at rest, which says
                // nothing of the sign) and show its sign.
                self.probe.confirm();
                self.direction_confirmed = true;
            }
        }
        self.y_hist.push(y);
        if !(auto && good) {
            self.probe.abort();
        }

        let result = if !auto {
            self.track(applied.unwrap_or(self.last.u), y, out_flags)
        } else if !good {
            self.hold(out_flags)
        } else {
            self.auto_move(input.setpoint, y, out_flags)
        };
        self.y_pred_next =
            self.active
                .predict_ahead(&self.partition, &self.u_hist, &self.y_hist, self.u_target);
        self.diag.y_pred = self.y_pred_next;
        self.diag.nd_estimate = self.active.nd;
        self.diag.steps += 1;
        self.diag.flags = result.flags;
        self.diag.u = result.u;
        self.last = result;
        Ok(result)
    }

    /// Rule 2 and 3 of the supervisor: plausible and no worse; `y` is `y(k)`.
    fn candidate_acceptable(&mut self, y: f64) -> bool {
        let cand = self.ident.current();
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
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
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
        let active = &self.active.d;
        let (a_first, a_last) = (active[0], active[active.len() - 1]);
        let (a_lo, a_hi) = active
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        let flips = (d[d.len() - 1] - d[0]) * (a_last - a_first) < 0.0;
        if flips && (self.direction_confirmed || hi - lo < 0.5 * (a_hi - a_lo)) {
            return false;
        }
        if !self.sse_candidate.is_full() {
            return true;
        }
        self.window
            .load(&self.partition, &self.u_hist, &self.y_hist);
        let needed = if flips {
            1.0 / SIGN_CHANGE_EVIDENCE
        } else {
            1.0
        };
        let (c, m, w) = (cand, &self.active, &mut self.window);
        // From the measured start the candidate must follow the transients;
        // from rest its static map must agree with the data (a slow model
        // started from measured outputs barely moves within the window and
        // would pass on a static map that is far off).
        [SimulationStart::Measured, SimulationStart::Steady]
            .into_iter()
            .all(|start| {
                w.sse(c.a(), c.b(), c.d(), c.structure().nd, y, start)
                    <= needed * w.sse(&m.a, &m.b, &m.d, m.nd, y, start)
            })
    }

    /// Whether the data of the window show the sign of the active model's
    /// static gain: the same model with its map mirrored about its value at
    /// the window's mean input `ū` (`d_j → 2 f(ū) − d_j`: the other sign,
    /// equal at `ū`) simulates at least `SIGN_CHANGE_EVIDENCE` times worse,
    /// from both starts. A window whose input hardly moves (the output
    /// settling from its initial state, say) fits either sign; a model
    /// still close to the prior is accepted on it with the prior's guess of
    /// the sign, which must not fix the direction (rule 2 would lock it in).
    /// Called right after [`Controller::candidate_acceptable`] accepted on a
    /// full window, which loaded `self.window` with this sample's data.
    fn sign_is_evident(&mut self, y: f64) -> bool {
        let m = &self.active;
        let window = self.tuning.accept_window;
        let u_mean = (m.nd..m.nd + window)
            .map(|i| self.u_hist.get(i))
            .sum::<f64>()
            / window as f64;
        let mu = self.partition.membership(u_mean);
        let level = mu.weights[0] * m.d[mu.index] + mu.weights[1] * m.d[mu.index + 1];
        for (o, d) in self.mono_out.iter_mut().zip(&m.d) {
            *o = 2.0 * level - d;
        }
        let w = &mut self.window;
        [SimulationStart::Measured, SimulationStart::Steady]
            .into_iter()
            .all(|start| {
                w.sse(&m.a, &m.b, &self.mono_out, m.nd, y, start)
                    >= SIGN_CHANGE_EVIDENCE * w.sse(&m.a, &m.b, &m.d, m.nd, y, start)
            })
    }

    /// Hands the active model to the inverse and the GPC.
    fn refresh_model(&mut self) {
        if self.inverse.set_forward(&self.active.d).is_err()
            || self
                .gpc
                .update_model_and_dead_time(&self.active.a, &self.active.b, self.active.nd)
                .is_err()
        {
            // The active model was checked finite and stable; should the
            // inverse or the GPC still refuse it, go back to the previous one.
            self.active.assign(&self.previous);
            let _ = self.inverse.set_forward(&self.active.d);
            let _ =
                self.gpc
                    .update_model_and_dead_time(&self.active.a, &self.active.b, self.active.nd);
        }
    }

    fn fill_past(&mut self, y: f64) {
        for (i, dv) in self.dv_past.iter_mut().enumerate() {
            *dv = self.v_hist.get(i) - self.v_hist.get(i + 1);
        }
        self.y_past[0] = y;
        for i in 1..self.y_past.len() {
            self.y_past[i] = self.y_hist.get(i);
        }
    }

    /// The two ends of the reachable range, `(u, f(u))` at the bottom and
    /// at the top of the model's `v` (the v-limits of the GPC, and where
    /// [`Controller::reach_end`] sends the input). With backlash the
    /// actuator output cannot leave `[u_min + w/2, u_max − w/2]` once it has
    /// moved; the ends follow. `None` if the map is not finite there.
    fn reachable_ends(&self) -> Option<[(f64, f64); 2]> {
        let inv = self.inverse.forward_model();
        let half = self.cfg.backlash / 2.0;
        let (u_lo, u_hi) = (self.cfg.u_min + half, self.cfg.u_max - half);
        let (v_lo, v_hi) = (inv.forward(u_lo).ok()?, inv.forward(u_hi).ok()?);
        Some(if v_hi >= v_lo {
            [(u_lo, v_lo), (u_hi, v_hi)]
        } else {
            [(u_hi, v_hi), (u_lo, v_lo)]
        })
    }

    /// The input for the GPC's `v`, given the inverse's `u`, when `v` has
    /// sat at one end of the reachable range for `hp + nd_max` samples.
    /// Where the model's map is flat up to that end (a non-monotone end
    /// pooled by the projection, typically a set seldom visited), every
    /// input of the flat segment gives that `v`, and the inverse returns the
    /// one nearest the interior. A loop held there learns nothing and keeps
    /// its offset if the flat end is an identification error. Once the GPC
    /// has asked for the end for a whole window (a persistent demand, not a
    /// transient), the end of the input range is the better choice: the
    /// model says it costs nothing, it is the ORACLE's `u = f⁻¹(v)` at the
    /// bound, and it is the only input that shows the truth. Not at once:
    /// a transient at the bound with a wrong flat end (an unknown dead
    /// time, say) would jump the input across the whole segment.
    /// `ends` as [`Controller::reachable_ends`] gives them.
    fn reach_end(&mut self, v: f64, u: f64, ends: Option<[(f64, f64); 2]>) -> f64 {
        let Some([(u_bottom, v_bottom), (u_top, v_top)]) = ends else {
            self.at_end_for = 0;
            return u;
        };
        let tol = 1e-9 * (v_top - v_bottom).max(f64::MIN_POSITIVE);
        let (side, u_end) = if v >= v_top - tol {
            (1, u_top)
        } else if v <= v_bottom + tol {
            (-1, u_bottom)
        } else {
            (0, u)
        };
        self.at_end_for = if side == 0 || self.at_end_for.signum() != side {
            side
        } else {
            (self.at_end_for + side).clamp(-(1 << 53), 1 << 53)
        };
        let window = (self.cfg.hp + self.cfg.nd_max.max(self.cfg.nd)) as i64;
        if self.at_end_for.abs() >= window {
            u_end
        } else {
            u
        }
    }

    fn auto_move(&mut self, setpoint: f64, y: f64, mut out_flags: u32) -> StepOutput {
        let w = self.filter.step(setpoint).unwrap_or(setpoint);
        self.diag.w = w;
        // The optional exciting policy: while the loop is settled (the
        // excitation test fails), the GPC tracks w ± dither_amplitude, a
        // square wave whose half period 2·(nd + hp) lets each half show
        // through the dead time and the window. Off (0) by default.
        self.settled_for = if self.excited {
            0
        } else {
            self.settled_for + 1
        };
        let half = 2 * (self.active.nd + self.cfg.hp) as u64;
        let dither = if self.tuning.dither_amplitude > 0.0 && self.settled_for > half {
            if (self.settled_for / half) % 2 == 0 {
                self.tuning.dither_amplitude
            } else {
                -self.tuning.dither_amplitude
            }
        } else {
            0.0
        };
        let w_gpc = w + dither;
        // At a limit, or within 1 % of the range of it: the inverse of a
        // map learned at rest (rule 1's bias) may hold the input just inside.
        let edge = 0.01 * (self.cfg.u_max - self.cfg.u_min);
        let at_limit = if self.u_cmd <= self.cfg.u_min + edge {
            Some(false)
        } else if self.u_cmd >= self.cfg.u_max - edge {
            Some(true)
        } else {
            None
        };
        let d = &self.active.d;
        let probe_input = ProbeInput {
            at_limit,
            moving: self.moving,
            error: w - y,
            y,
            threshold: self.tuning.excitation_threshold
                * self.noise.std().max(self.tuning.noise_std),
            model_sign: if d[d.len() - 1] >= d[0] { 1.0 } else { -1.0 },
        };
        match self.probe.step(&self.probe_plan, &probe_input) {
            ProbeAction::Hold(u) => return self.probe_move(u, out_flags),
            ProbeAction::Reverse => self.reverse_direction(),
            ProbeAction::None => {}
        }
        self.fill_past(y);
        let v_prev = self.v_hist.get(0);
        let ends = self.reachable_ends();
        let (mut v_min, mut v_max) =
            ends.map_or((f64::NEG_INFINITY, f64::INFINITY), |[b, t]| (b.1, t.1));
        // The actuator rate limit mapped through the local slope (4.85).
        let k_signed = self
            .inverse
            .forward_model()
            .local_gain(self.u_hist.get(0))
            .unwrap_or(1.0);
        let k = k_signed.abs();
        let dv_max = self.cfg.dv_max.min(k * self.cfg.du_max);
        // A model change may leave v(k−1) outside the new range; keep the
        // hard limits consistent so the move returns towards it at the rate
        // limit instead of the QP reporting infeasible.
        v_min = v_min.min(v_prev + dv_max);
        v_max = v_max.max(v_prev - dv_max);
        let limits = Limits {
            v_min,
            v_max,
            dv_max,
            y_min: self.cfg.y_min,
            y_max: self.cfg.y_max,
        };
        let past = Past {
            dv: &self.dv_past,
            y: &self.y_past,
            v: v_prev,
        };
        let outcome = self
            .gpc
            .constrained_move(&past, Reference::Constant(w_gpc), &limits);
        let mut status = StepStatus::Ok;
        let mut level = 0;
        let dv = match outcome {
            Ok(o) if o.status == QpStatus::Optimal => {
                self.diag.qp_iterations = o.iterations as u32;
                if o.slack_active() {
                    out_flags |= flags::OUTPUT_SOFTENED;
                }
                self.plan.copy_from_slice(self.gpc.plan());
                self.plan_age = 0;
                self.fallback_count = 0;
                o.dv
            }
            other => {
                if let Ok(o) = other {
                    self.diag.qp_iterations = o.iterations as u32;
                }
                out_flags |= flags::FALLBACK;
                status = StepStatus::Numerical;
                self.fallback_count = self.fallback_count.saturating_add(1);
                // Level 1: the previous plan shifted by one sample, if it
                // still meets every hard limit; else level 2: hold.
                self.plan_age = self.plan_age.saturating_add(1);
                let shifted = self.plan.get(self.plan_age).copied().unwrap_or(0.0);
                let v = v_prev + shifted;
                if self.plan_age < self.plan.len()
                    && shifted.abs() <= dv_max
                    && (v_min..=v_max).contains(&v)
                {
                    level = 1;
                    shifted
                } else {
                    level = 2;
                    0.0
                }
            }
        };
        if level > 0 && self.fallback_count >= FALLBACK_MANUAL_AFTER {
            level = 3;
        }
        let v = v_prev + dv;
        if dv.abs() >= dv_max * (1.0 - 1e-9) {
            out_flags |= flags::RATE_LIMITED;
        }
        let inv = self.inverse.invert(v).unwrap_or(fuzzy_inverse::Inversion {
            u: self.u_target,
            clipped: true,
        });
        // The exact inverse; with a rate-limited backlash only the fallback
        // (and the incumbent) of the MIQP, whose flags replace these.
        let mut simple_flags = out_flags;
        if inv.clipped {
            simple_flags |= flags::INVERSE_CLIPPED;
        }
        let u_target = self
            .reach_end(v, inv.u, ends)
            .clamp(self.cfg.u_min, self.cfg.u_max);
        let u_cmd = match &self.backlash {
            Some(b) => backlash_command(b, u_target, self.u_cmd),
            None => u_target,
        };
        let mut u = self.clip_command(u_cmd, &mut simple_flags);
        let u_aim = u_cmd.clamp(self.cfg.u_min, self.cfg.u_max);
        let mut v = v;
        let mut planned = false;
        self.diag.mip_nodes = 0;
        match (&mut self.backlash_plan, &self.backlash) {
            (Some(plan), Some(b)) if level == 0 => {
                match plan.solve(&self.gpc, w_gpc, k_signed, self.u_cmd, b.output(), u_aim) {
                    PlanOutcome::Planned { u_c, proven, nodes } => {
                        self.diag.mip_nodes = nodes as u32;
                        if !proven {
                            status = StepStatus::TimeLimit;
                        }
                        planned = true;
                        u = u_c;
                    }
                    PlanOutcome::Failed { nodes } => {
                        // The exact inverse of the GPC's move, flagged.
                        self.diag.mip_nodes = nodes as u32;
                        simple_flags |= flags::FALLBACK;
                        status = StepStatus::Numerical;
                        self.fallback_count = self.fallback_count.saturating_add(1);
                        level = if self.fallback_count >= FALLBACK_MANUAL_AFTER {
                            3
                        } else {
                            1
                        };
                    }
                }
            }
            (Some(plan), _) => plan.forget(),
            _ => {}
        }
        if planned {
            u = self.clip_command(u, &mut out_flags);
            if (u - self.u_cmd).abs() >= self.cfg.du_max * (1.0 - 1e-9) {
                out_flags |= flags::RATE_LIMITED;
            }
        } else {
            out_flags = simple_flags;
        }
        // What the plant will really get, for the inverse's learning and
        // the history (differs from the target when the command was clipped).
        let u_plant = self.plant_input(u);
        let v_plant = self.inverse.forward_model().forward(u_plant).unwrap_or(v);
        if planned {
            // The MIQP chose the actuator output; the GPC's history gets the
            // model's v of it, within dv_max of the last (a model change
            // moves f(u) itself; the inverse's feedback absorbs the rest).
            v = v_prev + (v_plant - v_prev).clamp(-self.cfg.dv_max, self.cfg.dv_max);
        }
        let _ = self.inverse.adapt(v, u_plant, v_plant);
        self.record_move(u, u_plant, v);
        StepOutput {
            u,
            fallback_level: level,
            flags: out_flags,
            status,
        }
    }

    /// What the plant's actuator output will be for the command `u`.
    fn plant_input(&self, u: f64) -> f64 {
        match &self.backlash {
            Some(b) => backlash_output_for(b, u),
            None => u,
        }
    }

    /// The sample's move, in every mode: the command, the actuator output
    /// it gives, and the `v` the GPC's history continues from.
    fn record_move(&mut self, u: f64, u_plant: f64, v: f64) {
        self.diag.dv = v - self.v_hist.get(0);
        self.diag.v = v;
        self.v_hist.push(v);
        self.u_cmd = u;
        self.u_target = u_plant;
    }

    /// The direction probe's sample: the command held at the probe's input
    /// (within the rate limit), the GPC's history following what the plant
    /// gets, as in TRACK.
    fn probe_move(&mut self, u_probe: f64, out_flags: u32) -> StepOutput {
        let mut out_flags = out_flags | flags::PROBING;
        // Towards the probe's input no faster than |Δv| <= dv_max allows
        // through the model's local slope (4.85): the probe is an
        // experiment, not an exemption from the limits.
        let v_prev = self.v_hist.get(0);
        let dv_max = self.cfg.dv_max;
        let inv = self.inverse.forward_model();
        let k = inv.local_gain(self.u_target).unwrap_or(1.0).abs();
        let du = if k * (u_probe - self.u_cmd).abs() <= dv_max {
            f64::INFINITY
        } else {
            dv_max / k
        };
        let u_step = self.u_cmd + (u_probe - self.u_cmd).clamp(-du, du);
        let u = self.clip_command(u_step, &mut out_flags);
        let u_plant = self.plant_input(u);
        let v_plant = self
            .inverse
            .forward_model()
            .forward(u_plant)
            .unwrap_or(v_prev);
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
        let Some(mirrored) = self.mirrored.as_mut() else {
            return;
        };
        std::mem::swap(&mut self.ident, mirrored);
        // No data-learned model was accepted (else the direction would be
        // known): the active model is the prior; mirror its map.
        self.active.d.reverse();
        self.previous.assign(&self.active);
        self.refresh_model();
        self.sse_active.clear();
        self.sse_candidate.clear();
        self.freeze_left = self.cfg.nd_max.max(self.cfg.nd) + self.cfg.nb + self.cfg.na + 1;
    }

    /// Clips a command to the amplitude and rate limits, flagging which bit.
    fn clip_command(&self, u: f64, out_flags: &mut u32) -> f64 {
        let mut u = u;
        if self.cfg.du_max.is_finite() {
            let lo = self.u_cmd - self.cfg.du_max;
            let hi = self.u_cmd + self.cfg.du_max;
            if u <= lo || u >= hi {
                *out_flags |= flags::RATE_LIMITED;
            }
            u = u.clamp(lo, hi);
        }
        u = u.clamp(self.cfg.u_min, self.cfg.u_max);
        if u <= self.cfg.u_min || u >= self.cfg.u_max {
            *out_flags |= flags::SATURATED;
        }
        u
    }

    /// A rejected measurement: the last output again, the plan kept.
    fn hold(&mut self, out_flags: u32) -> StepOutput {
        self.v_hist.push(self.v_hist.get(0));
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
    fn track(&mut self, u_applied: f64, y: f64, mut out_flags: u32) -> StepOutput {
        let _ = self.filter.reset(y);
        self.diag.w = y;
        let u = u_applied.clamp(self.cfg.u_min, self.cfg.u_max);
        if u <= self.cfg.u_min || u >= self.cfg.u_max {
            out_flags |= flags::SATURATED;
        }
        let u_plant = self.plant_input(u);
        let v = self
            .inverse
            .forward_model()
            .forward(u_plant)
            .unwrap_or(self.v_hist.get(0));
        self.record_move(u, u_plant, v);
        self.plan_age = usize::MAX;
        self.fallback_count = 0;
        if let Some(p) = &mut self.backlash_plan {
            p.forget();
        }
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
        self.u_cmd = u_applied;
        self.last.u = u_applied;
        Ok(())
    }

    /// The model in use: `a` (na), `b` (nb, `Σb = 1 − Σa`), `d` (n_sets).
    pub fn model(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.active.a, &self.active.b, &self.active.d)
    }

    /// The cores of the fuzzy sets, evenly spaced over `[u_min, u_max]`.
    pub fn cores(&self) -> &[f64] {
        self.partition.cores()
    }

    /// The diagnostics of the last sample.
    pub fn diagnostics(&self) -> Diagnostics {
        self.diag
    }

    /// Everything needed to continue where the controller stopped, as words:
    /// configuration and tuning first (so a loader can rebuild the
    /// structure), then the learned state, the histories and the supervisor.
    fn state_words(&self) -> Vec<f64> {
        let c = &self.cfg;
        let t = &self.tuning;
        let mut w = vec![
            c.sample_time,
            c.n_sets as f64,
            c.u_min,
            c.u_max,
            c.du_max,
            c.na as f64,
            c.nb as f64,
            c.nd as f64,
            c.nd_max as f64,
            c.forgetting,
            c.p0,
            c.hp as f64,
            c.hc as f64,
            c.lambda,
            c.dv_max,
            c.y_min,
            c.y_max,
            c.xi,
            c.ref_filter_pole,
            c.backlash,
            c.u_init,
            t.output_penalty,
            t.qp_max_iter as f64,
            t.mip_max_nodes as f64,
            t.prior_time_constant,
            t.covariance_max,
            t.forgetting_max,
            t.noise_std,
            t.excitation_threshold,
            t.accept_window as f64,
            t.dither_amplitude,
            t.probe_amplitude,
        ];
        match &self.ident {
            Identification::Fixed(id) => id.save_state(&mut w),
            Identification::Bank(bank) => bank.save_state(&mut w),
        }
        for m in [&self.active, &self.previous] {
            w.extend_from_slice(&m.a);
            w.extend_from_slice(&m.b);
            w.extend_from_slice(&m.d);
            w.push(m.nd as f64);
        }
        self.inverse.save_state(&mut w);
        w.push(self.filter.value());
        w.push(self.backlash.as_ref().map_or(0.0, |b| b.output()));
        for h in [&self.u_hist, &self.v_hist, &self.y_hist, &self.y_window] {
            w.extend(h.iter());
        }
        w.extend_from_slice(&self.noise.words());
        self.sse_active.save(&mut w);
        self.sse_candidate.save(&mut w);
        w.extend_from_slice(&self.change.words());
        w.push(self.freeze_left as f64);
        w.extend_from_slice(&self.probe.words());
        w.push(self.settled_for as f64);
        w.push(if self.direction_confirmed { 1.0 } else { 0.0 });
        w.push(self.at_end_for as f64);
        w.push(if self.excited { 1.0 } else { 0.0 });
        w.push(if self.started { 1.0 } else { 0.0 });
        w.extend_from_slice(&self.plan);
        w.push(self.plan_age.min(self.plan.len() + 1) as f64);
        let status = match self.last.status {
            StepStatus::Ok => 0.0,
            StepStatus::TimeLimit => 1.0,
            StepStatus::Numerical => 2.0,
            StepStatus::Infeasible => 3.0,
        };
        let d = &self.diag;
        w.extend_from_slice(&[
            self.u_cmd,
            self.u_target,
            self.last.u,
            f64::from(self.last.fallback_level),
            f64::from(self.last.flags),
            status,
            self.y_pred_next,
            f64::from(self.fallback_count),
            d.steps as f64,
            d.w,
            d.v,
            d.dv,
            d.u,
            d.y_pred,
            d.prediction_error,
            d.nd_estimate as f64,
            f64::from(d.qp_iterations),
            f64::from(d.mip_nodes),
            f64::from(d.flags),
        ]);
        if let Some(p) = &self.backlash_plan {
            p.save(&mut w);
        }
        w
    }

    /// Bytes [`Controller::save_into`] writes.
    pub fn save_len(&self) -> usize {
        crate::persist::encoded_len(self.state_words().len())
    }

    /// Writes the versioned, checksummed state into `buf` and returns the
    /// bytes written; `Err(needed)` writes nothing when `buf` is too short.
    /// Allocates (it is not a per-sample call).
    pub fn save_into(&self, buf: &mut [u8]) -> Result<usize, usize> {
        encode(&self.state_words(), buf)
    }

    /// Rebuilds a controller from [`Controller::save_into`]'s bytes. A
    /// truncated, altered or foreign buffer is an error, never a panic.
    pub fn load(buf: &[u8]) -> Result<Controller, LoadError> {
        let words = decode(buf)?;
        let mut r = Words::new(&words);
        let bad = |_| LoadError::Corrupt("saved configuration is invalid");
        let cfg = Config {
            sample_time: r.finite()?,
            n_sets: r.size(64)?,
            u_min: r.finite()?,
            u_max: r.finite()?,
            du_max: r.any()?,
            na: r.size(8)?,
            nb: r.size(8)?,
            nd: r.size(255)?,
            nd_max: r.size(255)?,
            forgetting: r.finite()?,
            p0: r.finite()?,
            hp: r.size(1000)?,
            hc: r.size(100)?,
            lambda: r.finite()?,
            dv_max: r.any()?,
            y_min: r.any()?,
            y_max: r.any()?,
            xi: r.finite()?,
            ref_filter_pole: r.finite()?,
            backlash: r.finite()?,
            u_init: r.finite()?,
        };
        let tuning = Tuning {
            output_penalty: r.finite()?,
            qp_max_iter: r.size(10_000)?,
            mip_max_nodes: r.size(4096)?,
            prior_time_constant: r.finite()?,
            covariance_max: r.finite()?,
            forgetting_max: r.finite()?,
            noise_std: r.finite()?,
            excitation_threshold: r.finite()?,
            accept_window: r.size(10_000)?,
            dither_amplitude: r.finite()?,
            probe_amplitude: r.finite()?,
        };
        let mut c = Controller::with_tuning(cfg, tuning).map_err(bad)?;
        const CORRUPT: LoadError = LoadError::Corrupt("saved learned state is invalid");
        match &mut c.ident {
            Identification::Fixed(id) => id.load_state(r.rest()).map_err(|_| CORRUPT)?,
            Identification::Bank(bank) => bank.load_state(r.rest()).map_err(|_| CORRUPT)?,
        }
        let nd_max = cfg.nd_max.max(cfg.nd);
        for m in [&mut c.active, &mut c.previous] {
            for x in m.a.iter_mut().chain(m.b.iter_mut()).chain(m.d.iter_mut()) {
                *x = r.finite()?;
            }
            m.nd = r.size(nd_max)?;
            if m.nd < cfg.nd {
                return Err(LoadError::Corrupt("saved dead time below the minimum"));
            }
        }
        c.inverse.load_state(r.rest()).map_err(|_| CORRUPT)?;
        let w = r.finite()?;
        c.filter.reset(w).map_err(|_| CORRUPT)?;
        let ua = r.finite()?;
        if let Some(b) = &mut c.backlash {
            b.reset(ua);
        }
        for h in [&mut c.u_hist, &mut c.v_hist, &mut c.y_hist, &mut c.y_window] {
            let n = h.capacity();
            let vals = (0..n).map(|_| r.finite()).collect::<Result<Vec<_>, _>>()?;
            h.restore(vals.into_iter());
        }
        c.noise = NoiseEstimate::from_words([r.finite()?, r.finite()?, r.finite()?, r.finite()?]);
        c.sse_active.load(&mut r)?;
        c.sse_candidate.load(&mut r)?;
        c.change = ChangeDetector::from_words([r.finite()?, r.finite()?, r.finite()?]);
        c.freeze_left = r.size(nd_max + cfg.na + cfg.nb + 1)?;
        let mut probe = [0.0; 7];
        for x in probe.iter_mut() {
            *x = r.any()?;
        }
        c.probe = DirectionProbe::from_words(probe, &c.probe_plan)
            .ok_or(LoadError::Corrupt("saved direction probe is invalid"))?;
        c.settled_for = r.size(1 << 53)? as u64;
        c.direction_confirmed = r.size(1)? == 1;
        c.at_end_for = r.signed(1 << 53)?;
        c.excited = r.size(1)? == 1;
        c.started = r.size(1)? == 1;
        for p in c.plan.iter_mut() {
            *p = r.finite()?;
        }
        let age = r.size(cfg.hc + 1)?;
        c.plan_age = if age > cfg.hc { usize::MAX } else { age };
        c.u_cmd = r.finite()?;
        c.u_target = r.finite()?;
        c.last.u = r.finite()?;
        c.last.fallback_level = r.size(3)? as u32;
        c.last.flags = r.size(u32::MAX as usize)? as u32;
        c.last.status = match r.size(3)? {
            0 => StepStatus::Ok,
            1 => StepStatus::TimeLimit,
            2 => StepStatus::Numerical,
            _ => StepStatus::Infeasible,
        };
        c.y_pred_next = r.any()?;
        c.fallback_count = r.size(u32::MAX as usize)? as u32;
        c.diag.steps = r.size(1 << 53)? as u64;
        c.diag.w = r.any()?;
        c.diag.v = r.any()?;
        c.diag.dv = r.any()?;
        c.diag.u = r.any()?;
        c.diag.y_pred = r.any()?;
        c.diag.prediction_error = r.any()?;
        c.diag.nd_estimate = r.size(nd_max)?;
        c.diag.qp_iterations = r.size(u32::MAX as usize)? as u32;
        c.diag.mip_nodes = r.size(u32::MAX as usize)? as u32;
        c.diag.flags = r.size(u32::MAX as usize)? as u32;
        if let Some(p) = &mut c.backlash_plan {
            if !p.load(r.rest()) {
                return Err(CORRUPT);
            }
        }
        r.end()?;
        let in_range = |u: f64| (cfg.u_min..=cfg.u_max).contains(&u);
        if !in_range(c.u_cmd) || !in_range(c.last.u) {
            return Err(LoadError::Corrupt("saved input outside [u_min, u_max]"));
        }
        c.refresh_model();
        Ok(c)
    }

    /// Forgets everything learned and starts again from the prior, with the
    /// input at `u_init` (the configuration is kept).
    pub fn reset(&mut self) {
        if let Ok(fresh) = Controller::with_tuning(self.cfg, self.tuning) {
            *self = fresh;
        }
    }
}

/// The documented start-up prior: a first-order lag with the time constant
/// `prior_time_constant`, unity gain on the first input tap, and the static
/// map `f(u) = u` (a ramp over the actuator range): safe from the first
/// sample, since it has the right sign for any increasing plant, and
/// forgotten as data arrive.
struct Prior {
    a: Vec<f64>,
    b: Vec<f64>,
    d: Vec<f64>,
}

impl Prior {
    fn new(cfg: &Config, tuning: &Tuning, partition: &Partition) -> Self {
        let pole = (-cfg.sample_time / tuning.prior_time_constant).exp();
        let mut a = vec![0.0; cfg.na];
        a[0] = pole;
        let mut b = vec![0.0; cfg.nb];
        b[0] = 1.0 - pole;
        Prior {
            a,
            b,
            d: partition.cores().to_vec(),
        }
    }
}

/// How many times smaller the simulation error of a candidate whose static
/// gain has the other sign must be than the active model's (rule 3): a
/// reversal turns the loop round, so noisy data that merely tolerate it are
/// not enough (early, poorly determined candidates on noisy data were seen
/// to flip a correct model and freeze the loop on the wrong branch).
const SIGN_CHANGE_EVIDENCE: f64 = 4.0;

/// Largest departure from monotone, as a fraction of the map's range, that a
/// new static map may have: beyond it the inverse (of the monotone
/// projection) and the v-domain limits `f(u_min)`, `f(u_max)` no longer
/// describe the map, and a loop can settle on a wrong branch.
const MONOTONE_TOLERANCE: f64 = 0.1;

/// Whether `d` is within [`MONOTONE_TOLERANCE`] of `range` of its least-squares
/// monotone projection in one direction or the other (ts-fuzzy's weighted
/// pool-adjacent-violators). No allocation.
fn nearly_monotone(d: &[f64], range: f64, out: &mut [f64], work: &mut MonotoneWorkspace) -> bool {
    [Direction::Increasing, Direction::Decreasing]
        .into_iter()
        .any(|dir| {
            monotone_projection_into(d, None, dir, out, work).is_ok()
                && d.iter()
                    .zip(out.iter())
                    .all(|(x, p)| (x - p).abs() <= MONOTONE_TOLERANCE * range)
        })
}

/// `ŷ(t) = Σᵢ aᵢ y(t−i) + Σⱼ bⱼ f(u(t−nd−j))`, `f(u) = Σ d_s μ_s(u)` (3.12,
/// 3.13), with `y_lag(i) = y(t−1−i)` and `u_lag(m) = u(t−1−m)`.
fn predict_with(
    a: &[f64],
    b: &[f64],
    d: &[f64],
    nd: usize,
    partition: &Partition,
    u_lag: impl Fn(usize) -> f64,
    y_lag: impl Fn(usize) -> f64,
) -> f64 {
    let ar: f64 = a.iter().enumerate().map(|(i, a)| a * y_lag(i)).sum();
    let br: f64 = b
        .iter()
        .enumerate()
        .map(|(j, b)| {
            let m = partition.membership(u_lag(nd + j));
            b * (m.weights[0] * d[m.index] + m.weights[1] * d[m.index + 1])
        })
        .sum();
    ar + br
}

/// The exact inverse of the backlash (dead band `w`) for an unlimited
/// command rate: to move the actuator output to `target`, command
/// `target ± w/2` in the direction of motion; to keep it, keep the command
/// inside the band around it (DESIGN.md).
fn backlash_command(b: &Backlash, target: f64, last_command: f64) -> f64 {
    let (out, half) = (b.output(), 0.5 * b.width());
    if target > out {
        target + half
    } else if target < out {
        target - half
    } else {
        last_command.clamp(out - half, out + half)
    }
}

/// The actuator output `b` would give for command `u`, without moving it.
fn backlash_output_for(b: &Backlash, u: f64) -> f64 {
    let mut probe = *b;
    probe.step(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat end of the map (the last two consequents out of order, as
    /// identified on a set seldom visited, pooled by the monotone
    /// projection; the same at the bottom): the inverse's input until the
    /// GPC has asked for that end for `hp + nd_max` samples in a row, then
    /// the end of the input range; any other `v` restarts the count.
    #[test]
    fn reach_end_goes_to_the_range_end_after_a_window_at_a_flat_end() {
        let cfg = Config {
            nd: 2,
            hp: 12,
            ..Config::default()
        };
        let mut c = Controller::new(cfg).unwrap();
        let n = cfg.n_sets;
        let mut d: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
        d[n - 1] = d[n - 2] - 0.02;
        d[0] = d[1] + 0.02;
        c.active.d.copy_from_slice(&d);
        c.refresh_model();
        let window = cfg.hp + cfg.nd_max.max(cfg.nd);
        let range = c.reachable_ends();
        let [(_, v_lo), (_, v_hi)] = range.unwrap();
        // The QP's v at an active bound, within rounding: the inverse is
        // discontinuous there (the exact end maps to the range end, a hair
        // inside to the flat segment's start).
        for (v_end, u_range_end) in [(v_hi - 1e-12, cfg.u_max), (v_lo + 1e-12, cfg.u_min)] {
            let u_inv = c.inverse.invert(v_end).unwrap().u;
            // The inverse stays off the range end on a flat end.
            assert!((u_inv - u_range_end).abs() > 0.1, "{u_inv}");
            for _ in 1..window {
                assert_eq!(c.reach_end(v_end, u_inv, range), u_inv);
            }
            assert_eq!(c.reach_end(v_end, u_inv, range), u_range_end);
            assert_eq!(c.reach_end(v_end, u_inv, range), u_range_end);
            assert_eq!(c.reach_end(0.5, 0.37, range), 0.37);
            assert_eq!(c.reach_end(v_end, u_inv, range), u_inv);
        }
    }
}
