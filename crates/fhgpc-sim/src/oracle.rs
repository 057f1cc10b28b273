//! The ORACLE: the same GPC on `v` with the true plant.

use gpc_toeplitz::{Gpc, GpcSettings, Horizons, Limits, ModelDims, QpStatus, Reference};

use super::history::GpcHistory;
use super::{
    Actuator, Identified, LoopController, Nonlinearity, PlantSpec, Sample, Scenario, SimError,
};

/// The same GPC as the fuzzy Hammerstein GPC's, with the exact plant model
/// in place of an identified one: it knows `f`, the pole `a` (and its
/// changes, from the sample they happen), the dead time and the backlash.
/// It is not a bound on what any controller can reach (a GPC with other
/// weights, horizons or limits can do better or worse); the ratio to it
/// measures what identification costs this GPC.
///
/// Each sample: the constrained GPC of [`gpc_toeplitz::Gpc`] on the model
/// `y(k) = a y(k−1) + (1−a) v(k−nd−1)` (`nd = delay`, `b = [1−a, 0]`, so
/// `nb = 2`), window `ŷ(k+nd+1) … ŷ(k+nd+hp)`, moves `Δv(k) … Δv(k+hc−1)`,
/// cost `Σ (r(k) − ŷ)² + λ Σ Δv²` with the set point held over the window,
/// `|Δv| ≤ dv_max`, `v ∈ [f(u_min), f(u_max)]`. Then the exact inverse
/// `u_a = f⁻¹(v)`, and the exact backlash inverse: command `u_a ± w/2` in the
/// direction of motion (the previous command when `u_a` stays), clipped to
/// `[u_min, u_max]` and to the rate limit. The past it predicts from is what
/// the plant really received: `v(k) = f(actuator(u(k)))`, which differs from
/// the plan where the backlash or a limit stops the actuator. That received
/// `v(k)` is also what [`Sample::v`] reports (the plan itself moves at most
/// `dv_max` from it).
///
/// Where the scenario puts the move penalty on the actuator
/// ([`crate::ControlSpec::penalise_actuator`]), the same rule as the fuzzy
/// Hammerstein GPC's `Tuning::actuator_move_penalty` with the true map's
/// slope `s` for the move from `u_a(k−1)` (its secant over the actuator's
/// reach in one sample, `u_a(k−1) ± du_max` within the range; the local
/// slope without a rate limit): weight [`fhgpc::actuator_move_weight`] and
/// `|Δv| <= min(dv_max, |s| du_max)` (4.85).
///
/// ```
/// use fhgpc_sim::{chapter5, run, Metrics, Oracle};
/// let set = chapter5().unwrap();
/// let s = set.get("system_c").unwrap();
/// let m = Metrics::of(&run(s, &mut Oracle::new(s).unwrap()).unwrap(), s);
/// assert!((m.iae_late - 142.8).abs() < 1.5);
/// ```
#[derive(Clone, Debug)]
pub struct Oracle {
    plant: PlantSpec,
    exact: ExactGpc,
    actuator: Actuator,
    a: [f64; 1],
    b: [f64; 2],
    cores: Vec<f64>,
    d: Vec<f64>,
    f: Nonlinearity,
    /// `λ` on `Δu²` when the scenario penalises the actuator's move.
    lambda_u: Option<f64>,
    /// The scenario's bound on `|Δv|`.
    dv_max: f64,
    k: usize,
}

/// The GPC half of an ORACLE: the constrained GPC of
/// [`gpc_toeplitz::Gpc`] on the true linear part
/// `y(k) = Σ aᵢ y(k−i) + Σ bⱼ v(k−nd−j)`, window after the dead time, the
/// set point held over it, predicting from the `v` the plant really got.
/// [`Oracle`] adds the chapter 5 plant's exact inverse and backlash; the
/// plant family of the robustness run adds its own maps.
///
/// ```
/// use fhgpc_sim::ExactGpc;
/// use gpc_toeplitz::Limits;
/// let limits = Limits { v_min: 0.0, v_max: 1.0, dv_max: 0.1, ..Limits::NONE };
/// let mut g = ExactGpc::new(&[0.9], &[0.1], 2, (10, 2, 0.1), limits, 0.0).unwrap();
/// let v = g.plan(0.5, 0.0);
/// assert!(v > 0.0 && v <= 0.1 + 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct ExactGpc {
    gpc: Gpc,
    history: GpcHistory,
    limits: Limits,
    qp_failures: usize,
}

impl ExactGpc {
    /// The GPC on `a`, `b` with dead time `delay`, `(hp, hc, λ)`, the
    /// limits on `v`, at rest at `v0`.
    ///
    /// # Errors
    /// The GPC's own, for horizons, weight or model it rejects.
    pub fn new(
        a: &[f64],
        b: &[f64],
        delay: usize,
        (hp, hc, lambda): (usize, usize, f64),
        limits: Limits,
        v0: f64,
    ) -> Result<Self, gpc_toeplitz::Error> {
        let dims = ModelDims {
            na: a.len(),
            nb: b.len(),
            nd_max: delay,
        };
        let settings = GpcSettings {
            lambda,
            ..GpcSettings::default()
        };
        let mut gpc = Gpc::new(dims, Horizons::after_dead_time(hp, hc), settings)?;
        gpc.update_model_and_dead_time(a, b, delay)?;
        Ok(Self {
            gpc,
            history: GpcHistory::new(dims.n_dv_past(), dims.n_y_past(), v0),
            limits,
            qp_failures: 0,
        })
    }

    /// Samples at which the QP did not return a verified optimum.
    pub fn qp_failures(&self) -> usize {
        self.qp_failures
    }

    /// A change of the linear part (same orders).
    pub fn set_model(&mut self, a: &[f64], b: &[f64]) {
        // The model is the validated truth; a rejection cannot happen.
        if self.gpc.update_model(a, b).is_err() {
            self.qp_failures += 1;
        }
    }

    /// The weight on `Δv²` in use.
    pub fn lambda(&self) -> f64 {
        self.gpc.settings().lambda
    }

    /// A new weight on `Δv²` (a refusal keeps the old one and counts as a
    /// failure).
    pub fn set_lambda(&mut self, lambda: f64) {
        if self.gpc.set_lambda(lambda).is_err() {
            self.qp_failures += 1;
        }
    }

    /// A new bound on `|Δv|`.
    pub fn set_dv_max(&mut self, dv_max: f64) {
        self.limits.dv_max = dv_max;
    }

    /// New amplitude limits on `v`.
    pub fn set_v_limits(&mut self, v_min: f64, v_max: f64) {
        self.limits.v_min = v_min;
        self.limits.v_max = v_max;
    }

    /// The planned `v(k)` for the set point `r` from the measurement `y(k)`
    /// (a NaN `y` repeats the last one: the sample is lost); the shifted
    /// previous input where the QP gives no verified optimum.
    pub fn plan(&mut self, r: f64, y: f64) -> f64 {
        let y = if y.is_finite() { y } else { self.history.y(0) };
        self.history.measure(y);
        match self
            .gpc
            .constrained_move(&self.history.past(), Reference::Constant(r), &self.limits)
        {
            Ok(out) => {
                if out.status != QpStatus::Optimal {
                    self.qp_failures += 1;
                }
                out.v
            }
            Err(_) => {
                self.qp_failures += 1;
                self.history.last_input()
            }
        }
    }

    /// Records the `v(k)` the plant really got.
    pub fn applied(&mut self, v: f64) {
        self.history.applied(v);
    }
}

impl Oracle {
    /// The ORACLE for a scenario.
    ///
    /// # Errors
    /// [`SimError::Controller`] if the GPC rejects the scenario's horizons or
    /// weight.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let p = &scenario.plant;
        let c = &scenario.control;
        let a = p.pole_at(0);
        let f = p.nonlinearity;
        let limits = Limits {
            v_min: f.eval(p.u_min),
            v_max: f.eval(p.u_max),
            dv_max: c.dv_max,
            ..Limits::NONE
        };
        let exact = ExactGpc::new(
            &[a],
            &[1.0 - a, 0.0],
            p.delay,
            (c.tuning.hp, c.tuning.hc, c.tuning.lambda),
            limits,
            f.eval(p.u_init),
        )
        .map_err(|e| SimError::Controller {
            controller: "ORACLE".into(),
            reason: e.to_string(),
        })?;
        let cores: Vec<f64> = (0..c.n_sets)
            .map(|j| p.u_min + (p.u_max - p.u_min) * j as f64 / (c.n_sets - 1) as f64)
            .collect();
        let d = cores.iter().map(|&u| f.eval(u)).collect();
        Ok(Self {
            actuator: Actuator::new(p.u_min, p.u_max, p.du_max, p.backlash, p.u_init),
            plant: p.clone(),
            exact,
            a: [a],
            b: [1.0 - a, 0.0],
            cores,
            d,
            f,
            lambda_u: c.penalise_actuator.then_some(c.tuning.lambda),
            dv_max: c.dv_max,
            k: 0,
        })
    }

    /// Samples at which the QP did not return a verified optimum (0 on every
    /// chapter 5 scenario; the move then is the shifted previous plan).
    pub fn qp_failures(&self) -> usize {
        self.exact.qp_failures()
    }

    /// Follows the plant's changes at sample `k`.
    fn track_changes(&mut self) {
        let a = self.plant.pole_at(self.k);
        if a != self.a[0] {
            self.a = [a];
            self.b = [1.0 - a, 0.0];
            self.exact.set_model(&self.a, &self.b);
        }
        let f = self.plant.nonlinearity_at(self.k);
        if f != self.f {
            self.f = f;
            self.exact
                .set_v_limits(f.eval(self.plant.u_min), f.eval(self.plant.u_max));
            for (d, &c) in self.d.iter_mut().zip(&self.cores) {
                *d = f.eval(c);
            }
        }
    }

    /// With the move penalty on the actuator: the weight and the v-domain
    /// rate limit for the move from the actuator's present output.
    fn weigh_actuator_move(&mut self) {
        let Some(lambda_u) = self.lambda_u else {
            return;
        };
        let (u_min, u_max) = (self.plant.u_min, self.plant.u_max);
        let u_a = self.actuator.output();
        let slope = match self.plant.du_max {
            Some(du) if du > 0.0 => {
                let (lo, hi) = ((u_a - du).max(u_min), (u_a + du).min(u_max));
                (self.f.eval(hi) - self.f.eval(lo)) / (hi - lo)
            }
            _ => self.f.slope(u_a),
        };
        let mean = (self.f.eval(u_max) - self.f.eval(u_min)) / (u_max - u_min);
        let current = self.exact.lambda();
        if let Some(l) = fhgpc::actuator_move_weight(lambda_u, slope, mean, current) {
            self.exact.set_lambda(l);
        }
        let du = self.plant.du_max.unwrap_or(f64::INFINITY);
        self.exact.set_dv_max(self.dv_max.min(slope.abs() * du));
    }

    /// The command that makes the actuator output `target`.
    fn backlash_inverse(&self, target: f64) -> f64 {
        let half = 0.5 * self.plant.backlash;
        let out = self.actuator.output();
        if target > out {
            target + half
        } else if target < out {
            target - half
        } else {
            self.actuator.command()
        }
    }
}

impl LoopController for Oracle {
    fn step(&mut self, r: f64, y: f64) -> Sample {
        self.track_changes();
        self.weigh_actuator_move();
        let (u_min, u_max) = (self.plant.u_min, self.plant.u_max);
        let v_plan = self.exact.plan(r, y);
        let u_a = self.f.inverse(v_plan, u_min, u_max);
        let mut u = self.backlash_inverse(u_a).clamp(u_min, u_max);
        if let Some(du) = self.plant.du_max {
            let prev = self.actuator.command();
            u = prev + (u - prev).clamp(-du, du);
        }
        let v_real = self.f.eval(self.actuator.apply(u));
        self.exact.applied(v_real);
        self.k += 1;
        Sample { u, v: v_real }
    }

    fn identified(&self) -> Option<Identified<'_>> {
        Some(Identified {
            a: &self.a,
            b: &self.b,
            cores: &self.cores,
            d: &self.d,
            nd: self.plant.delay,
        })
    }
}
