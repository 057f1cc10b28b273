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
/// Hammerstein GPC's `Tuning::actuator_move_penalty` with the true slope
/// `f'(u_a(k−1))`: weight [`fhgpc::actuator_move_weight`] and
/// `|Δv| <= min(dv_max, |f'| du_max)` (4.85).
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
    gpc: Gpc,
    history: GpcHistory,
    actuator: Actuator,
    limits: Limits,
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
    qp_failures: usize,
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
        let err = |e: gpc_toeplitz::Error| SimError::Controller {
            controller: "ORACLE".into(),
            reason: e.to_string(),
        };
        let dims = ModelDims {
            na: 1,
            nb: 2,
            nd_max: p.delay,
        };
        let settings = GpcSettings {
            lambda: c.tuning.lambda,
            ..GpcSettings::default()
        };
        let mut gpc = Gpc::new(
            dims,
            Horizons::after_dead_time(c.tuning.hp, c.tuning.hc),
            settings,
        )
        .map_err(err)?;
        let a = p.pole_at(0);
        gpc.update_model_and_dead_time(&[a], &[1.0 - a, 0.0], p.delay)
            .map_err(err)?;
        let f = p.nonlinearity;
        let cores: Vec<f64> = (0..c.n_sets)
            .map(|j| p.u_min + (p.u_max - p.u_min) * j as f64 / (c.n_sets - 1) as f64)
            .collect();
        let d = cores.iter().map(|&u| f.eval(u)).collect();
        Ok(Self {
            history: GpcHistory::new(dims.n_dv_past(), dims.n_y_past(), f.eval(p.u_init)),
            actuator: Actuator::new(p.u_min, p.u_max, p.du_max, p.backlash, p.u_init),
            limits: Limits {
                v_min: f.eval(p.u_min),
                v_max: f.eval(p.u_max),
                dv_max: c.dv_max,
                ..Limits::NONE
            },
            plant: p.clone(),
            gpc,
            a: [a],
            b: [1.0 - a, 0.0],
            cores,
            d,
            f,
            lambda_u: c.penalise_actuator.then_some(c.tuning.lambda),
            dv_max: c.dv_max,
            k: 0,
            qp_failures: 0,
        })
    }

    /// Samples at which the QP did not return a verified optimum (0 on every
    /// chapter 5 scenario; the move then is the shifted previous plan).
    pub fn qp_failures(&self) -> usize {
        self.qp_failures
    }

    /// Follows the plant's changes at sample `k`.
    fn track_changes(&mut self) {
        let a = self.plant.pole_at(self.k);
        if a != self.a[0] {
            self.a = [a];
            self.b = [1.0 - a, 0.0];
            // The model is the validated truth; a rejection cannot happen.
            if self.gpc.update_model(&self.a, &self.b).is_err() {
                self.qp_failures += 1;
            }
        }
        let f = self.plant.nonlinearity_at(self.k);
        if f != self.f {
            self.f = f;
            self.limits.v_min = f.eval(self.plant.u_min);
            self.limits.v_max = f.eval(self.plant.u_max);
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
        let slope = self.f.slope(self.actuator.output());
        let mean = (self.f.eval(u_max) - self.f.eval(u_min)) / (u_max - u_min);
        let current = self.gpc.settings().lambda;
        if let Some(l) = fhgpc::actuator_move_weight(lambda_u, slope, mean, current) {
            if self.gpc.set_lambda(l).is_err() {
                self.qp_failures += 1;
            }
        }
        let du = self.plant.du_max.unwrap_or(f64::INFINITY);
        self.limits.dv_max = self.dv_max.min(slope.abs() * du);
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
        self.history.measure(y);
        let (u_min, u_max) = (self.plant.u_min, self.plant.u_max);
        let v_plan = match self.gpc.constrained_move(
            &self.history.past(),
            Reference::Constant(r),
            &self.limits,
        ) {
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
        };
        let u_a = self.f.inverse(v_plan, u_min, u_max);
        let mut u = self.backlash_inverse(u_a).clamp(u_min, u_max);
        if let Some(du) = self.plant.du_max {
            let prev = self.actuator.command();
            u = prev + (u - prev).clamp(-du, du);
        }
        let v_real = self.f.eval(self.actuator.apply(u));
        self.history.applied(v_real);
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
