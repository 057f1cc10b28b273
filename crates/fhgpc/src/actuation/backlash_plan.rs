//! Backlash compensation under a command rate limit as a mixed-integer QP
//! (DESIGN.md "Backlash compensation as a mixed-integer QP").
//!
//! Used when the backlash width `w > 0` and the command rate limit
//! `du_max` is finite (and there are no output limits); otherwise the exact
//! inverse `u_a* ± w/2` of the controller is used.
//!
//! # Formulation
//!
//! Over `N` moves `i = 0 … N−1` the variables are
//! `x = [u_c(0..N), u_a(0..N), δ↑(0..N), δ↓(0..N)]` (commands, actuator
//! outputs, mode binaries), with the rows of [`miqp_actuator::BacklashMld`]:
//!
//! ```text
//! δᵢ↑ + δᵢ↓ <= 1
//! up:      u_a(i) = u_c(i) − w/2 >= u_a(i−1)            (big-M, active when δᵢ↑ = 1)
//! down:    u_a(i) = u_c(i) + w/2 <= u_a(i−1)            (big-M, active when δᵢ↓ = 1)
//! neither: u_a(i) = u_a(i−1),  |u_c(i) − u_a(i−1)| <= w/2  (active when δᵢ↑ = δᵢ↓ = 0)
//! u_c, u_a ∈ [u_min, u_max],  |u_c(i) − u_c(i−1)| <= du_max
//! ```
//!
//! The mode rows are written with their big-M tightened from about
//! `u_max − u_min` to `w` and `du_max`, valid because the output always lies
//! in the band around the command and so moves by at most the command's
//! move (the actuator keeps `|u_c(−1) − u_a(−1)| <= w/2`):
//!
//! ```text
//! u_a(i) − u_c(i) <= w/2 − w δᵢ↑,   u_c(i) − u_a(i) <= w/2 − w δᵢ↓
//! u_a(i) − u_a(i−1) <= du_max δᵢ↑,  u_a(i−1) − u_a(i) <= du_max δᵢ↓
//! |u_c(i) − u_a(i−1)| <= w/2 + du_max (δᵢ↑ + δᵢ↓)
//! u_a(i) ∈ [min(u_min + w/2, u_a(−1)), max(u_max − w/2, u_a(−1))]
//! ```
//!
//! At binary points these are exactly up / down / neither; they dominate the
//! other rows of `BacklashMld` (which are dropped), so the relaxations are
//! much tighter and smaller (9 rows per move instead of 13). Plus, when
//! `dv_max` is finite, the v-domain rate limit through the slope,
//! `|K (u_a(i) − u_a(i−1))| <= dv_max`. The cost is the GPC's own,
//! with `Δv(i) = K Δu_a(i)` (`K` the signed slope of the fuzzy model over
//! the actuator's reach in one sample from `u_a(−1)`, the same
//! linearisation as the v-domain rate limits):
//!
//! ```text
//! J = ½ Δvᵀ (H_Nᵀ H_N + λ I) Δv + Δvᵀ H_Nᵀ (f − w) + ½ρ Σ Δu_c² + ½ε Σ (δ² − δ)
//! ```
//!
//! with `f` the GPC's free response of this sample, `H_N` its step-response
//! (Toeplitz) matrix extended to `N` columns, `ρ` and `ε` tiny (a tie-break on
//! command movement that makes `H` positive definite; the ε term vanishes at
//! every binary point).
//!
//! # Horizon
//!
//! `N = hc + ⌈w / du_max⌉` (capped at `hp` and at 32 moves): crossing the
//! dead band at the rate limit takes `⌈w / du_max⌉` samples during which the
//! output cannot move, so over only `hc` moves a reversal can change nothing
//! the cost sees, and the plan would stay at the band's edge for ever. The
//! extra moves let the plan pay for the crossing and still have `hc` moves of
//! the output after it (with `w <= du_max`, `N = hc + 1`).
//!
//! # Search
//!
//! Plans of at most [`miqp_actuator::MAX_MODE_MOVES`] moves (8; the chapter
//! 5 plan has 6): [`miqp_actuator::BacklashModes`], exact over the mode
//! sequences (each a QP in the commands alone), on the MLD rows themselves
//! (which, at binary points, the cuts below only restate). Longer plans, or a mode search
//! that does not end optimal:
//! [`miqp_actuator::MiqpSolver`] (branch-and-bound over the dual active-set
//! QP, node limit `Tuning::mip_max_nodes`, everything preallocated). The
//! incumbent is the previous sample's mode sequence shifted by one move
//! (the last move "neither"), or, without one, the modes of the exact
//! inverse's command held as the aim and reached at the rate limit. A limit
//! with a feasible point gives that point (`StepStatus::TimeLimit`); no
//! feasible point falls back to the exact inverse (`FALLBACK`,
//! `StepStatus::Numerical`).
//!
//! # Use in the controller
//!
//! The command is the plan's `u_c(0)` (clipped to the limits once more);
//! the GPC's history gets `v = f̂(u_a(0))`, moved at most `dv_max` from the
//! last `v`.

use dense_kernels::AllocError;
use gpc_toeplitz::Gpc;
use miqp_actuator::{
    BacklashMld, BacklashModes, MiqpError, MiqpSettings, MiqpSolver, MiqpStatus, Mode, ModeProblem,
    ModeStatus, ModesError, QpError, QpProblem, QpSettings, MAX_MODE_MOVES, ROWS_PER_MOVE,
};

use crate::{Config, Tuning};
use std::time::Instant;

/// Most moves of the plan (`2N` binaries must fit the solver's 64).
const MAX_MOVES: usize = 32;

/// Valid inequalities per move that tighten the relaxation (see
/// [`BacklashPlan::solve`]).
const CUTS_PER_MOVE: usize = 6;

/// The rows of [`BacklashMld`] kept per move (`δ↑ + δ↓ <= 1` and the two
/// rate rows); the cuts dominate the other ten (see [`BacklashPlan::solve`]).
const KEPT_MLD_ROWS: [usize; 3] = [0, 11, 12];

/// Command-movement weight ρ, binary weight ε and the optimality gaps,
/// relative to the cost's scale. The ε term makes the relaxations up to
/// `2N·ε/8` cheaper than any binary point, so the absolute gap must exceed
/// that for the bound to prune. With the constants dropped, the optimum `J*`
/// is the improvement over holding the output (`J = 0`). A relative gap of
/// 1 % (until issue 16) accepted any plan within 1 % of the best
/// improvement, and which one the search met first then decided the move:
/// crossing the band or waiting in it are often that close, so the result
/// followed the search order, which later solver changes moved
/// (`system_a_backlash_rate` iae_late 550.5 when the gap was set, 589.5
/// after them). Measured there (6-move plans, branch-and-bound), gap /
/// node limit -> iae_late, mean nodes, samples at the limit: 1e-2 / 64 ->
/// 589.5, 4.3, 26; 1e-2 / 4096 -> 589.1; 1e-4 / 4096 -> 552.2, 26.7, 0;
/// 1e-6 / 64 -> 566.3, 11.7, 978; 1e-6 / 512 -> 546.9, 29.3, 22; 1e-6 /
/// 4096 -> 546.9, 29.6, 0 (ORACLE 547.9). Hence 1e-6 and
/// `Tuning::mip_max_nodes` 512. Since issue 18 that plan goes to the exact
/// mode search (iae_late 554.2, ORACLE 547.9, LINEAR 560.3): its optimum is
/// below the branch-and-bound's on 375 of 7900 samples, by at most 1.05e-6
/// (the absolute gap), and never above it by more than 3e-10; the
/// closed-loop figure moves with such ties either way. The gaps remain for
/// the branch-and-bound (longer plans, and the fallback).
const RHO: f64 = 1e-6;
const EPS: f64 = 1e-8;
const GAP_ABS: f64 = 1e-6;
const GAP_REL: f64 = 1e-6;

/// What a plan produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PlanOutcome {
    /// A feasible plan: its first command; `proven` when optimal, else a
    /// limit stopped the search.
    Planned {
        u_c: f64,
        proven: bool,
        nodes: usize,
    },
    /// No feasible plan in time or a numerical failure.
    Failed { nodes: usize },
}

/// The backlash MIQP and all its workspace.
#[derive(Debug, Clone)]
pub(crate) struct BacklashPlan {
    mld: BacklashMld,
    moves: usize,
    width: f64,
    u_min: f64,
    u_max: f64,
    du_max: f64,
    dv_max: f64,
    solver: MiqpSolver,
    /// The exact mode-sequence search, for plans of at most
    /// `MAX_MODE_MOVES` moves.
    modes_solver: Option<BacklashModes>,
    /// Its incumbent: the last plan's modes shifted by one move.
    mode_incumbent: [Mode; MAX_MODE_MOVES],
    /// GPC cost over `N` moves in Δv: `S_N` (N×N) and gradient.
    h_g: Vec<f64>,
    f_g: Vec<f64>,
    /// `H_N` (hp × N), column-major.
    h_n: Vec<f64>,
    h: Vec<f64>,
    f: Vec<f64>,
    a_mld: Vec<f64>,
    b_mld: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    binaries: Vec<usize>,
    incumbent: Vec<f64>,
    /// The last plan's binaries `[δ↑(0..N), δ↓(0..N)]`, when it had one.
    modes: Vec<f64>,
    have_modes: bool,
}

impl BacklashPlan {
    /// The plan for `cfg`, or `None` when the exact inverse is used instead
    /// (no backlash, unlimited command rate, output limits);
    /// [`AllocError`] when its workspace cannot be allocated.
    pub(crate) fn new(cfg: &Config, tuning: &Tuning) -> Result<Option<Self>, AllocError> {
        let applies = cfg.backlash > 0.0
            && cfg.du_max.is_finite()
            && !cfg.y_min.is_finite()
            && !cfg.y_max.is_finite();
        if !applies {
            return Ok(None);
        }
        let crossing = (cfg.backlash / cfg.du_max * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        // `crossing` saturates at usize::MAX for a backlash no rate can cross
        // within any horizon (backlash / du_max beyond usize): the plan is
        // capped below either way
        let moves = cfg
            .hc
            .saturating_add(crossing)
            .min(cfg.hp.max(cfg.hc))
            .min(MAX_MOVES);
        let Ok(mld) = BacklashMld::new(moves, cfg.u_min, cfg.u_max, cfg.backlash, cfg.du_max)
        else {
            return Ok(None);
        };
        let (n, m_mld) = (mld.n(), mld.m());
        let dv_rows = if cfg.dv_max.is_finite() { 2 * moves } else { 0 };
        let m = KEPT_MLD_ROWS.len() * moves + CUTS_PER_MOVE * moves + dv_rows;
        let settings = MiqpSettings {
            max_nodes: tuning.mip_max_nodes,
            gap_abs: GAP_ABS,
            gap_rel: GAP_REL,
            qp: QpSettings {
                max_iter: tuning.qp_max_iter,
                ..QpSettings::default()
            },
            ..MiqpSettings::default()
        };
        let solver = match MiqpSolver::new(n, m, settings) {
            Ok(solver) => solver,
            Err(MiqpError::Qp(QpError::OutOfMemory)) => return Err(AllocError),
            Err(_) => return Ok(None),
        };
        let modes_solver = if moves <= MAX_MODE_MOVES {
            match BacklashModes::new(moves, cfg.u_min, cfg.u_max, cfg.backlash, cfg.du_max) {
                Ok(modes) => Some(modes),
                Err(ModesError::OutOfMemory) => return Err(AllocError),
                Err(_) => None,
            }
        } else {
            None
        };
        let mut binaries = dense_kernels::try_filled(dense_kernels::try_size(2, moves)?, 0)?;
        mld.binaries_to(&mut binaries);
        let mut lb = dense_kernels::try_filled(n, 0.0)?;
        let mut ub = dense_kernels::try_filled(n, 0.0)?;
        if mld.bounds_to(&mut lb, &mut ub).is_err() {
            return Ok(None);
        }
        Ok(Some(BacklashPlan {
            mld,
            moves,
            width: cfg.backlash,
            u_min: cfg.u_min,
            u_max: cfg.u_max,
            du_max: cfg.du_max,
            dv_max: cfg.dv_max,
            solver,
            modes_solver,
            mode_incumbent: [Mode::Stay; MAX_MODE_MOVES],
            h_g: dense_kernels::try_filled(dense_kernels::try_size(moves, moves)?, 0.0)?,
            f_g: dense_kernels::try_filled(moves, 0.0)?,
            h_n: dense_kernels::try_filled(dense_kernels::try_size(cfg.hp, moves)?, 0.0)?,
            h: dense_kernels::try_filled(dense_kernels::try_size(n, n)?, 0.0)?,
            f: dense_kernels::try_filled(n, 0.0)?,
            a_mld: dense_kernels::try_filled(dense_kernels::try_size(m_mld, n)?, 0.0)?,
            b_mld: dense_kernels::try_filled(m_mld, 0.0)?,
            a: dense_kernels::try_filled(dense_kernels::try_size(m, n)?, 0.0)?,
            b: dense_kernels::try_filled(m, 0.0)?,
            lb,
            ub,
            binaries,
            incumbent: dense_kernels::try_filled(n, 0.0)?,
            modes: dense_kernels::try_filled(dense_kernels::try_size(2, moves)?, 0.0)?,
            have_modes: false,
        }))
    }

    /// The deadline of this sample's search (`None`: none), on the
    /// monotonic clock.
    pub(crate) fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.solver.set_deadline(deadline);
        if let Some(m) = self.modes_solver.as_mut() {
            m.set_deadline(deadline);
        }
    }

    /// Forgets the previous plan's modes (no shifted incumbent next time).
    pub(crate) fn forget(&mut self) {
        self.have_modes = false;
    }

    /// One plan from the GPC of this sample (after its `constrained_move`:
    /// the free response is this sample's), the filtered set point `w`, the
    /// signed slope `k` of the v-limits, the last command and actuator output, and the
    /// exact inverse's command before the rate limit `u_aim` (for the
    /// incumbent).
    pub(crate) fn solve(
        &mut self,
        gpc: &Gpc,
        w: f64,
        k: f64,
        u_c_prev: f64,
        u_a_prev: f64,
        u_aim: f64,
    ) -> PlanOutcome {
        let failed = PlanOutcome::Failed { nodes: 0 };
        if !self.gpc_cost(gpc, w) {
            self.have_modes = false;
            return failed;
        }
        let (n, nm) = (self.mld.n(), self.moves);
        // The cost is normalised by the scale of the Δu_a block, so that the
        // tie-break weights and the absolute gap mean the same every sample.
        let scale = (k * k * self.h_g[0]).abs().max(1e-12);
        if self
            .mld
            .cost_to(
                &self.h_g,
                &self.f_g,
                k,
                u_c_prev,
                u_a_prev,
                RHO * scale,
                EPS * scale,
                &mut self.h,
                &mut self.f,
            )
            .is_err()
        {
            self.have_modes = false;
            return failed;
        }
        self.h
            .iter_mut()
            .chain(self.f.iter_mut())
            .for_each(|v| *v /= scale);
        if let Some(planned) = self.solve_by_modes(k, u_c_prev, u_a_prev) {
            return planned;
        }
        // (the mode search needs no rows; the data are those cost_to checked)
        if self
            .mld
            .rows_to(u_c_prev, u_a_prev, &mut self.a_mld, &mut self.b_mld)
            .is_err()
        {
            self.have_modes = false;
            return failed;
        }
        // Of the MLD rows, δ↑ + δ↓ <= 1 and the rate rows; then the MLD's
        // mode rows with their big-M tightened from ~(u_max − u_min) to w and
        // du_max, valid at every binary point because the output always lies
        // in the band around the command and (so) moves by at most the
        // command's move (they need |u_c(−1) − u_a(−1)| <= w/2, which the
        // actuator keeps):
        //   u_a(i) − u_c(i) <= w/2 − w δᵢ↑,   u_c(i) − u_a(i) <= w/2 − w δᵢ↓,
        //   u_a(i) − u_a(i−1) <= du_max δᵢ↑,  u_a(i−1) − u_a(i) <= du_max δᵢ↓,
        //   |u_c(i) − u_a(i−1)| <= w/2 + du_max (δᵢ↑ + δᵢ↓).
        // At binary points they are exactly up / down / neither; they
        // dominate the other MLD rows (given δ↑ + δ↓ <= 1), so the
        // relaxations are the same with fewer rows. Then
        // |u_a(i) − u_a(i−1)| <= dv_max / |K|, and the output's bounds.
        let (m_all, m) = (self.mld.m(), self.b.len());
        let m_mld = KEPT_MLD_ROWS.len() * nm;
        self.a.fill(0.0);
        for i in 0..nm {
            for (t, &row) in KEPT_MLD_ROWS.iter().enumerate() {
                let (src, dst) = (ROWS_PER_MOVE * i + row, KEPT_MLD_ROWS.len() * i + t);
                for j in 0..n {
                    self.a[dst + j * m] = self.a_mld[src + j * m_all];
                }
                self.b[dst] = self.b_mld[src];
            }
        }
        let half = 0.5 * self.width;
        // (the dropped |u_c(i) − u_a(i−1)| rows have M = u_max − u_min − w/2)
        let du_max = self.du_max.min(self.u_max - self.u_min - half);
        // Once moved, the output stays in [u_min + w/2, u_max − w/2].
        let (lo, hi) = (
            (self.u_min + half).min(u_a_prev),
            (self.u_max - half).max(u_a_prev),
        );
        for i in 0..nm {
            self.lb[self.mld.output(i)] = lo;
            self.ub[self.mld.output(i)] = hi;
        }
        for i in 0..nm {
            let r = m_mld + CUTS_PER_MOVE * i;
            let (uc, ua) = (self.mld.command(i), self.mld.output(i));
            let (up, dn) = (self.mld.up(i), self.mld.down(i));
            self.a[r + ua * m] = 1.0;
            self.a[r + uc * m] = -1.0;
            self.a[r + up * m] = self.width;
            self.b[r] = half;
            self.a[r + 1 + ua * m] = -1.0;
            self.a[r + 1 + uc * m] = 1.0;
            self.a[r + 1 + dn * m] = self.width;
            self.b[r + 1] = half;
            self.a[r + 4 + uc * m] = 1.0;
            self.a[r + 5 + uc * m] = -1.0;
            for row in [r + 4, r + 5] {
                self.a[row + up * m] = -du_max;
                self.a[row + dn * m] = -du_max;
            }
            self.a[r + 2 + ua * m] = 1.0;
            self.a[r + 2 + up * m] = -du_max;
            self.a[r + 3 + ua * m] = -1.0;
            self.a[r + 3 + dn * m] = -du_max;
            if i == 0 {
                self.b[r + 2] = u_a_prev;
                self.b[r + 3] = -u_a_prev;
                self.b[r + 4] = half + u_a_prev;
                self.b[r + 5] = half - u_a_prev;
            } else {
                let prev = self.mld.output(i - 1);
                self.a[r + 2 + prev * m] = -1.0;
                self.a[r + 3 + prev * m] = 1.0;
                self.a[r + 4 + prev * m] = -1.0;
                self.a[r + 5 + prev * m] = 1.0;
                self.b[r + 2] = 0.0;
                self.b[r + 3] = 0.0;
                self.b[r + 4] = half;
                self.b[r + 5] = half;
            }
        }
        let m_cut = m_mld + CUTS_PER_MOVE * nm;
        if m > m_cut {
            let du_a = self.dv_max / k.abs().max(1e-12);
            for i in 0..nm {
                let (r_up, r_dn) = (m_cut + 2 * i, m_cut + 2 * i + 1);
                let ua = self.mld.output(i);
                self.a[r_up + ua * m] = 1.0;
                self.a[r_dn + ua * m] = -1.0;
                if i == 0 {
                    self.b[r_up] = du_a + u_a_prev;
                    self.b[r_dn] = du_a - u_a_prev;
                } else {
                    let prev = self.mld.output(i - 1);
                    self.a[r_up + prev * m] = -1.0;
                    self.a[r_dn + prev * m] = 1.0;
                    self.b[r_up] = du_a;
                    self.b[r_dn] = du_a;
                }
            }
        }
        self.incumbent_to(u_c_prev, u_a_prev, u_aim);
        let problem = QpProblem::new(&self.h, &self.f)
            .with_inequalities(&self.a, &self.b)
            .with_bounds(&self.lb, &self.ub);
        let status = self
            .solver
            .solve(&problem, &self.binaries, Some(&self.incumbent));
        let nodes = self.solver.nodes();
        let proven = match status {
            Ok(MiqpStatus::Optimal) => true,
            Ok(MiqpStatus::Feasible) => false,
            _ => {
                self.have_modes = false;
                return PlanOutcome::Failed { nodes };
            }
        };
        let Some(x) = self.solver.solution() else {
            self.have_modes = false;
            return PlanOutcome::Failed { nodes };
        };
        let u_c = x[self.mld.command(0)];
        for (t, &i) in self.binaries.iter().enumerate() {
            self.modes[t] = x[i];
        }
        self.have_modes = u_c.is_finite();
        if !u_c.is_finite() {
            return PlanOutcome::Failed { nodes };
        }
        PlanOutcome::Planned { u_c, proven, nodes }
    }

    /// The plan by [`BacklashModes`] on the cost in `h`, `f`; `None` (the
    /// branch-and-bound runs instead) for a long plan or when the search
    /// does not end optimal.
    fn solve_by_modes(&mut self, k: f64, u_c_prev: f64, u_a_prev: f64) -> Option<PlanOutcome> {
        let solver = self.modes_solver.as_mut()?;
        let nm = self.moves;
        let mut p = ModeProblem::new(&self.h, &self.f, u_c_prev, u_a_prev);
        if self.dv_max.is_finite() {
            p = p.with_output_rate(self.dv_max / k.abs().max(1e-12));
        }
        let incumbent = if self.have_modes {
            for i in 0..nm {
                self.mode_incumbent[i] = if i + 1 < nm {
                    Mode::from_binaries(self.modes[i + 1], self.modes[nm + i + 1])
                        .unwrap_or(Mode::Stay)
                } else {
                    Mode::Stay
                };
            }
            Some(&self.mode_incumbent[..nm])
        } else {
            None
        };
        let proven = match solver.solve(&p, incumbent).ok()? {
            ModeStatus::Optimal => true,
            // the best sequence found by the deadline, if any
            ModeStatus::TimeLimit => false,
            _ => return None,
        };
        let u_c = solver.x()?[self.mld.command(0)];
        let modes = solver.modes()?;
        if !u_c.is_finite() {
            return None;
        }
        for (i, m) in modes.iter().enumerate() {
            let (up, down) = m.binaries();
            self.modes[i] = up;
            self.modes[nm + i] = down;
        }
        self.have_modes = true;
        Some(PlanOutcome::Planned {
            u_c,
            proven,
            nodes: solver.leaves(),
        })
    }

    /// `S_N = H_Nᵀ H_N + λI` and `H_Nᵀ (f − w)` over `N` moves, `H_N` from
    /// the step response (`H[r, c] = g[nd + r − c]`, the GPC's `H` in its
    /// first `hc` columns). `false` on non-finite data.
    fn gpc_cost(&mut self, gpc: &Gpc, w: f64) -> bool {
        let pred = gpc.prediction();
        let (g, nd) = (pred.step_response(), pred.dead_time());
        let free = gpc.free_response();
        let (hp, nm) = (free.len(), self.moves);
        if self.h_n.len() != hp * nm || g.len() < nd + hp {
            return false;
        }
        for c in 0..nm {
            for r in 0..hp {
                self.h_n[r + c * hp] = if nd + r >= c { g[nd + r - c] } else { 0.0 };
            }
        }
        let lambda = gpc.settings().lambda;
        for p in 0..nm {
            let cp = &self.h_n[p * hp..(p + 1) * hp];
            for q in 0..nm {
                let cq = &self.h_n[q * hp..(q + 1) * hp];
                let s: f64 = cp.iter().zip(cq).map(|(a, b)| a * b).sum();
                self.h_g[p + q * nm] = s + if p == q { lambda } else { 0.0 };
            }
            self.f_g[p] = cp.iter().zip(free).map(|(h, f)| h * (f - w)).sum();
        }
        self.h_g.iter().chain(&self.f_g).all(|v| v.is_finite())
    }

    /// The incumbent's binaries: the last plan's modes shifted by one move,
    /// else the exact inverse's mode for the first move; "neither" after.
    fn incumbent_to(&mut self, u_c_prev: f64, u_a_prev: f64, u_aim: f64) {
        let nm = self.moves;
        self.incumbent.fill(0.0);
        let (up0, dn0) = (self.mld.up(0), self.mld.down(0));
        if self.have_modes {
            for i in 0..nm - 1 {
                self.incumbent[up0 + i] = self.modes[i + 1];
                self.incumbent[dn0 + i] = self.modes[nm + i + 1];
            }
        } else {
            // The exact inverse's command held as the aim, at the rate limit.
            let half = 0.5 * self.width;
            let (mut uc, mut ua) = (u_c_prev, u_a_prev);
            for i in 0..nm {
                uc += (u_aim - uc).clamp(-self.du_max, self.du_max);
                if uc - half > ua {
                    ua = uc - half;
                    self.incumbent[up0 + i] = 1.0;
                } else if uc + half < ua {
                    ua = uc + half;
                    self.incumbent[dn0 + i] = 1.0;
                }
            }
        }
    }

    /// The last plan's modes for saving: `[have, δ↑(0..N), δ↓(0..N)]`.
    pub(crate) fn save(&self, out: &mut impl Extend<f64>) {
        out.extend([if self.have_modes { 1.0 } else { 0.0 }]);
        out.extend(self.modes.iter().copied());
    }

    /// Restores [`BacklashPlan::save`]'s words; `false` if they are invalid.
    pub(crate) fn load(&mut self, words: &mut dyn Iterator<Item = f64>) -> bool {
        let Some(have) = words.next() else {
            return false;
        };
        for m in self.modes.iter_mut() {
            match words.next() {
                Some(v) if v == 0.0 || v == 1.0 => *m = v,
                _ => return false,
            }
        }
        self.have_modes = have == 1.0;
        have == 0.0 || have == 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpc_toeplitz::{GpcSettings, Horizons, Limits, ModelDims, Past, Reference};

    fn gpc_at(y: f64, w: f64) -> Gpc {
        let dims = ModelDims {
            na: 1,
            nb: 2,
            nd_max: 3,
        };
        let settings = GpcSettings {
            lambda: 0.4,
            ..GpcSettings::default()
        };
        let mut gpc = Gpc::new(dims, Horizons::after_dead_time(15, 2), settings).unwrap();
        gpc.update_model_and_dead_time(&[0.9], &[0.1, 0.0], 3)
            .unwrap();
        let past = Past {
            dv: &[0.0; 4],
            y: &[y, y],
            v: y,
        };
        gpc.constrained_move(&past, Reference::Constant(w), &Limits::NONE)
            .unwrap();
        gpc
    }

    fn config() -> Config {
        Config {
            nd: 3,
            hp: 15,
            hc: 2,
            backlash: 0.04,
            du_max: 0.01,
            ..Config::default()
        }
    }

    #[test]
    fn extended_toeplitz_matrix_agrees_with_the_gpc() {
        let gpc = gpc_at(0.3, 0.5);
        let mut plan = BacklashPlan::new(&config(), &Tuning::default())
            .unwrap()
            .unwrap();
        assert_eq!(plan.moves, 6);
        assert!(plan.gpc_cost(&gpc, 0.5));
        let h = gpc.prediction().h();
        for c in 0..2 {
            for r in 0..15 {
                assert_eq!(plan.h_n[r + c * 15], h[(r, c)]);
            }
        }
        let s = gpc.gain().hessian();
        for p in 0..2 {
            for q in 0..2 {
                assert!((plan.h_g[p + q * 6] - s[(p, q)]).abs() < 1e-12);
            }
        }
    }

    /// The last plan's `x`, from the solver that made it.
    fn plan_x(plan: &BacklashPlan) -> Vec<f64> {
        match plan.modes_solver.as_ref() {
            Some(modes) => modes.x().unwrap().to_vec(),
            None => plan.solver.solution().unwrap().to_vec(),
        }
    }

    /// By the mode search (6 moves) and by the branch-and-bound.
    #[test]
    fn a_reversal_crosses_the_band_at_the_rate_limit() {
        for exact in [true, false] {
            let mut plan = BacklashPlan::new(&config(), &Tuning::default())
                .unwrap()
                .unwrap();
            assert_eq!(plan.modes_solver.is_some(), plan.moves <= MAX_MODE_MOVES);
            if !exact {
                plan.modes_solver = None;
            }
            reversal_and_rest(&mut plan);
        }
    }

    fn reversal_and_rest(plan: &mut BacklashPlan) {
        // at rest after moving up (command at the band's top edge), the set
        // point far below: the plan starts down at once although the output
        // cannot move for ⌈w/du_max⌉ = 4 samples
        let gpc = gpc_at(0.5, 0.2);
        let (u_a, u_c) = (0.5, 0.52);
        match plan.solve(&gpc, 0.2, 1.0, u_c, u_a, 0.0) {
            PlanOutcome::Planned {
                u_c: first, nodes, ..
            } => {
                assert!((first - (u_c - 0.01)).abs() < 1e-7, "{first}");
                assert!(nodes >= 1);
            }
            other => panic!("{other:?}"),
        }
        // and the sequence of the exact inverse held: nothing to gain by waiting
        let x = plan_x(plan);
        for i in 0..4 {
            assert!((x[plan.mld.output(i)] - u_a).abs() < 1e-7);
        }
        assert!(x[plan.mld.output(5)] < u_a - 0.015);
        // At the set point the actuator does not move: the output plan holds
        // and the command stays in the band around it. Where in the band is
        // a tie the MIQP does not resolve: moving the command costs only the
        // tie-break ½ρΣΔu_c² (2e-10 here), far below the search's absolute
        // gap (1e-6), so a plan that walks the command inside the band is as
        // optimal as holding it.
        let gpc = gpc_at(0.5, 0.5);
        match plan.solve(&gpc, 0.5, 1.0, u_c, u_a, u_c) {
            PlanOutcome::Planned { u_c: first, .. } => {
                assert!((first - u_a).abs() <= 0.02 + 1e-12, "{first}");
            }
            other => panic!("{other:?}"),
        }
        let x = plan_x(plan);
        for i in 0..plan.moves {
            assert!((x[plan.mld.output(i)] - u_a).abs() < 1e-6, "move {i}");
        }
    }

    /// A plan of at most `MAX_MODE_MOVES` moves (4 and 6 here) goes to the
    /// exact mode search, and never costs more than the branch-and-bound's
    /// plan (which may stop within its gap); both start the same way where the
    /// optimum is clear, and keep the limits.
    #[test]
    fn a_short_plan_is_solved_exactly_by_the_mode_search() {
        // w = 0.04 at du_max = 0.02 / 0.01: N = hc + 2 = 4, hc + 4 = 6 moves
        for (du_max, moves) in [(0.02, 4), (0.01, 6)] {
            let compared = compare_plans(du_max, moves);
            assert_eq!(compared, 20);
        }
    }

    fn compare_plans(du_max: f64, moves: usize) -> usize {
        let cfg = Config { du_max, ..config() };
        let mut exact = BacklashPlan::new(&cfg, &Tuning::default())
            .unwrap()
            .unwrap();
        assert_eq!(exact.moves, moves);
        assert!(exact.modes_solver.is_some());
        let mut generic = BacklashPlan::new(&cfg, &Tuning::default())
            .unwrap()
            .unwrap();
        generic.modes_solver = None;
        let cost = |plan: &BacklashPlan, x: &[f64]| {
            let n = plan.mld.n();
            (0..n)
                .map(|r| {
                    let hx: f64 = (0..n).map(|c| plan.h[r + c * n] * x[c]).sum();
                    x[r] * (0.5 * hx + plan.f[r])
                })
                .sum::<f64>()
        };
        let mut compared = 0;
        for (y, w) in [(0.5, 0.2), (0.5, 0.8), (0.3, 0.35), (0.6, 0.58), (0.5, 0.5)] {
            for (u_a, u_c) in [(0.5, 0.52), (0.5, 0.48), (0.5, 0.5), (0.3, 0.31)] {
                let gpc = gpc_at(y, w);
                exact.forget();
                generic.forget();
                let a = exact.solve(&gpc, w, 1.0, u_c, u_a, u_c);
                let b = generic.solve(&gpc, w, 1.0, u_c, u_a, u_c);
                let (
                    PlanOutcome::Planned {
                        u_c: first_a,
                        proven: true,
                        ..
                    },
                    PlanOutcome::Planned { u_c: first_b, .. },
                ) = (a, b)
                else {
                    panic!("{a:?} {b:?}");
                };
                for first in [first_a, first_b] {
                    assert!((first - u_c).abs() <= cfg.du_max + 1e-9, "{first}");
                }
                let x_a = exact.modes_solver.as_ref().unwrap().x().unwrap().to_vec();
                let x_b = generic.solver.solution().unwrap().to_vec();
                let (j_a, j_b) = (cost(&exact, &x_a), cost(&generic, &x_b));
                // the same cost in both (the same data were written)
                assert_eq!(exact.h, generic.h);
                let scale = 1.0 + j_a.abs();
                assert!(j_a <= j_b + 1e-7 * scale, "exact {j_a} vs B&B {j_b}");
                assert!(
                    j_b - j_a <= GAP_REL * j_a.abs() + 2.0 * GAP_ABS,
                    "{j_a} {j_b}"
                );
                compared += 1;
            }
        }
        compared
    }
}
