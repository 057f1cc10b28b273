//! The numeric iteration of the dual active-set solver on the data that
//! `setup.rs` prepared: the working set's `L D Lᵀ` factor and its updates,
//! the dual steps from a cold or warm start to an optimal working set or a
//! Farkas certificate, and the a-posteriori check of the point it accepts.

use super::{row_activities, QpSolver, RhsChange};
use crate::qp::{QpProblem, QpStatus, QpVectors, WarmStart};
use dense_kernels::{axpy, axpy_to, dot_serial_tail};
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

/// Below this differenced pivot, dependence is decided by the directly
/// formed projection residual instead.
const AMBIGUOUS_PIVOT: f64 = 1e-6;

/// The a-posteriori check accepts a violation of constraint `j` up to this
/// fraction of its scale `1 + |b_j| + Σ_i |a_ji x_i|` (the rounding of a
/// consistent solve is some `ε · cond`, below 1e-9 of that scale on the GPC
/// problems; an actuator does not notice a millionth of its range).
const ACCEPT_TOL: f64 = 1e-6;

impl QpSolver {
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
        self.clear_aside();
        let k = self.ldl.len();
        self.in_w[self.work[pos]] = false;
        self.ldl.remove(pos);
        for t in pos..k - 1 {
            self.work[t] = self.work[t + 1];
            self.lam[t] = self.lam[t + 1];
        }
    }

    /// Sets aside row `j`: it does not enter while the working set stays.
    fn set_aside(&mut self, j: usize) {
        self.aside[j] = true;
        self.aside_rows[self.n_aside] = j;
        self.n_aside += 1;
    }

    /// The working set changed: every row may enter again.
    fn clear_aside(&mut self) {
        for &j in &self.aside_rows[..self.n_aside] {
            self.aside[j] = false;
        }
        self.n_aside = 0;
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

    pub(super) fn run(
        &mut self,
        p: &QpVectors<'_>,
        warm: WarmStart<'_>,
        change: RhsChange,
    ) -> QpStatus {
        let n = self.n;
        self.iterations = 0;
        self.cut_off = false;
        // a restored λ holds while the rows of its set keep their d
        let mut given = std::mem::take(&mut self.lam_given);
        // A warm start from the last optimal active set keeps its factor;
        // one given as a set is factored afresh, so that its solve does not
        // depend on the solves before (a factor updated through them differs
        // in its rounding from one built from the set).
        let mut keep = self.factor_current && matches!(warm, WarmStart::Previous);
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
            match self.iterate(std::mem::take(&mut given), p, restarts == MAX_REFACTOR) {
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
    /// is judged on `b_eq` itself, not on `d = (b − A x_u)/‖·‖`, whose entries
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
    /// rounding (refactor). `set_aside` (the last refactorisation's run):
    /// a dependent row that proves no violation is set aside instead of
    /// refactoring (module docs, *Degenerate vertices*).
    fn iterate(&mut self, mut given: bool, p: &QpVectors<'_>, set_aside: bool) -> Option<QpStatus> {
        let me = self.m_eq;
        let nc = self.nc();
        let st = self.settings;
        let k0 = self.ldl.len();
        // d (a new solve's) or the loaded rows differ from the last solve's
        self.ldl.forget_forward();
        if !given {
            self.lam[..k0].iter_mut().for_each(|l| *l = 0.0);
        }
        self.clear_aside();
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
                    let cancel = self.last_r2.sqrt() <= st.null_tol * p1;
                    if dp < -st.null_tol * scale && cancel {
                        return Some(self.finish_infeasible(k));
                    }
                    // The new row is `m_j = Σ q_t m_{w_t}`, so its slack is
                    // `dᵀp − qᵀs_W`: with the working rows met (`s_W` at
                    // rounding level), `dᵀp` not below the noise says the row
                    // is met, and its computed violation is `qᵀs_W`, the
                    // working rows' residual carried through `q` (seed
                    // 3576849788407879106 of qp_properties, a degenerate
                    // vertex of 13 rows in R¹²: `dᵀp = +8.1e-13`, `‖q‖₁ =
                    // 8.6e3`, slack −4.8e-9 against `primal_tol` 1e-9). The
                    // step along `p` would move neither `z` nor the dual
                    // objective (`G p = 0`, `dᵀp ≈ 0`). A drifted factor
                    // shows the same way, so refactoring comes first; when
                    // the last refactored factor finds the same row again,
                    // set it aside at this working set (see the module docs).
                    if set_aside && cancel && k > self.n {
                        self.ldl.pop();
                        let j = self.work[k - 1];
                        self.in_w[j] = false;
                        self.set_aside(j);
                        singular = false;
                        continue;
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
                        self.clear_aside();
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
                let (d, work) = (&self.d, &self.work);
                self.ldl
                    .solve_kept(|t| -d[work[t]], &mut self.lam_star[..k]);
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
                if s < smin && !self.in_w[j] && !self.aside[j] {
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
                // (at x = x_u, bit for bit, the activities are at hand)
                if k > 0 || !self.act_at_xu {
                    self.own_activities();
                }
                let (meets, worst) = self.scan(p, &self.x[..self.n], true);
                match worst {
                    None => return Some(self.verified(p, meets)),
                    Some(j) => {
                        self.factor_current = false;
                        self.n_active = 0;
                        jmin = j;
                    }
                }
            }
            singular = self.push_checked(jmin);
            self.in_w[jmin] = true;
            if !singular {
                self.clear_aside();
            }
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
    /// of the working rows, `s = d + g`, `g = Σ_t λ_t M m_{w_t}` (no `z`),
    /// with `g` formed only for the rows that are not the negation of
    /// another (a mirrored general row, the solver's `mirrored`, and every
    /// lower bound row `−m_{ub,i}` take `s = d − g` of their partner):
    /// `O((m_eq + m − mirrored + n)·k)`, for `k < 3` columns `s = d + Σ_t
    /// λ_t M m_{w_t}` directly; else from the rows (`O(nc·n)`).
    fn slacks(&mut self, k: usize) {
        let nc = self.nc();
        if k == 0 {
            return;
        }
        if self.gram_cached() && k < 3 {
            // two columns or one: `g` and the pass that adds it to `d`
            // would cost more than they save
            let s = self.gs;
            let slack = &mut self.slack[..nc];
            let (w0, l0) = (self.work[0], self.lam[0]);
            axpy_to(l0, &self.gram[w0 * s..w0 * s + nc], &self.d[..nc], slack);
            for (&w, &l) in self.work[1..k].iter().zip(&self.lam[1..k]) {
                axpy(l, &self.gram[w * s..w * s + nc], slack);
            }
        } else if self.gram_cached() {
            let (n, lo) = (self.n, self.m_eq + self.m);
            let (own, up) = (lo - self.mirrored, lo + n);
            let s = self.gs;
            let (g_own, g_up) = self.gsum[..nc].split_at_mut(up);
            let (g_own, g_up) = (&mut g_own[..own], &mut g_up[..n]);
            let (work, lam) = (&self.work[..k], &self.lam[..k]);
            combine_columns(&self.gram, s, work, lam, 0, g_own);
            combine_columns(&self.gram, s, work, lam, up, g_up);
            let (d, slack) = (&self.d[..nc], &mut self.slack[..nc]);
            let (d_own, d_rest) = d.split_at(own);
            let (d_mirror, d_bounds) = d_rest.split_at(lo - own);
            let (d_lo, d_up) = d_bounds.split_at(n);
            let (s_own, s_rest) = slack.split_at_mut(own);
            let (s_mirror, s_bounds) = s_rest.split_at_mut(lo - own);
            let (s_lo, s_up) = s_bounds.split_at_mut(n);
            add_to(d_own, g_own, 1.0, s_own);
            add_to(d_mirror, &g_own[own - self.mirrored..], -1.0, s_mirror);
            add_to(d_lo, g_up, -1.0, s_lo);
            add_to(d_up, g_up, 1.0, s_up);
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

    /// `x = R⁻¹(z − R⁻ᵀf) = x_u − Σ_t λ_t P_{w_t}` (4.80 mapped back) and
    /// the multipliers in [`ConstraintIndex`] numbering.
    fn finish_optimal(&mut self, k: usize) {
        let n = self.n;
        let nc = self.nc();
        let x = &mut self.x[..n];
        x.copy_from_slice(&self.xu[..n]);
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
    /// The a-posteriori check of a point the iteration accepted (`meets`:
    /// [`QpSolver::scan`]'s verdict on it): Optimal only when `x` and the
    /// objective are finite and `x` meets every equality, row and bound of
    /// the original data to [`ACCEPT_TOL`] of its scale, the working rows
    /// with equality. The iteration judges feasibility in the
    /// least-distance metric, where a row is met to `primal_tol ·
    /// ‖R⁻ᵀa‖` in its own units and `x = −H⁻¹f − Pᵀλ` cancels terms as
    /// large as `|H⁻¹f|` and `‖λ‖₁ max|P|`; when that loses a working row
    /// beyond the iteration's tolerance ([`QpSolver::working_rows_met`]) or
    /// any row beyond the check's, one refinement step on the active rows
    /// ([`QpSolver::refine_primal`]) recovers it, else the status is
    /// [`QpStatus::NumericalFailure`], never a wrong Optimal. (A GPC with
    /// multipliers of ~1e7 had `x` on a rate bound off by 1.2e-9, met to
    /// 1e-16 after the step: tests/explore_regressions.rs.)
    fn verified(&mut self, p: &QpVectors<'_>, mut meets: bool) -> QpStatus {
        let refined = self.n_aside > 0 || !self.working_rows_met(p);
        if refined {
            meets = self.refined_meets(p);
        }
        if meets || (!refined && self.refined_meets(p)) {
            return QpStatus::Optimal;
        }
        self.n_active = 0;
        self.factor_current = false;
        QpStatus::NumericalFailure
    }

    /// [`QpSolver::refine_primal`], then the check of the refined `x`.
    fn refined_meets(&mut self, p: &QpVectors<'_>) -> bool {
        self.refine_primal(p);
        self.own_activities();
        self.scan(p, &self.x[..self.n], true).0
    }

    /// Whether `x` meets every working row to the iteration's own
    /// tolerance, `|b_w − a_wᵀx| <= primal_tol · ‖R⁻ᵀa_w‖` (`primal_tol` in
    /// the least-distance metric, mapped to the row's units); the rows'
    /// activities at `x` are in `act`.
    fn working_rows_met(&self, p: &QpVectors<'_>) -> bool {
        let x = &self.x[..self.n];
        self.work[..self.ldl.len()]
            .iter()
            .all(|&w| self.residual(p, w, x).abs() * self.inv_norm[w] <= self.settings.primal_tol)
    }

    /// `act` at the solver's own `x` ([`row_activities`]).
    fn own_activities(&mut self) {
        let (n, me, m) = (self.n, self.m_eq, self.m);
        row_activities(
            &self.a_key,
            (n, me, m),
            self.mirrored,
            &self.x[..n],
            &mut self.act,
        );
        self.act_at_xu = false;
    }

    /// `b_j − a_jᵀx` of constraint `j` (any kind, [`ConstraintIndex`]
    /// numbering; a lower bound is the row `−x_i <= −lb_i`) at `x`; `+∞`
    /// for an absent one (never `∞ − ∞`). The activities of the equality
    /// and general rows at `x` are those in `act`.
    fn residual(&self, p: &QpVectors<'_>, j: usize, x: &[f64]) -> f64 {
        let (n, me, lo) = (self.n, self.m_eq, self.m_eq + self.m);
        let (rhs, act) = if j < lo {
            let rhs = if j < me { p.b_eq[j] } else { p.b[j - me] };
            (rhs, self.act[j])
        } else if j < lo + n {
            let i = j - lo;
            (-p.lb.map_or(f64::NEG_INFINITY, |l| l[i]), -x[i])
        } else {
            let i = j - lo - n;
            (p.ub.map_or(f64::INFINITY, |u| u[i]), x[i])
        };
        if rhs == f64::INFINITY {
            rhs
        } else {
            rhs - act
        }
    }

    /// Whether `x` (finite, with a finite objective) meets each constraint
    /// `j` of the matrices held and the vectors `p` to `ACCEPT_TOL · (1 +
    /// |b_j| + Σ_i |a_ji x_i|)` (equalities with equality); a NaN or an
    /// overflowing scale fails. Branch-and-bound's check of its points once
    /// their binaries are written exactly.
    pub(crate) fn meets(&mut self, p: &QpVectors<'_>, x: &[f64]) -> bool {
        let (n, me, m) = (self.n, self.m_eq, self.m);
        row_activities(
            &self.a_key,
            (n, me, m),
            self.mirrored,
            &x[..n],
            &mut self.act,
        );
        self.act_at_xu = false;
        self.scan(p, x, false).0
    }

    /// One pass over the constraints at `x`, whose row activities are in
    /// `act`: whether `x` meets them all as [`QpSolver::meets`] states
    /// (with `working_tight`, also the working rows with equality:
    /// complementarity, where cancellation in `x` shows first, issue 17:
    /// `x = 0` inside the box `[−1, 1]` where the lower bound was active),
    /// and the inequality or bound outside the working set that `x`
    /// violates most relative to that tolerance, when one exceeds it
    /// (equalities are all in the working set or dropped as redundant; zero
    /// rows were decided alone). A backlash MIQP of chapter 5, `‖R⁻ᵀa‖ ≈
    /// 2500`, had rows met to 2.2e-6 where the check asks 1.9e-6.
    ///
    /// The verdicts are those of the full tolerance at every row; its
    /// `Σ_i |a_ji x_i|` is formed only for a row not already met without it
    /// ([`Scan::row`]), so an accepted point costs one pass over `act`.
    fn scan(&self, p: &QpVectors<'_>, x: &[f64], working_tight: bool) -> (bool, Option<usize>) {
        let (n, me, m) = (self.n, self.m_eq, self.m);
        let lo = me + m;
        let x = &x[..n];
        // Within 1e100, every Σ_i |a_ji x_i| (at most n·1e150 with the data
        // in the domain, `DATA_MAX = 1e50`) and the tolerance are finite.
        let bounded = x.iter().fold(true, |ok, v| ok & (v.abs() <= 1e100));
        let in_w = &self.in_w[..lo + 2 * n];
        let bounds = [(-1.0, p.lb, lo), (1.0, p.ub, lo + n)];
        // The common case first, in one pass without branches: every row met
        // without its `Σ_i |a_ji x_i|` ([`met_without_mag`]; an absent row,
        // `b_j = +∞` outside the working set, counts as met).
        if bounded {
            let fold = |ok: bool, (rhs, act, tight)| ok & met_without_mag(rhs, act, tight);
            let eq = p.b_eq.iter().zip(&self.act[..me]);
            let general = p.b.iter().zip(&self.act[me..lo]).zip(&in_w[me..lo]);
            let mut quiet = eq.map(|(&b, &a)| (b, a, true)).fold(true, fold)
                & general
                    .map(|((&b, &a), &w)| (b, a, working_tight && w))
                    .fold(true, fold);
            for (sign, bounds, first) in bounds {
                if let Some(bounds) = bounds {
                    let rows = bounds.iter().zip(x).zip(&in_w[first..first + n]);
                    quiet &= rows
                        .map(|((&b, &xi), &w)| (sign * b, sign * xi, working_tight && w))
                        .fold(true, fold);
                }
            }
            if quiet {
                return (true, None);
            }
        }
        let mut s = Scan {
            bounded,
            ok: bounded || x.iter().all(|v| v.is_finite()),
            worst: 1.0,
            row: None,
        };
        // Σ_i |a_ji x_i| of row `r` of the column-major `a` of `rows` rows
        let mag = |a: &[f64], rows: usize, r: usize| {
            (0..n).fold(0.0, |g, i| g + (a[r + i * rows] * x[i]).abs())
        };
        let (a_eq, a) = self.a_key[..lo * n].split_at(me * n);
        for (j, (&rhs, &act)) in p.b_eq.iter().zip(&self.act[..me]).enumerate() {
            if rhs != f64::INFINITY {
                s.row(j, rhs, act, true, false, || mag(a_eq, me, j));
            }
        }
        let general =
            p.b.iter()
                .zip(&self.act[me..lo])
                .zip(&self.inv_norm[me..lo]);
        for (r, ((&rhs, &act), &inv)) in general.enumerate() {
            let j = me + r;
            if rhs != f64::INFINITY {
                let candidate = !in_w[j] && !self.aside[j] && inv != 0.0;
                let tight = working_tight && in_w[j];
                s.row(j, rhs, act, tight, candidate, || mag(a, m, r));
            }
        }
        for (sign, bounds, first) in bounds {
            let Some(bounds) = bounds else { continue };
            for ((&bi, &xi), (i, &w)) in bounds
                .iter()
                .zip(x)
                .zip(in_w[first..first + n].iter().enumerate())
            {
                let rhs = sign * bi;
                if rhs != f64::INFINITY {
                    let candidate = !w && !self.aside[first + i];
                    s.row(
                        first + i,
                        rhs,
                        sign * xi,
                        working_tight && w,
                        candidate,
                        || xi.abs(),
                    );
                }
            }
        }
        (s.ok && (bounded || self.objective_finite(x)), s.row)
    }

    /// Whether `½xᵀHx + fᵀx` is finite at `x`. (Within `max|x_i| <= 1e100`
    /// it always is, with `H` and `f` in the data domain: every term and
    /// partial sum is below `n²·1e250`, far inside the `f64` range.)
    fn objective_finite(&self, x: &[f64]) -> bool {
        let n = self.n;
        let h = QpProblem::new(&self.h_key[..n * n], &self.f_copy[..n]);
        h.objective(&x[..n]).is_finite()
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
            self.g[t] = self.residual(p, w, &self.x[..n]) * self.inv_norm[w];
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

/// The verdict of [`QpSolver::scan`] so far: whether every row was met,
/// and the candidate row of largest violation ratio above 1.
struct Scan {
    bounded: bool,
    ok: bool,
    worst: f64,
    row: Option<usize>,
}

impl Scan {
    /// Row `j` with right-hand side `rhs` (finite) and activity `act`
    /// (`mag`: its `Σ_i |a_ji x_i|`), `tight`: to be met with equality,
    /// `candidate`: may enter the working set. At a bounded `x` a row whose
    /// excess is within `ACCEPT_TOL · (1 + |b_j|)` needs no `mag`: the full
    /// tolerance, rounded monotonically from a larger sum, is at least that,
    /// so the row is met, and its violation ratio `−resid / tol <= excess /
    /// tol <= 1` makes it no candidate.
    #[inline(always)]
    fn row(
        &mut self,
        j: usize,
        rhs: f64,
        act: f64,
        tight: bool,
        candidate: bool,
        mag: impl FnOnce() -> f64,
    ) {
        if self.bounded && met_without_mag(rhs, act, tight) {
            return;
        }
        let resid = rhs - act;
        let excess = if tight { resid.abs() } else { -resid };
        let tol = ACCEPT_TOL * (1.0 + rhs.abs() + mag());
        self.ok &= !(excess.is_nan() || !tol.is_finite() || excess > tol);
        if candidate {
            let ratio = -resid / tol;
            if ratio > self.worst {
                self.worst = ratio;
                self.row = Some(j);
            }
        }
    }
}

/// Whether a row with right-hand side `rhs` and activity `act` is met
/// (`tight`: with equality) within `ACCEPT_TOL · (1 + |b_j|)`, the part of
/// [`QpSolver::meets`]'s tolerance without `Σ_i |a_ji x_i|`.
#[inline(always)]
fn met_without_mag(rhs: f64, act: f64, tight: bool) -> bool {
    let resid = rhs - act;
    let excess = if tight { resid.abs() } else { -resid };
    excess <= ACCEPT_TOL * (1.0 + rhs.abs())
}

/// `y = Σ_t λ_t G[from.., w_t]` over the length of `y`, the Gram columns
/// `G[.., w]` at `w · gs` of `gram`: four columns per pass over `y` (a
/// quarter of its loads and stores), `(λ₀c₀ + λ₁c₁) + (λ₂c₂ + λ₃c₃)` added
/// per pass, the last `k mod 4` columns one by one.
fn combine_columns(
    gram: &[f64],
    gs: usize,
    work: &[usize],
    lam: &[f64],
    from: usize,
    y: &mut [f64],
) {
    let len = y.len();
    let col = |w: usize| &gram[w * gs + from..w * gs + from + len];
    y.fill(0.0);
    let (mut ws, mut ls) = (work.chunks_exact(4), lam.chunks_exact(4));
    for (w, l) in (&mut ws).zip(&mut ls) {
        let (c0, c1, c2, c3) = (col(w[0]), col(w[1]), col(w[2]), col(w[3]));
        for ((((yi, a), b), c), d) in y.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
            *yi += (l[0] * a + l[1] * b) + (l[2] * c + l[3] * d);
        }
    }
    for (&w, &l) in ws.remainder().iter().zip(ls.remainder()) {
        axpy(l, col(w), y);
    }
}

/// `s = d + sign · g` over the length of `s` (`sign` ±1: an exact negation).
#[inline(always)]
fn add_to(d: &[f64], g: &[f64], sign: f64, s: &mut [f64]) {
    let (d, g) = (&d[..s.len()], &g[..s.len()]);
    for ((si, di), gi) in s.iter_mut().zip(d).zip(g) {
        *si = di + sign * gi;
    }
}
