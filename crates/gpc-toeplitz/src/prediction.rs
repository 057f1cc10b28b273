//! CARIMA prediction matrices from Toeplitz/Hankel algebra (4.42–4.49, 4.57–4.58).

use dense_kernels::axpy;
use nalgebra::DMatrix;

use crate::model::{a_tilde_to, q_b_to, validate_model};
use crate::toeplitz::series_div_to;
use crate::{Error, Horizons, ModelDims};

/// The predictor `ŷ = H Δv_f + P Δv_p + Q y_p` over `ŷ(k+N1) … ŷ(k+N2)`
/// for the CARIMA model `Ã y = q·B̄ Δv`, `Ã = (1 − Σ aᵢ q⁻ⁱ) Δ` (4.42–4.44).
///
/// Stacking (4.44) for `k+1 … k+N2` gives (4.47)
/// `C_Ã y_f + H_Ã y_p = C_{qB̄} Δv_f + H_{qB̄} Δv_p`, hence (4.48–4.49)
/// `H = C_Ã⁻¹ C_{qB̄}`, `P = C_Ã⁻¹ H_{qB̄}`, `Q = −C_Ã⁻¹ H_Ã`, keeping rows
/// `N1 … N2` and the first `hc` columns of `H` (4.58).
///
/// The inverse is never formed or applied by substitution: by (4.40–4.41)
/// `C_Ã⁻¹ = C_s` with `s = 1/Ã`, so with `g = qB̄/Ã` (the step response)
/// and 0-based row `i` of the stack,
/// - `H(i, c) = g_{i−c}` (a Toeplitz matrix, `C_{qB̄/Ã}`);
/// - `P(i, c) = g_{i+c+1} − Σ_{t=nd}^{c} s_{i+c+1−t} (qB̄)_t` (a Hankel
///   matrix of `g`; the correction vanishes for the first `nd` columns);
/// - `Q(i, c) = Σ_{t=0}^{c} s_{i+c+1−t} ã_t` (from `s·Ã = 1`).
///
/// Two series divisions and `O(hp·(nd + nb + na))` fills per model, only
/// the window rows. The dead time enters only as leading zeros of `B̄`, so the
/// predictions are exact for any `nd`. Past vectors are newest first:
/// `Δv_p = (Δv(k−1), …)`, `y_p = (y(k), …, y(k−na))`.
///
/// The free response `f = P Δv_p + Q y_p` is evaluated from the same rows
/// at a fraction of the product's cost: once no past move reaches
/// `ŷ(k+j)` (`j ≥ nd + nb`), the rows of `[P Q]` obey the model's own
/// recursion `Ã f = 0` (every row of the stack (4.47) with `Δv_f = 0`), so
/// only the first rows of the window are products with `Δv_p`, `y_p` and
/// the rest is `f_r = −Σ_{t=1}^{na+1} ã_t f_{r−t}`.
///
/// All storage is allocated in [`Prediction::new`]; [`Prediction::update_model`]
/// rebuilds in place without allocating.
///
/// ```
/// use gpc_toeplitz::{Horizons, ModelDims, Prediction};
/// // y(k) = 0.9 y(k−1) + 0.1 v(k−1): one step after a unit move, ŷ rises by 0.1.
/// let dims = ModelDims { na: 1, nb: 1, nd_max: 0 };
/// let mut p = Prediction::new(dims, Horizons::after_dead_time(3, 1)).unwrap();
/// p.update_model(&[0.9], &[0.1], 0).unwrap();
/// assert!((p.h()[(0, 0)] - 0.1).abs() < 1e-15);
/// assert!((p.h()[(1, 0)] - 0.19).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct Prediction {
    dims: ModelDims,
    horizons: Horizons,
    nd: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    a_tilde: Vec<f64>,
    q_b: Vec<f64>,
    /// `s = 1/Ã` and `g = qB̄/Ã`, as far as the Hankel parts reach.
    s: Vec<f64>,
    g: Vec<f64>,
    h: DMatrix<f64>,
    p: DMatrix<f64>,
    q: DMatrix<f64>,
    /// The rows of the window before the recursion `Ã f = 0` holds, by
    /// rows: `[P_r (first nd + nb − 1 columns) | Q_r]`.
    head: usize,
    pq_head: Vec<f64>,
}

impl Prediction {
    /// Allocates for `dims` and `horizons`; the model is zero (`a = 0`,
    /// `b = 0`, `nd = 0`) until [`Prediction::update_model`].
    pub fn new(dims: ModelDims, horizons: Horizons) -> Result<Self, Error> {
        dims.validate()?;
        horizons.validate()?;
        let hp = horizons.hp();
        let n2_max = horizons.n2_max(dims.nd_max);
        let mut pred = Prediction {
            dims,
            horizons,
            nd: 0,
            a: dense_kernels::try_filled(dims.na, 0.0)?,
            b: dense_kernels::try_filled(dims.nb, 0.0)?,
            a_tilde: dense_kernels::try_filled(dims.na + 2, 0.0)?,
            q_b: dense_kernels::try_filled(dims.nd_max + dims.nb, 0.0)?,
            s: dense_kernels::try_filled(n2_max + dims.n_dv_past().max(dims.n_y_past()), 0.0)?,
            g: dense_kernels::try_filled(n2_max + dims.n_dv_past().max(dims.n_y_past()), 0.0)?,
            h: dense_kernels::try_zeros(hp, horizons.hc)?,
            p: dense_kernels::try_zeros(hp, dims.n_dv_past())?,
            q: dense_kernels::try_zeros(hp, dims.n_y_past())?,
            head: 0,
            pq_head: dense_kernels::try_filled(
                dense_kernels::try_size(hp, dims.n_dv_past() + dims.n_y_past())?,
                0.0,
            )?,
        };
        pred.rebuild();
        Ok(pred)
    }

    /// Replaces the model by `a`, `b` (lengths `na`, `nb`, finite) and dead
    /// time `nd ≤ nd_max` and rebuilds `H`, `P`, `Q` in place. Unstable
    /// models are accepted. On error nothing changes. Does not allocate.
    pub fn update_model(&mut self, a: &[f64], b: &[f64], nd: usize) -> Result<(), Error> {
        validate_model(&self.dims, a, b, nd)?;
        self.a.copy_from_slice(a);
        self.b.copy_from_slice(b);
        self.nd = nd;
        self.rebuild();
        Ok(())
    }

    fn rebuild(&mut self) {
        let (n1, _) = self.horizons.window.range(self.nd);
        let hp = self.horizons.hp();
        let nd = self.nd;
        a_tilde_to(&self.a, &mut self.a_tilde);
        q_b_to(&self.b, nd, &mut self.q_b);
        let np = nd + self.dims.nb - 1;
        let ny = self.dims.na + 1;
        // Highest series index used: i + c + 1 with i ≤ N2 − 1, c < max(np, ny).
        let len = n1 - 1 + hp + np.max(ny);
        series_div_to(&[1.0], &self.a_tilde, &mut self.s[..len]).expect("Ã is monic");
        // g = s·qB̄ (C_{qB̄/Ã} = C_{1/Ã} C_{qB̄}): nb shifted copies of s
        // rather than a second serial division.
        let g = &mut self.g[..len];
        g.fill(0.0);
        for (j, &bj) in self.b.iter().enumerate() {
            let lag = (nd + j).min(len);
            axpy(bj, &self.s[..len - lag], &mut g[lag..]);
        }
        let (s, g) = (&self.s[..len], &self.g[..len]);

        // Every column is a window of a series: copies and axpys over
        // contiguous slices, row i = N1 − 1 + r of the stack.
        for (c, col) in self.h.as_mut_slice().chunks_exact_mut(hp).enumerate() {
            // Rows with i < c are above the Toeplitz diagonal.
            let zeros = (c + 1).saturating_sub(n1).min(hp);
            col[..zeros].fill(0.0);
            let from = n1 - 1 + zeros - c;
            col[zeros..].copy_from_slice(&g[from..from + hp - zeros]);
        }
        for (c, col) in self.p.as_mut_slice().chunks_exact_mut(hp).enumerate() {
            if c >= np {
                col.fill(0.0);
                continue;
            }
            col.copy_from_slice(&g[n1 + c..n1 + c + hp]);
            for t in nd..=c {
                axpy(-self.q_b[t], &s[n1 + c - t..n1 + c - t + hp], col);
            }
        }
        for (c, col) in self.q.as_mut_slice().chunks_exact_mut(hp).enumerate() {
            col.fill(0.0);
            for t in 0..=c {
                axpy(self.a_tilde[t], &s[n1 + c - t..n1 + c - t + hp], col);
            }
        }

        // Row r predicts ŷ(k+N1+r); from N1 + r ≥ nd + nb on it involves no
        // past move, and from r ≥ na + 1 its recursion stays in the window.
        self.head = (ny.max((nd + self.dims.nb).saturating_sub(n1))).min(hp);
        let width = np + ny;
        let (p, q) = (self.p.as_slice(), self.q.as_slice());
        for (r, row) in self.pq_head[..self.head * width]
            .chunks_exact_mut(width)
            .enumerate()
        {
            for (c, x) in row.iter_mut().enumerate() {
                *x = if c < np {
                    p[r + c * hp]
                } else {
                    q[r + (c - np) * hp]
                };
            }
        }
    }

    /// `H` (hp × hc): the response of the window to the free moves.
    pub fn h(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// `P` (hp × (nd_max + nb − 1)): the response to the past moves `Δv_p`.
    pub fn p(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// `Q` (hp × (na + 1)): the response to the past outputs `y_p`.
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }

    /// The step response `g₁, g₂, …, g_{N2}` of `q⁻ⁿᵈ B̄ / A`: `g_j` is the
    /// rise of `y(k+j)` after a unit step of `v` at `k`.
    pub fn step_response(&self) -> &[f64] {
        &self.g[..self.horizons.window.range(self.nd).1]
    }

    /// Current dead time.
    pub fn dead_time(&self) -> usize {
        self.nd
    }

    /// Current window `(N1, N2)`.
    pub fn window(&self) -> (usize, usize) {
        self.horizons.window.range(self.nd)
    }

    /// Structure given at construction.
    pub fn dims(&self) -> ModelDims {
        self.dims
    }

    /// Horizons given at construction.
    pub fn horizons(&self) -> Horizons {
        self.horizons
    }

    /// Current `a`.
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Current `b`.
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// The free response `f = P Δv_p + Q y_p` into `out` (length hp): the
    /// predictions if every future move is zero. Does not allocate.
    pub fn free_response_to(
        &self,
        dv_past: &[f64],
        y_past: &[f64],
        out: &mut [f64],
    ) -> Result<(), Error> {
        check_len("dv_past", self.dims.n_dv_past(), dv_past.len())?;
        check_len("y_past", self.dims.n_y_past(), y_past.len())?;
        check_len("out", self.horizons.hp(), out.len())?;
        let np = self.nd + self.dims.nb - 1;
        let (dv, y) = (&dv_past[..np], y_past);
        let width = np + y.len();
        for (r, o) in out[..self.head].iter_mut().enumerate() {
            let (p, q) = self.pq_head[r * width..(r + 1) * width].split_at(np);
            let mut acc = 0.0;
            for (pc, x) in p.iter().zip(dv) {
                acc += pc * x;
            }
            for (qc, x) in q.iter().zip(y) {
                acc += qc * x;
            }
            *o = acc;
        }
        // head ≥ na + 1 whenever a row follows it.
        let a = &self.a_tilde[1..];
        match a.len() {
            1 => homogeneous_tail::<1>(a, self.head, out),
            2 => homogeneous_tail::<2>(a, self.head, out),
            3 => homogeneous_tail::<3>(a, self.head, out),
            4 => homogeneous_tail::<4>(a, self.head, out),
            5 => homogeneous_tail::<5>(a, self.head, out),
            _ => {
                for r in self.head..out.len() {
                    let mut acc = 0.0;
                    // Oldest term first: only the newest, f_{r−1}, is on
                    // the chain from row to row.
                    for (at, f) in a.iter().zip(out[r - a.len()..r].iter().rev()).rev() {
                        acc -= at * f;
                    }
                    out[r] = acc;
                }
            }
        }
        Ok(())
    }

    /// The predictions `ŷ = H Δv_f + P Δv_p + Q y_p` into `out` (length hp).
    /// Does not allocate.
    pub fn predict_to(
        &self,
        dv_future: &[f64],
        dv_past: &[f64],
        y_past: &[f64],
        out: &mut [f64],
    ) -> Result<(), Error> {
        check_len("dv_future", self.horizons.hc, dv_future.len())?;
        self.free_response_to(dv_past, y_past, out)?;
        axpy_columns(&self.h, dv_future, out);
        Ok(())
    }
}

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), Error> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            what,
            expected,
            got,
        })
    }
}

/// `out += M x`, column by column (column-major storage).
pub(crate) fn axpy_columns(m: &DMatrix<f64>, x: &[f64], out: &mut [f64]) {
    if m.nrows() == 0 {
        return;
    }
    // Columns by index, not `chunks_exact` (a division per call).
    let (rows, ms) = (m.nrows(), m.as_slice());
    for (c, &xc) in x.iter().enumerate().take(m.ncols()) {
        axpy(xc, &ms[c * rows..(c + 1) * rows], out);
    }
}

/// `f_r = −Σ_{t=1}^{K} ã_t f_{r−t}` for `r ≥ head` (`a = ã_1 … ã_K`,
/// `K = na + 1 ≤ head`), the same sums as the general loop of
/// [`Prediction::free_response_to`] with the last `K` values in registers
/// (na ≤ 4 covers the models in use).
fn homogeneous_tail<const K: usize>(a: &[f64], head: usize, out: &mut [f64]) {
    if head >= out.len() {
        return;
    }
    let mut c = [0.0; K];
    c.copy_from_slice(a);
    // last[t] = f_{r−1−t}
    let mut last = [0.0; K];
    for (t, l) in last.iter_mut().enumerate() {
        *l = out[head - 1 - t];
    }
    for o in &mut out[head..] {
        let mut acc = 0.0;
        for (ct, l) in c.iter().zip(&last).rev() {
            acc -= ct * l;
        }
        last.copy_within(..K - 1, 1);
        last[0] = acc;
        *o = acc;
    }
}
