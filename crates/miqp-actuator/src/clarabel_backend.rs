//! Clarabel (interior point) behind [`QpBackend`]: the reference in tests and
//! a robust fallback. It builds a fresh Clarabel problem per solve and so
//! allocates; it is not for the per-sample path of a PLC.

use crate::dual_active_set::cholesky_upper_to;
use crate::qp::{QpBackend, QpError, QpProblem, QpStatus, WarmStart};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};

/// Settings of [`ClarabelQp`]; each default is given beside its field.
///
/// ```
/// use miqp_actuator::ClarabelSettings;
/// assert_eq!(ClarabelSettings::default().tol, 1e-10);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClarabelSettings {
    /// Clarabel's `tol_gap_abs`, `tol_gap_rel`, `tol_feas` and the infeasibility
    /// tolerances. Default `1e-10` (tighter than Clarabel's 1e-8, so that it can
    /// serve as a 1e-8 reference). A solve that ends neither solved nor
    /// infeasible at this tolerance is retried once with Clarabel's defaults.
    pub tol: f64,
    /// Interior-point iteration limit. Default 200.
    pub max_iter: u32,
    /// Convexity tolerance (as [`crate::QpSettings::pd_tol`]). Default `1e-13`.
    pub pd_tol: f64,
    /// Symmetry tolerance (as [`crate::QpSettings::sym_tol`]). Default `1e-10`.
    pub sym_tol: f64,
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 200,
            pd_tol: 1e-13,
            sym_tol: 1e-10,
        }
    }
}

/// The Clarabel backend. Warm starts are ignored (interior point).
///
/// ```
/// use miqp_actuator::{ClarabelQp, ClarabelSettings, QpBackend, QpProblem, QpStatus, WarmStart};
/// let h = [2.0, 0.0, 0.0, 2.0];
/// let f = [-2.0, -5.0];
/// let (a, b) = ([1.0, 1.0], [1.0]);
/// let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
/// let mut s = ClarabelQp::new(ClarabelSettings::default());
/// assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
/// let x = s.solution().unwrap();
/// assert!((x[0] + 0.25).abs() < 1e-7 && (x[1] - 1.25).abs() < 1e-7); // projection of (1, 2.5)
/// ```
#[derive(Debug, Clone)]
pub struct ClarabelQp {
    settings: ClarabelSettings,
    status: Option<QpStatus>,
    x: Vec<f64>,
    mult: Vec<f64>,
    obj: f64,
    iterations: usize,
    clarabel_status: Option<SolverStatus>,
}

impl ClarabelQp {
    /// A backend with the given settings.
    pub fn new(settings: ClarabelSettings) -> Self {
        Self {
            settings,
            status: None,
            x: Vec::new(),
            mult: Vec::new(),
            obj: f64::NAN,
            iterations: 0,
            clarabel_status: None,
        }
    }

    /// Clarabel's own status of the last solve.
    pub fn clarabel_status(&self) -> Option<SolverStatus> {
        self.clarabel_status
    }
}

/// The constraint(s) a Clarabel row stands for.
#[derive(Clone, Copy, Debug)]
enum Origin {
    Row(usize),
    /// A fixed variable: its lower and upper bound indices.
    Fixed(usize, usize),
}

/// Triplets of Clarabel's `A`, its right-hand side and row origins.
#[derive(Default)]
struct Rows {
    ti: Vec<usize>,
    tj: Vec<usize>,
    tv: Vec<f64>,
    rhs: Vec<f64>,
    origin: Vec<Origin>,
}

impl Rows {
    fn push_dense(&mut self, a: &[f64], rows: usize, r: usize, n: usize, b: f64, o: Origin) {
        let row = self.rhs.len();
        for j in 0..n {
            let v = a[r + j * rows];
            if v != 0.0 {
                self.ti.push(row);
                self.tj.push(j);
                self.tv.push(v);
            }
        }
        self.rhs.push(b);
        self.origin.push(o);
    }

    fn push_unit(&mut self, i: usize, sign: f64, b: f64, o: Origin) {
        self.ti.push(self.rhs.len());
        self.tj.push(i);
        self.tv.push(sign);
        self.rhs.push(b);
        self.origin.push(o);
    }

    fn append(&mut self, other: Rows) {
        let off = self.rhs.len();
        self.ti.extend(other.ti.iter().map(|r| r + off));
        self.tj.extend(other.tj);
        self.tv.extend(other.tv);
        self.rhs.extend(other.rhs);
        self.origin.extend(other.origin);
    }
}

impl QpBackend for ClarabelQp {
    fn solve(&mut self, p: &QpProblem<'_>, _warm: WarmStart<'_>) -> Result<QpStatus, QpError> {
        p.validate_vectors()?;
        p.validate_hessian(self.settings.sym_tol)?;
        p.validate_matrices()?;
        let n = p.n();
        let (m, me) = (p.m(), p.m_eq());
        let idx = p.index();
        self.status = None;
        let mut r = vec![0.0; n * n];
        if !cholesky_upper_to(p.h, n, self.settings.pd_tol, &mut r) {
            self.status = Some(QpStatus::NotConvex);
            self.iterations = 0;
            return Ok(QpStatus::NotConvex);
        }
        // rows: equalities (fixed variables among them, since an interior
        // point method stalls on an empty interior), then finite
        // inequalities and bounds, remembering the constraint each row is
        let mut rows_eq = Rows::default();
        let mut rows_in = Rows::default();
        for r in 0..me {
            rows_eq.push_dense(p.a_eq, me, r, n, p.b_eq[r], Origin::Row(idx.equality(r)));
        }
        for r in 0..m {
            if p.b[r].is_finite() {
                rows_in.push_dense(p.a, m, r, n, p.b[r], Origin::Row(idx.row(r)));
            }
        }
        for i in 0..n {
            let l = p.lb.map_or(f64::NEG_INFINITY, |lb| lb[i]);
            let u = p.ub.map_or(f64::INFINITY, |ub| ub[i]);
            if l == u {
                rows_eq.push_unit(i, 1.0, u, Origin::Fixed(idx.lower(i), idx.upper(i)));
                continue;
            }
            if l.is_finite() {
                rows_in.push_unit(i, -1.0, -l, Origin::Row(idx.lower(i)));
            }
            if u.is_finite() {
                rows_in.push_unit(i, 1.0, u, Origin::Row(idx.upper(i)));
            }
        }
        let me_rows = rows_eq.rhs.len();
        let mut all = rows_eq;
        all.append(rows_in);
        let Rows {
            ti,
            tj,
            tv,
            rhs,
            origin,
        } = all;
        let rows = rhs.len();
        let a = CscMatrix::new_from_triplets(rows, n, ti, tj, tv);
        let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..=j {
                let v = p.h[i + j * n];
                if v != 0.0 {
                    pi.push(i);
                    pj.push(j);
                    pv.push(v);
                }
            }
        }
        let pm = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let cones = [ZeroConeT(me_rows), NonnegativeConeT(rows - me_rows)];
        let tol = self.settings.tol;
        let settings = DefaultSettings {
            verbose: false,
            max_iter: self.settings.max_iter,
            tol_gap_abs: tol,
            tol_gap_rel: tol,
            tol_feas: tol,
            tol_infeas_abs: tol,
            tol_infeas_rel: tol,
            ..DefaultSettings::default()
        };
        let mut solver = match DefaultSolver::new(&pm, p.f, &a, &rhs, &cones, settings) {
            Ok(s) => s,
            // the data were validated above, so Clarabel's own checks pass
            Err(_) => {
                return Err(QpError::InvalidSettings {
                    what: "clarabel setup",
                })
            }
        };
        solver.solve();
        if !matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::PrimalInfeasible
        ) {
            // nearly degenerate problems can stall at tight tolerances:
            // retry once with Clarabel's own defaults
            let relaxed = DefaultSettings {
                verbose: false,
                max_iter: self.settings.max_iter,
                ..DefaultSettings::default()
            };
            if let Ok(mut s2) = DefaultSolver::new(&pm, p.f, &a, &rhs, &cones, relaxed) {
                s2.solve();
                if matches!(
                    s2.solution.status,
                    SolverStatus::Solved | SolverStatus::PrimalInfeasible
                ) {
                    solver = s2;
                }
            }
        }
        let sol = &solver.solution;
        self.iterations = sol.iterations as usize;
        self.clarabel_status = Some(sol.status);
        let status = match sol.status {
            SolverStatus::Solved => QpStatus::Optimal,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::PrimalInfeasible
            }
            _ => QpStatus::IterationLimit,
        };
        if status == QpStatus::Optimal {
            self.x.clear();
            self.x.extend_from_slice(&sol.x);
            self.mult.clear();
            self.mult.resize(idx.total(), 0.0);
            for (k, o) in origin.iter().enumerate() {
                match *o {
                    Origin::Row(id) => self.mult[id] = sol.z[k],
                    // x_i = u carries μ_ub − μ_lb
                    Origin::Fixed(lo, up) => {
                        self.mult[up] = sol.z[k].max(0.0);
                        self.mult[lo] = (-sol.z[k]).max(0.0);
                    }
                }
            }
            self.obj = p.objective(&self.x);
        }
        self.status = Some(status);
        Ok(status)
    }

    fn solution(&self) -> Option<&[f64]> {
        (self.status == Some(QpStatus::Optimal)).then_some(&self.x[..])
    }

    fn multipliers(&self) -> Option<&[f64]> {
        (self.status == Some(QpStatus::Optimal)).then_some(&self.mult[..])
    }

    fn objective(&self) -> Option<f64> {
        (self.status == Some(QpStatus::Optimal)).then_some(self.obj)
    }

    fn iterations(&self) -> usize {
        self.iterations
    }
}
