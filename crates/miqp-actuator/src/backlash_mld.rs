//! Backlash over a control horizon as mixed-logical constraints (Bemporad &
//! Morari's MLD form; DESIGN.md "Backlash compensation as a mixed-integer
//! QP"), and the GPC cost through it.
//!
//! Variables, for moves `i = 0 … hc−1` (`n = 4·hc`):
//! `x = [u_c(0..hc), u_a(0..hc), δ↑(0..hc), δ↓(0..hc)]`, the commands, the
//! actuator outputs and the mode binaries. With `R = u_max − u_min`, the
//! big-M constants are the exact ranges of the expressions they relax:
//! `M₁ = R + w/2` for `|u_a − u_c ± w/2|`, `R` for `|u_a(i) − u_a(i−1)|`,
//! `M₃ = max(R − w/2, 0)` for `|u_c(i) − u_a(i−1)| − w/2`. Rows per move:
//!
//! ```text
//! δ↑ + δ↓ <= 1
//! up:      u_a = u_c − w/2  (two rows, ±, relaxed by M₁(1−δ↑)),  u_a(i−1) − u_a(i) <= R(1−δ↑)
//! down:    u_a = u_c + w/2  (two rows, ±, relaxed by M₁(1−δ↓)),  u_a(i) − u_a(i−1) <= R(1−δ↓)
//! neither: |u_a(i) − u_a(i−1)| <= R(δ↑+δ↓),  |u_c(i) − u_a(i−1)| <= w/2 + M₃(δ↑+δ↓)
//! rate:    |u_c(i) − u_c(i−1)| <= du_max
//! ```
//!
//! plus the bounds `u_c, u_a ∈ [u_min, u_max]`, `δ ∈ [0, 1]`. For a fixed
//! command sequence in the limits exactly one output sequence is feasible,
//! the one of [`crate::Backlash`] (up, down and neither cover all commands
//! and agree where they meet).

use crate::actuator::ActuatorError;

/// Rows of [`BacklashMld`] per move.
pub const ROWS_PER_MOVE: usize = 13;

/// The backlash MLD constraints over `hc` moves.
///
/// ```
/// use miqp_actuator::BacklashMld;
/// let mld = BacklashMld::new(2, 0.0, 1.0, 0.04, 0.1).unwrap();
/// assert_eq!((mld.n(), mld.m()), (8, 26));
/// let mut bins = [0; 4];
/// mld.binaries_to(&mut bins);
/// assert_eq!(bins, [4, 5, 6, 7]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BacklashMld {
    hc: usize,
    u_min: f64,
    u_max: f64,
    w: f64,
    du_max: f64,
}

impl BacklashMld {
    /// `hc >= 1` moves, limits `[u_min, u_max]`, dead band `w`, command rate
    /// limit `du_max` (may be `INFINITY`).
    pub fn new(
        hc: usize,
        u_min: f64,
        u_max: f64,
        w: f64,
        du_max: f64,
    ) -> Result<Self, ActuatorError> {
        if !(u_min.is_finite() && u_max.is_finite() && u_min < u_max) {
            return Err(ActuatorError::Limits);
        }
        if !(w.is_finite() && w >= 0.0 && w < u_max - u_min) {
            return Err(ActuatorError::Parameter { what: "w" });
        }
        if du_max.is_nan() || du_max <= 0.0 {
            return Err(ActuatorError::Parameter { what: "du_max" });
        }
        if hc == 0 {
            return Err(ActuatorError::Parameter { what: "hc" });
        }
        Ok(Self {
            hc,
            u_min,
            u_max,
            w,
            du_max,
        })
    }

    /// Number of variables `4·hc`.
    pub fn n(&self) -> usize {
        4 * self.hc
    }
    /// Number of rows `13·hc`.
    pub fn m(&self) -> usize {
        ROWS_PER_MOVE * self.hc
    }
    /// Index of `u_c(i)`.
    pub fn command(&self, i: usize) -> usize {
        i
    }
    /// Index of `u_a(i)`.
    pub fn output(&self, i: usize) -> usize {
        self.hc + i
    }
    /// Index of `δ↑(i)`.
    pub fn up(&self, i: usize) -> usize {
        2 * self.hc + i
    }
    /// Index of `δ↓(i)`.
    pub fn down(&self, i: usize) -> usize {
        3 * self.hc + i
    }

    /// The binary indices (`2hc` of them) into `out`.
    pub fn binaries_to(&self, out: &mut [usize]) {
        for (t, o) in out.iter_mut().enumerate().take(2 * self.hc) {
            *o = 2 * self.hc + t;
        }
    }

    /// Bounds `u_c, u_a ∈ [u_min, u_max]`, `δ ∈ [0, 1]`.
    pub fn bounds_to(&self, lb: &mut [f64], ub: &mut [f64]) -> Result<(), ActuatorError> {
        let n = self.n();
        if lb.len() != n || ub.len() != n {
            return Err(ActuatorError::Buffer { what: "lb/ub" });
        }
        let h2 = 2 * self.hc;
        lb[..h2].iter_mut().for_each(|v| *v = self.u_min);
        ub[..h2].iter_mut().for_each(|v| *v = self.u_max);
        lb[h2..].iter_mut().for_each(|v| *v = 0.0);
        ub[h2..].iter_mut().for_each(|v| *v = 1.0);
        Ok(())
    }

    /// The rows `A x <= b` (column-major `a`, `m×n`) given the last command
    /// `u_c(−1)` and output `u_a(−1)`.
    pub fn rows_to(
        &self,
        u_c_prev: f64,
        u_a_prev: f64,
        a: &mut [f64],
        b: &mut [f64],
    ) -> Result<(), ActuatorError> {
        let (n, m) = (self.n(), self.m());
        if a.len() != m * n || b.len() != m {
            return Err(ActuatorError::Buffer { what: "a/b" });
        }
        if !(u_c_prev.is_finite() && u_a_prev.is_finite()) {
            return Err(ActuatorError::Buffer { what: "u_prev" });
        }
        a.iter_mut().for_each(|v| *v = 0.0);
        let h = 0.5 * self.w;
        let r = self.u_max - self.u_min;
        let m1 = r + h;
        let m3 = (r - h).max(0.0);
        // per row: coefficients of u_c(i), u_a(i), δ↑(i), δ↓(i), u_a(i−1),
        // u_c(i−1), and the right-hand side (the rows of the module doc)
        #[rustfmt::skip]
        let rows: [[f64; 7]; ROWS_PER_MOVE] = [
            [ 0.0,  0.0,  1.0,  1.0,  0.0,  0.0, 1.0],
            [-1.0,  1.0,  m1,   0.0,  0.0,  0.0, m1 - h],
            [ 1.0, -1.0,  m1,   0.0,  0.0,  0.0, m1 + h],
            [ 0.0, -1.0,  r,    0.0,  1.0,  0.0, r],
            [-1.0,  1.0,  0.0,  m1,   0.0,  0.0, m1 + h],
            [ 1.0, -1.0,  0.0,  m1,   0.0,  0.0, m1 - h],
            [ 0.0,  1.0,  0.0,  r,   -1.0,  0.0, r],
            [ 0.0,  1.0, -r,   -r,   -1.0,  0.0, 0.0],
            [ 0.0, -1.0, -r,   -r,    1.0,  0.0, 0.0],
            [ 1.0,  0.0, -m3,  -m3,  -1.0,  0.0, h],
            [-1.0,  0.0, -m3,  -m3,   1.0,  0.0, h],
            [ 1.0,  0.0,  0.0,  0.0,  0.0, -1.0, self.du_max],
            [-1.0,  0.0,  0.0,  0.0,  0.0,  1.0, self.du_max],
        ];
        for i in 0..self.hc {
            let cols = [self.command(i), self.output(i), self.up(i), self.down(i)];
            for (row, c) in rows.iter().enumerate() {
                let at = ROWS_PER_MOVE * i + row;
                for (&col, &v) in cols.iter().zip(c) {
                    a[at + col * m] += v;
                }
                let (prev_a, prev_c) = (c[4], c[5]);
                // terms in u_a(i−1) and u_c(i−1): variables, or constants for i = 0
                b[at] = if i == 0 {
                    c[6] - (prev_a * u_a_prev + prev_c * u_c_prev)
                } else {
                    a[at + self.output(i - 1) * m] += prev_a;
                    a[at + self.command(i - 1) * m] += prev_c;
                    c[6]
                };
            }
        }
        Ok(())
    }

    /// The GPC cost through the backlash: with `Δv(i) = K (u_a(i) − u_a(i−1))`
    /// (K the local slope of the static nonlinearity, DESIGN.md),
    ///
    /// ```text
    /// J = ½ Δvᵀ H_g Δv + f_gᵀ Δv + ½ρ Σ (u_c(i) − u_c(i−1))² + ½ε Σ (δ² − δ)
    /// ```
    ///
    /// into `h` (`n×n`, column-major) and `f` (constants dropped). The ρ term
    /// (command movement) and the ε term make `H` positive definite; the ε
    /// term vanishes at every binary point, so it leaves the MIQP optimum
    /// unchanged.
    #[allow(clippy::too_many_arguments)]
    pub fn cost_to(
        &self,
        h_g: &[f64],
        f_g: &[f64],
        k: f64,
        u_c_prev: f64,
        u_a_prev: f64,
        rho: f64,
        eps: f64,
        h: &mut [f64],
        f: &mut [f64],
    ) -> Result<(), ActuatorError> {
        let (hc, n) = (self.hc, self.n());
        if h_g.len() != hc * hc || f_g.len() != hc || h.len() != n * n || f.len() != n {
            return Err(ActuatorError::Buffer { what: "h/f" });
        }
        let finite = |s: &[f64]| s.iter().all(|v| v.is_finite());
        if !(finite(h_g)
            && finite(f_g)
            && k.is_finite()
            && u_c_prev.is_finite()
            && u_a_prev.is_finite())
        {
            return Err(ActuatorError::Buffer { what: "cost data" });
        }
        if !(rho.is_finite() && rho > 0.0 && eps.is_finite() && eps > 0.0) {
            return Err(ActuatorError::Parameter { what: "rho/eps" });
        }
        h.iter_mut().for_each(|v| *v = 0.0);
        f.iter_mut().for_each(|v| *v = 0.0);
        // D: (D u)_i = u_i − u_{i−1};  Δv = K D u_a − K u_a(−1) e₀
        let dmat = |i: usize, j: usize| -> f64 {
            if i == j {
                1.0
            } else if j + 1 == i {
                -1.0
            } else {
                0.0
            }
        };
        for p in 0..hc {
            for q in 0..hc {
                // (Dᵀ H_g D)_pq
                let mut s = 0.0;
                for i in 0..hc {
                    for j in 0..hc {
                        s += dmat(i, p) * h_g[i + j * hc] * dmat(j, q);
                    }
                }
                h[self.output(p) + self.output(q) * n] = k * k * s;
                // ρ Dᵀ D on the commands
                let dtd: f64 = (0..hc).map(|i| dmat(i, p) * dmat(i, q)).sum();
                h[self.command(p) + self.command(q) * n] = rho * dtd;
            }
            // K Dᵀ f_g − K² u_a(−1) Dᵀ H_g e₀
            let mut s = 0.0;
            for i in 0..hc {
                s += dmat(i, p) * (k * f_g[i] - k * k * u_a_prev * h_g[i]);
            }
            f[self.output(p)] = s;
        }
        f[self.command(0)] = -rho * u_c_prev;
        for t in 2 * hc..n {
            h[t + t * n] = eps;
            f[t] = -0.5 * eps;
        }
        Ok(())
    }
}
