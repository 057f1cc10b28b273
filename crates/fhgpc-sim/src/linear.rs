//! LINEAR: adaptive linear GPC on `u`, the nonlinearity ignored.

use gpc_toeplitz::{Gpc, GpcSettings, Horizons, Limits, ModelDims, QpStatus, Reference};
use hammerstein_rls::{CovarianceBound, Rls, RlsSettings};

use super::history::GpcHistory;
use super::{Identified, LoopController, Sample, Scenario, SimError};

/// Settings of [`Linear`]; each default beside its field.
///
/// ```
/// let s = fhgpc_sim::LinearSettings::default();
/// assert_eq!(s.prior_pole, 0.95);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSettings {
    /// The RLS: by default the forgetting factor, `P(0)` and covariance
    /// bound the fuzzy Hammerstein GPC is given ([`fhgpc::Config`]'s
    /// `forgetting` 0.995 and `p0` 100, [`fhgpc::Tuning`]'s
    /// `covariance_max` 1e3 on each diagonal element), constant forgetting.
    /// (Until issue 16 it was [`RlsSettings::default`], forgetting 0.998:
    /// iae_late 353.6 on `varying` instead of 266.8, a reference weaker
    /// than an engineer would build.)
    pub rls: RlsSettings,
    /// Prior pole `a₁` of the start-up model, which has unit gain on the
    /// first `b` tap (`b₁ = 1 − a₁`) and no bias: a safe move direction from
    /// the first sample. Default 0.95.
    pub prior_pole: f64,
}

impl Default for LinearSettings {
    fn default() -> Self {
        let (config, tuning) = (fhgpc::Config::default(), fhgpc::Tuning::default());
        Self {
            rls: RlsSettings {
                lambda: config.forgetting,
                p0: config.p0,
                covariance_bound: CovarianceBound::Diagonal {
                    p_max: tuning.covariance_max,
                },
                variable_forgetting: None,
            },
            prior_pole: 0.95,
        }
    }
}

/// The "linear MPC" the seed says fuzzy MPC beats: RLS on the ARX model with
/// a bias term
///
/// ```text
/// y(k) = Σᵢ aᵢ y(k−i) + Σⱼ bⱼ u(k−nd−j) + c,   i = 1..na, j = 1..nb′
/// ```
///
/// (`hammerstein_rls::Rls` on `φ = (y(k−1)…, u(k−nd−1)…, 1)`), and the
/// constrained GPC of [`gpc_toeplitz::Gpc`] on `u` with the scenario's `hp`,
/// `hc`, `λ` on `Δu`, `|Δu| ≤ min(dv_max, du_max)`, `u ∈ [u_min, u_max]`
/// (the CARIMA increment removes the bias). Where the dead time is uncertain
/// (`nd_max > nd`), the numerator spans it: `nb′ = nb + nd_max − nd` taps
/// from `nd`, the usual linear answer to an unknown delay, and the window
/// `ŷ(k+nd+1) … ŷ(k+nd_max+hp)` covers every dead time it may have.
///
/// The GPC takes a new estimate only if it is plausible: finite,
/// `Σ|aᵢ| < 1` (stable), and a positive static gain `Σbⱼ / (1 − Σaᵢ)` (every
/// chapter 5 nonlinearity is increasing); otherwise it keeps the last
/// plausible model. The backlash is not compensated.
///
/// ```
/// use fhgpc_sim::{chapter5, run, Linear, LinearSettings, Metrics};
/// let set = chapter5().unwrap();
/// let s = set.get("system_c").unwrap();
/// let mut lin = Linear::new(s, LinearSettings::default()).unwrap();
/// let m = Metrics::of(&run(s, &mut lin).unwrap(), s);
/// assert_eq!(m.u_violation, 0.0);
/// ```
#[derive(Clone, Debug)]
pub struct Linear {
    rls: Rls,
    gpc: Gpc,
    history: GpcHistory,
    limits: Limits,
    /// Applied inputs `u(k−1), u(k−2), …` (length `nd + nb′`).
    inputs: Vec<f64>,
    phi: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    na: usize,
    nd: usize,
    k: usize,
    qp_failures: usize,
}

impl Linear {
    /// LINEAR for a scenario.
    ///
    /// # Errors
    /// [`SimError::Controller`] if the RLS or GPC rejects the settings or
    /// the scenario's structure, or `prior_pole ∉ [0, 1)`.
    pub fn new(scenario: &Scenario, settings: LinearSettings) -> Result<Self, SimError> {
        let c = &scenario.control;
        let err = |reason: String| SimError::Controller {
            controller: "LINEAR".into(),
            reason,
        };
        if !(0.0..1.0).contains(&settings.prior_pole) || c.na == 0 {
            return Err(err("needs na >= 1 and a prior pole in [0, 1)".into()));
        }
        let (na, nd) = (c.na, c.nd);
        let nb = c.nb + c.nd_max - c.nd;
        let n = na + nb + 1;
        let mut rls = Rls::new(n, settings.rls).map_err(|e| err(e.to_string()))?;
        let mut theta = vec![0.0; n];
        theta[0] = settings.prior_pole;
        theta[na] = 1.0 - settings.prior_pole;
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            p[i * n + i] = settings.rls.p0;
        }
        rls.set_state(&theta, &p).map_err(|e| err(e.to_string()))?;
        let dims = ModelDims { na, nb, nd_max: nd };
        let gpc_settings = GpcSettings {
            lambda: c.tuning.lambda,
            ..GpcSettings::default()
        };
        let horizons = if c.nd_max > c.nd {
            Horizons::fixed(nd + 1, c.nd_max + c.tuning.hp, c.tuning.hc)
        } else {
            Horizons::after_dead_time(c.tuning.hp, c.tuning.hc)
        };
        let mut gpc = Gpc::new(dims, horizons, gpc_settings).map_err(|e| err(e.to_string()))?;
        let (a, b) = (theta[..na].to_vec(), theta[na..na + nb].to_vec());
        gpc.update_model_and_dead_time(&a, &b, nd)
            .map_err(|e| err(e.to_string()))?;
        Ok(Self {
            rls,
            gpc,
            history: GpcHistory::new(dims.n_dv_past(), dims.n_y_past().max(na + 1), c.u_init),
            limits: Limits {
                v_min: c.u_min,
                v_max: c.u_max,
                dv_max: c.du_max.map_or(c.dv_max, |du| du.min(c.dv_max)),
                ..Limits::NONE
            },
            inputs: vec![c.u_init; nd + nb],
            phi: vec![0.0; n],
            a,
            b,
            na,
            nd,
            k: 0,
            qp_failures: 0,
        })
    }

    /// Samples at which the QP did not return a verified optimum.
    pub fn qp_failures(&self) -> usize {
        self.qp_failures
    }

    /// The RLS estimate `(a, b, c)` as one vector.
    pub fn theta(&self) -> &[f64] {
        self.rls.theta()
    }

    /// One RLS step on `y(k)` and, if the estimate is plausible, the GPC's
    /// new model.
    fn identify(&mut self, y: f64) {
        let na = self.na;
        let nb = self.b.len();
        for i in 0..na {
            self.phi[i] = self.history.y(i + 1);
        }
        self.phi[na..na + nb].copy_from_slice(&self.inputs[self.nd..self.nd + nb]);
        self.phi[na + nb] = 1.0;
        if self.rls.update(&self.phi, y).is_err() {
            return;
        }
        let theta = self.rls.theta();
        let (a, b) = (&theta[..na], &theta[na..na + nb]);
        let sum_abs_a: f64 = a.iter().map(|x| x.abs()).sum();
        let gain = b.iter().sum::<f64>() / (1.0 - a.iter().sum::<f64>());
        if sum_abs_a < 1.0 && gain > 0.0 && gain.is_finite() && b.iter().all(|x| x.is_finite()) {
            self.a.copy_from_slice(a);
            self.b.copy_from_slice(b);
            // Validated above; on a rejection the GPC keeps its old model.
            let _ = self.gpc.update_model(&self.a, &self.b);
        }
    }
}

impl LoopController for Linear {
    fn step(&mut self, r: f64, y: f64) -> Sample {
        self.history.measure(y);
        if self.k > 0 {
            self.identify(y);
        }
        let u = match self.gpc.constrained_move(
            &self.history.past(),
            Reference::Constant(r),
            &self.limits,
        ) {
            Ok(out) if out.status == QpStatus::Optimal => out.v,
            _ => {
                self.qp_failures += 1;
                self.history.last_input()
            }
        }
        .clamp(self.limits.v_min, self.limits.v_max);
        self.history.applied(u);
        self.inputs.rotate_right(1);
        self.inputs[0] = u;
        self.k += 1;
        Sample { u, v: f64::NAN }
    }

    fn identified(&self) -> Option<Identified<'_>> {
        Some(Identified {
            a: &self.a,
            b: &self.b,
            cores: &[],
            d: &[],
            nd: self.nd,
        })
    }
}
