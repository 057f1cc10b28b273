//! OSQP (ADMM, the `osqp` crate) set up once per size; per instance `q`
//! and the bounds are updated and the solve is warm-started from the previous
//! instance's `(x, y)`, as OSQP does in a sequence by default.

use crate::common::Size;
use osqp::{CscMatrix, Problem, Settings, Status};

pub struct Osqp {
    prob: Problem,
    n: usize,
    q: Vec<f64>,
    l: Vec<f64>,
    u: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    x_prev: Vec<f64>,
    y_prev: Vec<f64>,
}

impl Osqp {
    /// Rows `[L; I]` with `l = [vmin − vprev; lb]`, `u = [vmax − vprev; ub]`;
    /// `eps` is both `eps_abs` and `eps_rel`; solution polishing on.
    pub fn new(s: &Size, eps: f64) -> Self {
        let n = s.hc;
        let m = 2 * n;
        let p = CscMatrix::from_column_iter_dense(n, n, s.h.iter().copied()).into_upper_tri();
        // column-major [L; I]: column j has ones in rows j..n (L) and n + j (I)
        let a = CscMatrix::from_column_iter(
            m,
            n,
            (0..m * n).map(|k| {
                let (r, j) = (k % m, k / m);
                if (r < n && r >= j) || r == n + j {
                    1.0
                } else {
                    0.0
                }
            }),
        );
        let settings = Settings::default()
            .verbose(false)
            .eps_abs(eps)
            .eps_rel(eps)
            .polishing(true);
        let mut o = Osqp {
            prob: Problem::new(p, &s.inst[0].0, a, &vec![-1.0; m], &vec![1.0; m], &settings)
                .expect("OSQP setup"),
            n,
            q: vec![0.0; n],
            l: vec![0.0; m],
            u: vec![0.0; m],
            x: vec![0.0; n],
            y: vec![0.0; m],
            x_prev: vec![0.0; n],
            y_prev: vec![0.0; m],
        };
        o.l[n..].copy_from_slice(&s.lb);
        o.u[n..].copy_from_slice(&s.ub);
        o
    }

    pub fn set_instance(&mut self, s: &Size, k: usize) {
        let (f, vprev, _) = &s.inst[k];
        self.q.copy_from_slice(f);
        self.l[..self.n].fill(s.vmin - vprev);
        self.u[..self.n].fill(s.vmax - vprev);
    }

    /// Update, warm start, solve; true if OSQP reports it solved.
    pub fn solve(&mut self) -> bool {
        self.prob.update_lin_cost(&self.q);
        self.prob.update_bounds(&self.l, &self.u);
        self.prob.warm_start(&self.x_prev, &self.y_prev);
        match self.prob.solve() {
            Status::Solved(sol) => {
                self.x.copy_from_slice(sol.x());
                self.y.copy_from_slice(sol.y());
                true
            }
            _ => false,
        }
    }

    /// The next instance warm-starts from this one's solution.
    pub fn keep_solution(&mut self) {
        self.x_prev.copy_from_slice(&self.x);
        self.y_prev.copy_from_slice(&self.y);
    }

    pub fn x(&self) -> &[f64] {
        &self.x
    }
}
