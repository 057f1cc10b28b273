//! Dual active-set QP solver (Goldfarb–Idnani family, in the form of
//! Arnström's DAQP): a primal active-set method on the dual of the QP, with a
//! recursively updated `L D Lᵀ` factor of the working set's Gram matrix.
//!
//! # Method
//!
//! With `H = RᵀR` (Cholesky) and `z = R x + R⁻ᵀ f` the QP becomes a
//! least-distance problem
//!
//! ```text
//! min ½‖z‖²  s.t.  m_jᵀ z <= d_j,   M = A R⁻¹ (rows normalised),  d = b + M R⁻ᵀ f,
//! ```
//!
//! whose dual is `min ½ λᵀ M Mᵀ λ + dᵀλ, λ >= 0` (λ free on equalities). For a
//! working set `W` the stationary point of the dual is the seed's (4.79),
//! `λ_W = −(M_W M_Wᵀ)⁻¹ d_W`, and the primal point is (4.80), `z = −M_Wᵀ λ_W`.
//! Starting from `λ = 0` (the unconstrained minimiser, always dual feasible),
//! each iteration either
//! - moves `λ` toward `λ_W` and drops the first multiplier that would turn
//!   negative (4.77), or
//! - accepts `λ_W`, and adds the most violated constraint (4.76) to `W`, or
//!   returns optimal when none is violated beyond `primal_tol`;
//! - when an added row is dependent on `W` (zero pivot), moves along the null
//!   vector `p` of the Gram matrix; if no multiplier blocks, `p` is a Farkas
//!   certificate `Aᵀy = 0, bᵀy < 0, y >= 0` and the problem is infeasible.
//!
//! # Degenerate vertices
//! At a vertex where more than `n` rows meet, a row `m_j = Σ_t q_t m_{w_t}`
//! dependent on a full working set (`n` rows) has the slack `dᵀp − qᵀs_W`
//! (`p = [−q; 1]`), where `dᵀp` is its slack in exact arithmetic and `s_W`
//! the working rows' residual of (4.79). With multipliers in the thousands
//! `s_W` is some `ε ‖λ‖₁`, and a large `q` (an ill-conditioned vertex) makes
//! `qᵀs_W` exceed `primal_tol`: the row looks violated although `dᵀp >= 0`.
//! Entering it cannot help: no multiplier blocks the null direction, which
//! moves neither `z` (`M_Wᵀp = 0`) nor the dual objective (`dᵀp ≈ 0`), and a
//! refactorisation reproduces the same residual (seed 3576849788407879106
//! of tests/qp_properties.rs returned `IterationLimit` after its refactor
//! budget, adding the same row to the same 12 rows in `R¹²` after each of
//! the three factorisations). A drifted factor looks the same, so the
//! refactorisations are tried first. In the run on the last one, a
//! dependent row whose rows cancel (as a certificate needs, `‖r‖ <=
//! null_tol · ‖p‖₁`) and whose `dᵀp` proves no violation (`dᵀp >= −null_tol
//! · Σ|p_t d_t|`) is judged by `dᵀp`, i.e. met, and set aside: it may not
//! enter while the working set stays as it is. An accepted point with rows
//! set aside is refined on its working rows (driving `s_W`, and with it the
//! set-aside rows' residual `qᵀs_W`, to rounding) before the a-posteriori
//! check, which still checks every row, set aside or not: a row the rule
//! misjudged gives `NumericalFailure`, never a wrong Optimal.
//!
//! Termination: setting a row aside changes neither the working set nor
//! `λ` and removes one candidate, so at most `m_eq + m + 2n` set-asides
//! follow one another before the iteration accepts the point or a row
//! enters or leaves for good (which clears the set-asides). The rule thus
//! adds no new cycle to the method's ordinary steps, whose dual objective
//! rises on every step of positive length, and `max_iter` bounds the rest.
//!
//! # Why this method
//! GPC QPs are small and dense (`n = Hc`), `H` changes rarely, and most
//! constraints are inactive: the dual method starts from the unconstrained
//! optimum, touches only the few active rows (`O(k²)` per update), needs no
//! feasible starting point, detects infeasibility from the dual step instead
//! of looping, and warm-starts naturally from a previous active set. This is
//! why DAQP and qpOASES-style solvers dominate embedded MPC; interior-point
//! methods (Clarabel) pay a full factorisation per iteration.
//!
//! # Caching
//! `R⁻¹`, `H⁻¹`, the normalised rows `M` and their primal directions
//! `P = M R⁻ᵀ` are recomputed only when `H`, `A` or `A_eq` differ (bitwise)
//! from the previous solve, or when [`QpSolver::setup`] is given new ones; a
//! GPC with a fixed model thus pays per sample only `O(n·(m+n))` for
//! `d = (b − A x_u)/‖·‖` at the unconstrained minimiser `x_u = −H⁻¹f` plus
//! the active-set iterations. The Gram matrix `M Mᵀ` of all constraints is
//! cached column by column as rows first enter a working set, so an
//! iteration costs `O((m+n)·k)` for the slacks of all rows (`k` working
//! rows, no primal iterate until the end) plus `O(k²)` for the factor,
//! whose forward substitution of `−d_W` is kept between iterations (only
//! the rows after the first changed one are formed again). A row that is
//! the negation of another (each lower bound of an upper one; the second
//! half `−L` of the two-sided rows `[L; −L]` of a GPC, detected when the
//! rows are set up) takes its activity and slack from its partner's. A warm
//! start from the last optimal active set ([`WarmStart::Previous`], or
//! [`WarmStart::ActiveSet`] equal to [`QpSolver::active_set`]) keeps its
//! factor instead of rebuilding it.
//!
//! # Layout
//! As in Clarabel and OSQP, the problem setup is kept apart from the
//! kernel: `setup.rs` validates a problem, factors and caches its matrices
//! and forms the right-hand sides of each solve; `iteration.rs` is the
//! numeric iteration on them and the a-posteriori check of its answer; this
//! file holds the solver's state, its construction and its interface.

mod iteration;
mod setup;

use setup::check_warm_start;
// Clarabel's backend tests convexity with the same factor.
#[cfg(feature = "clarabel")]
pub(crate) use setup::cholesky_upper_to;

use crate::gram_ldl::GramLdl;
use std::time::Instant;

/// The Gram matrix of all constraints, `M Mᵀ`, is cached (column by column,
/// as rows enter a working set) when the constraint count `m_max + 2 n_max`
/// is at most this (a 2 MB cache); larger solvers form every product from
/// the rows.
const GRAM_CACHE_MAX: usize = 512;

use crate::qp::{
    dim, size_product, try_filled, ConstraintIndex, QpBackend, QpError, QpProblem, QpStatus,
    QpVectors, WarmStart,
};
use crate::settings::QpSettings;

/// What changed in the vectors of a solve since the last one on the same
/// matrices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RhsChange {
    /// `f`, `b`, `b_eq` and the bounds may all be new.
    All,
    /// As `All`, and the parts of the solve that depend on `f`, `b`, `b_eq`
    /// are kept for later `BoundsOnly` solves (branch-and-bound's root).
    AllKeep,
    /// Only the bounds differ from the last `AllKeep` solve.
    BoundsOnly,
}

/// The real-time dense QP solver (dual active set). All workspace is
/// allocated in [`QpSolver::new`] for up to `n_max` variables and `m_max`
/// general plus equality rows; [`QpBackend::solve`] allocates nothing.
///
/// ```
/// use miqp_actuator::{QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart};
/// // min (x0-1)² + (x1-2.5)²  s.t.  x0 + x1 <= 1, x >= 0
/// let h = [2.0, 0.0, 0.0, 2.0];
/// let f = [-2.0, -5.0];
/// let (a, b) = ([1.0, 1.0], [1.0]);
/// let (lb, ub) = ([0.0, 0.0], [f64::INFINITY; 2]);
/// let p = QpProblem::new(&h, &f).with_inequalities(&a, &b).with_bounds(&lb, &ub);
/// let mut s = QpSolver::new(2, 1, QpSettings::default()).unwrap();
/// assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
/// let x = s.solution().unwrap();
/// assert!((x[0] - 0.0).abs() < 1e-12 && (x[1] - 1.0).abs() < 1e-12);
/// assert_eq!(s.active_set(), &[0, 1]); // the row, then the lower bound of x0
/// ```
#[derive(Debug, Clone)]
pub struct QpSolver {
    settings: QpSettings,
    n_max: usize,
    m_max: usize,
    // cache key and validity
    n: usize,
    m: usize,
    m_eq: usize,
    h_ok: bool,
    rows_ok: bool,
    convex: bool,
    h_key: Vec<f64>,
    a_key: Vec<f64>,
    // factorisation: R (then, in `build_rows`, the columns of R⁻¹ with
    // stride n), R⁻¹ row-major upper (stride n), H⁻¹ (n×n), normalised
    // rows M (stride n), their primal directions P = M R⁻ᵀ by rows (stride
    // n), whether some general row is zero
    r: Vec<f64>,
    rinv: Vec<f64>,
    hinv: Vec<f64>,
    mrow: Vec<f64>,
    prow: Vec<f64>,
    inv_norm: Vec<f64>,
    zero_rows: bool,
    // the number of general rows that are the negations of those just
    // before them (the two-sided rows `[L; −L]` of a GPC), or 0
    mirrored: usize,
    // Σ_t λ_t M m_{w_t} of the rows whose slacks are formed (`slacks`)
    gsum: Vec<f64>,
    // Gram entries m_iᵀm_j (column j at j·gs), valid where gram_ok[j]
    gram: Vec<f64>,
    gram_ok: Vec<bool>,
    gs: usize,
    // per solve
    f_copy: Vec<f64>,
    slack: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    x: Vec<f64>,
    ldl: GramLdl,
    work: Vec<usize>,
    lam: Vec<f64>,
    lam_star: Vec<f64>,
    g: Vec<f64>,
    null: Vec<f64>,
    tmpk: Vec<f64>,
    resid: Vec<f64>,
    // the unconstrained minimiser x_u = −H⁻¹f of the solve's f
    xu: Vec<f64>,
    // a_jᵀx of the equality and general rows at the point under the
    // a-posteriori check, or (while `act_at_xu`) at x_u
    act: Vec<f64>,
    act_at_xu: bool,
    in_w: Vec<bool>,
    // rows set aside at the current working set (met there to the accuracy
    // of their null vector, iteration.rs), listed in `aside_rows[..n_aside]`
    aside: Vec<bool>,
    aside_rows: Vec<usize>,
    n_aside: usize,
    mult: Vec<f64>,
    cert: Vec<f64>,
    active: Vec<usize>,
    n_active: usize,
    // the factor `ldl` and `work`, `in_w` still describe `active` (the last
    // solve ended optimal and the matrices did not change since)
    factor_current: bool,
    // `d` of the general rows and `xu` are those of the last solve's `f`,
    // `b`, `b_eq`
    d_rows_current: bool,
    // stop (as `IterationLimit`, with `cut_off` set) once the dual bound on
    // the optimum reaches `cutoff`; `½fᵀH⁻¹f` of the current `f`
    cutoff: f64,
    cut_off: bool,
    // stop (as `TimeLimit`) once the monotonic clock passes this
    deadline: Option<Instant>,
    // multipliers restored with a factor (in `lam`) and the d_W they solve
    lam_given: bool,
    given_dw: Vec<f64>,
    half_fhf: f64,
    half_fhf_current: bool,
    last_r2: f64,
    status: Option<QpStatus>,
    iterations: usize,
}

impl QpSolver {
    /// A solver for up to `n_max` variables and `m_max` rows (general
    /// inequalities plus equalities; bounds come on top).
    pub fn new(n_max: usize, m_max: usize, settings: QpSettings) -> Result<Self, QpError> {
        settings.validate()?;
        if n_max == 0 {
            return Err(QpError::Empty);
        }
        let nc = size_product(2, n_max)?
            .checked_add(m_max)
            .ok_or(QpError::OutOfMemory)?;
        let gram_len = if nc <= GRAM_CACHE_MAX { nc * nc } else { 0 };
        let n1 = n_max + 1;
        let nn = size_product(n_max, n_max)?;
        let nc_n = size_product(nc, n_max)?;
        Ok(Self {
            settings,
            n_max,
            m_max,
            n: 0,
            m: 0,
            m_eq: 0,
            h_ok: false,
            rows_ok: false,
            convex: false,
            h_key: try_filled(nn, 0.0)?,
            a_key: try_filled(size_product(m_max, n_max)?, 0.0)?,
            r: try_filled(nn, 0.0)?,
            rinv: try_filled(nn, 0.0)?,
            hinv: try_filled(nn, 0.0)?,
            mrow: try_filled(nc_n, 0.0)?,
            prow: try_filled(nc_n, 0.0)?,
            inv_norm: try_filled(nc, 0.0)?,
            zero_rows: false,
            mirrored: 0,
            gsum: try_filled(nc, 0.0)?,
            gram: try_filled(gram_len, 0.0)?,
            gram_ok: try_filled(nc, false)?,
            gs: nc,
            f_copy: try_filled(n_max, 0.0)?,
            slack: try_filled(nc, 0.0)?,
            d: try_filled(nc, 0.0)?,
            z: try_filled(n_max, 0.0)?,
            x: try_filled(n_max, 0.0)?,
            ldl: GramLdl::new(n1)?,
            work: try_filled(n1, 0)?,
            lam: try_filled(n1, 0.0)?,
            lam_star: try_filled(n1, 0.0)?,
            g: try_filled(n1, 0.0)?,
            null: try_filled(n1, 0.0)?,
            tmpk: try_filled(n1, 0.0)?,
            resid: try_filled(n_max, 0.0)?,
            xu: try_filled(n_max, 0.0)?,
            act: try_filled(m_max, 0.0)?,
            act_at_xu: false,
            in_w: try_filled(nc, false)?,
            aside: try_filled(nc, false)?,
            aside_rows: try_filled(nc, 0)?,
            n_aside: 0,
            mult: try_filled(nc, 0.0)?,
            cert: try_filled(nc, 0.0)?,
            active: try_filled(n1, 0)?,
            n_active: 0,
            factor_current: false,
            d_rows_current: false,
            cutoff: f64::INFINITY,
            cut_off: false,
            deadline: None,
            lam_given: false,
            given_dw: try_filled(n1, 0.0)?,
            half_fhf: 0.0,
            half_fhf_current: false,
            last_r2: 0.0,
            status: None,
            iterations: 0,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &QpSettings {
        &self.settings
    }

    /// Capacity `(n_max, m_max)` given at construction.
    pub fn capacity(&self) -> (usize, usize) {
        (self.n_max, self.m_max)
    }

    /// Status of the last solve (`None` before the first).
    pub fn status(&self) -> Option<QpStatus> {
        self.status
    }

    /// The active set of the last optimal solve (constraint indices in
    /// [`ConstraintIndex`] numbering, in the order they entered); empty
    /// otherwise.
    pub fn active_set(&self) -> &[usize] {
        &self.active[..self.n_active]
    }

    /// After [`QpStatus::PrimalInfeasible`]: a Farkas certificate `y` in
    /// [`ConstraintIndex`] numbering with `y >= 0` on the inequalities and
    /// bounds, `A_eqᵀy_eq + Aᵀy_A − y_lb + y_ub = 0` and
    /// `b_eqᵀy_eq + bᵀy_A − lbᵀy_lb + ubᵀy_ub = −1` (up to rounding).
    pub fn farkas_certificate(&self) -> Option<&[f64]> {
        match self.status {
            Some(QpStatus::PrimalInfeasible) => Some(&self.cert[..self.nc()]),
            _ => None,
        }
    }

    /// Forgets the cached factorisation, so that the next solve refactors.
    pub fn invalidate(&mut self) {
        self.factor_current = false;
        self.h_ok = false;
        self.rows_ok = false;
    }

    fn nc(&self) -> usize {
        self.m_eq + self.m + 2 * self.n
    }

    fn index(&self) -> ConstraintIndex {
        ConstraintIndex {
            n: self.n,
            m: self.m,
            m_eq: self.m_eq,
        }
    }

    /// Takes the matrices `H`, `A`, `A_eq` of `problem` (validated, then
    /// factored unless bitwise equal to those already held) for later
    /// [`QpSolver::solve_vectors`] calls; its vectors are validated but not
    /// solved. Clears the last solution. Nothing changes on `Err`.
    ///
    /// This is the set-up/update split of an MPC with a fixed model: per
    /// sample only `f`, `b`, `b_eq` and the bounds change, and
    /// `solve_vectors` skips the comparison of the matrices that
    /// [`QpBackend::solve`] makes to decide whether to refactor. A `H` that
    /// is not positive definite is not an `Err` here: the solves report
    /// [`QpStatus::NotConvex`].
    ///
    /// ```
    /// use miqp_actuator::{QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, QpVectors, WarmStart};
    /// // min ½x² + f x  s.t.  x <= 1, for two samples of f
    /// let (h, a, b) = ([1.0], [1.0], [1.0]);
    /// let mut s = QpSolver::new(1, 1, QpSettings::default()).unwrap();
    /// s.setup(&QpProblem::new(&h, &[0.0]).with_inequalities(&a, &b)).unwrap();
    /// for (f, x) in [(-0.5, 0.5), (-3.0, 1.0)] {
    ///     let v = QpVectors { f: &[f], b: &b, b_eq: &[], lb: None, ub: None };
    ///     assert_eq!(s.solve_vectors(&v, WarmStart::Cold).unwrap(), QpStatus::Optimal);
    ///     assert_eq!(s.solution().unwrap(), &[x]);
    /// }
    /// ```
    pub fn setup(&mut self, problem: &QpProblem<'_>) -> Result<(), QpError> {
        self.prepare(problem, WarmStart::Cold)?;
        self.status = None;
        Ok(())
    }

    /// Solves the QP with the matrices of the last [`QpSolver::setup`] (or
    /// of the last [`QpBackend::solve`]) and the vectors `v`; allocates
    /// nothing. `Err` (before any work, nothing changed) for vectors whose
    /// lengths differ from the set-up `n`, `m`, `m_eq`, for NaN or misplaced
    /// infinities, for a bad warm-start index, and [`QpError::Empty`] when
    /// nothing was set up yet. Results as after [`QpBackend::solve`].
    pub fn solve_vectors(
        &mut self,
        v: &QpVectors<'_>,
        warm: WarmStart<'_>,
    ) -> Result<QpStatus, QpError> {
        if self.n == 0 {
            return Err(QpError::Empty);
        }
        dim("f", self.n, v.f.len())?;
        dim("b", self.m, v.b.len())?;
        dim("b_eq", self.m_eq, v.b_eq.len())?;
        v.validate()?;
        check_warm_start(warm, self.nc())?;
        Ok(self.solve_valid_vectors(v, warm, RhsChange::All))
    }

    /// [`QpSolver::solve_vectors`] for vectors and a warm start already known
    /// to be valid for the set-up problem (branch-and-bound's node bounds,
    /// derived from validated ones, and its own active sets).
    pub(crate) fn solve_valid_vectors(
        &mut self,
        v: &QpVectors<'_>,
        warm: WarmStart<'_>,
        change: RhsChange,
    ) -> QpStatus {
        if !(self.h_ok && self.rows_ok) {
            self.d_rows_current = false;
            self.half_fhf_current = false;
            // after `invalidate`: refactor the matrices held
            self.convex = self.factor_hessian();
            self.h_ok = true;
            if self.convex {
                self.build_rows();
            }
            self.rows_ok = true;
        }
        let status = self.run(v, warm, change);
        self.status = Some(status);
        status
    }

    /// Makes the next solves stop as soon as their optimum is proven to be at
    /// least `cutoff` (`INFINITY`: never); such a solve reports
    /// [`QpStatus::IterationLimit`] and [`QpSolver::stopped_at_cutoff`].
    /// Branch-and-bound's pruning by the incumbent.
    pub(crate) fn set_cutoff(&mut self, cutoff: f64) {
        self.cutoff = cutoff;
    }

    /// Makes the next solves stop with [`QpStatus::TimeLimit`] once the
    /// monotonic clock ([`Instant`], `CLOCK_MONOTONIC` on Linux) has passed
    /// `deadline` (`None`: never). The clock is read every
    /// `DEADLINE_STRIDE` (4) iterations, so a solve does at least that many
    /// before it stops.
    pub fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    /// The deadline of [`QpSolver::set_deadline`].
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// Whether the last solve stopped at the cutoff.
    pub(crate) fn stopped_at_cutoff(&self) -> bool {
        self.cut_off
    }

    /// Length of a [`QpSolver::save_factor`] record.
    pub(crate) fn factor_record_len(&self) -> usize {
        GramLdl::record_len(self.n_max + 1) + 2 * (self.n_max + 1)
    }

    /// After an optimal solve, the factor of its active set, its multipliers
    /// and their right-hand sides `d_W` into `out` (`factor_record_len`
    /// long); `false`, nothing written, when there is no current factor.
    pub(crate) fn save_factor(&self, out: &mut [f64]) -> bool {
        if self.factor_current {
            let (k, cap) = (self.ldl.len(), self.n_max + 1);
            let (fac, rest) = out.split_at_mut(GramLdl::record_len(cap));
            self.ldl.save_to(fac);
            rest[..k].copy_from_slice(&self.lam[..k]);
            for (dw, &w) in rest[cap..cap + k].iter_mut().zip(&self.work[..k]) {
                *dw = self.d[w];
            }
        }
        self.factor_current
    }

    /// Makes `set`, an active set of an optimal solve since the last change
    /// of the matrices, and its factor `rec` (from `save_factor` after that
    /// solve) the current ones: a [`WarmStart::Previous`] solve then starts
    /// from them without refactoring (branch-and-bound returning to an open
    /// node whose parent was not the last solve).
    pub(crate) fn restore_factor(&mut self, set: &[usize], rec: &[f64]) {
        let (k, nc) = (set.len(), self.nc());
        self.in_w[..nc].iter_mut().for_each(|b| *b = false);
        for &j in set {
            self.in_w[j] = true;
        }
        self.work[..k].copy_from_slice(set);
        self.active[..k].copy_from_slice(set);
        self.n_active = k;
        let cap = self.n_max + 1;
        let (fac, rest) = rec.split_at(GramLdl::record_len(cap));
        self.ldl.restore_from(k, fac);
        self.factor_current = true;
        // the multipliers, used if the rows of the set keep their d
        self.lam[..k].copy_from_slice(&rest[..k]);
        self.given_dw[..k].copy_from_slice(&rest[cap..cap + k]);
        self.lam_given = true;
    }
}

impl QpBackend for QpSolver {
    /// Solves without allocating; `R⁻¹` and the normalised rows are reused
    /// when `H`, `A`, `A_eq` are bitwise unchanged since the last solve.
    fn solve(&mut self, problem: &QpProblem<'_>, warm: WarmStart<'_>) -> Result<QpStatus, QpError> {
        self.prepare(problem, warm)?;
        let status = self.run(&problem.vectors(), warm, RhsChange::All);
        self.status = Some(status);
        Ok(status)
    }

    fn solution(&self) -> Option<&[f64]> {
        match self.status {
            Some(QpStatus::Optimal) => Some(&self.x[..self.n]),
            _ => None,
        }
    }

    fn multipliers(&self) -> Option<&[f64]> {
        match self.status {
            Some(QpStatus::Optimal) => Some(&self.mult[..self.nc()]),
            _ => None,
        }
    }

    fn objective(&self) -> Option<f64> {
        let x = self.solution()?;
        let n = self.n;
        let p = QpProblem::new(&self.h_key[..n * n], &self.f_copy[..n]);
        Some(p.objective(x))
    }

    fn iterations(&self) -> usize {
        self.iterations
    }
}

impl QpSolver {
    /// The constraint numbering of the last solved problem.
    pub fn constraint_index(&self) -> ConstraintIndex {
        self.index()
    }
}

/// `a_jᵀx` of the `me` equality and `m` general rows of `a_key` (both
/// column-major, the equalities first) into `act`, column by column: each
/// row's terms are summed in the order of `i`, as a loop over the row
/// would, while the loop runs down contiguous columns (it vectorises; the
/// right-hand sides' and the a-posteriori check's `O(m·n)`). The last
/// `mirrored` general rows are the negations of the `mirrored` before them
/// (the solver's `mirrored`): their sums are `0 − a_jᵀx` of those, which is
/// what summing them would give bit for bit (every partial sum negates
/// exactly, and a zero one is `+0` in both).
#[inline(always)]
fn row_activities(
    a_key: &[f64],
    (n, me, m): (usize, usize, usize),
    mirrored: usize,
    x: &[f64],
    act: &mut [f64],
) {
    let (a_eq, a) = a_key[..(me + m) * n].split_at(me * n);
    let (act_eq, act) = act[..me + m].split_at_mut(me);
    let x = &x[..n];
    block_activities(a_eq, me, me, x, act_eq);
    block_activities(a, m, m - mirrored, x, act);
    let (own, mirror) = act.split_at_mut(m - mirrored);
    for (s, &o) in mirror.iter_mut().zip(&own[m - 2 * mirrored..]) {
        *s = 0.0 - o;
    }
}

/// `a_jᵀx` of the first `formed` of the `rows` rows of the column-major
/// `a` into `act` ([`row_activities`]).
#[inline(always)]
fn block_activities(a: &[f64], rows: usize, formed: usize, x: &[f64], act: &mut [f64]) {
    if formed == 0 {
        return;
    }
    let act = &mut act[..formed];
    let mut cols = a.chunks_exact(rows).zip(x);
    // `0 + a_j0 x_0` first: the sums from zero, without a pass to clear
    if let Some((col, &x0)) = cols.next() {
        for (s, &aj0) in act.iter_mut().zip(&col[..formed]) {
            *s = 0.0 + aj0 * x0;
        }
    }
    for (col, &xi) in cols {
        for (s, &aji) in act.iter_mut().zip(&col[..formed]) {
            *s += aji * xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equality_and_bound_problem_by_hand() {
        // min x0² + x1² s.t. x0 + x1 = 2, x1 <= 0.5  ->  x = (1.5, 0.5)
        let h = [2.0, 0.0, 0.0, 2.0];
        let f = [0.0, 0.0];
        let (aeq, beq) = ([1.0, 1.0], [2.0]);
        let lb = [f64::NEG_INFINITY; 2];
        let ub = [f64::INFINITY, 0.5];
        let p = QpProblem::new(&h, &f)
            .with_equalities(&aeq, &beq)
            .with_bounds(&lb, &ub);
        let mut s = QpSolver::new(2, 1, QpSettings::default()).unwrap();
        assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
        let x = s.solution().unwrap();
        assert!((x[0] - 1.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12);
        // stationarity: 2x + λ_eq [1,1] + μ_ub1 e1 = 0  ->  λ_eq = −3, μ = 2
        let y = s.multipliers().unwrap();
        assert!((y[0] + 3.0).abs() < 1e-12 && (y[4] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_warm_start_longer_than_the_working_set_is_accepted() {
        // Repeated indices, more of them than constraints: the extra ones are
        // skipped (this indexed past the solver's own active set once).
        let h = [2.0, 0.0, 0.0, 2.0];
        let f = [-4.0, -4.0];
        let (a, b) = ([1.0, 0.0], [1.0]);
        let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
        let mut s = QpSolver::new(2, 1, QpSettings::default()).unwrap();
        let warm = [0usize; 9];
        assert_eq!(
            s.solve(&p, WarmStart::ActiveSet(&warm)).unwrap(),
            QpStatus::Optimal
        );
        let x = s.solution().unwrap();
        // min (x0 − 2)² + (x1 − 2)² s.t. x0 <= 1  ->  (1, 2)
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn crossed_bounds_are_infeasible_with_certificate() {
        let h = [1.0];
        let f = [0.0];
        let (lb, ub) = ([1.0], [0.0]);
        let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
        let mut s = QpSolver::new(1, 0, QpSettings::default()).unwrap();
        assert_eq!(
            s.solve(&p, WarmStart::Cold).unwrap(),
            QpStatus::PrimalInfeasible
        );
        let y = s.farkas_certificate().unwrap();
        // −y_lb + y_ub = 0, −lb y_lb + ub y_ub = −1
        assert!((y[1] - y[0]).abs() < 1e-12 && (-y[0] + 0.0 * y[1] + 1.0).abs() < 1e-12);
        assert!(s.solution().is_none());
    }

    /// Random strictly convex QPs with rows and bounds (some infeasible): a
    /// cutoff above the optimum never stops the solve, one below it may stop
    /// it only as `stopped_at_cutoff`, and the dual bound never exceeds the
    /// optimum (so branch-and-bound prunes no node that could improve).
    #[test]
    fn the_cutoff_stops_only_solves_that_cannot_beat_it() {
        let mut state = 11u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut stopped, mut optimal) = (0, 0);
        for trial in 0..300 {
            let n = 1 + trial % 7;
            let m = trial % 11;
            let g: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            let mut h = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    h[i + j * n] = (0..n).map(|t| g[t + i * n] * g[t + j * n]).sum::<f64>()
                        + if i == j { 1e-3 } else { 0.0 };
                }
            }
            let f: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
            let a: Vec<f64> = (0..m * n).map(|_| rnd()).collect();
            let b: Vec<f64> = (0..m).map(|_| 0.5 * rnd()).collect();
            let lb: Vec<f64> = (0..n).map(|_| -1.0 + 0.5 * rnd()).collect();
            let ub: Vec<f64> = (0..n).map(|_| 1.0 + 0.5 * rnd()).collect();
            let p = QpProblem::new(&h, &f)
                .with_inequalities(&a, &b)
                .with_bounds(&lb, &ub);
            let mut s = QpSolver::new(n, m, QpSettings::default()).unwrap();
            let st = s.solve(&p, WarmStart::Cold).unwrap();
            if st != QpStatus::Optimal {
                continue;
            }
            let opt = s.objective().unwrap();
            let tol = 1e-9 * opt.abs().max(1.0);
            for (cut, may_stop) in [(opt + tol, false), (opt - 0.1 * opt.abs() - 1e-3, true)] {
                s.set_cutoff(cut);
                let st = s.solve(&p, WarmStart::Cold).unwrap();
                if s.stopped_at_cutoff() {
                    assert!(may_stop, "trial {trial}: stopped above the optimum");
                    assert_eq!(st, QpStatus::IterationLimit);
                    stopped += 1;
                } else {
                    assert_eq!(st, QpStatus::Optimal, "trial {trial}");
                    assert!((s.objective().unwrap() - opt).abs() <= tol);
                    optimal += 1;
                }
            }
        }
        // both outcomes occurred
        assert!(stopped > 20 && optimal > 100, "{stopped} {optimal}");
    }

    /// The a-posteriori tolerance `ACCEPT_TOL · (1 + |b| + Σ_i |a_i x_i|)`
    /// of `meets`, with the sum formed only for rows not met without it:
    /// the row `1000 x0 − 1000 x1 <= 0` near `x = (1, 1)` has the scale
    /// 2001; beyond `max|x_i| = 1e100` the objective is formed.
    #[test]
    fn the_check_scales_by_the_row_activity() {
        let h = [1.0, 0.0, 0.0, 1.0];
        let f = [0.0, 0.0];
        let (a, b) = ([1e3, -1e3], [0.0]);
        let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
        let mut s = QpSolver::new(2, 1, QpSettings::default()).unwrap();
        assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
        let v = p.vectors();
        assert!(s.meets(&v, &[1.0, 1.0]));
        // violated by 1e-3: beyond ACCEPT_TOL (1 + |b|), within the scale
        assert!(s.meets(&v, &[1.0 + 1e-6, 1.0]));
        // violated by 3e-3: beyond the scale
        assert!(!s.meets(&v, &[1.0 + 3e-6, 1.0]));
        assert!(!s.meets(&v, &[f64::NAN, 1.0]));
        // met, with a finite and an overflowing objective
        assert!(s.meets(&v, &[1e101, 1e101]));
        assert!(!s.meets(&v, &[1e200, 1e200]));
    }

    /// The second half of the rows is detected as the negation of the
    /// first (zeros of either sign count as negations of each other), and
    /// the activities taken from it are those the sums give bit for bit.
    #[test]
    fn mirrored_rows_give_the_activities_of_the_sums() {
        let mut state = 5u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for trial in 0..200 {
            let (n, h) = (1 + trial % 6, 1 + trial % 5);
            let m = 2 * h;
            // column-major m × n, a third of the entries zero (of both signs)
            let mut a = vec![0.0; m * n];
            for i in 0..n {
                for r in 0..h {
                    let v = if (r + i + trial) % 3 == 0 { 0.0 } else { rnd() };
                    a[r + i * m] = v;
                    a[h + r + i * m] = if v == 0.0 && trial % 2 == 0 { 0.0 } else { -v };
                }
            }
            assert_eq!(setup::mirrored_rows(&a, m), h, "trial {trial}");
            let x: Vec<f64> = (0..n)
                .map(|i| if i % 4 == 1 { 0.0 } else { rnd() })
                .collect();
            let (mut full, mut mirrored) = (vec![0.0; m], vec![0.0; m]);
            row_activities(&a, (n, 0, m), 0, &x, &mut full);
            row_activities(&a, (n, 0, m), h, &x, &mut mirrored);
            for (u, v) in full.iter().zip(&mirrored) {
                assert_eq!(
                    u.to_bits(),
                    v.to_bits(),
                    "trial {trial}: {full:?} {mirrored:?}"
                );
            }
            // a row that differs from the negation is no mirror
            let mut b = a.clone();
            b[h + (trial % h) + (trial % n) * m] += 0.5;
            assert_eq!(setup::mirrored_rows(&b, m), 0, "trial {trial}");
        }
        assert_eq!(setup::mirrored_rows(&[1.0, -1.0, 2.0], 3), 0);
        assert_eq!(setup::mirrored_rows(&[], 0), 0);
    }

    /// The same two-sided rows written as halves `[L; −L]` (mirrored) and
    /// interleaved (not): the same solutions, multipliers and active rows,
    /// on random GPC-like QPs with amplitude rows and move bounds.
    #[test]
    fn mirrored_and_interleaved_two_sided_rows_solve_alike() {
        let mut state = 23u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut constrained = 0;
        for trial in 0..300 {
            let n = 1 + trial % 8;
            let g: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            let mut h = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    h[i + j * n] = (0..n).map(|t| g[t + i * n] * g[t + j * n]).sum::<f64>()
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            let f: Vec<f64> = (0..n).map(|_| 4.0 * rnd()).collect();
            let (up, lo) = (0.5 + rnd().abs(), 0.5 + rnd().abs());
            // L (ones on and below the diagonal) and −L, as halves and interleaved
            let m = 2 * n;
            let (mut halves, mut inter) = (vec![0.0; m * n], vec![0.0; m * n]);
            let (mut b_h, mut b_i) = (vec![0.0; m], vec![0.0; m]);
            for r in 0..n {
                for i in 0..=r {
                    halves[r + i * m] = 1.0;
                    halves[n + r + i * m] = -1.0;
                    inter[2 * r + i * m] = 1.0;
                    inter[2 * r + 1 + i * m] = -1.0;
                }
                (b_h[r], b_h[n + r]) = (up, lo);
                (b_i[2 * r], b_i[2 * r + 1]) = (up, lo);
            }
            let (lb, ub) = (vec![-0.4; n], vec![0.3; n]);
            let solve = |a: &[f64], b: &[f64]| {
                let p = QpProblem::new(&h, &f)
                    .with_inequalities(a, b)
                    .with_bounds(&lb, &ub);
                let mut s = QpSolver::new(n, m, QpSettings::default()).unwrap();
                assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
                (
                    s.mirrored,
                    s.solution().unwrap().to_vec(),
                    s.multipliers().unwrap().to_vec(),
                )
            };
            let (mh, xh, yh) = solve(&halves, &b_h);
            let (mi, xi, yi) = solve(&inter, &b_i);
            assert_eq!((mh, mi), (n, usize::from(n == 1)), "trial {trial}");
            for (u, v) in xh.iter().zip(&xi) {
                assert!((u - v).abs() <= 1e-9, "trial {trial}: {xh:?} {xi:?}");
            }
            // the multipliers of row r: position r (halves) and 2r (interleaved)
            for r in 0..n {
                assert!((yh[r] - yi[2 * r]).abs() <= 1e-7 * (1.0 + yh[r].abs()));
                assert!((yh[n + r] - yi[2 * r + 1]).abs() <= 1e-7 * (1.0 + yh[n + r].abs()));
            }
            constrained += usize::from(yh.iter().any(|&v| v != 0.0));
        }
        assert!(constrained > 150, "{constrained}");
    }

    #[test]
    fn indefinite_hessian_is_not_convex() {
        let h = [1.0, 2.0, 2.0, 1.0];
        let f = [0.0, 0.0];
        let mut s = QpSolver::new(2, 0, QpSettings::default()).unwrap();
        assert_eq!(
            s.solve(&QpProblem::new(&h, &f), WarmStart::Cold).unwrap(),
            QpStatus::NotConvex
        );
    }
}
