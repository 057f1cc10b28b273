//! The same predictor from the recursive Diophantine identity (4.20–4.33),
//! kept as an independent cross-check of [`crate::Prediction`].

use nalgebra::DMatrix;

use crate::model::{a_tilde_to, q_b_to, validate_model};
use crate::{Error, Horizons, ModelDims};

/// `H`, `P`, `Q` from `1 = E_j Ã + q⁻ʲ F_j` (4.20, 4.26–4.27), solved for
/// `j = 1, 2, …` by the recursion (4.30–4.32): `E₁ = 1`, `F₁ = q(1 − Ã)`,
/// `r_j = f_{j,0}`, `E_{j+1} = E_j + r_j q⁻ʲ`, `f_{j+1,i} = f_{j,i+1} − r_j ã_{i+1}`.
/// Then `y(k+j) = F_j y(k) + G_j Δv(k+j)` with `G_j = E_j · q⁻¹(qB̄)` (4.22–4.24,
/// 4.33): the terms of `G_j` on `Δv(k) … Δv(k+j−1)` fill `H`, those on
/// `Δv(k−1), …` fill `P`, and `F_j` is the row of `Q`.
///
/// Costs `O(N2 · (N2 + nd + nb))` per model; the Toeplitz form is the one
/// the controller uses. Same layout and sign convention as
/// [`crate::Prediction`].
///
/// ```
/// use gpc_toeplitz::{DiophantinePredictor, Horizons, ModelDims, Prediction};
/// let dims = ModelDims { na: 2, nb: 2, nd_max: 3 };
/// let hz = Horizons::after_dead_time(6, 2);
/// let (a, b) = ([1.2, -0.35], [0.1, 0.05]);
/// let mut t = Prediction::new(dims, hz).unwrap();
/// let mut d = DiophantinePredictor::new(dims, hz).unwrap();
/// t.update_model(&a, &b, 3).unwrap();
/// d.update_model(&a, &b, 3).unwrap();
/// assert!((t.p() - d.p()).norm() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct DiophantinePredictor {
    dims: ModelDims,
    horizons: Horizons,
    a_tilde: Vec<f64>,
    b_delayed: Vec<f64>,
    e: Vec<f64>,
    f: Vec<f64>,
    f_next: Vec<f64>,
    g: Vec<f64>,
    h: DMatrix<f64>,
    p: DMatrix<f64>,
    q: DMatrix<f64>,
}

impl DiophantinePredictor {
    /// Allocates for `dims` and `horizons`; the model is zero until
    /// [`DiophantinePredictor::update_model`].
    pub fn new(dims: ModelDims, horizons: Horizons) -> Result<Self, Error> {
        dims.validate()?;
        horizons.validate()?;
        let hp = horizons.hp();
        let n2_max = horizons.n2_max(dims.nd_max);
        let mut d = DiophantinePredictor {
            dims,
            horizons,
            a_tilde: dense_kernels::try_filled(dims.na + 2, 0.0)?,
            b_delayed: dense_kernels::try_filled(dims.nd_max + dims.nb + 1, 0.0)?,
            e: dense_kernels::try_filled(n2_max, 0.0)?,
            f: dense_kernels::try_filled(dims.na + 1, 0.0)?,
            f_next: dense_kernels::try_filled(dims.na + 1, 0.0)?,
            g: dense_kernels::try_filled(n2_max + dims.nd_max + dims.nb, 0.0)?,
            h: dense_kernels::try_zeros(hp, horizons.hc)?,
            p: dense_kernels::try_zeros(hp, dims.n_dv_past())?,
            q: dense_kernels::try_zeros(hp, dims.n_y_past())?,
        };
        let (a0, b0) = (
            dense_kernels::try_filled(dims.na, 0.0)?,
            dense_kernels::try_filled(dims.nb, 0.0)?,
        );
        d.update_model(&a0, &b0, 0)?;
        Ok(d)
    }

    /// Rebuilds `H`, `P`, `Q` for `a`, `b`, `nd` (validated as in
    /// [`crate::Prediction::update_model`]). Does not allocate.
    pub fn update_model(&mut self, a: &[f64], b: &[f64], nd: usize) -> Result<(), Error> {
        validate_model(&self.dims, a, b, nd)?;
        let na = self.dims.na;
        let (n1, n2) = self.horizons.window.range(nd);
        a_tilde_to(a, &mut self.a_tilde);
        // b_delayed[m] is the coefficient of q⁻ᵐ in B = q⁻ⁿᵈ Σ bⱼ q⁻ʲ.
        q_b_to(b, nd, &mut self.b_delayed[1..]);
        self.b_delayed[0] = 0.0;
        let nbd = nd + self.dims.nb; // degree of B

        self.e[0] = 1.0;
        for i in 0..=na {
            self.f[i] = -self.a_tilde[i + 1];
        }
        self.h.fill(0.0);
        self.p.fill(0.0);
        for j in 1..=n2 {
            if j >= n1 {
                let r = j - n1;
                // G_j = E_j B, degree j − 1 + nbd.
                let g = &mut self.g[..j + nbd];
                g.fill(0.0);
                for (l, &el) in self.e[..j].iter().enumerate() {
                    for m in 1..=nbd {
                        g[l + m] += el * self.b_delayed[m];
                    }
                }
                for c in 0..self.horizons.hc.min(j) {
                    self.h[(r, c)] = g[j - c];
                }
                for (pc, &gm) in g[j + 1..].iter().enumerate() {
                    self.p[(r, pc)] = gm;
                }
                for i in 0..=na {
                    self.q[(r, i)] = self.f[i];
                }
            }
            if j < n2 {
                let rj = self.f[0];
                self.e[j] = rj;
                for i in 0..=na {
                    let f_up = if i < na { self.f[i + 1] } else { 0.0 };
                    self.f_next[i] = f_up - rj * self.a_tilde[i + 1];
                }
                core::mem::swap(&mut self.f, &mut self.f_next);
            }
        }
        Ok(())
    }

    /// `H` (hp × hc).
    pub fn h(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// `P` (hp × (nd_max + nb − 1)).
    pub fn p(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// `Q` (hp × (na + 1)).
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }
}
