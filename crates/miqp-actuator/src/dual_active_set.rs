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
//! `d = b/‖·‖ + P f` plus the active-set iterations. The Gram matrix `M Mᵀ`
//! of all constraints is cached column by column as rows first enter a
//! working set, so an iteration costs `O((m+n)·k)` for the slacks of all
//! rows (`k` working rows, no primal iterate until the end) plus `O(k²)` for
//! the factor. A warm start from the last optimal active set
//! ([`WarmStart::Previous`], or [`WarmStart::ActiveSet`] equal to
//! [`QpSolver::active_set`]) keeps its factor instead of rebuilding it.

use crate::gram_ldl::GramLdl;
use dense_kernels::{axpy, axpy_to, cholesky_in_place, dot_serial_tail};
use std::time::Instant;
/// Refactorisations allowed per solve when the accepted point fails the
/// check of its active rows (a drifted factor), before giving up.
const MAX_REFACTOR: usize = 2;

/// The deadline is read every this many iterations (a clock read,
/// `clock_gettime(CLOCK_MONOTONIC)` through the vDSO, costs about as much
/// as a short iteration); a solve overruns it by at most this many.
const DEADLINE_STRIDE: usize = 4;

/// Multipliers are refined when some pivot of the working set's factor (the
/// squared sine between a row and the span of the rows before it) is below
/// this, i.e. the Gram matrix has a condition number above ~10⁴.
const REFINE_BELOW: f64 = 1e-4;

/// The a-posteriori check accepts a violation of constraint `j` up to this
/// fraction of its scale `1 + |b_j| + Σ_i |a_ji x_i|` (the rounding of a
/// consistent solve is some `ε · cond`, below 1e-9 of that scale on the GPC
/// problems; an actuator does not notice a millionth of its range).
const ACCEPT_TOL: f64 = 1e-6;

/// Below this differenced pivot, dependence is decided by the directly
/// formed projection residual instead.
const AMBIGUOUS_PIVOT: f64 = 1e-6;

/// The Gram matrix of all constraints, `M Mᵀ`, is cached (column by column,
/// as rows enter a working set) when the constraint count `m_max + 2 n_max`
/// is at most this (a 2 MB cache); larger solvers form every product from
/// the rows.
const GRAM_CACHE_MAX: usize = 512;

use crate::qp::{
    capacity, dim, size_product, try_filled, ConstraintIndex, QpBackend, QpError, QpProblem,
    QpStatus, QpVectors, WarmStart,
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
    // rows M (stride n), their primal directions P = M R⁻ᵀ by rows (stride n)
    // and by columns (stride nc), whether some general row is zero
    r: Vec<f64>,
    rinv: Vec<f64>,
    hinv: Vec<f64>,
    mrow: Vec<f64>,
    prow: Vec<f64>,
    pcol: Vec<f64>,
    inv_norm: Vec<f64>,
    zero_rows: bool,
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
    in_w: Vec<bool>,
    mult: Vec<f64>,
    cert: Vec<f64>,
    active: Vec<usize>,
    n_active: usize,
    // the factor `ldl` and `work`, `in_w` still describe `active` (the last
    // solve ended optimal and the matrices did not change since)
    factor_current: bool,
    // `d` of the general rows and `pf_bounds` (the `P f` part of the bound
    // rows) are those of the last solve's `f`, `b`, `b_eq`
    d_rows_current: bool,
    pf_bounds: Vec<f64>,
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
            pcol: try_filled(nc_n, 0.0)?,
            inv_norm: try_filled(nc, 0.0)?,
            zero_rows: false,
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
            in_w: try_filled(nc, false)?,
            mult: try_filled(nc, 0.0)?,
            cert: try_filled(nc, 0.0)?,
            active: try_filled(n1, 0)?,
            n_active: 0,
            factor_current: false,
            d_rows_current: false,
            pf_bounds: try_filled(2 * n_max, 0.0)?,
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

    /// Validates `problem` and refreshes the cache; nothing changes on `Err`.
    fn prepare(&mut self, p: &QpProblem<'_>, warm: WarmStart<'_>) -> Result<(), QpError> {
        let n = p.n();
        capacity("n", self.n_max, n)?;
        capacity("m", self.m_max, p.m() + p.m_eq())?;
        p.validate_vectors()?;
        let same_dims = n == self.n && p.m() == self.m && p.m_eq() == self.m_eq;
        let h_same = same_dims && self.h_ok && bits_eq(&self.h_key[..n * n], p.h);
        let (me, m) = (p.m_eq() * n, p.m() * n);
        let rows_same = h_same
            && self.rows_ok
            && bits_eq(&self.a_key[..me], p.a_eq)
            && bits_eq(&self.a_key[me..me + m], p.a);
        if !h_same {
            p.validate_hessian(self.settings.sym_tol)?;
            p.validate_hessian_range()?;
        }
        if !rows_same {
            p.validate_matrices()?;
        }
        check_warm_start(warm, p.index().total())?;
        // From here on nothing can fail.
        self.d_rows_current = false;
        self.half_fhf_current = false;
        if !rows_same {
            self.factor_current = false;
        }
        if !same_dims {
            self.n = n;
            self.m = p.m();
            self.m_eq = p.m_eq();
            self.n_active = 0;
        }
        if !h_same {
            self.h_key[..n * n].copy_from_slice(p.h);
            self.h_ok = true;
            self.convex = self.factor_hessian();
        }
        if !rows_same {
            self.a_key[..me].copy_from_slice(p.a_eq);
            self.a_key[me..me + m].copy_from_slice(p.a);
            self.rows_ok = true;
            if self.convex {
                self.build_rows();
            }
        }
        Ok(())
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

    /// `H = RᵀR`, then `R⁻¹`; `false` when a pivot is not positive enough.
    fn factor_hessian(&mut self) -> bool {
        let n = self.n;
        let r = &mut self.r;
        if !cholesky_upper_to(&self.h_key[..n * n], n, self.settings.pd_tol, r) {
            return false;
        }
        // R⁻¹ by back substitution, column by column.
        let ri = &mut self.rinv;
        for c in 0..n {
            for i in (0..n).rev() {
                if i > c {
                    ri[i * n + c] = 0.0;
                    continue;
                }
                let mut s = if i == c { 1.0 } else { 0.0 };
                for k in i + 1..=c {
                    s -= r[i * n + k] * ri[k * n + c];
                }
                ri[i * n + c] = s / r[i * n + i];
            }
        }
        // H⁻¹ = R⁻¹R⁻ᵀ: (H⁻¹)_ij = Σ_{c ≥ max(i,j)} (R⁻¹)_ic (R⁻¹)_jc
        for j in 0..n {
            for i in 0..n {
                let c0 = i.max(j);
                self.hinv[i + j * n] =
                    dot_serial_tail(&ri[i * n + c0..(i + 1) * n], &ri[j * n + c0..(j + 1) * n]);
            }
        }
        true
    }

    /// Normalised rows `m_j = R⁻ᵀ a_j / ‖R⁻ᵀ a_j‖` of every constraint.
    fn build_rows(&mut self) {
        let n = self.n;
        let (me, m) = (self.m_eq, self.m);
        let ri = &self.rinv;
        for j in 0..me + m {
            // a_eq rows first, then a rows, both column-major in a_key
            let (base, stride, r) = if j < me {
                (0, me, j)
            } else {
                (me * n, m, j - me)
            };
            let row = &mut self.mrow[j * n..(j + 1) * n];
            row.iter_mut().for_each(|v| *v = 0.0);
            // (R⁻ᵀa)_k = Σ_{i<=k} (R⁻¹)_ik a_i, accumulated over the rows of
            // R⁻¹ in the order of i; the zeros of sparse rows cost nothing
            for i in 0..n {
                let ai = self.a_key[base + r + i * stride];
                if ai != 0.0 {
                    axpy(ai, &ri[i * n + i..(i + 1) * n], &mut row[i..]);
                }
            }
            let nrm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
            if nrm > 0.0 {
                let inv = 1.0 / nrm;
                row.iter_mut().for_each(|v| *v *= inv);
                self.inv_norm[j] = inv;
            } else {
                self.inv_norm[j] = 0.0;
            }
        }
        for i in 0..n {
            let src = &ri[i * n..(i + 1) * n];
            let nrm = src.iter().map(|v| v * v).sum::<f64>().sqrt();
            let inv = 1.0 / nrm;
            let lo = me + m + i;
            let up = me + m + n + i;
            for k in 0..n {
                self.mrow[lo * n + k] = -src[k] * inv;
                self.mrow[up * n + k] = src[k] * inv;
            }
            self.inv_norm[lo] = inv;
            self.inv_norm[up] = inv;
        }
        self.zero_rows = self.inv_norm[..me + m].contains(&0.0);
        // P_j = R⁻¹ m_j = H⁻¹ a_j / ‖R⁻ᵀa_j‖: d = b/‖·‖ + P f, x = −H⁻¹f − Pᵀλ;
        // R⁻¹ m_j = Σ_k m_jk (column k of R⁻¹, entries 0..=k), the columns
        // first copied out of the row-major R⁻¹ (into `r`, no longer needed)
        let nc = self.nc();
        for k in 0..n {
            for i in 0..=k {
                self.r[k * n + i] = self.rinv[i * n + k];
            }
        }
        for j in 0..nc {
            let pj = &mut self.prow[j * n..(j + 1) * n];
            pj.iter_mut().for_each(|v| *v = 0.0);
            for (k, &mjk) in self.mrow[j * n..(j + 1) * n].iter().enumerate() {
                if mjk != 0.0 {
                    axpy(mjk, &self.r[k * n..k * n + k + 1], &mut pj[..=k]);
                }
            }
            for (i, &pji) in pj.iter().enumerate() {
                self.pcol[j + i * nc] = pji;
            }
        }
        self.gram_ok.iter_mut().for_each(|v| *v = false);
    }

    fn gram_cached(&self) -> bool {
        !self.gram.is_empty()
    }

    /// Column `j` of the Gram matrix `M Mᵀ` (all constraints), computed on
    /// first use after the rows changed; entries of columns already formed
    /// are taken from them (symmetry), and those of the bound rows
    /// `m = ∓R⁻ᵀe_i/‖R⁻ᵀe_i‖` from `P_j = R⁻¹m_j`: `mᵀm_j = ∓P_ji/‖R⁻ᵀe_i‖`.
    fn gram_column(&mut self, j: usize) -> &[f64] {
        let (n, nc) = (self.n, self.nc());
        let lo = self.m_eq + self.m;
        let s = self.gs;
        if !self.gram_ok[j] {
            for i in 0..nc {
                self.gram[i + j * s] = if self.gram_ok[i] {
                    self.gram[j + i * s]
                } else if i < lo {
                    self.dot_row(i, &self.mrow[j * n..(j + 1) * n])
                } else if i < lo + n {
                    -self.inv_norm[i] * self.prow[j * n + i - lo]
                } else {
                    self.inv_norm[i] * self.prow[j * n + i - lo - n]
                };
            }
            self.gram_ok[j] = true;
        }
        &self.gram[j * s..j * s + nc]
    }

    fn dot_row(&self, j: usize, y: &[f64]) -> f64 {
        let n = self.n;
        dot_serial_tail(&self.mrow[j * n..(j + 1) * n], y)
    }

    /// Appends constraint `j` to the factor; returns the pivot.
    fn push_row(&mut self, j: usize) -> f64 {
        let n = self.n;
        let k = self.ldl.len();
        let gamma = if self.gram_cached() {
            self.gram_column(j);
            let col = &self.gram[j * self.gs..];
            for (g, &w) in self.g[..k].iter_mut().zip(&self.work[..k]) {
                *g = col[w];
            }
            col[j]
        } else {
            let mj = &self.mrow[j * n..(j + 1) * n];
            for (t, &w) in self.work[..k].iter().enumerate() {
                let mw = &self.mrow[w * n..(w + 1) * n];
                self.g[t] = mw.iter().zip(mj).map(|(a, b)| a * b).sum();
            }
            mj.iter().map(|a| a * a).sum()
        };
        let piv = self.ldl.push(&self.g[..k], gamma);
        self.work[k] = j;
        self.lam[k] = 0.0;
        piv
    }

    /// Appends constraint `j` and decides whether it is dependent on the
    /// working set. The differenced pivot `γ − ℓᵀDℓ` loses accuracy with the
    /// conditioning of the set, so when it is small (or the set already has
    /// `n` rows) the projection residual `r = m_j − M_Wᵀ q`, `G q = M_W m_j`,
    /// is formed from the rows with one refinement step and `‖r‖²` decides.
    /// When dependent, `null` holds `q` (the null vector of the new Gram
    /// matrix is `[−q; 1]`). Returns `true` when dependent.
    fn push_checked(&mut self, j: usize) -> bool {
        let n = self.n;
        let k = self.ldl.len();
        let piv = self.push_row(j);
        if piv >= AMBIGUOUS_PIVOT && k < n {
            return false;
        }
        self.null[..k].copy_from_slice(&self.g[..k]);
        self.ldl.solve_leading_mut(k, &mut self.null[..k]);
        let mut r2 = 0.0;
        for pass in 0..2 {
            self.resid[..n].copy_from_slice(&self.mrow[j * n..(j + 1) * n]);
            for t in 0..k {
                let w = self.work[t];
                let q = self.null[t];
                for (ri, mi) in self.resid[..n]
                    .iter_mut()
                    .zip(&self.mrow[w * n..(w + 1) * n])
                {
                    *ri -= q * mi;
                }
            }
            r2 = self.resid[..n].iter().map(|v| v * v).sum();
            if pass == 1 {
                break;
            }
            for t in 0..k {
                self.tmpk[t] = self.dot_row(self.work[t], &self.resid[..n]);
            }
            self.ldl.solve_leading_mut(k, &mut self.tmpk[..k]);
            for t in 0..k {
                self.null[t] += self.tmpk[t];
            }
        }
        self.last_r2 = r2;
        if r2 <= self.settings.singular_tol || k == n {
            true
        } else {
            self.ldl.set_last_pivot(r2);
            false
        }
    }

    /// The null vector `[−q; 1]` of the dependent working set into `lam_star`.
    fn null_direction(&mut self, k: usize) {
        for t in 0..k - 1 {
            self.lam_star[t] = -self.null[t];
        }
        self.lam_star[k - 1] = 1.0;
    }

    fn remove_at(&mut self, pos: usize) {
        let k = self.ldl.len();
        self.in_w[self.work[pos]] = false;
        self.ldl.remove(pos);
        for t in pos..k - 1 {
            self.work[t] = self.work[t + 1];
            self.lam[t] = self.lam[t + 1];
        }
    }

    /// Writes the Farkas certificate from the dual direction in `lam_star`
    /// (over the `k` working rows), scaled to `rhs = −1`.
    fn finish_infeasible(&mut self, k: usize) -> QpStatus {
        let nc = self.nc();
        self.cert[..nc].iter_mut().for_each(|c| *c = 0.0);
        let mut rhs = 0.0;
        for t in 0..k {
            let j = self.work[t];
            let y = self.lam_star[t] * self.inv_norm[j];
            // negative inequality components here are below the noise level
            self.cert[j] = if j < self.m_eq { y } else { y.max(0.0) };
            rhs += self.lam_star[t] * self.d[j];
        }
        // dᵀp equals the certificate's bᵀy (the R⁻ᵀf parts cancel since Aᵀy = 0)
        if rhs < 0.0 {
            let s = -1.0 / rhs;
            self.cert[..nc].iter_mut().for_each(|c| *c *= s);
        }
        self.n_active = 0;
        QpStatus::PrimalInfeasible
    }

    fn run(&mut self, p: &QpVectors<'_>, warm: WarmStart<'_>, change: RhsChange) -> QpStatus {
        let n = self.n;
        self.iterations = 0;
        self.cut_off = false;
        // a restored λ holds while the rows of its set keep their d
        let mut given = std::mem::take(&mut self.lam_given);
        // a warm start from the last optimal active set keeps its factor
        let active = &self.active[..self.n_active];
        let mut keep = self.factor_current
            && match warm {
                WarmStart::Cold => false,
                WarmStart::Previous => true,
                WarmStart::ActiveSet(ws) => ws == active,
            };
        self.factor_current = false;
        if !self.convex {
            self.n_active = 0;
            return QpStatus::NotConvex;
        }
        self.f_copy[..n].copy_from_slice(p.f);
        if change == RhsChange::BoundsOnly && self.d_rows_current {
            self.bound_slacks(p);
        } else if let Some(status) = self.scaled_slacks(p, change == RhsChange::AllKeep) {
            return status;
        }
        let mut restarts = 0;
        let mut from_active = matches!(warm, WarmStart::Previous);
        let warm_set: &[usize] = match warm {
            WarmStart::ActiveSet(s) => s,
            _ => &[],
        };
        loop {
            if keep && self.working_set_still_valid() {
                let k = self.ldl.len();
                given &= (0..k).all(|t| self.d[self.work[t]] == self.given_dw[t]);
            } else {
                given = false;
                if let Some(status) =
                    self.load_working_set(p.b_eq, if from_active { None } else { Some(warm_set) })
                {
                    return status;
                }
            }
            keep = false;
            match self.iterate(std::mem::take(&mut given), p) {
                Some(QpStatus::Optimal) => return self.verified(p),
                Some(status) => return status,
                None => {
                    // The factor drifted: an active row is violated at the
                    // accepted point, or a dependent set gave no clear
                    // certificate. Refactor from the current working set
                    // (dependent rows are skipped) and continue from λ = 0.
                    restarts += 1;
                    if restarts > MAX_REFACTOR {
                        self.n_active = 0;
                        return QpStatus::IterationLimit;
                    }
                    let k = self.ldl.len();
                    self.active[..k].copy_from_slice(&self.work[..k]);
                    self.n_active = k;
                    from_active = true;
                }
            }
        }
    }

    /// The right-hand sides of the least-distance problem,
    /// `d = b/‖R⁻ᵀa‖ + M R⁻ᵀ f = b/‖R⁻ᵀa‖ + P f`: the slacks at the
    /// unconstrained minimiser `x_u = −H⁻¹f`, scaled by the rows' norms,
    /// `d_j = (b_j − a_jᵀx_u)/‖R⁻ᵀa_j‖`. Returns a status only when a zero row
    /// is infeasible on its own.
    /// `keep`: the `P f` part of the bound rows is kept for
    /// [`RhsChange::BoundsOnly`] solves.
    fn scaled_slacks(&mut self, p: &QpVectors<'_>, keep: bool) -> Option<QpStatus> {
        let n = self.n;
        let (me, m) = (self.m_eq, self.m);
        let nc = self.nc();
        let (lo, up) = (me + m, me + m + n);
        self.d_rows_current = false;
        self.half_fhf_current = false;
        let d = &mut self.d[..nc];
        let inv = &self.inv_norm[..nc];
        let mut cols = self.pcol[..n * nc].chunks_exact(nc).zip(p.f);
        if let Some((col, &f0)) = cols.next() {
            d.iter_mut().zip(col).for_each(|(dj, pj)| *dj = f0 * pj);
        }
        for (col, &fc) in cols {
            axpy(fc, col, d);
        }
        if keep {
            self.pf_bounds[..2 * n].copy_from_slice(&d[lo..]);
        }
        // b = +∞ (an absent row) gives d = +∞
        for ((dj, ij), bj) in d[..me].iter_mut().zip(&inv[..me]).zip(p.b_eq) {
            *dj += bj * ij;
        }
        for ((dj, ij), bj) in d[me..lo].iter_mut().zip(&inv[me..lo]).zip(p.b) {
            *dj += bj * ij;
        }
        match p.lb {
            Some(lb) => {
                for ((dj, ij), l) in d[lo..up].iter_mut().zip(&inv[lo..up]).zip(lb) {
                    *dj -= l * ij;
                }
            }
            None => d[lo..up].iter_mut().for_each(|v| *v = f64::INFINITY),
        }
        match p.ub {
            Some(ub) => {
                for ((dj, ij), u) in d[up..].iter_mut().zip(&inv[up..]).zip(ub) {
                    *dj += u * ij;
                }
            }
            None => d[up..].iter_mut().for_each(|v| *v = f64::INFINITY),
        }
        if self.zero_rows {
            for j in 0..lo {
                if self.inv_norm[j] != 0.0 {
                    continue;
                }
                // zero row: 0 <= rhs (or 0 = rhs) holds or is infeasible alone
                let rhs = if j < me { p.b_eq[j] } else { p.b[j - me] };
                let bad = if j < me {
                    rhs.abs() > self.settings.primal_tol
                } else {
                    rhs < -self.settings.primal_tol
                };
                if bad {
                    self.cert[..nc].iter_mut().for_each(|c| *c = 0.0);
                    self.cert[j] = -1.0 / rhs;
                    self.n_active = 0;
                    return Some(QpStatus::PrimalInfeasible);
                }
                self.d[j] = f64::INFINITY;
            }
        }
        self.d_rows_current = keep;
        None
    }

    /// The bound rows of `d` (`lo..` of [`QpSolver::scaled_slacks`]) from
    /// their stored `P f` part and the bounds of `p`, for a solve that
    /// changes only bounds.
    // out of line: only branch-and-bound takes this path
    #[inline(never)]
    fn bound_slacks(&mut self, p: &QpVectors<'_>) {
        let n = self.n;
        let lo = self.m_eq + self.m;
        let (dl, du) = self.d[lo..lo + 2 * n].split_at_mut(n);
        let (pl, pu) = self.pf_bounds[..2 * n].split_at(n);
        let inv = &self.inv_norm[lo..lo + n];
        match p.lb {
            Some(lb) => {
                let lb = &lb[..n];
                for i in 0..n {
                    dl[i] = pl[i] - lb[i] * inv[i];
                }
            }
            None => dl.iter_mut().for_each(|v| *v = f64::INFINITY),
        }
        // the lower and upper rows of a variable have the same norm
        match p.ub {
            Some(ub) => {
                let ub = &ub[..n];
                for i in 0..n {
                    du[i] = pu[i] + ub[i] * inv[i];
                }
            }
            None => du.iter_mut().for_each(|v| *v = f64::INFINITY),
        }
    }

    /// Whether the kept working set (the last optimal one, factored) fits the
    /// new right-hand sides: no row of it became absent (`d = +∞`), and every
    /// present equality is in it (a dependent equality left out earlier may
    /// now be inconsistent, which only a reload detects).
    fn working_set_still_valid(&self) -> bool {
        let k = self.ldl.len();
        self.work[..k].iter().all(|&w| self.d[w] != f64::INFINITY)
            && (0..self.m_eq).all(|j| self.in_w[j] || self.d[j] == f64::INFINITY)
    }

    /// Clears the working set and loads the equalities (right-hand sides
    /// `b_eq`), then the warm-start rows (`None`: the previous active set).
    /// Returns a status only when the equalities alone are infeasible.
    ///
    /// An equality dependent on those before it is redundant or
    /// inconsistent: with the null vector `p` of the normalised rows, `y_j =
    /// p_j/‖R⁻ᵀa_j‖` combines the original rows to zero, and `b_eqᵀy` is
    /// the new row's inconsistency in units of `y_new = 1/‖R⁻ᵀa_new‖`. It
    /// is judged on `b_eq` itself, not on `d = b/‖·‖ + P f`, whose entries
    /// carry the unconstrained minimiser `|H⁻¹f|` that cancels in `dᵀp`
    /// (issue 17: `x = −1/32` and `−10¹²x = 0` with `f = −10¹²` passed as
    /// consistent, `dᵀp` lost in the rounding of `d ≈ 1.5e12`): the row is
    /// dropped when `|b_eqᵀy| <= primal_tol · (|y_new| + Σ_j |y_j b_j|)`,
    /// else its inconsistency is proved.
    fn load_working_set(&mut self, b_eq: &[f64], warm: Option<&[usize]>) -> Option<QpStatus> {
        let me = self.m_eq;
        let nc = self.nc();
        let st = self.settings;
        self.in_w[..nc].iter_mut().for_each(|b| *b = false);
        self.ldl.clear();
        // equalities first: they never leave the working set
        for j in 0..me {
            if self.d[j] == f64::INFINITY {
                continue;
            }
            if self.push_checked(j) {
                let k = self.ldl.len();
                self.null_direction(k);
                let (mut by, mut scale) = (0.0, self.inv_norm[j]);
                for t in 0..k {
                    let w = self.work[t];
                    let term = self.lam_star[t] * self.inv_norm[w] * b_eq[w];
                    by += term;
                    scale += term.abs();
                }
                if by.abs() <= st.primal_tol * scale {
                    self.ldl.pop();
                    continue;
                }
                if by > 0.0 {
                    self.lam_star[..k].iter_mut().for_each(|v| *v = -*v);
                }
                return Some(self.finish_infeasible(k));
            }
            self.in_w[j] = true;
        }
        let count = warm.map_or(self.n_active, |w| w.len());
        for t in 0..count {
            // Not `map_or`: its default would index `active` even for a
            // warm-start slice longer than it.
            let j = match warm {
                Some(w) => w[t],
                None => self.active[t],
            };
            if j < me || self.in_w[j] || self.d[j] == f64::INFINITY || self.ldl.len() >= self.n {
                continue;
            }
            if self.push_checked(j) {
                self.ldl.pop();
            } else {
                self.in_w[j] = true;
            }
        }
        None
    }

    /// The active-set iterations from `λ = 0` on the loaded working set, or,
    /// when `given`, from the `λ` in `lam` (the stationary multipliers of
    /// the loaded set for the current `d`). `None` when the accepted point
    /// violates an active row or an infeasibility direction is not clear of
    /// rounding (refactor).
    fn iterate(&mut self, mut given: bool, p: &QpVectors<'_>) -> Option<QpStatus> {
        let me = self.m_eq;
        let nc = self.nc();
        let st = self.settings;
        let k0 = self.ldl.len();
        if !given {
            self.lam[..k0].iter_mut().for_each(|l| *l = 0.0);
        }
        let mut singular = false;
        loop {
            if self.iterations >= st.max_iter {
                self.n_active = 0;
                return Some(QpStatus::IterationLimit);
            }
            if self.iterations > 0
                && self.iterations % DEADLINE_STRIDE == 0
                && self.deadline.is_some_and(|d| Instant::now() >= d)
            {
                self.n_active = 0;
                return Some(QpStatus::TimeLimit);
            }
            self.iterations += 1;
            let k = self.ldl.len();
            if singular {
                self.null_direction(k);
                let pmax = self.lam_star[..k]
                    .iter()
                    .fold(0.0f64, |s, v| s.max(v.abs()));
                let noise = st.null_tol * pmax;
                let mut block = usize::MAX;
                let mut tmin = f64::INFINITY;
                for t in 0..k - 1 {
                    let pt = self.lam_star[t];
                    if self.work[t] >= me && pt < -noise {
                        let tt = -self.lam[t] / pt;
                        if tt < tmin {
                            tmin = tt;
                            block = t;
                        }
                    }
                }
                if block == usize::MAX {
                    // dᵀp is the violation the certificate proves; trust it
                    // only when it is clear of the rounding in its own terms
                    let (mut dp, mut scale) = (0.0, 0.0);
                    for t in 0..k {
                        let term = self.lam_star[t] * self.d[self.work[t]];
                        dp += term;
                        scale += term.abs();
                    }
                    // and only when the rows really cancel: ‖Σ p_i m_i‖ = ‖r‖
                    let p1: f64 = self.lam_star[..k].iter().map(|v| v.abs()).sum();
                    if dp < -st.null_tol * scale && self.last_r2.sqrt() <= st.null_tol * p1 {
                        return Some(self.finish_infeasible(k));
                    }
                    // `singular_tol` bounds the squared distance ‖r‖² of the
                    // new row from the span, the certificate the distance ‖r‖
                    // itself at `null_tol · ‖p‖₁`: a row between the two
                    // (fewer than n rows, so not dependent by dimension) is
                    // nearly but not really dependent. Refactoring finds the
                    // same row again (seed 18161112328527609253 of
                    // miqp_enumeration: ‖r‖ = 4.0e-6 against 4.2e-9, three
                    // restarts, IterationLimit on a problem Clarabel proves
                    // infeasible), so take it as independent with its
                    // measured pivot ‖r‖², as `push_checked` does above
                    // `singular_tol`, and go on with the ordinary dual step.
                    if k <= self.n && self.last_r2 > 0.0 {
                        self.ldl.set_last_pivot(self.last_r2);
                        singular = false;
                        continue;
                    }
                    return None;
                }
                for t in 0..k {
                    self.lam[t] += tmin * self.lam_star[t];
                }
                self.lam[block] = 0.0;
                self.remove_at(block);
                singular = false;
                continue;
            }
            // a given λ is already λ* of the loaded set
            if !std::mem::take(&mut given) {
                for t in 0..k {
                    self.lam_star[t] = -self.d[self.work[t]];
                }
                self.ldl.solve_mut(&mut self.lam_star[..k]);
                if k >= 2 && self.ldl.min_pivot() < REFINE_BELOW {
                    self.refine_multipliers(k);
                }
                let mut block = usize::MAX;
                let mut tmin = f64::INFINITY;
                for t in 0..k {
                    let ls = self.lam_star[t];
                    if self.work[t] >= me && ls < -st.dual_tol {
                        let l = self.lam[t];
                        let tt = l / (l - ls);
                        if tt < tmin {
                            tmin = tt;
                            block = t;
                        }
                    }
                }
                if block != usize::MAX {
                    for t in 0..k {
                        self.lam[t] += tmin * (self.lam_star[t] - self.lam[t]);
                    }
                    self.remove_at(block);
                    continue;
                }
                // λ ← λ* (the old λ is not needed again; λ* is rewritten next)
                std::mem::swap(&mut self.lam, &mut self.lam_star);
            }
            if self.cutoff < f64::INFINITY && self.reaches_cutoff(k) {
                self.cut_off = true;
                self.n_active = 0;
                return Some(QpStatus::IterationLimit);
            }
            self.slacks(k);
            // at λ = 0 (the cold start) the slacks are d itself
            let slack = if k == 0 {
                &self.d[..nc]
            } else {
                &self.slack[..nc]
            };
            let mut jmin = usize::MAX;
            let mut smin = -st.primal_tol;
            for (j, &s) in slack.iter().enumerate().skip(me) {
                // working rows and absent rows (+∞) never qualify
                if s < smin && !self.in_w[j] {
                    smin = s;
                    jmin = j;
                }
            }
            if jmin == usize::MAX {
                if self.factor_drifted(k) {
                    return None;
                }
                self.finish_optimal(k);
                // the metric of `d` meets a row only to `primal_tol ·
                // ‖R⁻ᵀa‖` in its own units: one violated beyond the
                // a-posteriori tolerance there enters the working set
                match self.violated_row(p) {
                    None => return Some(QpStatus::Optimal),
                    Some(j) => {
                        self.factor_current = false;
                        self.n_active = 0;
                        jmin = j;
                    }
                }
            }
            singular = self.push_checked(jmin);
            self.in_w[jmin] = true;
        }
    }

    /// Whether the optimum is proven to be at least the cutoff, from the
    /// multipliers `λ` of the working set by weak duality: `J* >= q(λ) −
    /// ½fᵀH⁻¹f` with the dual function `q(λ) = −½‖M_Wᵀλ‖² − d_Wᵀλ` of the
    /// least-distance problem, valid for every `λ >= 0` (the inequality
    /// entries are clipped at 0, so it does not rely on the accuracy of `λ`),
    /// less a margin for the rounding of the difference. At the optimum it is
    /// the optimal value; the dual method raises it monotonically. The
    /// `O(k·n)` bound is formed only when its stationary value `−½d_Wᵀλ`
    /// (`G λ = −d_W`, `O(k)`) comes near the cutoff.
    // out of line: only branch-and-bound takes this path
    #[inline(never)]
    fn reaches_cutoff(&mut self, k: usize) -> bool {
        let (n, me) = (self.n, self.m_eq);
        if !self.half_fhf_current {
            let f = &self.f_copy[..n];
            let mut s = 0.0;
            for (col, &fj) in self.hinv[..n * n].chunks_exact(n).zip(f) {
                s += fj * dot_serial_tail(col, f);
            }
            self.half_fhf = 0.5 * s;
            self.half_fhf_current = true;
        }
        let (c, cut) = (self.half_fhf, self.cutoff);
        let dl: f64 = (0..k).map(|t| self.lam[t] * self.d[self.work[t]]).sum();
        let stationary = -0.5 * dl - c;
        if stationary < cut - 1e-6 * (stationary.abs() + c.abs() + cut.abs()) {
            return false;
        }
        let z = &mut self.z[..n];
        z.iter_mut().for_each(|v| *v = 0.0);
        let mut dl = 0.0;
        for (&w, &l) in self.work[..k].iter().zip(&self.lam[..k]) {
            let l = if w < me { l } else { l.max(0.0) };
            axpy(l, &self.mrow[w * n..(w + 1) * n], z);
            dl += l * self.d[w];
        }
        let q = -0.5 * dot_serial_tail(z, z) - dl;
        q - c - 1e-12 * (q.abs() + c.abs()) >= cut
    }

    /// The slacks `s = d − M z` of every constraint at the primal point
    /// `z = −M_Wᵀλ` (4.80) of the working set: from the cached Gram columns
    /// of the working rows, `s = d + Σ_t λ_t M m_{w_t}` (`O(nc·k)`, no `z`),
    /// else from the rows (`O(nc·n)`).
    fn slacks(&mut self, k: usize) {
        let nc = self.nc();
        if k == 0 {
            return;
        }
        if self.gram_cached() {
            let s = self.gs;
            let slack = &mut self.slack[..nc];
            let (w0, l0) = (self.work[0], self.lam[0]);
            axpy_to(l0, &self.gram[w0 * s..w0 * s + nc], &self.d[..nc], slack);
            for (&w, &l) in self.work[1..k].iter().zip(&self.lam[1..k]) {
                axpy(l, &self.gram[w * s..w * s + nc], slack);
            }
        } else {
            let n = self.n;
            self.primal_z(k);
            for j in 0..nc {
                self.slack[j] = self.d[j] - self.dot_row(j, &self.z[..n]);
            }
        }
    }

    /// Whether the slack of some working row exceeds `primal_tol` beyond
    /// the rounding of the multipliers it comes from (the factor no longer
    /// describes the working set: refactor). The working rows hold only as
    /// well as the factor: their slacks `s_W = d_W + G_W λ` are the residual
    /// of the dual stationarity (4.79), `G_W λ = −d_W`. For rows of unit
    /// norm (`|G_ij| <= 1`) a backward-stable `L D Lᵀ` solve leaves that
    /// residual at up to `γ_{3k+1} ‖λ‖₁` (Higham, *Accuracy and Stability
    /// of Numerical Algorithms*, Thm 10.4, with `|L||D||Lᵀ| = |Rᵀ||R| <= 1`
    /// entrywise by Cauchy–Schwarz), the Gram entries (dot products of
    /// length `n`) differ between the factor's and the slacks' evaluation by
    /// `γ_n`, and forming `s_w` rounds by `γ_{k+1} (|d_w| + ‖λ‖₁)`: a slack
    /// below `primal_tol + (n + 4k + 2) ε (|d_w| + ‖λ‖₁)` is zero to
    /// working accuracy. With a fixed `primal_tol` alone, multipliers of
    /// ~1e7 (the five rate bounds of a GPC with poles near 1, hp 25, hc 5,
    /// all binding against a soft output limit) left slacks of 1.8e-9 at
    /// 0.4 ε (|d_w| + Σ|λ_t G_wt|), which every refactorisation reproduced:
    /// an IterationLimit on a problem with a clear solution.
    fn factor_drifted(&self, k: usize) -> bool {
        let lam_1: f64 = self.lam[..k].iter().map(|v| v.abs()).sum();
        let units = (self.n + 4 * k + 2) as f64 * f64::EPSILON;
        self.work[..k].iter().any(|&w| {
            self.slack[w].abs() > self.settings.primal_tol + units * (self.d[w].abs() + lam_1)
        })
    }

    /// `z = −M_Wᵀλ` (4.80).
    fn primal_z(&mut self, k: usize) {
        let n = self.n;
        let z = &mut self.z[..n];
        z.iter_mut().for_each(|v| *v = 0.0);
        for (&w, &l) in self.work[..k].iter().zip(&self.lam[..k]) {
            axpy(-l, &self.mrow[w * n..(w + 1) * n], z);
        }
    }

    /// One step of iterative refinement of `λ* = −G⁻¹ d_W`, with the residual
    /// formed from the rows themselves (`G λ = M_W (M_Wᵀ λ)`), since the Gram
    /// matrix squares the conditioning of the working rows.
    fn refine_multipliers(&mut self, k: usize) {
        let n = self.n;
        self.x[..n].iter_mut().for_each(|v| *v = 0.0);
        for t in 0..k {
            let w = self.work[t];
            let l = self.lam_star[t];
            for (ui, mi) in self.x[..n].iter_mut().zip(&self.mrow[w * n..(w + 1) * n]) {
                *ui += l * mi;
            }
        }
        for t in 0..k {
            let w = self.work[t];
            self.g[t] = -self.d[w] - self.dot_row(w, &self.x[..n]);
        }
        self.ldl.solve_mut(&mut self.g[..k]);
        for t in 0..k {
            self.lam_star[t] += self.g[t];
        }
    }

    /// `x = R⁻¹(z − R⁻ᵀf) = −H⁻¹f − Σ_t λ_t P_{w_t}` (4.80 mapped back) and
    /// the multipliers in [`ConstraintIndex`] numbering.
    fn finish_optimal(&mut self, k: usize) {
        let n = self.n;
        let nc = self.nc();
        let x = &mut self.x[..n];
        x.iter_mut().for_each(|v| *v = 0.0);
        for (col, &fc) in self.hinv[..n * n].chunks_exact(n).zip(&self.f_copy[..n]) {
            axpy(-fc, col, x);
        }
        for (&w, &l) in self.work[..k].iter().zip(&self.lam[..k]) {
            axpy(-l, &self.prow[w * n..(w + 1) * n], x);
        }
        self.mult[..nc].iter_mut().for_each(|v| *v = 0.0);
        for t in 0..k {
            let j = self.work[t];
            self.mult[j] = self.lam[t] * self.inv_norm[j];
            self.active[t] = j;
        }
        self.n_active = k;
        self.factor_current = true;
    }
}

impl QpSolver {
    /// The a-posteriori check of a point the iteration accepted: Optimal
    /// only when `x` and the objective are finite and `x` meets every
    /// equality, row and bound of the original data to [`ACCEPT_TOL`] of
    /// its scale ([`QpSolver::feasible`]). The iteration judges feasibility
    /// in the least-distance metric, where a row is met to `primal_tol ·
    /// ‖R⁻ᵀa‖` in its own units and `x = −H⁻¹f − Pᵀλ` cancels terms as
    /// large as `|H⁻¹f|` and `‖λ‖₁ max|P|`; when that loses a working row
    /// beyond the iteration's tolerance ([`QpSolver::working_rows_met`]) or
    /// any row beyond the check's, one refinement step on the active rows
    /// ([`QpSolver::refine_primal`]) recovers it, else the status is
    /// [`QpStatus::NumericalFailure`], never a wrong Optimal. (A GPC with
    /// multipliers of ~1e7 had `x` on a rate bound off by 1.2e-9, met to
    /// 1e-16 after the step: tests/explore_regressions.rs.)
    fn verified(&mut self, p: &QpVectors<'_>) -> QpStatus {
        let refined = !self.working_rows_met(p);
        if refined {
            self.refine_primal(p);
        }
        if self.feasible(p) {
            return QpStatus::Optimal;
        }
        if !refined {
            self.refine_primal(p);
            if self.feasible(p) {
                return QpStatus::Optimal;
            }
        }
        self.n_active = 0;
        self.factor_current = false;
        QpStatus::NumericalFailure
    }

    /// Whether `x` meets every working row to the iteration's own
    /// tolerance, `|b_w − a_wᵀx| <= primal_tol · ‖R⁻ᵀa_w‖` (`primal_tol` in
    /// the least-distance metric, mapped to the row's units).
    fn working_rows_met(&self, p: &QpVectors<'_>) -> bool {
        let x = &self.x[..self.n];
        self.work[..self.ldl.len()]
            .iter()
            .all(|&w| self.residual(p, w, x).0.abs() * self.inv_norm[w] <= self.settings.primal_tol)
    }

    /// `a_jᵀx` and `Σ_i |a_ji x_i|` of general or equality row `j` (in
    /// [`ConstraintIndex`] numbering) from the rows as given.
    fn row_activity(&self, j: usize, x: &[f64]) -> (f64, f64) {
        let (n, me, m) = (self.n, self.m_eq, self.m);
        let (base, stride, r) = if j < me {
            (0, me, j)
        } else {
            (me * n, m, j - me)
        };
        (0..n).fold((0.0, 0.0), |(s, a), i| {
            let t = self.a_key[base + r + i * stride] * x[i];
            (s + t, a + t.abs())
        })
    }

    /// `b_j − a_jᵀx` of constraint `j` (any kind, [`ConstraintIndex`]
    /// numbering; a lower bound is the row `−x_i <= −lb_i`) at `x`, with its right-hand side (`+∞`: absent) and `Σ_i |a_ji x_i|`.
    fn residual(&self, p: &QpVectors<'_>, j: usize, x: &[f64]) -> (f64, f64, f64) {
        let (n, me, lo) = (self.n, self.m_eq, self.m_eq + self.m);
        let (rhs, act, mag) = if j < lo {
            let rhs = if j < me { p.b_eq[j] } else { p.b[j - me] };
            let (act, mag) = self.row_activity(j, x);
            (rhs, act, mag)
        } else if j < lo + n {
            let i = j - lo;
            (-p.lb.map_or(f64::NEG_INFINITY, |l| l[i]), -x[i], x[i].abs())
        } else {
            let i = j - lo - n;
            (p.ub.map_or(f64::INFINITY, |u| u[i]), x[i], x[i].abs())
        };
        // an absent constraint's residual is +∞ (never ∞ − ∞)
        let resid = if rhs == f64::INFINITY { rhs } else { rhs - act };
        (resid, rhs, mag)
    }

    /// Whether `x` (finite, with a finite objective) meets each constraint
    /// `j` of the matrices held and the vectors `p` to `ACCEPT_TOL · (1 +
    /// |b_j| + Σ_i |a_ji x_i|)`, and also with equality the constraints in
    /// `tight`; a NaN or an overflowing scale fails. The a-posteriori check of the
    /// dense QP, and of branch-and-bound's points once their binaries are
    /// written exactly.
    pub(crate) fn meets(&self, p: &QpVectors<'_>, x: &[f64], tight: &[usize]) -> bool {
        let (n, me) = (self.n, self.m_eq);
        if !x[..n].iter().all(|v| v.is_finite()) {
            return false;
        }
        for j in 0..self.nc() {
            let (resid, rhs, mag) = self.residual(p, j, x);
            if rhs == f64::INFINITY {
                continue;
            }
            let excess = if j < me || tight.contains(&j) {
                resid.abs()
            } else {
                -resid
            };
            let tol = ACCEPT_TOL * (1.0 + rhs.abs() + mag);
            if excess.is_nan() || !tol.is_finite() || excess > tol {
                return false;
            }
        }
        let h = QpProblem::new(&self.h_key[..n * n], &self.f_copy[..n]);
        h.objective(&x[..n]).is_finite()
    }

    /// The inequality or bound outside the working set that `x` violates
    /// most, relative to its a-posteriori tolerance (that of
    /// [`QpSolver::meets`]), when one exceeds it (equalities are all in the
    /// working set or dropped as redundant; zero rows were decided alone).
    /// A backlash MIQP of chapter 5, `‖R⁻ᵀa‖ ≈ 2500`, had rows met to 2.2e-6
    /// where the check asks 1.9e-6.
    fn violated_row(&self, p: &QpVectors<'_>) -> Option<usize> {
        let (n, lo) = (self.n, self.m_eq + self.m);
        let mut worst = (1.0, None);
        for j in self.m_eq..self.nc() {
            if self.in_w[j] || (j < lo && self.inv_norm[j] == 0.0) {
                continue;
            }
            let (resid, rhs, mag) = self.residual(p, j, &self.x[..n]);
            if rhs == f64::INFINITY {
                continue;
            }
            let ratio = -resid / (ACCEPT_TOL * (1.0 + rhs.abs() + mag));
            if ratio > worst.0 {
                worst = (ratio, Some(j));
            }
        }
        worst.1
    }

    /// [`QpSolver::meets`] at the solver's `x` with the working rows tight:
    /// complementarity, where cancellation in `x` shows first (issue 17:
    /// `x = 0` inside the box `[−1, 1]` where the lower bound was active).
    fn feasible(&self, p: &QpVectors<'_>) -> bool {
        self.meets(p, &self.x[..self.n], &self.work[..self.ldl.len()])
    }

    /// One step of iterative refinement of `x` on the `k` working rows:
    /// with the normalised residuals `r_t = (b_w − a_wᵀx)/‖R⁻ᵀa_w‖`, `G μ =
    /// r` (the working set's factor) and `x ← x + Σ_t μ_t P_{w_t}`, which
    /// puts `A_W x = b_W` back to rounding, since `a_wᵀP_t/‖R⁻ᵀa_w‖ = G_wt`;
    /// `H x + f` moves by `Σ μ_t a_t/‖R⁻ᵀa_t‖`, so the reported multipliers
    /// become `λ − μ` (the dual iterate `λ`, kept for warm starts, does not
    /// change).
    fn refine_primal(&mut self, p: &QpVectors<'_>) {
        let n = self.n;
        let k = self.ldl.len();
        for t in 0..k {
            let w = self.work[t];
            self.g[t] = self.residual(p, w, &self.x[..n]).0 * self.inv_norm[w];
        }
        self.ldl.solve_mut(&mut self.g[..k]);
        for t in 0..k {
            let w = self.work[t];
            let mu = self.g[t];
            axpy(mu, &self.prow[w * n..(w + 1) * n], &mut self.x[..n]);
            self.mult[w] -= mu * self.inv_norm[w];
        }
    }
}

/// `Err` when a warm-start index is outside `0..total`.
fn check_warm_start(warm: WarmStart<'_>, total: usize) -> Result<(), QpError> {
    if let WarmStart::ActiveSet(ws) = warm {
        if let Some(&index) = ws.iter().find(|&&j| j >= total) {
            return Err(QpError::WarmStartIndex { index, total });
        }
    }
    Ok(())
}

/// Bitwise equality (the cache key: `−0.0 ≠ 0.0` here, which only costs a
/// refactorisation), without early exit so that it vectorises.
fn bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .fold(0u64, |acc, (x, y)| acc | (x.to_bits() ^ y.to_bits()))
            == 0
}

/// Cholesky factor `H = RᵀR` of the column-major `n×n` `h` into `r`
/// (row-major upper, stride `n`); `false` when a pivot falls below
/// `pd_tol · max_i H_ii`, i.e. `H` is not positive definite beyond the tolerance.
pub(crate) fn cholesky_upper_to(h: &[f64], n: usize, pd_tol: f64, r: &mut [f64]) -> bool {
    let dmax = (0..n).fold(0.0f64, |s, i| s.max(h[i + i * n]));
    if dmax.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return false;
    }
    // Row-major upper R is, in memory, the column-major lower factor of Hᵀ:
    // H's upper triangle (h[j + i n], i ≥ j) goes into that layout and the
    // shared kernel factors it, the same sums in the same order.
    for j in 0..n {
        for i in j..n {
            r[j * n + i] = h[j + i * n];
        }
    }
    let tol = pd_tol * dmax;
    // Refuses exactly the pivots `s <= tol` (a NaN one passes, as it always
    // has; a validated H is finite).
    cholesky_in_place(r, n, |d| d > tol || d.is_nan())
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
