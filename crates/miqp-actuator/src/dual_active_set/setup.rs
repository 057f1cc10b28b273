//! Problem setup of the dual active-set solver: the validation of a
//! problem and the cache of its matrices (`H = RᵀR`, `R⁻¹`, `H⁻¹`, the
//! normalised rows `M`, their primal directions `P = M R⁻ᵀ` and the Gram
//! columns `M Mᵀ`), refreshed only when the matrices change, and per solve
//! the right-hand sides `d` of the least-distance problem. The iteration
//! that works on them is in `iteration.rs`.

use super::{row_activities, QpSolver};
use crate::qp::{capacity, QpError, QpProblem, QpStatus, QpVectors, WarmStart};
use dense_kernels::{axpy, cholesky_in_place, dot_serial_tail};

impl QpSolver {
    /// Validates `problem` and refreshes the cache; nothing changes on `Err`.
    pub(super) fn prepare(
        &mut self,
        p: &QpProblem<'_>,
        warm: WarmStart<'_>,
    ) -> Result<(), QpError> {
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

    /// `H = RᵀR`, then `R⁻¹`; `false` when a pivot is not positive enough.
    pub(super) fn factor_hessian(&mut self) -> bool {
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
    pub(super) fn build_rows(&mut self) {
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
        self.mirrored = mirrored_rows(&self.a_key[me * n..(me + m) * n], m);
        // P_j = R⁻¹ m_j = H⁻¹ a_j / ‖R⁻ᵀa_j‖: x = −H⁻¹f − Pᵀλ;
        // R⁻¹ m_j = Σ_k m_jk (column k of R⁻¹, entries 0..=k), the columns
        // first copied out of the row-major R⁻¹ (into `r`, no longer needed)
        for k in 0..n {
            for i in 0..=k {
                self.r[k * n + i] = self.rinv[i * n + k];
            }
        }
        for j in 0..self.nc() {
            let pj = &mut self.prow[j * n..(j + 1) * n];
            pj.iter_mut().for_each(|v| *v = 0.0);
            for (k, &mjk) in self.mrow[j * n..(j + 1) * n].iter().enumerate() {
                if mjk != 0.0 {
                    axpy(mjk, &self.r[k * n..k * n + k + 1], &mut pj[..=k]);
                }
            }
        }
        self.gram_ok.iter_mut().for_each(|v| *v = false);
    }

    pub(super) fn gram_cached(&self) -> bool {
        !self.gram.is_empty()
    }

    /// Column `j` of the Gram matrix `M Mᵀ` (all constraints), computed on
    /// first use after the rows changed; entries of columns already formed
    /// are taken from them (symmetry). Each entry has one formula whichever
    /// of its two columns is formed first ([`QpSolver::gram_entry`]), so the
    /// matrix, and every solve, is the same bit for bit whatever the order
    /// in which rows entered earlier working sets: a solver restored with
    /// the same matrices and warm start (a controller loaded from its saved
    /// state) solves exactly as the one that ran all along.
    pub(super) fn gram_column(&mut self, j: usize) -> &[f64] {
        let nc = self.nc();
        let s = self.gs;
        if !self.gram_ok[j] {
            for i in 0..nc {
                self.gram[i + j * s] = if self.gram_ok[i] {
                    self.gram[j + i * s]
                } else {
                    self.gram_entry(i, j)
                };
            }
            self.gram_ok[j] = true;
        }
        &self.gram[j * s..j * s + nc]
    }

    /// `m_iᵀm_j`, symmetric in `i`, `j` bit for bit: of two general rows the
    /// dot product (its terms commute exactly); with a bound row
    /// `m_b = ∓R⁻ᵀe_v/‖R⁻ᵀe_v‖` (the one of larger index if both are) from the
    /// other row's `P = R⁻¹m`: `m_bᵀm_o = ∓P_ov/‖R⁻ᵀe_v‖`.
    fn gram_entry(&self, i: usize, j: usize) -> f64 {
        let n = self.n;
        let lo = self.m_eq + self.m;
        let (b, o) = if i >= j { (i, j) } else { (j, i) };
        if b < lo {
            self.dot_row(o, &self.mrow[b * n..(b + 1) * n])
        } else if b < lo + n {
            -self.inv_norm[b] * self.prow[o * n + b - lo]
        } else {
            self.inv_norm[b] * self.prow[o * n + b - lo - n]
        }
    }

    pub(super) fn dot_row(&self, j: usize, y: &[f64]) -> f64 {
        let n = self.n;
        dot_serial_tail(&self.mrow[j * n..(j + 1) * n], y)
    }

    /// The right-hand sides of the least-distance problem, the slacks at
    /// the unconstrained minimiser `x_u = −H⁻¹f` scaled by the rows' norms,
    /// `d_j = (b_j − a_jᵀx_u)/‖R⁻ᵀa_j‖` (`= b_j/‖R⁻ᵀa_j‖ + P_j f`): `x_u`
    /// (`O(n²)`, kept in `xu` for the primal point of the solve), the
    /// activities `a_jᵀx_u` of the equality and general rows into `act`
    /// (`O(m·n)`; the a-posteriori check of a solve that ends at `x_u` takes
    /// them), and the bound rows from `x_u` alone (`O(n)`, where `P f` for all
    /// rows cost `O((m+2n)·n)`). Returns a status only when a zero row is
    /// infeasible on its own.
    /// `keep`: `x_u` stays valid for
    /// [`RhsChange::BoundsOnly`](super::RhsChange::BoundsOnly) solves.
    pub(super) fn scaled_slacks(&mut self, p: &QpVectors<'_>, keep: bool) -> Option<QpStatus> {
        let n = self.n;
        let (me, m) = (self.m_eq, self.m);
        let lo = me + m;
        self.d_rows_current = false;
        self.half_fhf_current = false;
        let xu = &mut self.xu[..n];
        let mut cols = self.hinv[..n * n].chunks_exact(n).zip(p.f);
        // `0 − f_0 (H⁻¹)_{:,0}` first: the sums from zero, without a pass to clear
        if let Some((col, &f0)) = cols.next() {
            xu.iter_mut().zip(col).for_each(|(x, c)| *x = 0.0 + -f0 * c);
        }
        for (col, &fc) in cols {
            axpy(-fc, col, xu);
        }
        row_activities(
            &self.a_key,
            (n, me, m),
            self.mirrored,
            xu,
            &mut self.act[..lo],
        );
        self.act_at_xu = true;
        let (d_eq, d) = self.d[..lo].split_at_mut(me);
        let (inv_eq, inv) = self.inv_norm[..lo].split_at(me);
        let (act_eq, act) = self.act[..lo].split_at(me);
        // b = +∞ (an absent row) gives d = +∞
        for (d, inv, b, act) in [(d_eq, inv_eq, p.b_eq, act_eq), (d, inv, p.b, act)] {
            for (((dj, ij), bj), aj) in d.iter_mut().zip(inv).zip(b).zip(act) {
                *dj = (bj - aj) * ij;
            }
        }
        self.bound_slacks(p);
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
                    let nc = self.nc();
                    self.cert[..nc].fill(0.0);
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
    /// `x_u` and the bounds of `p`: `(x_u,i − lb_i)/‖R⁻ᵀe_i‖` and `(ub_i −
    /// x_u,i)/‖R⁻ᵀe_i‖` (an absent bound gives `+∞`); alone, for a solve that
    /// changes only bounds.
    #[inline]
    pub(super) fn bound_slacks(&mut self, p: &QpVectors<'_>) {
        let n = self.n;
        let lo = self.m_eq + self.m;
        let (dl, du) = self.d[lo..lo + 2 * n].split_at_mut(n);
        let xu = &self.xu[..n];
        // the lower and upper rows of a variable have the same norm
        let inv = &self.inv_norm[lo..lo + n];
        match p.lb {
            Some(lb) => {
                for (((d, &x), &l), &i) in dl.iter_mut().zip(xu).zip(&lb[..n]).zip(inv) {
                    *d = (x - l) * i;
                }
            }
            None => dl.fill(f64::INFINITY),
        }
        match p.ub {
            Some(ub) => {
                for (((d, &x), &u), &i) in du.iter_mut().zip(xu).zip(&ub[..n]).zip(inv) {
                    *d = (u - x) * i;
                }
            }
            None => du.fill(f64::INFINITY),
        }
    }
}

/// `m/2` when the second half of the `m` column-major rows `a` is the
/// negation of the first (a two-sided row `l <= a_jᵀx <= u` written as
/// two; a zero of either sign is its own negation: its products add nothing
/// to a nonzero sum and leave a zero one `+0`), else 0: the activities and
/// slacks of the second half are those of the first, negated.
pub(super) fn mirrored_rows(a: &[f64], m: usize) -> usize {
    let h = m / 2;
    let mirror = h > 0
        && m % 2 == 0
        && a.chunks_exact(m)
            .all(|col| col[..h].iter().zip(&col[h..]).all(|(x, y)| -x == *y));
    if mirror {
        h
    } else {
        0
    }
}

/// `Err` when a warm-start index is outside `0..total`.
pub(super) fn check_warm_start(warm: WarmStart<'_>, total: usize) -> Result<(), QpError> {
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
