//! The constraint rows of the GPC QP (4.59–4.66), only for the limits that
//! are finite, and their right-hand sides per sample.
//!
//! Over `x = (Δv_f, s)` (the slack `s` only with an output limit), the
//! general rows are, in this order and each block only when its limit is
//! finite:
//!
//! ```text
//! v_max:   C_{1/Δ} Δv_f       ≤ v_max − v(k−1)      (hc rows, 4.62)
//! v_min:  −C_{1/Δ} Δv_f       ≤ v(k−1) − v_min      (hc rows)
//! y_max:   H Δv_f − s          ≤ y_max − f           (hp rows, 4.66)
//! y_min:  −H Δv_f − s          ≤ f − y_min           (hp rows)
//! ```
//!
//! with `C_{1/Δ}` lower triangular ones (`v(k+i) − v(k−1) = Σ_{l ≤ i} Δv(k+l)`);
//! the rate limit `|Δv(k+i)| ≤ dv_max` is the QP's simple bounds, `s ≥ 0`
//! its lower bound. The matrix depends only on the model and the [`Shape`],
//! so the QP's factorisation survives every sample with the same model and
//! the same finite limits; the right-hand sides carry the sample.
//!
//! A row that the rate bounds already imply gets `b = +∞` (the QP skips it):
//! the upper amplitude row `i` when `v(k−1) + (i+1)·dv_max ≤ v_max`, the
//! upper output row `r` when `f_r + dv_max·Σ_j |H_rj| ≤ y_max` (and the
//! lower ones alike). The feasible set is unchanged, so is the solution.

use miqp_actuator::ConstraintIndex;
use nalgebra::DMatrix;

use crate::Limits;

/// Which limit blocks the QP carries (a block only for a finite limit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Shape {
    v_max: bool,
    v_min: bool,
    y_max: bool,
    y_min: bool,
}

impl Shape {
    pub(crate) fn of(limits: &Limits) -> Shape {
        Shape {
            v_max: limits.v_max.is_finite(),
            v_min: limits.v_min.is_finite(),
            y_max: limits.y_max.is_finite(),
            y_min: limits.y_min.is_finite(),
        }
    }

    /// Whether `x` carries the slack `s` of the soft output limits.
    pub(crate) fn slack(&self) -> bool {
        self.y_max || self.y_min
    }

    /// Number of variables.
    pub(crate) fn n(&self, hc: usize) -> usize {
        hc + usize::from(self.slack())
    }

    /// The blocks' row counts in row order (0 for an absent block).
    fn lens(&self, hc: usize, hp: usize) -> [usize; 4] {
        let on = |b: bool, len: usize| if b { len } else { 0 };
        [
            on(self.v_max, hc),
            on(self.v_min, hc),
            on(self.y_max, hp),
            on(self.y_min, hp),
        ]
    }

    /// Number of general rows.
    pub(crate) fn m(&self, hc: usize, hp: usize) -> usize {
        self.lens(hc, hp).iter().sum()
    }
}

/// The rows of one [`Shape`] for one model (column-major `m × n`), with
/// `Σ_j |H_rj|` for the screening of the output rows.
#[derive(Debug, Clone)]
pub(crate) struct Rows {
    hc: usize,
    hp: usize,
    shape: Shape,
    a: Vec<f64>,
    h_abs: Vec<f64>,
}

impl Rows {
    /// Storage for the largest shape.
    pub(crate) fn new(hc: usize, hp: usize) -> Rows {
        Rows {
            hc,
            hp,
            shape: Shape::of(&Limits::NONE),
            a: vec![0.0; (2 * hc + 2 * hp) * (hc + 1)],
            h_abs: vec![0.0; hp],
        }
    }

    /// Writes the rows of `shape` from `h` (hp × hc).
    pub(crate) fn build(&mut self, shape: Shape, h: &DMatrix<f64>) {
        let (hc, hp) = (self.hc, self.hp);
        let (m, n) = (shape.m(hc, hp), shape.n(hc));
        self.shape = shape;
        let a = &mut self.a[..m * n];
        a.fill(0.0);
        let [l_vmax, l_vmin, l_ymax, _] = shape.lens(hc, hp);
        let (o_vmin, o_ymax) = (l_vmax, l_vmax + l_vmin);
        let o_ymin = o_ymax + l_ymax;
        let hs = h.as_slice();
        for j in 0..hc {
            let col = &mut a[j * m..(j + 1) * m];
            if shape.v_max {
                col[j..hc].fill(1.0);
            }
            if shape.v_min {
                col[o_vmin + j..o_vmin + hc].fill(-1.0);
            }
            let hj = &hs[j * hp..(j + 1) * hp];
            if shape.y_max {
                col[o_ymax..o_ymax + hp].copy_from_slice(hj);
            }
            if shape.y_min {
                for (o, &x) in col[o_ymin..o_ymin + hp].iter_mut().zip(hj) {
                    *o = -x;
                }
            }
        }
        if shape.slack() {
            a[hc * m + o_ymax..].fill(-1.0);
        }
        self.h_abs.fill(0.0);
        for hj in hs.chunks_exact(hp) {
            for (s, x) in self.h_abs.iter_mut().zip(hj) {
                *s += x.abs();
            }
        }
    }

    /// The shape the rows were built for.
    pub(crate) fn shape(&self) -> Shape {
        self.shape
    }

    /// The matrix, column-major `m × n`.
    pub(crate) fn a(&self) -> &[f64] {
        let (m, n) = (self.shape.m(self.hc, self.hp), self.shape.n(self.hc));
        &self.a[..m * n]
    }

    /// The right-hand sides for `limits` (of this shape), `v(k−1) = v` and
    /// the free response `free`, into `b` (length `m`), with implied rows
    /// set to `+∞`.
    pub(crate) fn rhs_to(&self, limits: &Limits, v: f64, free: &[f64], b: &mut [f64]) {
        let (hc, hp) = (self.hc, self.hp);
        let shape = self.shape;
        let dv = limits.dv_max;
        let mut o = 0;
        if shape.v_max {
            for (i, bi) in b[o..o + hc].iter_mut().enumerate() {
                let implied = v + (i + 1) as f64 * dv <= limits.v_max;
                *bi = if implied {
                    f64::INFINITY
                } else {
                    limits.v_max - v
                };
            }
            o += hc;
        }
        if shape.v_min {
            for (i, bi) in b[o..o + hc].iter_mut().enumerate() {
                let implied = v - (i + 1) as f64 * dv >= limits.v_min;
                *bi = if implied {
                    f64::INFINITY
                } else {
                    v - limits.v_min
                };
            }
            o += hc;
        }
        // With dv_max = ∞ the reach is ∞ (or NaN for a zero row of H):
        // neither passes the tests below, so nothing is dropped.
        if shape.y_max {
            let rows = b[o..o + hp].iter_mut().zip(free).zip(&self.h_abs);
            for ((bi, &f), &ha) in rows {
                let implied = f + ha * dv <= limits.y_max;
                *bi = if implied {
                    f64::INFINITY
                } else {
                    limits.y_max - f
                };
            }
            o += hp;
        }
        if shape.y_min {
            let rows = b[o..o + hp].iter_mut().zip(free).zip(&self.h_abs);
            for ((bi, &f), &ha) in rows {
                let implied = f - ha * dv >= limits.y_min;
                *bi = if implied {
                    f64::INFINITY
                } else {
                    f - limits.y_min
                };
            }
        }
    }

    /// The previous active set moved one sample on: the constraint on move
    /// `i + 1` (rate bound, amplitude row) or prediction `r + 1` (output
    /// row) becomes the one on `i` (`r`); constraints on move 0 or
    /// prediction 0 are dropped; the slack's bound is kept. Returns the
    /// count written to `out`.
    pub(crate) fn shift_active_set(&self, active: &[usize], out: &mut [usize]) -> usize {
        let (hc, hp) = (self.hc, self.hp);
        let ix = ConstraintIndex {
            n: self.shape.n(hc),
            m: self.shape.m(hc, hp),
            m_eq: 0,
        };
        let lens = self.shape.lens(hc, hp);
        let mut count = 0;
        for &j in active {
            let shifted = if j < ix.m {
                // Position within its block: a shift moves it one back.
                let mut start = 0;
                let mut pos = j;
                for &len in &lens {
                    if pos < len {
                        break;
                    }
                    pos -= len;
                    start += len;
                }
                (pos > 0).then(|| start + pos - 1)
            } else {
                let k = j - ix.m;
                let (side, i) = (k / ix.n, k % ix.n);
                if i == hc {
                    Some(j)
                } else {
                    (i > 0).then(|| ix.m + side * ix.n + i - 1)
                }
            };
            if let Some(s) = shifted {
                out[count] = s;
                count += 1;
            }
        }
        count
    }
}
