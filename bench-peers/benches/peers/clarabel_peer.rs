//! Clarabel (interior point) set up once per size; per instance `q` and `b`
//! are updated in place (Clarabel's data updates; presolve off, which they
//! require and which has nothing to remove here: every bound is finite).

use crate::common::Size;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};

pub struct Clarabel {
    solver: DefaultSolver<f64>,
    n: usize,
    q: Vec<f64>,
    b: Vec<f64>,
}

impl Clarabel {
    /// Rows `[L; −L; −I; I] x <= [vmax − vprev; vprev − vmin; −lb; ub]`;
    /// `tol` sets the gap, feasibility and infeasibility tolerances (`None`:
    /// Clarabel's defaults, 1e-8).
    pub fn new(s: &Size, tol: Option<f64>) -> Self {
        let n = s.hc;
        let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..=j {
                pi.push(i);
                pj.push(j);
                pv.push(s.h[i + j * n]);
            }
        }
        let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            for j in 0..=i {
                ai.extend([i, n + i]);
                aj.extend([j, j]);
                av.extend([1.0, -1.0]);
            }
            ai.extend([2 * n + i, 3 * n + i]);
            aj.extend([i, i]);
            av.extend([-1.0, 1.0]);
        }
        let a = CscMatrix::new_from_triplets(4 * n, n, ai, aj, av);
        let mut b = vec![0.0; 4 * n];
        for i in 0..n {
            b[2 * n + i] = -s.lb[i];
            b[3 * n + i] = s.ub[i];
        }
        let mut settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            ..DefaultSettings::default()
        };
        if let Some(t) = tol {
            settings.tol_gap_abs = t;
            settings.tol_gap_rel = t;
            settings.tol_feas = t;
            settings.tol_infeas_abs = t;
            settings.tol_infeas_rel = t;
        }
        let mut c = Clarabel {
            solver: DefaultSolver::new(
                &p,
                &s.inst[0].0,
                &a,
                &b,
                &[NonnegativeConeT(4 * n)],
                settings,
            )
            .expect("Clarabel setup"),
            n,
            q: vec![0.0; n],
            b,
        };
        c.set_instance(s, 0);
        c
    }

    pub fn set_instance(&mut self, s: &Size, k: usize) {
        let n = self.n;
        let (f, vprev, _) = &s.inst[k];
        self.q.copy_from_slice(f);
        self.b[..n].fill(s.vmax - vprev);
        self.b[n..2 * n].fill(vprev - s.vmin);
    }

    /// Update and solve; true if Clarabel reports it solved.
    pub fn solve(&mut self) -> bool {
        self.solver.update_q(&self.q).expect("Clarabel update_q");
        self.solver.update_b(&self.b).expect("Clarabel update_b");
        self.solver.solve();
        self.solver.solution.status == SolverStatus::Solved
    }

    pub fn x(&self) -> &[f64] {
        &self.solver.solution.x
    }
}
