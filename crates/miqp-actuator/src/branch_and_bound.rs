//! MIQP by branch-and-bound over the dual active-set QP.
//!
//! ```text
//! min ½xᵀHx + fᵀx  s.t. the QP's constraints,  x_i ∈ {0, 1} for i ∈ B
//! ```
//!
//! Each node fixes some binaries (`lb_i = ub_i = 0 or 1`) and solves the QP
//! relaxation of the rest, warm-started from its parent's active set (a child
//! differs from its parent by one bound, so the dual method typically needs
//! a few iterations). Branching is on the most fractional binary; the child
//! on the rounding side is explored first.
//!
//! What a node costs (in the manner of Arnström et al.'s BnB-DAQP): `H` and
//! the rows are factored once per solve ([`QpSolver::setup`]), and a node
//! changes only the bound rows of the least-distance problem's `d`. Each
//! open node keeps its parent's `L D Lᵀ` factor, multipliers and `d_W`
//! (while all fit in 2 MiB), so a node returned to after other nodes starts
//! from its parent's solution, not from a refactored warm-start set. A
//! node's solve stops as soon as its dual bound (weak duality, rising
//! monotonically in the dual method) proves that it cannot beat the
//! incumbent by the gap.
//!
//! Node selection: depth-first until an incumbent exists (it finds feasible
//! points fast and keeps warm starts local), then the open node with the
//! lowest bound, ties to the deepest (best-bound proves optimality with the
//! fewest nodes, and along ties it still dives). Incumbents come from the
//! caller (e.g. the previous sample's shifted solution, checked by one QP with
//! its binaries fixed) and from rounding the root relaxation; a rounding that
//! breaks a row on binaries alone is dropped without a QP.
//!
//! Until an incumbent exists the cutoff is the objective's maximum over the
//! bounds' box (when every variable is bounded): a relaxation whose dual
//! bound passes it is infeasible, which the dual method proves even where
//! it would cycle. A relaxation left at the QP's iteration limit is split
//! on its first free binary rather than abandoned.
//!
//! All node storage is preallocated for `max_nodes + 1` open nodes (every
//! processed node opens at most one more than it closes), so a solve
//! allocates nothing.

use crate::dual_active_set::{QpSolver, RhsChange};
use crate::qp::{
    capacity, size_product, try_filled, try_with_capacity, QpBackend, QpError, QpProblem, QpStatus,
    QpVectors, WarmStart,
};
use crate::settings::QpSettings;
use std::fmt;
use std::time::{Duration, Instant};

/// Most binaries one problem may have (fixings are kept as 64-bit masks).
pub const MAX_BINARIES: usize = 64;

/// Open nodes keep their parent's factor (the `L D Lᵀ` of its active set's
/// Gram matrix) when all of them fit in this many `f64` (2 MiB); otherwise a
/// node returned to refactors its warm-start set row by row.
const FACTOR_STORE_MAX: usize = 1 << 18;

/// Settings of [`MiqpSolver`]; each default is given beside its field.
///
/// ```
/// use miqp_actuator::MiqpSettings;
/// let s = MiqpSettings { max_nodes: 31, ..MiqpSettings::default() };
/// assert_eq!(s.int_tol, 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MiqpSettings {
    /// Node limit (QP relaxations solved, incumbent checks included); fixes
    /// the node storage at construction. Default 1000.
    pub max_nodes: usize,
    /// Wall-clock limit per solve, or `None`. Default `None`.
    pub time_limit: Option<Duration>,
    /// A binary is integral when within `int_tol` of 0 or 1. Default `1e-9`.
    pub int_tol: f64,
    /// A node is pruned when its bound is within `gap_abs + gap_rel·|J*|` of
    /// the incumbent `J*`. Default `1e-9`.
    pub gap_abs: f64,
    /// See `gap_abs`. Default `1e-9`.
    pub gap_rel: f64,
    /// Settings of the QP solver of the relaxations (its `max_iter` is the
    /// iteration limit per node). Default [`QpSettings::default`].
    pub qp: QpSettings,
}

impl Default for MiqpSettings {
    fn default() -> Self {
        Self {
            max_nodes: 1000,
            time_limit: None,
            int_tol: 1e-9,
            gap_abs: 1e-9,
            gap_rel: 1e-9,
            qp: QpSettings::default(),
        }
    }
}

impl MiqpSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), MiqpError> {
        if self.max_nodes == 0 {
            return Err(MiqpError::InvalidSettings { what: "max_nodes" });
        }
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !ok(self.int_tol) || self.int_tol >= 0.5 {
            return Err(MiqpError::InvalidSettings { what: "int_tol" });
        }
        if !ok(self.gap_abs) {
            return Err(MiqpError::InvalidSettings { what: "gap_abs" });
        }
        if !ok(self.gap_rel) {
            return Err(MiqpError::InvalidSettings { what: "gap_rel" });
        }
        self.qp.validate().map_err(MiqpError::Qp)
    }
}

/// Outcome of a MIQP solve.
///
/// ```
/// use miqp_actuator::MiqpStatus;
/// assert!(MiqpStatus::Optimal.has_solution() && MiqpStatus::Feasible.has_solution());
/// assert!(!MiqpStatus::Infeasible.has_solution());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MiqpStatus {
    /// The incumbent is proven optimal (to the gap tolerances).
    Optimal,
    /// A limit (nodes, time, or a relaxation's iteration limit) or a
    /// relaxation the QP could not resolve (`QpStatus::NumericalFailure`
    /// with every binary fixed) left the search incomplete; the incumbent is
    /// feasible but not proven optimal.
    Feasible,
    /// No assignment of the binaries is feasible (proven).
    Infeasible,
    /// As `Feasible`, before any feasible point was found.
    LimitNoSolution,
    /// `H` is not positive definite.
    NotConvex,
}

impl MiqpStatus {
    /// `true` when a feasible solution is available.
    pub fn has_solution(self) -> bool {
        matches!(self, MiqpStatus::Optimal | MiqpStatus::Feasible)
    }
}

/// Invalid use of [`MiqpSolver::solve`], detected before any work.
///
/// ```
/// use miqp_actuator::{MiqpError, MiqpSettings, MiqpSolver, QpProblem};
/// let mut s = MiqpSolver::new(1, 0, MiqpSettings::default()).unwrap();
/// let (h, f) = ([1.0], [0.0]);
/// let e = s.solve(&QpProblem::new(&h, &f), &[3], None).unwrap_err();
/// assert_eq!(e, MiqpError::BinaryIndex { index: 3, n: 1 });
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MiqpError {
    /// The QP data are invalid.
    Qp(QpError),
    /// A binary index is not a variable.
    BinaryIndex {
        /// The index.
        index: usize,
        /// Number of variables.
        n: usize,
    },
    /// A binary index appears twice.
    DuplicateBinary {
        /// The index.
        index: usize,
    },
    /// More than [`MAX_BINARIES`] binaries.
    TooManyBinaries {
        /// Number given.
        got: usize,
    },
    /// The incumbent has the wrong length or a non-finite entry.
    Incumbent,
    /// A settings field is out of range.
    InvalidSettings {
        /// Which field.
        what: &'static str,
    },
}

impl fmt::Display for MiqpError {
    fn fmt(&self, fm: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MiqpError::Qp(e) => write!(fm, "QP data: {e}"),
            MiqpError::BinaryIndex { index, n } => {
                write!(fm, "binary index {index} out of 0..{n}")
            }
            MiqpError::DuplicateBinary { index } => write!(fm, "binary index {index} repeated"),
            MiqpError::TooManyBinaries { got } => {
                write!(fm, "{got} binaries exceed the limit {MAX_BINARIES}")
            }
            MiqpError::Incumbent => write!(fm, "incumbent has the wrong length or a NaN"),
            MiqpError::InvalidSettings { what } => write!(fm, "invalid setting `{what}`"),
        }
    }
}

impl std::error::Error for MiqpError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            MiqpError::Qp(e) => Some(e),
            _ => None,
        }
    }
}

impl From<QpError> for MiqpError {
    fn from(e: QpError) -> Self {
        MiqpError::Qp(e)
    }
}

/// An open node: which binaries are fixed (bit `t` of `fixed` for
/// `binaries[t]`) to which value, the parent's bound and its active set
/// (with its factor when `factored`).
#[derive(Clone, Copy, Debug, Default)]
struct Node {
    fixed: u64,
    value: u64,
    bound: f64,
    depth: u32,
    ws_len: usize,
    factored: bool,
}

/// Branch-and-bound MIQP solver owning its QP solver and node storage.
///
/// ```
/// use miqp_actuator::{MiqpSettings, MiqpSolver, MiqpStatus, QpProblem};
/// // min (x0 − 0.6)² + (x1 − 0.4)² with x0, x1 binary and x0 + x1 <= 1
/// let h = [2.0, 0.0, 0.0, 2.0];
/// let f = [-1.2, -0.8];
/// let (a, b) = ([1.0, 1.0], [1.0]);
/// let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
/// let mut s = MiqpSolver::new(2, 1, MiqpSettings::default()).unwrap();
/// assert_eq!(s.solve(&p, &[0, 1], None).unwrap(), MiqpStatus::Optimal);
/// assert_eq!(s.solution().unwrap(), &[1.0, 0.0]);
/// ```
#[derive(Debug, Clone)]
pub struct MiqpSolver {
    settings: MiqpSettings,
    qp: QpSolver,
    n_max: usize,
    lb0: Vec<f64>,
    ub0: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    nodes: Vec<Node>,
    open: Vec<usize>,
    // slots given back, and the first slot never used in this solve
    free: Vec<usize>,
    fresh: usize,
    ws: Vec<usize>,
    // the parents' factors, `fac_len` per slot (0: not kept)
    fac: Vec<f64>,
    fac_len: usize,
    x_best: Vec<f64>,
    // a candidate, checked before it replaces `x_best`
    x_try: Vec<f64>,
    obj_best: f64,
    have_best: bool,
    // the objective's maximum over the bounds' box (∞ if one is open)
    box_max: f64,
    n: usize,
    explored: usize,
    status: Option<MiqpStatus>,
    deadline: Option<Instant>,
}

enum Relaxation {
    Solved(f64),
    Pruned,
    Unresolved,
}

impl MiqpSolver {
    /// A solver for up to `n_max` variables and `m_max` general plus equality
    /// rows; node storage for `settings.max_nodes`.
    pub fn new(n_max: usize, m_max: usize, settings: MiqpSettings) -> Result<Self, MiqpError> {
        settings.validate()?;
        let qp = QpSolver::new(n_max, m_max, settings.qp)?;
        let cap = settings.max_nodes + 1;
        let fac_len = match qp.factor_record_len() {
            len if cap.saturating_mul(len) <= FACTOR_STORE_MAX => len,
            _ => 0,
        };
        Ok(Self {
            settings,
            qp,
            n_max,
            lb0: try_filled(n_max, 0.0)?,
            ub0: try_filled(n_max, 0.0)?,
            lb: try_filled(n_max, 0.0)?,
            ub: try_filled(n_max, 0.0)?,
            nodes: try_filled(cap, Node::default())?,
            open: try_with_capacity(cap)?,
            free: try_with_capacity(cap)?,
            fresh: 0,
            ws: try_filled(size_product(cap, n_max + 1)?, 0)?,
            fac: try_filled(size_product(cap, fac_len)?, 0.0)?,
            fac_len,
            x_best: try_filled(n_max, 0.0)?,
            x_try: try_filled(n_max, 0.0)?,
            obj_best: f64::INFINITY,
            have_best: false,
            box_max: f64::INFINITY,
            n: 0,
            explored: 0,
            status: None,
            deadline: None,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &MiqpSettings {
        &self.settings
    }

    /// The best feasible point, when the last status has one.
    pub fn solution(&self) -> Option<&[f64]> {
        match self.status {
            Some(s) if s.has_solution() => Some(&self.x_best[..self.n]),
            _ => None,
        }
    }

    /// Objective of [`MiqpSolver::solution`].
    pub fn objective(&self) -> Option<f64> {
        self.solution().map(|_| self.obj_best)
    }

    /// Makes the next solves stop once the monotonic clock ([`Instant`],
    /// `CLOCK_MONOTONIC` on Linux) has passed `deadline` (`None`: never;
    /// with [`MiqpSettings::time_limit`] too, the earlier stops). The clock
    /// is read before each node and every few iterations of a relaxation;
    /// the incumbent checks (the caller's candidate and the rounded root,
    /// each one QP with every binary fixed) are exempt, so that a solve with
    /// a feasible candidate returns a feasible point
    /// ([`MiqpStatus::Feasible`]) at any deadline.
    pub fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    /// QP relaxations solved in the last solve.
    pub fn nodes(&self) -> usize {
        self.explored
    }

    /// Solves the MIQP: `binaries` lists the variables restricted to {0, 1};
    /// `incumbent` (length `n`) is a candidate such as the previous sample's
    /// shifted solution: its binaries are rounded and fixed and one QP gives
    /// the continuous part. `Err` for invalid use only, before any work.
    pub fn solve(
        &mut self,
        p: &QpProblem<'_>,
        binaries: &[usize],
        incumbent: Option<&[f64]>,
    ) -> Result<MiqpStatus, MiqpError> {
        let n = p.n();
        capacity("n", self.n_max, n)?;
        p.validate_vectors()?;
        if binaries.len() > MAX_BINARIES {
            return Err(MiqpError::TooManyBinaries {
                got: binaries.len(),
            });
        }
        for &i in binaries {
            if i >= n {
                return Err(MiqpError::BinaryIndex { index: i, n });
            }
            if binaries.iter().filter(|&&j| j == i).count() > 1 {
                return Err(MiqpError::DuplicateBinary { index: i });
            }
        }
        if let Some(x) = incumbent {
            if x.len() != n || !x.iter().all(|v| v.is_finite()) {
                return Err(MiqpError::Incumbent);
            }
        }
        // H and the rows: validated and factored once, every node then only
        // changes bounds (nothing of this solver changed on `Err`)
        self.qp.setup(p)?;
        self.n = n;
        for i in 0..n {
            self.lb0[i] = p.lb.map_or(f64::NEG_INFINITY, |l| l[i]);
            self.ub0[i] = p.ub.map_or(f64::INFINITY, |u| u[i]);
        }
        // a binary takes the values in {0, 1} its bounds admit (to int_tol):
        // lb > 0 leaves 1 alone, ub < 1 leaves 0, both leave none (crossed
        // bounds, which the root proves infeasible; so do lb > 1, ub < 0)
        let tol = self.settings.int_tol;
        for &i in binaries {
            let (lb, ub) = (self.lb0[i], self.ub0[i]);
            self.lb0[i] = match lb {
                _ if lb <= tol => 0.0,
                _ if lb <= 1.0 + tol => 1.0,
                _ => lb,
            };
            self.ub0[i] = match ub {
                _ if ub >= 1.0 - tol => 1.0,
                _ if ub >= -tol => 0.0,
                _ => ub,
            };
        }
        self.box_max = self.box_maximum(p);
        self.explored = 0;
        self.have_best = false;
        self.obj_best = f64::INFINITY;
        self.open.clear();
        self.free.clear();
        self.fresh = 0;
        let deadline = match (self.deadline, self.settings.time_limit) {
            (d, None) => d,
            (d, Some(t)) => {
                let own = Instant::now() + t;
                Some(d.map_or(own, |d| d.min(own)))
            }
        };
        self.qp.set_deadline(deadline);
        let mut incomplete = false;

        // root relaxation (validates H and the rows)
        self.set_bounds(binaries, 0, 0);
        let root = self.relax(p, WarmStart::Cold, f64::INFINITY);
        match root {
            Relaxation::Pruned => {
                let s = if self.qp.status() == Some(QpStatus::NotConvex) {
                    MiqpStatus::NotConvex
                } else {
                    MiqpStatus::Infeasible
                };
                self.status = Some(s);
                return Ok(s);
            }
            Relaxation::Unresolved => {
                let root = Node {
                    bound: f64::NEG_INFINITY,
                    ..Node::default()
                };
                incomplete |= self.split_unresolved(binaries, &root);
                if let Some(x) = incumbent {
                    self.try_rounded(p, binaries, x)?;
                }
            }
            Relaxation::Solved(obj) => {
                let (frac, value) = self.rounding_of_solution(binaries);
                let root = Node::default();
                incomplete |= self.branch(p, binaries, &root, obj)?;
                // incumbents: the caller's candidate, then the rounded root
                if let Some(x) = incumbent {
                    self.try_rounded(p, binaries, x)?;
                }
                if frac != 0 && !self.violates_binary_rows(p, binaries, value) {
                    self.try_fixed(p, binaries, value)?;
                }
            }
        }

        while !self.open.is_empty() {
            if self.explored >= self.settings.max_nodes
                || deadline.is_some_and(|d| Instant::now() >= d)
            {
                incomplete = true;
                break;
            }
            let pos = self.select();
            let slot = self.open.swap_remove(pos);
            let node = self.nodes[slot];
            self.free.push(slot);
            if self.have_best && node.bound >= self.cutoff() {
                continue;
            }
            self.set_bounds(binaries, node.fixed, node.value);
            let base = slot * (self.n_max + 1);
            let set = &self.ws[base..base + node.ws_len];
            let r = if node.factored {
                let rec = &self.fac[slot * self.fac_len..(slot + 1) * self.fac_len];
                self.qp.restore_factor(set, rec);
                self.relax(p, WarmStart::Previous, self.node_cutoff())
            } else {
                // moved out for the duration of the solve (no allocation)
                let ws = std::mem::take(&mut self.ws);
                let cut = self.node_cutoff();
                let r = self.relax(p, WarmStart::ActiveSet(&ws[base..base + node.ws_len]), cut);
                self.ws = ws;
                r
            };
            let obj = match r {
                Relaxation::Pruned => continue,
                Relaxation::Unresolved => {
                    incomplete |= self.split_unresolved(binaries, &node);
                    continue;
                }
                Relaxation::Solved(obj) => obj,
            };
            incomplete |= self.branch(p, binaries, &node, obj)?;
        }
        let status = match (self.have_best, incomplete) {
            (true, false) => MiqpStatus::Optimal,
            (true, true) => MiqpStatus::Feasible,
            (false, false) => MiqpStatus::Infeasible,
            (false, true) => MiqpStatus::LimitNoSolution,
        };
        self.status = Some(status);
        Ok(status)
    }

    /// After `node`'s relaxation (objective `obj`, solution in the QP
    /// solver): prune by bound, take an integral point, or open the two
    /// children on the most fractional binary. Returns `true` when a limit
    /// left the node unfinished.
    fn branch(
        &mut self,
        p: &QpProblem<'_>,
        binaries: &[usize],
        node: &Node,
        obj: f64,
    ) -> Result<bool, MiqpError> {
        if self.have_best && obj >= self.cutoff() {
            return Ok(false);
        }
        let x = self.qp.solution().unwrap_or(&[]);
        let mut pick = usize::MAX;
        let mut best_frac = self.settings.int_tol;
        for (t, &i) in binaries.iter().enumerate() {
            if node.fixed >> t & 1 == 1 {
                continue;
            }
            let fr = (x[i] - x[i].round()).abs();
            if fr > best_frac {
                best_frac = fr;
                pick = t;
            }
        }
        if pick == usize::MAX {
            // integral: the point with every binary fixed at its rounded value
            if node.fixed.count_ones() as usize == binaries.len() {
                self.accept_current(p, binaries, obj);
            } else if self.explored < self.settings.max_nodes {
                let (_, value) = self.rounding_of_solution(binaries);
                let value = (value & !node.fixed) | (node.value & node.fixed);
                self.try_fixed(p, binaries, value)?;
            } else {
                return Ok(true);
            }
            return Ok(false);
        }
        let up_first = x[binaries[pick]] >= 0.5;
        let bit = 1u64 << pick;
        let (first, second) = if up_first { (bit, 0) } else { (0, bit) };
        let fixed = node.fixed | bit;
        // pushed second is explored first (ties go to the latest)
        let a = self.open_child(fixed, node.value | second, node.depth + 1, obj, true);
        let b = self.open_child(fixed, node.value | first, node.depth + 1, obj, true);
        Ok(!(a && b))
    }

    /// A node whose relaxation hit the QP's iteration limit (the dual method
    /// can cycle on a nearly degenerate infeasible relaxation, its
    /// multipliers growing without bound) proves nothing, but its two
    /// children on the first free binary cover every integer point it has
    /// and are smaller problems the QP may well resolve: they are opened,
    /// cold and with the node's inherited bound, instead of abandoning the
    /// subtree (which left a provably infeasible MIQP at `LimitNoSolution`).
    /// Returns `true` when nothing is left to split (every binary fixed) or
    /// the storage is full, i.e. the node stays unfinished.
    fn split_unresolved(&mut self, binaries: &[usize], node: &Node) -> bool {
        let Some(t) = (0..binaries.len()).find(|&t| node.fixed >> t & 1 == 0) else {
            return true;
        };
        let bit = 1u64 << t;
        let fixed = node.fixed | bit;
        let (depth, bound) = (node.depth + 1, node.bound);
        let a = self.open_child(fixed, node.value, depth, bound, false);
        let b = self.open_child(fixed, node.value | bit, depth, bound, false);
        !(a && b)
    }

    /// A node needs solving only while it may beat the incumbent by the
    /// gap; before there is one, while its bound stays at most the
    /// objective's maximum over the box (see [`MiqpSolver::box_maximum`]).
    fn node_cutoff(&self) -> f64 {
        if self.have_best {
            self.cutoff()
        } else {
            self.box_max
        }
    }

    /// An upper bound on `½xᵀHx + fᵀx` over the box `lb0 <= x <= ub0`
    /// (binaries in [0, 1]): with `c_i = max(|lb_i|, |ub_i|)`,
    /// `½ Σ|H_ij| c_i c_j + Σ|f_i| c_i`, plus a margin for rounding; `∞`
    /// when a variable is unbounded. Every feasible point lies in the box,
    /// so a relaxation whose dual bound (weak duality) exceeds this is
    /// infeasible. It is the cutoff until an incumbent exists: the dual
    /// method's bound grows without limit on an infeasible relaxation, so
    /// the cutoff proves the infeasibility even when the QP cycles on a
    /// nearly degenerate one and would otherwise stop at its iteration
    /// limit, proving nothing (issue 17: two backlash MIQPs left at
    /// `LimitNoSolution` although every fixing is infeasible).
    fn box_maximum(&self, p: &QpProblem<'_>) -> f64 {
        let n = self.n;
        let c = |i: usize| self.lb0[i].abs().max(self.ub0[i].abs());
        // decided before any product: 0·∞ would raise FE_INVALID, and the
        // per-sample path must not raise under trapping hosts (test_fenv)
        if (0..n).any(|i| !c(i).is_finite()) {
            return f64::INFINITY;
        }
        let mut s = 0.0;
        for j in 0..n {
            let cj = c(j);
            s += p.f[j].abs() * cj;
            for i in 0..n {
                s += 0.5 * p.h[i + j * n].abs() * c(i) * cj;
            }
        }
        if s.is_finite() {
            s + 1e-9 * (1.0 + s)
        } else {
            f64::INFINITY
        }
    }

    fn cutoff(&self) -> f64 {
        self.obj_best - self.settings.gap_abs - self.settings.gap_rel * self.obj_best.abs()
    }

    /// Index into `open` of the next node: the top while there is no
    /// incumbent, else the lowest bound (ties to the deepest, then latest).
    fn select(&self) -> usize {
        let last = self.open.len() - 1;
        if !self.have_best {
            return last;
        }
        let mut best = last;
        for (pos, &slot) in self.open.iter().enumerate().rev() {
            let (a, b) = (&self.nodes[slot], &self.nodes[self.open[best]]);
            if a.bound < b.bound || (a.bound == b.bound && a.depth > b.depth) {
                best = pos;
            }
        }
        best
    }

    fn set_bounds(&mut self, binaries: &[usize], fixed: u64, value: u64) {
        let n = self.n;
        self.lb[..n].copy_from_slice(&self.lb0[..n]);
        self.ub[..n].copy_from_slice(&self.ub0[..n]);
        for (t, &i) in binaries.iter().enumerate() {
            if fixed >> t & 1 == 1 {
                // a value the binary's bounds exclude crosses them: the QP
                // proves the fixing infeasible
                let v = (value >> t & 1) as f64;
                self.lb[i] = self.lb0[i].max(v);
                self.ub[i] = self.ub0[i].min(v);
            }
        }
    }

    /// Solves the relaxation with the current bounds (one node) on the
    /// matrices set up at the start of the solve.
    /// The bounds, derived from the validated ones of the problem, and the
    /// warm starts, this solver's own active sets, need no checks.
    /// Only the root forms the slacks of the general rows; the other nodes
    /// change only bounds. The solve stops (`Pruned`) once its optimum is
    /// proven to be at least `cutoff`: the dual method's bound rises
    /// monotonically.
    fn relax(&mut self, p: &QpProblem<'_>, warm: WarmStart<'_>, cutoff: f64) -> Relaxation {
        let n = self.n;
        let v = QpVectors {
            lb: Some(&self.lb[..n]),
            ub: Some(&self.ub[..n]),
            ..p.vectors()
        };
        let change = if self.explored == 0 {
            RhsChange::AllKeep
        } else {
            RhsChange::BoundsOnly
        };
        self.explored += 1;
        self.qp.set_cutoff(cutoff);
        match self.qp.solve_valid_vectors(&v, warm, change) {
            QpStatus::Optimal => Relaxation::Solved(self.qp.objective().unwrap_or(f64::INFINITY)),
            QpStatus::PrimalInfeasible | QpStatus::NotConvex => Relaxation::Pruned,
            QpStatus::IterationLimit if self.qp.stopped_at_cutoff() => Relaxation::Pruned,
            QpStatus::IterationLimit | QpStatus::TimeLimit | QpStatus::NumericalFailure => {
                Relaxation::Unresolved
            }
        }
    }

    /// Fixing masks of the current QP solution's binaries, rounded.
    fn rounding_of_solution(&self, binaries: &[usize]) -> (u64, u64) {
        let x = self.qp.solution().unwrap_or(&[]);
        let mut value = 0u64;
        let mut frac = 0u64;
        for (t, &i) in binaries.iter().enumerate() {
            if x[i] >= 0.5 {
                value |= 1 << t;
            }
            if (x[i] - x[i].round()).abs() > self.settings.int_tol {
                frac |= 1 << t;
            }
        }
        (frac, value)
    }

    fn try_rounded(
        &mut self,
        p: &QpProblem<'_>,
        binaries: &[usize],
        x: &[f64],
    ) -> Result<(), MiqpError> {
        let mut value = 0u64;
        for (t, &i) in binaries.iter().enumerate() {
            if x[i] >= 0.5 {
                value |= 1 << t;
            }
        }
        if self.violates_binary_rows(p, binaries, value) {
            return Ok(());
        }
        self.try_fixed(p, binaries, value)
    }

    /// Whether fixing the binaries to `value` violates a row (inequality or
    /// equality) whose nonzeros all lie on binaries, beyond the QP's primal
    /// tolerance: such a candidate is infeasible whatever the continuous
    /// part, and needs no QP (rounding `δ↑ = δ↓ = ½` of a backlash
    /// relaxation to 1 breaks `δ↑ + δ↓ <= 1`, for one).
    fn violates_binary_rows(&mut self, p: &QpProblem<'_>, binaries: &[usize], value: u64) -> bool {
        let n = self.n;
        // value of each column: 0/1 on binaries, NaN on continuous ones
        self.lb[..n].iter_mut().for_each(|v| *v = f64::NAN);
        for (t, &i) in binaries.iter().enumerate() {
            self.lb[i] = (value >> t & 1) as f64;
        }
        let tol = self.settings.qp.primal_tol;
        let activity = |a: &[f64], rows: usize, j: usize| -> f64 {
            (0..n)
                .filter(|&i| a[j + i * rows] != 0.0)
                .map(|i| a[j + i * rows] * self.lb[i])
                .sum()
        };
        // a NaN activity (a continuous column in the row) compares false
        (0..p.m()).any(|j| activity(p.a, p.m(), j) > p.b[j] + tol * (1.0 + p.b[j].abs()))
            || (0..p.m_eq()).any(|j| {
                (activity(p.a_eq, p.m_eq(), j) - p.b_eq[j]).abs() > tol * (1.0 + p.b_eq[j].abs())
            })
    }

    /// Solves with every binary fixed to `value`; keeps the point if better.
    fn try_fixed(
        &mut self,
        p: &QpProblem<'_>,
        binaries: &[usize],
        value: u64,
    ) -> Result<(), MiqpError> {
        let all = if binaries.len() == 64 {
            u64::MAX
        } else {
            (1u64 << binaries.len()) - 1
        };
        self.set_bounds(binaries, all, value);
        // a candidate is kept only if strictly better than the incumbent
        let cut = if self.have_best {
            self.obj_best
        } else {
            self.box_max
        };
        let deadline = self.qp.deadline();
        self.qp.set_deadline(None);
        let r = self.relax(p, WarmStart::Previous, cut);
        self.qp.set_deadline(deadline);
        if let Relaxation::Solved(obj) = r {
            self.accept_current(p, binaries, obj);
        }
        Ok(())
    }

    /// Keeps the current QP point (all binaries fixed) if it improves and,
    /// with its binaries written exactly (the solver returns them to
    /// rounding), still meets the problem's constraints to the QP's
    /// a-posteriori tolerance: a row with a large coefficient on a binary
    /// turns that rounding into a violation (issue 17: `−10¹²x = 0.4375`
    /// with `x` binary, met at `x = −4.4e-13`, broken by 0.44 at `x = 0`).
    fn accept_current(&mut self, p: &QpProblem<'_>, binaries: &[usize], obj: f64) {
        if obj >= self.obj_best {
            return;
        }
        let n = self.n;
        let Some(x) = self.qp.solution() else {
            return;
        };
        self.x_try[..n].copy_from_slice(x);
        for &i in binaries {
            self.x_try[i] = self.lb[i];
        }
        if self.qp.meets(&p.vectors(), &self.x_try[..n]) {
            self.x_best[..n].copy_from_slice(&self.x_try[..n]);
            self.obj_best = obj;
            self.have_best = true;
        }
    }

    /// Opens a node, warm-started from the current QP's active set when
    /// `warm` (else cold); `false` if the storage is full (cannot happen
    /// within the node limit, since each processed node opens at most one
    /// more than it closes).
    fn open_child(&mut self, fixed: u64, value: u64, depth: u32, bound: f64, warm: bool) -> bool {
        let slot = match self.free.pop() {
            Some(slot) => slot,
            None if self.fresh < self.nodes.len() => {
                self.fresh += 1;
                self.fresh - 1
            }
            None => return false,
        };
        let act = if warm { self.qp.active_set() } else { &[] };
        let base = slot * (self.n_max + 1);
        let len = act.len().min(self.n_max + 1);
        self.ws[base..base + len].copy_from_slice(&act[..len]);
        let fl = self.fac_len;
        let factored = warm
            && fl > 0
            && self
                .qp
                .save_factor(&mut self.fac[slot * fl..(slot + 1) * fl]);
        self.nodes[slot] = Node {
            fixed,
            value,
            bound,
            depth,
            ws_len: len,
            factored,
        };
        self.open.push(slot);
        true
    }
}
