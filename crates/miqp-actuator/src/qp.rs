//! The dense convex QP: problem view, statuses, errors and the backend trait
//! shared by the dual active-set solver and Clarabel (the solver's settings
//! are beside them in `settings.rs`).
//!
//! ```text
//! minimise    ½ xᵀ H x + fᵀ x
//! subject to  A_eq x  = b_eq          (equalities, optional)
//!             A x    <= b             (general rows)
//!             lb <= x <= ub           (simple bounds, optional, ±∞ allowed)
//! ```
//!
//! This is the seed's (4.67)–(4.80) with `S = H`, `M = A`, `γ = b`; the
//! Kuhn–Tucker conditions (4.74) in the sign convention used throughout this
//! crate read
//!
//! ```text
//! H x + f + A_eqᵀ λ_eq + Aᵀ λ + μ_ub − μ_lb = 0,   λ, μ_lb, μ_ub >= 0,
//! λ_i (A x − b)_i = 0,  μ_ub,i (x − ub)_i = 0,  μ_lb,i (lb − x)_i = 0.
//! ```

use std::fmt;

/// Numbering of the constraints in multipliers, certificates, active sets and
/// warm starts: equalities first, then the general rows, then the lower and
/// the upper bounds.
///
/// For a problem with `m_eq` equalities, `m` general rows and `n` variables:
/// `0 .. m_eq` are the equalities, `m_eq .. m_eq+m` the rows of `A x <= b`,
/// `m_eq+m+i` the lower bound `lb_i <= x_i` (written `−x_i <= −lb_i`) and
/// `m_eq+m+n+i` the upper bound `x_i <= ub_i`.
///
/// ```
/// use miqp_actuator::ConstraintIndex;
/// let ix = ConstraintIndex { n: 2, m: 3, m_eq: 1 };
/// assert_eq!(ix.row(0), 1);
/// assert_eq!(ix.lower(1), 5);
/// assert_eq!(ix.upper(0), 6);
/// assert_eq!(ix.total(), 8);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConstraintIndex {
    /// Number of variables.
    pub n: usize,
    /// Number of general inequality rows.
    pub m: usize,
    /// Number of equality rows.
    pub m_eq: usize,
}

impl ConstraintIndex {
    /// Index of equality `i`.
    pub fn equality(&self, i: usize) -> usize {
        i
    }
    /// Index of general row `i` of `A x <= b`.
    pub fn row(&self, i: usize) -> usize {
        self.m_eq + i
    }
    /// Index of the lower bound of `x_i`.
    pub fn lower(&self, i: usize) -> usize {
        self.m_eq + self.m + i
    }
    /// Index of the upper bound of `x_i`.
    pub fn upper(&self, i: usize) -> usize {
        self.m_eq + self.m + self.n + i
    }
    /// Number of constraints in this numbering, `m_eq + m + 2n`.
    pub fn total(&self) -> usize {
        self.m_eq + self.m + 2 * self.n
    }
}

/// A borrowed view of one QP. Matrices are column-major (`h[i + j*n]` is
/// `H_ij`; `a[i + j*m]` is `A_ij`), which is what nalgebra's `as_slice` gives.
///
/// `H` must be symmetric (checked to a relative tolerance); bounds may be
/// `±INFINITY` where absent; `b` entries may be `+INFINITY` (row inactive).
///
/// ```
/// use miqp_actuator::QpProblem;
/// let h = [2.0, 0.0, 0.0, 2.0];
/// let f = [-2.0, -5.0];
/// let a = [1.0, 1.0]; // one row: x0 + x1 <= 1 (column-major 1x2)
/// let b = [1.0];
/// let lb = [0.0, 0.0];
/// let ub = [f64::INFINITY, f64::INFINITY];
/// let p = QpProblem::new(&h, &f).with_inequalities(&a, &b).with_bounds(&lb, &ub);
/// assert_eq!(p.n(), 2);
/// assert_eq!(p.m(), 1);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct QpProblem<'a> {
    /// Hessian, `n×n` column-major.
    pub h: &'a [f64],
    /// Linear term, length `n`.
    pub f: &'a [f64],
    /// General inequality rows, `m×n` column-major (`m = b.len()`).
    pub a: &'a [f64],
    /// Right-hand side of `A x <= b`.
    pub b: &'a [f64],
    /// Equality rows, `m_eq×n` column-major (`m_eq = b_eq.len()`).
    pub a_eq: &'a [f64],
    /// Right-hand side of `A_eq x = b_eq`.
    pub b_eq: &'a [f64],
    /// Lower bounds (length `n`), or `None` for none.
    pub lb: Option<&'a [f64]>,
    /// Upper bounds (length `n`), or `None` for none.
    pub ub: Option<&'a [f64]>,
}

impl<'a> QpProblem<'a> {
    /// An unconstrained problem `min ½xᵀHx + fᵀx`; `n = f.len()`.
    pub fn new(h: &'a [f64], f: &'a [f64]) -> Self {
        Self {
            h,
            f,
            a: &[],
            b: &[],
            a_eq: &[],
            b_eq: &[],
            lb: None,
            ub: None,
        }
    }
    /// Adds the general rows `A x <= b` (`A` is `b.len()×n`, column-major).
    pub fn with_inequalities(mut self, a: &'a [f64], b: &'a [f64]) -> Self {
        self.a = a;
        self.b = b;
        self
    }
    /// Adds the equalities `A_eq x = b_eq` (column-major).
    pub fn with_equalities(mut self, a_eq: &'a [f64], b_eq: &'a [f64]) -> Self {
        self.a_eq = a_eq;
        self.b_eq = b_eq;
        self
    }
    /// Adds the bounds `lb <= x <= ub`.
    pub fn with_bounds(mut self, lb: &'a [f64], ub: &'a [f64]) -> Self {
        self.lb = Some(lb);
        self.ub = Some(ub);
        self
    }
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.f.len()
    }
    /// Number of general inequality rows.
    pub fn m(&self) -> usize {
        self.b.len()
    }
    /// Number of equality rows.
    pub fn m_eq(&self) -> usize {
        self.b_eq.len()
    }
    /// The constraint numbering of this problem.
    pub fn index(&self) -> ConstraintIndex {
        ConstraintIndex {
            n: self.n(),
            m: self.m(),
            m_eq: self.m_eq(),
        }
    }

    /// Objective `½xᵀHx + fᵀx` at `x` (length `n`).
    pub fn objective(&self, x: &[f64]) -> f64 {
        let n = self.n();
        let cols = self.h[..n * n].chunks_exact(n);
        cols.zip(x).zip(self.f).fold(0.0, |q, ((hj, xj), fj)| {
            q + xj * (0.5 * dense_kernels::dot_serial_tail(hj, &x[..n]) + fj)
        })
    }

    /// Largest constraint violation at `x` (0 when feasible): max over
    /// `|A_eq x − b_eq|`, `(A x − b)₊`, `(lb − x)₊`, `(x − ub)₊`.
    pub fn max_violation(&self, x: &[f64]) -> f64 {
        let n = self.n();
        let mut worst = 0.0f64;
        let row = |a: &[f64], m: usize, r: usize| -> f64 {
            (0..n).map(|j| a[r + j * m] * x[j]).sum::<f64>()
        };
        for r in 0..self.m_eq() {
            worst = worst.max((row(self.a_eq, self.m_eq(), r) - self.b_eq[r]).abs());
        }
        for r in 0..self.m() {
            worst = worst.max(row(self.a, self.m(), r) - self.b[r]);
        }
        for i in 0..n {
            if let Some(lb) = self.lb {
                worst = worst.max(lb[i] - x[i]);
            }
            if let Some(ub) = self.ub {
                worst = worst.max(x[i] - ub[i]);
            }
        }
        worst
    }

    /// The vectors of this problem (everything but `H` and the rows).
    pub fn vectors(&self) -> QpVectors<'a> {
        QpVectors {
            f: self.f,
            b: self.b,
            b_eq: self.b_eq,
            lb: self.lb,
            ub: self.ub,
        }
    }

    /// Checks dimensions and finiteness of everything but `H` and the
    /// constraint matrices (which solvers check once per change).
    pub(crate) fn validate_vectors(&self) -> Result<(), QpError> {
        let n = self.n();
        if n == 0 {
            return Err(QpError::Empty);
        }
        dim("h", n * n, self.h.len())?;
        dim("a", self.m() * n, self.a.len())?;
        dim("a_eq", self.m_eq() * n, self.a_eq.len())?;
        self.vectors().validate()
    }

    /// Checks `H` for finiteness and symmetry (relative tolerance `tol`).
    pub(crate) fn validate_hessian(&self, tol: f64) -> Result<(), QpError> {
        if !self.h.iter().all(|v| v.is_finite()) {
            return Err(QpError::NonFinite { what: "h" });
        }
        let n = self.n();
        let scale = self.h.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for j in 0..n {
            for i in 0..j {
                if (self.h[i + j * n] - self.h[j + i * n]).abs() > tol * scale {
                    return Err(QpError::NotSymmetric { row: i, col: j });
                }
            }
        }
        Ok(())
    }

    /// Checks `H` (finite) against the dense QP's data domain
    /// ([`DATA_MAX`]): entries within `±DATA_MAX`, and the largest diagonal
    /// entry at most 0 (then `NotConvex`) or at least `1/DATA_MAX`.
    pub(crate) fn validate_hessian_range(&self) -> Result<(), QpError> {
        let n = self.n();
        let dmax = (0..n).fold(0.0f64, |s, i| s.max(self.h[i + i * n]));
        if !within_domain(self.h) || (dmax > 0.0 && dmax < 1.0 / DATA_MAX) {
            return Err(QpError::OutOfRange { what: "h" });
        }
        Ok(())
    }

    /// Checks the constraint matrices for finiteness and the data domain
    /// ([`DATA_MAX`]: entries within `±DATA_MAX`, and each row zero or with
    /// its largest entry at least `1/DATA_MAX` in magnitude).
    pub(crate) fn validate_matrices(&self) -> Result<(), QpError> {
        if !self.a.iter().all(|v| v.is_finite()) {
            return Err(QpError::NonFinite { what: "a" });
        }
        if !self.a_eq.iter().all(|v| v.is_finite()) {
            return Err(QpError::NonFinite { what: "a_eq" });
        }
        let n = self.n();
        for (what, a, rows) in [("a", self.a, self.m()), ("a_eq", self.a_eq, self.m_eq())] {
            if !within_domain(a) {
                return Err(QpError::OutOfRange { what });
            }
            for r in 0..rows {
                let big = (0..n).fold(0.0f64, |s, j| s.max(a[r + j * rows].abs()));
                if big > 0.0 && big < 1.0 / DATA_MAX {
                    return Err(QpError::OutOfRange { what });
                }
            }
        }
        Ok(())
    }
}

/// The vectors of a QP whose matrices `H`, `A`, `A_eq` a solver already holds
/// (from [`crate::QpSolver::setup`] or its last solve): the per-sample data of
/// an MPC with a fixed model. Same conventions as [`QpProblem`]; `n`, `m` and
/// `m_eq` are those of the matrices set up.
///
/// ```
/// use miqp_actuator::{QpProblem, QpVectors};
/// let (h, f) = ([2.0], [-1.0]);
/// let v: QpVectors = QpProblem::new(&h, &f).vectors();
/// assert_eq!(v.f, &[-1.0]);
/// assert!(v.lb.is_none() && v.b.is_empty());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct QpVectors<'a> {
    /// Linear term, length `n`.
    pub f: &'a [f64],
    /// Right-hand side of `A x <= b` (`+INFINITY` entries: row inactive).
    pub b: &'a [f64],
    /// Right-hand side of `A_eq x = b_eq`.
    pub b_eq: &'a [f64],
    /// Lower bounds (length `n`), or `None` for none.
    pub lb: Option<&'a [f64]>,
    /// Upper bounds (length `n`), or `None` for none.
    pub ub: Option<&'a [f64]>,
}

impl QpVectors<'_> {
    /// Checks the finiteness rules and the bounds' lengths (`n = f.len()`).
    pub(crate) fn validate(&self) -> Result<(), QpError> {
        let n = self.f.len();
        if let Some(lb) = self.lb {
            dim("lb", n, lb.len())?;
        }
        if let Some(ub) = self.ub {
            dim("ub", n, ub.len())?;
        }
        if self.in_domain() {
            return Ok(());
        }
        if !self.f.iter().all(|v| v.is_finite()) {
            return Err(QpError::NonFinite { what: "f" });
        }
        if !self.b_eq.iter().all(|v| v.is_finite()) {
            return Err(QpError::NonFinite { what: "b_eq" });
        }
        if self.b.iter().any(|v| v.is_nan() || *v == f64::NEG_INFINITY) {
            return Err(QpError::NonFinite { what: "b" });
        }
        if let Some(lb) = self.lb {
            if lb.iter().any(|v| v.is_nan() || *v == f64::INFINITY) {
                return Err(QpError::NonFinite { what: "lb" });
            }
        }
        if let Some(ub) = self.ub {
            if ub.iter().any(|v| v.is_nan() || *v == f64::NEG_INFINITY) {
                return Err(QpError::NonFinite { what: "ub" });
            }
        }
        // the infinities' signs were checked above (absent rows and bounds)
        let finite_within = |v: &[f64]| v.iter().all(|e| e.is_infinite() || e.abs() <= DATA_MAX);
        for (what, v) in [("f", self.f), ("b", self.b), ("b_eq", self.b_eq)]
            .into_iter()
            .chain(self.lb.map(|v| ("lb", v)))
            .chain(self.ub.map(|v| ("ub", v)))
        {
            if !finite_within(v) {
                return Err(QpError::OutOfRange { what });
            }
        }
        Ok(())
    }

    /// Whether every rule of [`QpVectors::validate`] holds, in one pass per
    /// vector without early exit (it vectorises; the per-sample path): `f`
    /// and `b_eq` within `±DATA_MAX`, `b` and `ub` within it or `+∞`, `lb`
    /// within it or `−∞`. Only when one fails are the rules checked one by
    /// one, for the error that names it.
    fn in_domain(&self) -> bool {
        let within = |v: &[f64], inf: f64| {
            v.iter()
                .fold(true, |ok, &e| ok & ((e.abs() <= DATA_MAX) | (e == inf)))
        };
        // (`NAN`: no infinity admitted, it equals nothing)
        within(self.f, f64::NAN)
            & within(self.b_eq, f64::NAN)
            & within(self.b, f64::INFINITY)
            & self.lb.map_or(true, |v| within(v, f64::NEG_INFINITY))
            & self.ub.map_or(true, |v| within(v, f64::INFINITY))
    }
}

/// The data domain of the dense QP: every finite entry of `H`, `f`, `A`,
/// `b`, `A_eq`, `b_eq` and the bounds is at most `DATA_MAX = 1e50` in
/// magnitude, and the largest diagonal entry of `H` and the largest entry of
/// each nonzero row are at least `1/DATA_MAX` (out of it:
/// [`QpError::OutOfRange`]; tiny entries beside a larger one are fine).
///
/// Why `1e50`: the dual method forms reciprocals and products of up to
/// four data. With `H`'s pivots at least `pd_tol · max H_ii` (default
/// `1e-13`), `H⁻¹` stays below `DATA_MAX/pd_tol = 1e63`, the unconstrained
/// minimiser `H⁻¹f` below `1e113`, the objective below `1e163`, the squared
/// norms `‖R⁻ᵀa‖²` of the rows between `1e-151` and `1e164`, the normalised
/// right-hand sides `b/‖R⁻ᵀa‖` below `1e126` and the rows' multipliers
/// below `1e202`: all inside the normal `f64` range (`2.2e-308 .. 1.8e308`)
/// with ~1e100 to spare for the conditioning of `H` beyond its pivots. At
/// `1e150` the squared row norms overflow (a row was taken for a zero row)
/// and at a subnormal `H` its inverse does. A solve inside the domain can
/// still lose accuracy to conditioning; the a-posteriori check of every
/// Optimal point ([`QpStatus::NumericalFailure`]) covers that.
pub const DATA_MAX: f64 = 1e50;

/// Every entry within `±DATA_MAX` (NaN and infinities fail).
fn within_domain(v: &[f64]) -> bool {
    v.iter().all(|e| e.abs() <= DATA_MAX)
}

/// `Err(Capacity)` when `got > max`.
pub(crate) fn capacity(what: &'static str, max: usize, got: usize) -> Result<(), QpError> {
    if got <= max {
        Ok(())
    } else {
        Err(QpError::Capacity { what, max, got })
    }
}

/// `Err(Dimension)` unless `got == expected`.
pub(crate) fn dim(what: &'static str, expected: usize, got: usize) -> Result<(), QpError> {
    if expected == got {
        Ok(())
    } else {
        Err(QpError::Dimension {
            what,
            expected,
            got,
        })
    }
}

/// Numerical outcome of a solve (invalid use is a [`QpError`] instead).
///
/// ```
/// use miqp_actuator::QpStatus;
/// assert!(QpStatus::Optimal.is_optimal());
/// assert!(!QpStatus::IterationLimit.is_optimal());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum QpStatus {
    /// KKT conditions hold to the tolerances; the solution is available.
    Optimal,
    /// No point satisfies the constraints; a Farkas certificate is available.
    PrimalInfeasible,
    /// The iteration limit was reached before optimality was verified.
    IterationLimit,
    /// The deadline of [`QpSolver::set_deadline`](crate::QpSolver::set_deadline)
    /// passed before optimality was verified (no solution: the dual
    /// iterates are not primal feasible).
    TimeLimit,
    /// `H` is not positive definite beyond the tolerance.
    NotConvex,
    /// The method ended at a point that fails the a-posteriori check of
    /// every Optimal point — finite `x` and objective, and each equality,
    /// row and bound met to `1e-6 · (1 + |b_j| + Σ_i |a_ji x_i|)` — even
    /// after one refinement step on its active rows: rounding beyond what
    /// the data's conditioning allows (a tiny `H` beside a large `f`, say).
    /// No solution is given.
    NumericalFailure,
}

impl QpStatus {
    /// `true` for [`QpStatus::Optimal`].
    pub fn is_optimal(self) -> bool {
        self == QpStatus::Optimal
    }
}

/// Invalid use, detected before any numerical work (nothing is changed).
///
/// ```
/// use miqp_actuator::{QpError, QpProblem, QpSettings, QpSolver, WarmStart, QpBackend};
/// let mut s = QpSolver::new(2, 0, QpSettings::default()).unwrap();
/// let h = [1.0, 0.0, 0.0, 1.0];
/// let f = [f64::NAN, 0.0];
/// let err = s.solve(&QpProblem::new(&h, &f), WarmStart::Cold).unwrap_err();
/// assert_eq!(err, QpError::NonFinite { what: "f" });
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum QpError {
    /// A slice has the wrong length.
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// The problem is larger than the capacity given at construction.
    Capacity {
        /// Which size (`"n"` or `"m"`).
        what: &'static str,
        /// Capacity.
        max: usize,
        /// Requested.
        got: usize,
    },
    /// A NaN or a wrongly signed infinity in an argument.
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// `H_ij` and `H_ji` differ beyond the symmetry tolerance.
    NotSymmetric {
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
    },
    /// A warm-start index outside the problem's constraint numbering.
    WarmStartIndex {
        /// The index given.
        index: usize,
        /// Number of constraints.
        total: usize,
    },
    /// A problem with no variables.
    Empty,
    /// A settings field is out of range.
    InvalidSettings {
        /// Which field.
        what: &'static str,
    },
    /// The workspace for the requested capacity could not be allocated (or
    /// its size overflows `usize`): a constructor reports it instead of
    /// aborting the host.
    OutOfMemory,
    /// An entry outside the data domain of [`DATA_MAX`] (too large, or a
    /// Hessian or a nonzero row too small to invert in `f64`).
    OutOfRange {
        /// Which argument.
        what: &'static str,
    },
}

/// `n` copies of `value`, allocated fallibly: [`QpError::OutOfMemory`]
/// instead of the abort of `vec!` when the allocator refuses.
pub(crate) fn try_filled<T: Clone>(n: usize, value: T) -> Result<Vec<T>, QpError> {
    Ok(dense_kernels::try_filled(n, value)?)
}

/// An empty vector with room for `n`, allocated fallibly (see [`try_filled`]).
pub(crate) fn try_with_capacity<T>(n: usize) -> Result<Vec<T>, QpError> {
    Ok(dense_kernels::try_with_capacity(n)?)
}

/// `a · b` for a workspace size; [`QpError::OutOfMemory`] on overflow.
pub(crate) fn size_product(a: usize, b: usize) -> Result<usize, QpError> {
    Ok(dense_kernels::try_size(a, b)?)
}

impl From<dense_kernels::AllocError> for QpError {
    fn from(_: dense_kernels::AllocError) -> Self {
        QpError::OutOfMemory
    }
}

impl fmt::Display for QpError {
    fn fmt(&self, fm: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            QpError::Dimension {
                what,
                expected,
                got,
            } => write!(fm, "`{what}` has length {got}, expected {expected}"),
            QpError::Capacity { what, max, got } => {
                write!(fm, "`{what}` = {got} exceeds the capacity {max}")
            }
            QpError::NonFinite { what } => write!(fm, "`{what}` has a NaN or misplaced infinity"),
            QpError::NotSymmetric { row, col } => {
                write!(fm, "H is not symmetric at ({row}, {col})")
            }
            QpError::WarmStartIndex { index, total } => {
                write!(fm, "warm-start index {index} out of 0..{total}")
            }
            QpError::Empty => write!(fm, "the problem has no variables"),
            QpError::InvalidSettings { what } => write!(fm, "invalid setting `{what}`"),
            QpError::OutOfMemory => write!(fm, "the workspace could not be allocated"),
            QpError::OutOfRange { what } => {
                write!(
                    fm,
                    "`{what}` is outside the data domain (DATA_MAX = {DATA_MAX:e})"
                )
            }
        }
    }
}

impl std::error::Error for QpError {}

/// Where a solve starts.
///
/// ```
/// use miqp_actuator::WarmStart;
/// let w = WarmStart::ActiveSet(&[0, 3]);
/// assert!(matches!(w, WarmStart::ActiveSet(s) if s.len() == 2));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WarmStart<'a> {
    /// Empty working set (the unconstrained minimiser).
    Cold,
    /// The active set of the previous solve on this solver.
    Previous,
    /// The given constraints (in [`ConstraintIndex`] numbering) as the initial
    /// working set; dependent or absent ones are skipped.
    ActiveSet(&'a [usize]),
}

/// What every QP backend offers; [`crate::QpSolver`] (the dual active-set
/// solver) and `ClarabelQp` (feature `clarabel`) implement it.
///
/// ```
/// use miqp_actuator::{QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart};
/// fn solve_with(s: &mut dyn QpBackend) -> f64 {
///     let h = [1.0];
///     let f = [-3.0];
///     let (lb, ub) = ([0.0], [1.0]);
///     let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
///     assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
///     s.solution().unwrap()[0]
/// }
/// let mut das = QpSolver::new(1, 0, QpSettings::default()).unwrap();
/// assert_eq!(solve_with(&mut das), 1.0);
/// ```
pub trait QpBackend {
    /// Solves `problem`. `Err` only for invalid use, detected before any work.
    fn solve(&mut self, problem: &QpProblem<'_>, warm: WarmStart<'_>) -> Result<QpStatus, QpError>;
    /// The minimiser, only after [`QpStatus::Optimal`].
    fn solution(&self) -> Option<&[f64]>;
    /// The multipliers in [`ConstraintIndex`] numbering, only after
    /// [`QpStatus::Optimal`].
    fn multipliers(&self) -> Option<&[f64]>;
    /// Objective value at the solution, only after [`QpStatus::Optimal`].
    fn objective(&self) -> Option<f64>;
    /// Iterations of the last solve.
    fn iterations(&self) -> usize;
}
