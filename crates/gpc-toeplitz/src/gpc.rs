//! The controller object: unconstrained and constrained GPC moves
//! (4.50–4.66) in the v-domain of the Hammerstein model (4.81–4.86).

use dense_kernels::{axpy, cholesky_solve_in_place, dot};
use miqp_actuator::{QpBackend, QpError, QpProblem, QpSolver, QpStatus, WarmStart};

use crate::constraints::{Rows, Slot, V_MAX, V_MIN};
use crate::prediction::{axpy_columns, check_len};
use crate::{
    cholesky, Error, GpcSettings, HessianStatus, Horizons, Limits, ModelDims, Past, Prediction,
    Reference, UnconstrainedGain,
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
    /// Active-set iterations of the QP (0: no QP was solved, because the
    /// unconstrained minimiser, or the minimiser with the warm start's rate
    /// bounds and amplitude rows held, met every limit and the KKT
    /// conditions).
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
///   sample as warm start. When the unconstrained minimiser
///   `Δv_f = S⁻¹Hᵀ(w − f)` meets every limit, or the minimiser with the
///   warm start's rate bounds and amplitude rows held (a ramp at its rate
///   limit, an input resting at a limit) meets every limit with
///   multipliers of the right sign, it is the QP's solution (its KKT
///   conditions hold) and is returned without the QP (`O(hc² + hc·hp)` for
///   a few held constraints, [`MoveOutcome::iterations`] 0).
///   The QP carries rows only for the limits that are finite and can bind
///   (a row the rate bounds imply is skipped); its matrices are built and
///   factored when the model or λ changed, or when a block of rows that can
///   now bind is missing (at most four times per model); every other sample
///   hands the QP only the new linear term and right-hand sides.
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
    /// `S` (hc × hc) and `[S 0; 0 ρ_q]`, column-major, and `S⁻¹` (zero
    /// when `S` is singular).
    h_plain: Vec<f64>,
    h_slack: Vec<f64>,
    s_inv: Vec<f64>,
    /// The general rows of the QP; valid for the current model, and set up
    /// in `solver`, only while `rows_valid`.
    rows: Rows,
    rows_valid: bool,
    /// Rows restored by [`Gpc::load_moves`] are not yet set up in `solver`.
    setup_pending: bool,
    f_qp: Vec<f64>,
    b_qp: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    free: Vec<f64>,
    err: Vec<f64>,
    y_hat: Vec<f64>,
    plan: Vec<f64>,
    /// The last optimal move's active set shifted one sample on (`n_warm`
    /// slots), and its indices in the next QP; `warm_next` receives the
    /// shift of a move solved without the QP.
    warm: Vec<Slot>,
    n_warm: usize,
    warm_ix: Vec<usize>,
    warm_next: Vec<Slot>,
    /// `S⁻¹C_{1/Δ}ᵀ` (column i: `S⁻¹` applied to the amplitude row of move
    /// i) and `C_{1/Δ} S⁻¹ C_{1/Δ}ᵀ`, the blocks of `E S⁻¹ Eᵀ` for held
    /// constraints.
    s_inv_sum: Vec<f64>,
    c_s_inv_ct: Vec<f64>,
    /// The constraints a move without the QP holds, the Cholesky factor of
    /// `G = E S⁻¹ Eᵀ` over them (valid for the `held_factored` first ones,
    /// in this order, and the current S) and their multipliers.
    held: Vec<Held>,
    held_block: Vec<f64>,
    held_factored: usize,
    held_mult: Vec<f64>,
}

/// A constraint on the moves alone, `sign · x_i ≤ b` (a rate bound) or
/// `sign · Σ_{l ≤ i} x_l ≤ b` (an amplitude row, `sum`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Held {
    i: usize,
    sum: bool,
    sign: f64,
    b: f64,
}

impl Held {
    /// Whether `other` is the same row (`b` aside).
    fn same_row(&self, other: &Held) -> bool {
        (self.i, self.sum, self.sign) == (other.i, other.sum, other.sign)
    }

    /// `aᵀy`.
    fn apply(&self, y: &[f64]) -> f64 {
        self.sign
            * if self.sum {
                y[..=self.i].iter().sum()
            } else {
                y[self.i]
            }
    }
}

/// Projects the moves `x` from `v(k−1) = v` onto the hard limits, move by
/// move: a plan that meets them to the QP's tolerance (~1e-9) then meets
/// them exactly up to rounding and moves by no more than that.
fn project_mut(x: &mut [f64], mut v: f64, limits: &Limits) {
    for xi in x.iter_mut() {
        let v_next =
            (v + xi.clamp(-limits.dv_max, limits.dv_max)).clamp(limits.v_min, limits.v_max);
        *xi = v_next - v;
        v = v_next;
    }
}

impl Gpc {
    /// Allocates everything for `dims` and `horizons`; the model is zero
    /// until [`Gpc::update_model_and_dead_time`].
    pub fn new(dims: ModelDims, horizons: Horizons, settings: GpcSettings) -> Result<Self, Error> {
        settings.validate()?;
        let pred = Prediction::new(dims, horizons)?;
        let (hp, hc) = (horizons.hp(), horizons.hc);
        let m_max = 2 * hc + 2 * hp;
        let solver = QpSolver::new(hc + 1, m_max, settings.qp).map_err(|e| match e {
            QpError::OutOfMemory => Error::OutOfMemory,
            _ => Error::InvalidWeight {
                what: "qp settings (see QpSettings::validate)",
            },
        })?;
        let mut gpc = Gpc {
            settings,
            gain: UnconstrainedGain::new(&pred)?,
            pred,
            solver,
            h_plain: dense_kernels::try_filled(dense_kernels::try_size(hc, hc)?, 0.0)?,
            h_slack: dense_kernels::try_filled(dense_kernels::try_size(hc + 1, hc + 1)?, 0.0)?,
            s_inv: dense_kernels::try_filled(dense_kernels::try_size(hc, hc)?, 0.0)?,
            rows: Rows::new(hc, hp)?,
            rows_valid: false,
            setup_pending: false,
            f_qp: dense_kernels::try_filled(hc + 1, 0.0)?,
            b_qp: dense_kernels::try_filled(m_max, 0.0)?,
            lb: dense_kernels::try_filled(hc + 1, 0.0)?,
            ub: dense_kernels::try_filled(hc + 1, 0.0)?,
            free: dense_kernels::try_filled(hp, 0.0)?,
            err: dense_kernels::try_filled(hp, 0.0)?,
            y_hat: dense_kernels::try_filled(hp, 0.0)?,
            plan: dense_kernels::try_filled(hc, 0.0)?,
            warm: dense_kernels::try_filled(dense_kernels::try_size(2, hc + 2)?, Slot::Lower(0))?,
            n_warm: 0,
            warm_ix: dense_kernels::try_filled(dense_kernels::try_size(2, hc + 2)?, 0)?,
            warm_next: dense_kernels::try_filled(
                dense_kernels::try_size(2, hc + 2)?,
                Slot::Lower(0),
            )?,
            s_inv_sum: dense_kernels::try_filled(dense_kernels::try_size(hc, hc)?, 0.0)?,
            c_s_inv_ct: dense_kernels::try_filled(dense_kernels::try_size(hc, hc)?, 0.0)?,
            held: dense_kernels::try_filled(
                hc + 1,
                Held {
                    i: 0,
                    sum: false,
                    sign: 1.0,
                    b: 0.0,
                },
            )?,
            held_block: dense_kernels::try_filled(dense_kernels::try_size(hc + 1, hc + 1)?, 0.0)?,
            held_factored: 0,
            held_mult: dense_kernels::try_filled(hc + 1, 0.0)?,
        };
        gpc.rebuild()?;
        Ok(gpc)
    }

    /// New `a`, `b` with the dead time kept; see
    /// [`Gpc::update_model_and_dead_time`].
    pub fn update_model(&mut self, a: &[f64], b: &[f64]) -> Result<HessianStatus, Error> {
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
    ) -> Result<HessianStatus, Error> {
        self.pred.update_model(a, b, nd)?;
        self.rebuild()
    }

    /// Changes λ (finite, `≥ 0`) and recomputes the gain. On `Err` nothing
    /// changes. Does not allocate.
    pub fn set_lambda(&mut self, lambda: f64) -> Result<HessianStatus, Error> {
        GpcSettings {
            lambda,
            ..self.settings
        }
        .validate()?;
        self.settings.lambda = lambda;
        self.rebuild()
    }

    fn rebuild(&mut self) -> Result<HessianStatus, Error> {
        let status = self.gain.update(&self.pred, self.settings.lambda)?;
        let hc = self.pred.horizons().hc;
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
        // The unconstrained plan of every move is S⁻¹ times a vector: hc²
        // products instead of two triangular solves with their loops.
        self.s_inv.fill(0.0);
        for (j, col) in self.s_inv.chunks_exact_mut(hc).enumerate() {
            col[j] = 1.0;
            if !self.gain.solve_hessian_mut(col) {
                col.fill(0.0);
            }
        }
        for i in 0..hc {
            let (done, rest) = self.s_inv_sum.split_at_mut(i * hc);
            let col = &mut rest[..hc];
            col.copy_from_slice(&self.s_inv[i * hc..(i + 1) * hc]);
            if i > 0 {
                axpy(1.0, &done[(i - 1) * hc..], col);
            }
        }
        self.held_factored = 0;
        for (j, col) in self.c_s_inv_ct.chunks_exact_mut(hc).enumerate() {
            let mut acc = 0.0;
            for (c, &u) in col.iter_mut().zip(&self.s_inv_sum[j * hc..(j + 1) * hc]) {
                acc += u;
                *c = acc;
            }
        }
        // The rows follow at the next move that needs the QP.
        self.rows.set_model(self.pred.h());
        self.rows_valid = false;
        Ok(status)
    }

    fn check_past(&self, past: &Past<'_>) -> Result<(), Error> {
        let dims = self.pred.dims();
        check_len("past.dv", dims.n_dv_past(), past.dv.len())?;
        check_len("past.y", dims.n_y_past(), past.y.len())?;
        // One pass without early exit each (vectorised).
        let finite = |x: &[f64]| x.iter().fold(true, |ok, v| ok & v.is_finite());
        if !finite(past.dv) {
            return Err(Error::NonFinite { what: "past.dv" });
        }
        if !finite(past.y) {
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
        self.move_within(past, w, limits, true)
    }

    /// [`Gpc::constrained_move`]; `shortcut = false` sends every problem to
    /// the QP (the tests compare the two).
    fn move_within(
        &mut self,
        past: &Past<'_>,
        w: Reference<'_>,
        limits: &Limits,
        shortcut: bool,
    ) -> Result<MoveOutcome, Error> {
        self.check_past(past)?;
        let hz = self.pred.horizons();
        let (hp, hc) = (hz.hp(), hz.hc);
        w.validate(hp)?;
        limits.validate()?;

        self.pred
            .free_response_to(past.dv, past.y, &mut self.free)?;

        // ½J: ½ Δv_fᵀ S Δv_f + Δv_fᵀ Hᵀ(f − w) + ½ρ_q s² + ½ρ_l s.
        match w {
            Reference::Constant(w) => {
                for (e, &f) in self.err.iter_mut().zip(&self.free) {
                    *e = f - w;
                }
            }
            Reference::Profile(w) => {
                for ((e, &f), &wr) in self.err.iter_mut().zip(&self.free).zip(w) {
                    *e = f - wr;
                }
            }
        }
        // Columns by index, not `chunks_exact` (a division per call).
        let h = self.pred.h().as_slice();
        for (j, f) in self.f_qp[..hc].iter_mut().enumerate() {
            *f = dot(&h[j * hp..(j + 1) * hp], &self.err);
        }
        if shortcut {
            if let Some(held) = self.guessed_plan_is_optimal(past.v, limits) {
                // The guess meets every limit with s = 0 and the KKT
                // conditions of the QP with the held constraints as its
                // only active ones (the slack's bound s ≥ 0 has multiplier
                // ρ_l/2 > 0): it is the QP's solution, found without
                // iterating. The held constraints, shifted, are the next
                // guess.
                self.n_warm = if held {
                    let slots = self.warm[..self.n_warm].iter().copied();
                    let n = self.rows.shift_slots(slots, &mut self.warm_next);
                    std::mem::swap(&mut self.warm, &mut self.warm_next);
                    n
                } else {
                    0
                };
                let dv = self.plan[0];
                return Ok(MoveOutcome {
                    dv,
                    v: past.v + dv,
                    status: QpStatus::Optimal,
                    iterations: 0,
                    slack: 0.0,
                });
            }
        }

        // The right-hand sides for the rows the QP holds; when a block that
        // can bind is missing, the rows are built anew and written again.
        let binding = self
            .rows
            .rhs_and_binding_to(limits, past.v, &self.free, &mut self.b_qp);
        let new_rows = self.rows.needs(binding, self.rows_valid);
        if let Some(blocks) = new_rows {
            self.rows.build(blocks, self.pred.h());
            self.rows_valid = true;
            self.rows
                .rhs_and_binding_to(limits, past.v, &self.free, &mut self.b_qp);
        }
        let with_slack = self.rows.blocks().slack();
        let (n, m) = (hc + usize::from(with_slack), self.rows.m());
        self.f_qp[hc] = 0.5 * self.settings.slack_linear;
        self.lb[..hc].fill(-limits.dv_max);
        self.ub[..hc].fill(limits.dv_max);
        self.lb[hc] = 0.0;
        self.ub[hc] = f64::INFINITY;

        let hq = if with_slack {
            &self.h_slack[..]
        } else {
            &self.h_plain[..]
        };
        let problem = QpProblem::new(hq, &self.f_qp[..n])
            .with_inequalities(self.rows.a(), &self.b_qp[..m])
            .with_bounds(&self.lb[..n], &self.ub[..n]);
        let mut n_ix = 0;
        for &slot in &self.warm[..self.n_warm] {
            if let Some(j) = self.rows.index(slot) {
                self.warm_ix[n_ix] = j;
                n_ix += 1;
            }
        }
        let warm = WarmStart::ActiveSet(&self.warm_ix[..n_ix]);
        // The QP factors H and the rows only here; otherwise it takes the
        // new vectors alone.
        // The data are validated and the storage preallocated, so the QP
        // can only refuse numbers that overflowed on the way (an explosive
        // model driven by extreme signals): an error, and the rows are set
        // up again on the next move.
        // consumed also when new rows set the solver up anyway
        let pending = std::mem::take(&mut self.setup_pending);
        let solved = if new_rows.is_some() || pending {
            self.solver.setup(&problem)
        } else {
            Ok(())
        }
        .and_then(|()| self.solver.solve_vectors(&problem.vectors(), warm));
        let Ok(status) = solved else {
            self.rows_valid = false;
            return Err(Error::NonFinite {
                what: "QP data (the prediction overflowed)",
            });
        };
        let iterations = self.solver.iterations();

        let ix = problem.index();
        let mut slack = 0.0;
        match (status, self.solver.solution()) {
            (QpStatus::Optimal, Some(x)) => {
                self.plan.copy_from_slice(&x[..hc]);
                project_mut(&mut self.plan, past.v, limits);
                if with_slack && !self.solver.active_set().contains(&ix.lower(hc)) {
                    slack = x[hc].max(0.0);
                }
                self.n_warm = self
                    .rows
                    .shift_active_set(self.solver.active_set(), &mut self.warm);
            }
            _ => {
                self.plan.copy_within(1.., 0);
                self.plan[hc - 1] = 0.0;
                self.n_warm = 0;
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

    /// The minimiser of `½ Δv_fᵀ S Δv_f + gᵀΔv_f` (`g = Hᵀ(f − w)` from
    /// `f_qp`) with the rate bounds and amplitude rows of the warm start
    /// held active (none after an unconstrained move) and no other
    /// constraint, written into the plan if it is the QP's solution: it
    /// meets every limit (the hard ones to the QP's tolerance, then
    /// projected onto them as a QP's plan; the soft output limits with
    /// `s = 0` exactly), and the multipliers of the held constraints have
    /// their sign. These are the QP's KKT conditions, and its minimiser is
    /// unique. With the unconstrained minimiser `x_u = −S⁻¹g` and the held
    /// rows `E x ≤ c` (each `a_jᵀx ≤ c_j`): `x = x_u + S⁻¹Eᵀμ`,
    /// `(E S⁻¹ Eᵀ) μ = c − E x_u`, and `μ = −λ ≤ 0`.
    /// `O(hc² + hc·hp + |E|²·hc + |E|³)`. Returns whether constraints were
    /// held, `None` (plan unchanged) when the guess is not the solution or
    /// the warm start holds an output row.
    fn guessed_plan_is_optimal(&mut self, v_prev: f64, limits: &Limits) -> Option<bool> {
        if self.gain.status() != HessianStatus::Ok {
            return None;
        }
        let hc = self.plan.len();
        let dv = limits.dv_max;
        let mut k = 0;
        for &slot in &self.warm[..self.n_warm] {
            let (i, sum, sign, b) = match slot {
                Slot::Upper(i) if i < hc => (i, false, 1.0, dv),
                Slot::Lower(i) if i < hc => (i, false, -1.0, dv),
                Slot::Row { block: V_MAX, pos } => (pos, true, 1.0, limits.v_max - v_prev),
                Slot::Row { block: V_MIN, pos } => (pos, true, -1.0, v_prev - limits.v_min),
                Slot::Row { .. } => return None,
                // the slack's bound, s = 0 here
                _ => continue,
            };
            if k == self.held.len() || !b.is_finite() {
                return None;
            }
            let h = Held { i, sum, sign, b };
            if k < self.held_factored && !self.held[k].same_row(&h) {
                self.held_factored = 0;
            }
            self.held[k] = h;
            k += 1;
        }
        // The factor of the last held set serves while the rows are the
        // same (a steady ramp or saturation), whatever their right-hand
        // sides.
        let factored = self.held_factored == k;
        // `err` is free once f_qp holds Hᵀ(f − w); its head holds the plan
        // until it is known to be optimal. S⁻¹ is symmetric: row i is
        // column i.
        let x = &mut self.err[..hc];
        for (i, xi) in x.iter_mut().enumerate() {
            let row = &self.s_inv[i * hc..(i + 1) * hc];
            let mut acc = 0.0;
            for (s, f) in row.iter().zip(&self.f_qp) {
                acc -= s * f;
            }
            *xi = acc;
        }
        if k > 0 {
            let held = &self.held[..k];
            if !factored {
                self.held_factored = 0;
                let g = &mut self.held_block[..k * k];
                for (a, ha) in held.iter().enumerate() {
                    for (b, hb) in held.iter().enumerate() {
                        let (i, j) = (ha.i, hb.i);
                        let aub = match (ha.sum, hb.sum) {
                            (false, false) => self.s_inv[i + j * hc],
                            (false, true) => self.s_inv_sum[i + j * hc],
                            (true, false) => self.s_inv_sum[j + i * hc],
                            (true, true) => self.c_s_inv_ct[i + j * hc],
                        };
                        g[a + b * k] = ha.sign * hb.sign * aub;
                    }
                }
                if !cholesky::factor_mut(g, k) {
                    return None;
                }
                self.held_factored = k;
            }
            let mu = &mut self.held_mult[..k];
            for (m, h) in mu.iter_mut().zip(held) {
                *m = h.b - h.apply(x);
            }
            cholesky_solve_in_place(&self.held_block[..k * k], k, mu);
            // NaN fails too.
            if !mu.iter().all(|&m| m <= 0.0) {
                return None;
            }
            for (&m, h) in mu.iter().zip(held) {
                let s = if h.sum { &self.s_inv_sum } else { &self.s_inv };
                axpy(h.sign * m, &s[h.i * hc..(h.i + 1) * hc], x);
            }
        }
        let tol = self.settings.qp.primal_tol;
        let mut v = v_prev;
        for &d in x.iter() {
            v += d;
            // NaN from an overflowing model fails too.
            if !(d.abs() <= dv + tol && v >= limits.v_min - tol && v <= limits.v_max + tol) {
                return None;
            }
        }
        project_mut(x, v_prev, limits);
        if limits.has_output_limits() {
            self.y_hat.copy_from_slice(&self.free);
            axpy_columns(self.pred.h(), x, &mut self.y_hat);
            // One pass without early exit (vectorised); NaN fails too.
            let inside = |ok: bool, &y: &f64| ok & (y >= limits.y_min) & (y <= limits.y_max);
            if !self.y_hat.iter().fold(true, inside) {
                return None;
            }
        }
        self.plan.copy_from_slice(x);
        Some(k > 0)
    }

    /// Number of words [`Gpc::save_moves`] writes: `hc` planned moves, the
    /// QP's row blocks, the warm start's slot count and `2(hc + 2)` slot
    /// codes.
    pub fn saved_moves_len(&self) -> usize {
        self.plan.len() + 2 + self.warm.len()
    }

    /// Appends what the next constrained move starts from besides its
    /// arguments and the model: the plan (shifted after a failed QP), which
    /// row blocks the QP holds (they accumulate while the model stays, and
    /// are kept, marked stale, when it changes), and
    /// the warm start (the last optimal move's active set, shifted, in its
    /// order), so that a GPC given the same model and then these words by
    /// [`Gpc::load_moves`] takes its next move bit for bit as this one
    /// would. Unused slots are written as 0.
    pub fn save_moves(&self, out: &mut impl Extend<f64>) {
        out.extend(self.plan.iter().copied());
        out.extend([self.rows.blocks_code(self.rows_valid)]);
        out.extend([self.n_warm as f64]);
        out.extend(self.warm.iter().enumerate().map(
            |(i, s)| {
                if i < self.n_warm {
                    s.code()
                } else {
                    0.0
                }
            },
        ));
    }

    /// Restores what [`Gpc::save_moves`] wrote (its
    /// [`Gpc::saved_moves_len`] words), after the model is set: a model set
    /// later starts the rows afresh, as it would have in the saved GPC.
    /// Planned moves must be finite, blocks and slots ones of this GPC's
    /// horizons; otherwise [`Error::InvalidState`] (or
    /// [`Error::DimensionMismatch`] for too few words) and nothing changes.
    pub fn load_moves(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        let hc = self.plan.len();
        let want = self.saved_moves_len();
        let short = |got| Error::DimensionMismatch {
            what: "saved GPC moves",
            expected: want,
            got,
        };
        let invalid = Error::InvalidState {
            what: "saved GPC moves",
        };
        // Read into the per-move scratch (`err`, hp >= hc long, and
        // `warm_next`), which every move writes before it reads, so that a
        // refused state changes nothing.
        for (i, x) in self.err[..hc].iter_mut().enumerate() {
            *x = words.next().ok_or(short(i))?;
            if !x.is_finite() {
                return Err(invalid);
            }
        }
        let blocks = words
            .next()
            .ok_or(short(hc))
            .map(Rows::blocks_of_code)?
            .ok_or(invalid)?;
        let count = words.next().ok_or(short(hc + 1))?;
        let cap = self.warm.len();
        if !(0.0..=cap as f64).contains(&count) || count.fract() != 0.0 {
            return Err(invalid);
        }
        let count = count as usize;
        for i in 0..cap {
            let code = words.next().ok_or(short(hc + 2 + i))?;
            if i < count {
                self.warm_next[i] = self.rows.slot_of_code(code).ok_or(invalid)?;
            } else if code != 0.0 {
                return Err(invalid);
            }
        }
        self.plan.copy_from_slice(&self.err[..hc]);
        self.warm[..count].copy_from_slice(&self.warm_next[..count]);
        self.n_warm = count;
        // Stale blocks are built too (for the current model): until a QP
        // builds them anew only their shape is read, as in the saved GPC.
        if let Some((blocks, valid)) = blocks {
            self.rows.build(blocks, self.pred.h());
            self.rows_valid = valid;
            self.setup_pending = valid;
        } else {
            self.rows_valid = false;
        }
        Ok(())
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

    /// Makes the next constrained moves' QP stop at `deadline` on the
    /// monotonic clock (`None`: never; see
    /// [`miqp_actuator::QpSolver::set_deadline`]); such a move reports
    /// [`QpStatus::TimeLimit`] with the previous plan shifted, as after the
    /// iteration limit.
    pub fn set_deadline(&mut self, deadline: Option<std::time::Instant>) {
        self.solver.set_deadline(deadline);
    }

    /// Whether `HᵀH + λI` is positive definite for the current model and λ.
    pub fn gain_status(&self) -> HessianStatus {
        self.gain.status()
    }

    /// The settings in use.
    pub fn settings(&self) -> &GpcSettings {
        &self.settings
    }

    /// Forgets the plan and the warm start (e.g. after a manual period).
    pub fn reset_plan(&mut self) {
        self.plan.fill(0.0);
        self.n_warm = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Horizons, ModelDims};

    /// The shortcut's plan equals the QP's to 1e-9 of the move's size.
    fn assert_same_plan(fast: &Gpc, qp: &Gpc, dv: f64, context: &str) {
        let scale = dv.abs().max(1.0);
        for (x, y) in fast.plan().iter().zip(qp.plan()) {
            assert!(
                (x - y).abs() < 1e-9 * scale,
                "{context}: {:?} vs QP {:?}",
                fast.plan(),
                qp.plan()
            );
        }
    }

    /// Deterministic uniform numbers in `[lo, hi)`.
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * 0.5 * (crate::toeplitz::tests::lcg(&mut self.0) + 1.0)
        }
    }

    /// Where the unconstrained minimiser meets the limits, the move without
    /// the QP equals the QP's; elsewhere both take the QP. Both branches are
    /// exercised often.
    #[test]
    fn shortcut_equals_the_qp() {
        let mut rng = Lcg(17);
        let (mut shortcuts, mut qps) = (0, 0);
        for case in 0..400 {
            let nb = 1 + case % 2;
            let nd = case % 5;
            let hp = 1 + (rng.next(0.0, 20.0) as usize);
            let hc = (1 + case % 4).min(hp);
            let dims = ModelDims {
                na: 1,
                nb,
                nd_max: nd,
            };
            let settings = GpcSettings {
                lambda: rng.next(0.01, 2.0),
                ..GpcSettings::default()
            };
            let mut g = Gpc::new(dims, Horizons::after_dead_time(hp, hc), settings).unwrap();
            let b: Vec<f64> = (0..nb).map(|_| rng.next(0.05, 1.0)).collect();
            g.update_model(&[rng.next(-0.9, 0.99)], &b).unwrap();
            let dv: Vec<f64> = (0..dims.n_dv_past()).map(|_| rng.next(-0.2, 0.2)).collect();
            let y = [rng.next(-1.0, 1.0), rng.next(-1.0, 1.0)];
            let past = Past {
                dv: &dv,
                y: &y,
                v: rng.next(-1.0, 1.0),
            };
            let y_mid = rng.next(-1.0, 1.0);
            let y_span = rng.next(0.1, 4.0);
            let limits = Limits {
                v_min: past.v - rng.next(0.05, 3.0),
                v_max: past.v + rng.next(0.05, 3.0),
                dv_max: rng.next(0.05, 2.0),
                y_min: y_mid - y_span,
                y_max: y_mid + y_span,
            };
            let w = Reference::Constant(rng.next(-2.0, 2.0));
            let mut qp = g.clone();
            let fast = g.constrained_move(&past, w, &limits).unwrap();
            let slow = qp.move_within(&past, w, &limits, false).unwrap();
            assert_eq!(fast.status, slow.status);
            if fast.iterations == 0 {
                shortcuts += 1;
                assert_eq!(slow.slack, 0.0);
                assert_same_plan(&g, &qp, slow.dv, "");
            } else {
                qps += 1;
                assert_eq!(g.plan(), qp.plan());
            }
        }
        assert!(
            shortcuts >= 50 && qps >= 50,
            "{shortcuts} shortcuts, {qps} QPs"
        );
    }

    /// Along closed loops that ramp at the rate limit and rest at the
    /// amplitude limits, the moves found without the QP by holding the warm
    /// start's constraints equal the QP's (solved, from the same state, on
    /// a twin that always calls it); the held path, the unconstrained one
    /// and the QP are all taken often.
    #[test]
    fn held_constraints_equal_the_qp() {
        let mut rng = Lcg(29);
        let (mut held, mut held_rows, mut free, mut qps) = (0, 0, 0, 0);
        for case in 0..40 {
            let (hc, nd) = (1 + case % 4, case % 3);
            let hp = hc + rng.next(0.0, 15.0) as usize;
            let dims = ModelDims {
                na: 1,
                nb: 1,
                nd_max: nd,
            };
            let settings = GpcSettings {
                lambda: rng.next(0.01, 1.0),
                ..GpcSettings::default()
            };
            let mut g = Gpc::new(dims, Horizons::after_dead_time(hp, hc), settings).unwrap();
            let (a, b) = (rng.next(0.5, 0.98), rng.next(0.05, 0.5));
            g.update_model_and_dead_time(&[a], &[b], nd).unwrap();
            let gain = b / (1.0 - a);
            let limits = Limits {
                v_min: -rng.next(0.5, 2.0) / gain,
                v_max: rng.next(0.5, 2.0) / gain,
                dv_max: rng.next(0.01, 0.1) / gain,
                y_min: -rng.next(0.9, 3.0),
                y_max: rng.next(0.9, 3.0),
            };
            let n = 80;
            let (mut v, mut y) = (vec![0.0; n], vec![0.0; n]);
            for k in nd + 2..n {
                y[k] = a * y[k - 1] + b * v[k - 1 - nd];
                let dv: Vec<f64> = (0..nd).map(|p| v[k - 1 - p] - v[k - 2 - p]).collect();
                let yp = [y[k], y[k - 1]];
                let past = Past {
                    dv: &dv,
                    y: &yp,
                    v: v[k - 1],
                };
                let w = Reference::Constant(if k < n / 2 { 0.8 } else { -0.8 });
                let mut twin = g.clone();
                let fast = g.constrained_move(&past, w, &limits).unwrap();
                let slow = twin.move_within(&past, w, &limits, false).unwrap();
                assert_eq!(
                    (fast.status, slow.status),
                    (QpStatus::Optimal, QpStatus::Optimal)
                );
                assert_same_plan(&g, &twin, slow.dv, &format!("case {case} k {k}"));
                let rows = g.warm[..g.n_warm]
                    .iter()
                    .any(|s| matches!(s, Slot::Row { .. }));
                match (fast.iterations, g.n_warm, rows) {
                    (0, 0, _) => free += 1,
                    (0, _, false) => held += 1,
                    (0, _, true) => held_rows += 1,
                    _ => qps += 1,
                }
                v[k] = fast.v;
            }
        }
        assert!(
            held >= 1000 && held_rows >= 200 && free >= 200 && qps >= 150,
            "{held} bounds held, {held_rows} with amplitude rows, {free} unconstrained, {qps} QPs"
        );
    }

    /// A GPC built afresh and given the saved moves of another
    /// ([`Gpc::save_moves`], [`Gpc::load_moves`]) takes every next move
    /// bit for bit as that one does, along closed loops that ramp at the
    /// rate limit and rest at the amplitude and output limits; without the
    /// saved moves it does not always (the warm start and the shifted plan
    /// are the state). Corrupt words are refused and change nothing.
    #[test]
    fn a_gpc_given_the_saved_moves_continues_exactly() {
        let mut rng = Lcg(41);
        let (mut compared, mut differ_without) = (0, 0);
        for case in 0..30 {
            let (hc, nd) = (1 + case % 4, case % 3);
            let hp = hc + rng.next(0.0, 15.0) as usize;
            let dims = ModelDims {
                na: 1,
                nb: 1,
                nd_max: nd,
            };
            let settings = GpcSettings {
                lambda: rng.next(0.01, 1.0),
                ..GpcSettings::default()
            };
            let (a, b) = (rng.next(0.5, 0.98), rng.next(0.05, 0.5));
            let fresh = || {
                let mut g = Gpc::new(dims, Horizons::after_dead_time(hp, hc), settings).unwrap();
                g.update_model_and_dead_time(&[a], &[b], nd).unwrap();
                g
            };
            let mut g = fresh();
            let gain = b / (1.0 - a);
            let limits = Limits {
                v_min: -rng.next(0.5, 2.0) / gain,
                v_max: rng.next(0.5, 2.0) / gain,
                dv_max: rng.next(0.01, 0.1) / gain,
                y_min: -rng.next(0.6, 1.2),
                y_max: rng.next(0.6, 1.2),
            };
            let n = 60;
            let (mut v, mut y) = (vec![0.0; n], vec![0.0; n]);
            for k in nd + 2..n {
                y[k] = a * y[k - 1] + b * v[k - 1 - nd];
                let dv: Vec<f64> = (0..nd).map(|p| v[k - 1 - p] - v[k - 2 - p]).collect();
                let yp = [y[k], y[k - 1]];
                let past = Past {
                    dv: &dv,
                    y: &yp,
                    v: v[k - 1],
                };
                let w = Reference::Constant(if k < n / 2 { 0.9 } else { -0.9 });
                let mut words = Vec::new();
                g.save_moves(&mut words);
                assert_eq!(words.len(), g.saved_moves_len());
                let mut restored = fresh();
                restored.load_moves(&mut words.iter().copied()).unwrap();
                let mut cold = fresh();
                let want = g.constrained_move(&past, w, &limits).unwrap();
                let got = restored.constrained_move(&past, w, &limits).unwrap();
                let without = cold.constrained_move(&past, w, &limits).unwrap();
                let bits = |o: &MoveOutcome, p: &[f64]| {
                    let mut b: Vec<u64> = p.iter().map(|x| x.to_bits()).collect();
                    b.extend([o.dv.to_bits(), o.slack.to_bits(), o.iterations as u64]);
                    b
                };
                assert_eq!(
                    bits(&got, restored.plan()),
                    bits(&want, g.plan()),
                    "case {case} k {k}"
                );
                compared += 1;
                differ_without += usize::from(bits(&without, cold.plan()) != bits(&want, g.plan()));
                v[k] = want.v;

                // Corrupt words: refused, the GPC unchanged.
                let before = (restored.plan().to_vec(), restored.n_warm);
                let len = words.len();
                for (i, bad) in [
                    (0, f64::NAN),
                    (hc, 0.5),
                    (hc, (2 * (hc + 2) + 1) as f64),
                    (len - 1, 7.0),
                    (hc + 1, 3.0 * (hc as f64 + 1.0) + 1.0),
                ] {
                    let mut w2 = words.clone();
                    w2[hc] = w2[hc].max(1.0);
                    w2[i] = bad;
                    let r = restored.load_moves(&mut w2.iter().copied());
                    assert!(
                        matches!(r, Err(Error::InvalidState { .. })),
                        "case {case} k {k} word {i} = {bad}: {r:?}"
                    );
                    assert_eq!((restored.plan().to_vec(), restored.n_warm), before);
                }
                let r = restored.load_moves(&mut words[..len - 1].iter().copied());
                assert!(matches!(r, Err(Error::DimensionMismatch { .. })));
                assert_eq!((restored.plan().to_vec(), restored.n_warm), before);
            }
        }
        assert!(
            compared > 1000 && differ_without > 0,
            "{compared} compared, {differ_without} differ without the saved moves"
        );
    }
}
