//! The controller object: unconstrained and constrained GPC moves
//! (4.50–4.66) in the v-domain of the Hammerstein model (4.81–4.86).

use miqp_actuator::{ConstraintIndex, QpBackend, QpProblem, QpSolver, QpStatus, WarmStart};

use crate::prediction::check_len;
use crate::{
    Error, GainStatus, GpcSettings, Horizons, Limits, ModelDims, Past, Prediction, Reference,
    UnconstrainedGain,
};

/// What one constrained move produced. The planned sequence is
/// [`Gpc::plan`].
///
/// ```
/// use gpc_toeplitz::{MoveOutcome, QpStatus};
/// let o = MoveOutcome { dv: 0.1, v: 1.1, status: QpStatus::Optimal, iterations: 0, slack: 0.0 };
/// assert!(!o.slack_active());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveOutcome {
    /// `Δv(k)`, the first move. Verified optimal only with
    /// [`QpStatus::Optimal`]; otherwise the first move of the previous plan
    /// shifted by one sample (a fallback that may violate the new limits).
    pub dv: f64,
    /// `v(k) = v(k−1) + Δv(k)`, the virtual input to hand to the inverse.
    pub v: f64,
    /// The QP's numerical outcome.
    pub status: QpStatus,
    /// Active-set iterations of the QP.
    pub iterations: usize,
    /// The slack `s` of the soft output limits (0 without output limits or
    /// when the limits hold).
    pub slack: f64,
}

impl MoveOutcome {
    /// Whether the soft output limits had to be relaxed (`s > 0`).
    pub fn slack_active(&self) -> bool {
        self.slack > 0.0
    }
}

/// Generalized Predictive Control of `y(k) = Σ aᵢ y(k−i) + Σ bⱼ v(k−nd−j)`
/// as CARIMA, minimising `J = ‖w − ŷ‖² + λ‖Δv_f‖²` over the window of
/// [`Horizons`] (4.50, 4.81–4.83 with `λ = λ'`, the weight on Δv).
///
/// - [`Gpc::unconstrained_move`]: `Δv(k) = kᵀ(w − P Δv_p − Q y_p)` with the
///   precomputed gain row of [`UnconstrainedGain`].
/// - [`Gpc::constrained_move`]: the QP of (4.59–4.66) over
///   `x = (Δv_f, s)` with rate bounds, amplitude rows `C_{1/Δ} Δv_f + L v(k−1)`
///   and soft output rows `H Δv_f + f ∓ s`, solved by
///   [`miqp_actuator::QpSolver`] with the previous active set shifted by one
///   sample as warm start.
///
/// All workspace is allocated in [`Gpc::new`]; the moves and
/// [`Gpc::update_model`] allocate nothing. The matrices and the gain change
/// only in [`Gpc::update_model`], [`Gpc::update_model_and_dead_time`] and
/// [`Gpc::set_lambda`].
///
/// ```
/// use gpc_toeplitz::{Gpc, GpcSettings, Horizons, Limits, ModelDims, Past, QpStatus, Reference};
/// let dims = ModelDims { na: 1, nb: 1, nd_max: 2 };
/// let mut gpc = Gpc::new(dims, Horizons::after_dead_time(10, 2), GpcSettings::default()).unwrap();
/// gpc.update_model_and_dead_time(&[0.9], &[0.1], 2).unwrap();
/// let past = Past { dv: &[0.0, 0.0], y: &[0.0, 0.0], v: 0.0 };
/// let free = gpc.unconstrained_move(&past, Reference::Constant(1.0)).unwrap();
/// assert!(free > 0.0);
/// let lim = Limits { dv_max: 0.5 * free, ..Limits::NONE };
/// let out = gpc.constrained_move(&past, Reference::Constant(1.0), &lim).unwrap();
/// assert_eq!(out.status, QpStatus::Optimal);
/// assert!((out.dv - 0.5 * free).abs() < 1e-9);
/// assert_eq!(gpc.plan().len(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct Gpc {
    settings: GpcSettings,
    pred: Prediction,
    gain: UnconstrainedGain,
    solver: QpSolver,
    /// `S` (hc × hc) and `[S 0; 0 ρ_q]`, column-major.
    h_plain: Vec<f64>,
    h_slack: Vec<f64>,
    /// Amplitude rows (2hc × hc), and amplitude + output rows
    /// ((2hc + 2hp) × (hc + 1)), column-major.
    a_plain: Vec<f64>,
    a_slack: Vec<f64>,
    f_qp: Vec<f64>,
    b_qp: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    free: Vec<f64>,
    err: Vec<f64>,
    plan: Vec<f64>,
    warm: Vec<usize>,
    n_warm: usize,
    /// Shape of the last optimal QP (`true`: with slack); its active set is
    /// in `warm`.
    warm_shape: Option<bool>,
}

impl Gpc {
    /// Allocates everything for `dims` and `horizons`; the model is zero
    /// until [`Gpc::update_model_and_dead_time`].
    pub fn new(dims: ModelDims, horizons: Horizons, settings: GpcSettings) -> Result<Self, Error> {
        settings.validate()?;
        let pred = Prediction::new(dims, horizons)?;
        let (hp, hc) = (horizons.hp(), horizons.hc);
        let m_slack = 2 * hc + 2 * hp;
        let solver =
            QpSolver::new(hc + 1, m_slack, settings.qp).map_err(|_| Error::InvalidWeight {
                what: "qp settings (see QpSettings::validate)",
            })?;
        let mut gpc = Gpc {
            settings,
            gain: UnconstrainedGain::new(&pred),
            pred,
            solver,
            h_plain: vec![0.0; hc * hc],
            h_slack: vec![0.0; (hc + 1) * (hc + 1)],
            a_plain: vec![0.0; 2 * hc * hc],
            a_slack: vec![0.0; m_slack * (hc + 1)],
            f_qp: vec![0.0; hc + 1],
            b_qp: vec![0.0; m_slack],
            lb: vec![0.0; hc + 1],
            ub: vec![0.0; hc + 1],
            free: vec![0.0; hp],
            err: vec![0.0; hp],
            plan: vec![0.0; hc],
            warm: vec![0; hc + 2],
            n_warm: 0,
            warm_shape: None,
        };
        gpc.rebuild()?;
        Ok(gpc)
    }

    /// New `a`, `b` with the dead time kept; see
    /// [`Gpc::update_model_and_dead_time`].
    pub fn update_model(&mut self, a: &[f64], b: &[f64]) -> Result<GainStatus, Error> {
        let nd = self.pred.dead_time();
        self.update_model_and_dead_time(a, b, nd)
    }

    /// Replaces the model (finite `a`, `b` of lengths `na`, `nb`; any
    /// stability; `nd ≤ nd_max`), rebuilds `H`, `P`, `Q`, the gain and the QP
    /// matrices in place. On `Err` nothing changes. Does not allocate.
    pub fn update_model_and_dead_time(
        &mut self,
        a: &[f64],
        b: &[f64],
        nd: usize,
    ) -> Result<GainStatus, Error> {
        self.pred.update_model(a, b, nd)?;
        self.rebuild()
    }

    /// Changes λ (finite, `≥ 0`) and recomputes the gain. On `Err` nothing
    /// changes. Does not allocate.
    pub fn set_lambda(&mut self, lambda: f64) -> Result<GainStatus, Error> {
        GpcSettings {
            lambda,
            ..self.settings
        }
        .validate()?;
        self.settings.lambda = lambda;
        self.rebuild()
    }

    fn rebuild(&mut self) -> Result<GainStatus, Error> {
        let status = self.gain.update(&self.pred, self.settings.lambda)?;
        let hc = self.pred.horizons().hc;
        let hp = self.pred.horizons().hp();
        let s = self.gain.hessian();
        let n = hc + 1;
        for j in 0..hc {
            for i in 0..hc {
                self.h_plain[i + j * hc] = s[(i, j)];
                self.h_slack[i + j * n] = s[(i, j)];
            }
            self.h_slack[hc + j * n] = 0.0;
            self.h_slack[j + hc * n] = 0.0;
        }
        self.h_slack[hc + hc * n] = self.settings.slack_quadratic;

        // v(k+i) − v(k−1) = Σ_{l ≤ i} Δv(k+l): the rows of C_{1/Δ} (4.62).
        let m_plain = 2 * hc;
        let m = 2 * hc + 2 * hp;
        self.a_slack.fill(0.0);
        for j in 0..hc {
            for i in 0..hc {
                let c = if j <= i { 1.0 } else { 0.0 };
                self.a_plain[i + j * m_plain] = c;
                self.a_plain[hc + i + j * m_plain] = -c;
                self.a_slack[i + j * m] = c;
                self.a_slack[hc + i + j * m] = -c;
            }
        }
        let h = self.pred.h();
        for r in 0..hp {
            for j in 0..hc {
                self.a_slack[2 * hc + r + j * m] = h[(r, j)];
                self.a_slack[2 * hc + hp + r + j * m] = -h[(r, j)];
            }
            self.a_slack[2 * hc + r + hc * m] = -1.0;
            self.a_slack[2 * hc + hp + r + hc * m] = -1.0;
        }
        Ok(status)
    }

    fn check_past(&self, past: &Past<'_>) -> Result<(), Error> {
        let dims = self.pred.dims();
        check_len("past.dv", dims.n_dv_past(), past.dv.len())?;
        check_len("past.y", dims.n_y_past(), past.y.len())?;
        if past.dv.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what: "past.dv" });
        }
        if past.y.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what: "past.y" });
        }
        if !past.v.is_finite() {
            return Err(Error::NonFinite { what: "past.v" });
        }
        Ok(())
    }

    /// `Δv(k)` of the unconstrained law (4.56 with the sign of DESIGN.md)
    /// from the precomputed gain: `O(hp + nd + nb + na)`, no allocation.
    /// Zero when the Hessian is singular ([`Gpc::gain_status`]).
    pub fn unconstrained_move(&self, past: &Past<'_>, w: Reference<'_>) -> Result<f64, Error> {
        self.check_past(past)?;
        w.validate(self.pred.horizons().hp())?;
        self.gain.first_move(w, past.dv, past.y)
    }

    /// One constrained move: `min J` subject to `limits` (validated; see
    /// [`Limits`]). Output limits are soft, so with only output limits the
    /// QP is always feasible; rate and amplitude limits are hard and may
    /// conflict (e.g. `v(k−1)` farther than `dv_max` outside
    /// `[v_min, v_max]`), which returns [`QpStatus::PrimalInfeasible`].
    /// Invalid arguments are an `Err` and change nothing. No allocation.
    pub fn constrained_move(
        &mut self,
        past: &Past<'_>,
        w: Reference<'_>,
        limits: &Limits,
    ) -> Result<MoveOutcome, Error> {
        self.check_past(past)?;
        let hz = self.pred.horizons();
        let (hp, hc) = (hz.hp(), hz.hc);
        w.validate(hp)?;
        limits.validate()?;

        self.pred
            .free_response_to(past.dv, past.y, &mut self.free)?;
        let with_slack = limits.has_output_limits();
        let n = if with_slack { hc + 1 } else { hc };
        let m = if with_slack { 2 * hc + 2 * hp } else { 2 * hc };

        // ½J: ½ Δv_fᵀ S Δv_f + Δv_fᵀ Hᵀ(f − w) + ½ρ_q s² + ½ρ_l s.
        for (r, (e, &f)) in self.err.iter_mut().zip(&self.free).enumerate() {
            *e = f - w.at(r);
        }
        let h_cols = self.pred.h().as_slice().chunks_exact(hp);
        for (f, col) in self.f_qp.iter_mut().zip(h_cols) {
            *f = col.iter().zip(&self.err).map(|(h, e)| h * e).sum();
        }
        self.f_qp[hc] = 0.5 * self.settings.slack_linear;
        for i in 0..hc {
            self.b_qp[i] = limits.v_max - past.v;
            self.b_qp[hc + i] = past.v - limits.v_min;
            self.lb[i] = -limits.dv_max;
            self.ub[i] = limits.dv_max;
        }
        self.lb[hc] = 0.0;
        self.ub[hc] = f64::INFINITY;
        if with_slack {
            for r in 0..hp {
                self.b_qp[2 * hc + r] = limits.y_max - self.free[r];
                self.b_qp[2 * hc + hp + r] = self.free[r] - limits.y_min;
            }
        }

        let (hq, aq) = if with_slack {
            (&self.h_slack[..], &self.a_slack[..])
        } else {
            (&self.h_plain[..], &self.a_plain[..])
        };
        let problem = QpProblem::new(hq, &self.f_qp[..n])
            .with_inequalities(aq, &self.b_qp[..m])
            .with_bounds(&self.lb[..n], &self.ub[..n]);
        let warm = if self.warm_shape == Some(with_slack) {
            WarmStart::ActiveSet(&self.warm[..self.n_warm])
        } else {
            WarmStart::Cold
        };
        let status = self
            .solver
            .solve(&problem, warm)
            .expect("the QP is built from validated data in preallocated storage");
        let iterations = self.solver.iterations();

        let ix = problem.index();
        let mut slack = 0.0;
        match (status, self.solver.solution()) {
            (QpStatus::Optimal, Some(x)) => {
                // The QP meets the hard limits to its tolerance (~1e-9);
                // projecting onto them, move by move, makes them exact up
                // to rounding and moves the plan by no more than that.
                let mut v = past.v;
                for (p, &xi) in self.plan.iter_mut().zip(&x[..hc]) {
                    let v_next = (v + xi.clamp(-limits.dv_max, limits.dv_max))
                        .clamp(limits.v_min, limits.v_max);
                    *p = v_next - v;
                    v = v_next;
                }
                if with_slack && !self.solver.active_set().contains(&ix.lower(hc)) {
                    slack = x[hc].max(0.0);
                }
                self.n_warm =
                    shift_active_set(self.solver.active_set(), ix, hc, hp, &mut self.warm);
                self.warm_shape = Some(with_slack);
            }
            _ => {
                self.plan.copy_within(1.., 0);
                self.plan[hc - 1] = 0.0;
                self.warm_shape = None;
            }
        }
        let dv = self.plan[0];
        Ok(MoveOutcome {
            dv,
            v: past.v + dv,
            status,
            iterations,
            slack,
        })
    }

    /// The planned moves `Δv(k) … Δv(k+hc−1)` of the last constrained move
    /// (see [`MoveOutcome::dv`] for what it holds after a failed QP).
    pub fn plan(&self) -> &[f64] {
        &self.plan
    }

    /// The free response `f = P Δv_p + Q y_p` of the last constrained move.
    pub fn free_response(&self) -> &[f64] {
        &self.free
    }

    /// The predictor (matrices `H`, `P`, `Q`, current model and window).
    pub fn prediction(&self) -> &Prediction {
        &self.pred
    }

    /// The unconstrained gain.
    pub fn gain(&self) -> &UnconstrainedGain {
        &self.gain
    }

    /// Whether `HᵀH + λI` is positive definite for the current model and λ.
    pub fn gain_status(&self) -> GainStatus {
        self.gain.status()
    }

    /// The settings in use.
    pub fn settings(&self) -> &GpcSettings {
        &self.settings
    }

    /// Forgets the plan and the warm start (e.g. after a manual period).
    pub fn reset_plan(&mut self) {
        self.plan.fill(0.0);
        self.warm_shape = None;
    }
}

/// The previous active set moved one sample on: the constraint on move
/// `i + 1` (rate bound, amplitude row) or prediction `r + 1` (output row)
/// becomes the one on `i` (`r`); constraints on move 0 or prediction 0 are
/// dropped; the slack's bound is kept. Returns the count written to `out`.
fn shift_active_set(
    active: &[usize],
    ix: ConstraintIndex,
    hc: usize,
    hp: usize,
    out: &mut [usize],
) -> usize {
    let mut count = 0;
    for &j in active {
        let shifted = if j < ix.m {
            let (block, pos, len) = if j < 2 * hc {
                (j / hc, j % hc, hc)
            } else {
                let k = j - 2 * hc;
                (2 + k / hp, k % hp, hp)
            };
            let base = if block < 2 {
                block * hc
            } else {
                2 * hc + (block - 2) * hp
            };
            (pos > 0 && pos < len).then(|| base + pos - 1)
        } else {
            let k = j - ix.m;
            let (side, i) = (k / ix.n, k % ix.n);
            if i == hc {
                Some(j)
            } else {
                (i > 0).then(|| ix.m + side * ix.n + i - 1)
            }
        };
        if let Some(s) = shifted {
            out[count] = s;
            count += 1;
        }
    }
    count
}
