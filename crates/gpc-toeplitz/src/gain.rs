//! The unconstrained GPC law as a precomputed gain row (4.50–4.58).

use nalgebra::DMatrix;

use dense_kernels::{cholesky_solve_in_place, dot};

use crate::prediction::{axpy_columns, check_len};
use crate::{cholesky, Error, Prediction, Reference};

/// Whether the Hessian `HᵀH + λI` could be factored.
///
/// ```
/// use gpc_toeplitz::HessianStatus;
/// assert_ne!(HessianStatus::Ok, HessianStatus::SingularHessian);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum HessianStatus {
    /// Positive definite; the gain is valid.
    Ok,
    /// Not positive definite to working precision (only possible with
    /// `λ = 0` and an `H` of deficient column rank, e.g. `b = 0`); the gain
    /// row is zero, the move is `Δv = 0`.
    SingularHessian,
}

/// The minimiser of `J = ‖w − ŷ‖² + λ‖Δv_f‖²` (4.50, 4.81 with λ = λ'),
/// `Δv_f = (HᵀH + λI)⁻¹ Hᵀ (w − P Δv_p − Q y_p)` (4.56 with the sign of
/// DESIGN.md), kept as its first row `k = Hᵀ(HᵀH + λI)⁻¹e₁` and the
/// products `kᵀP`, `kᵀQ`, so a move costs `O(hp + nd + nb + na)`:
/// `Δv(k) = kᵀw − (Pᵀk)ᵀ Δv_p − (Qᵀk)ᵀ y_p`.
///
/// Recomputed only by [`UnconstrainedGain::update`] (model or λ changed).
///
/// ```
/// use gpc_toeplitz::{HessianStatus, Horizons, ModelDims, Prediction, Reference, UnconstrainedGain};
/// let dims = ModelDims { na: 1, nb: 1, nd_max: 0 };
/// let mut pred = Prediction::new(dims, Horizons::after_dead_time(1, 1)).unwrap();
/// pred.update_model(&[0.5], &[2.0], 0).unwrap();
/// let mut k = UnconstrainedGain::new(&pred).unwrap();
/// assert_eq!(k.update(&pred, 0.0).unwrap(), HessianStatus::Ok);
/// // Deadbeat: at rest at y = 0, a unit set point needs Δv = 1/b.
/// let dv = k.first_move(Reference::Constant(1.0), &[], &[0.0, 0.0]).unwrap();
/// assert!((dv - 0.5).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct UnconstrainedGain {
    lambda: f64,
    status: HessianStatus,
    s: DMatrix<f64>,
    l: DMatrix<f64>,
    z: Vec<f64>,
    k: Vec<f64>,
    k_sum: f64,
    kp: Vec<f64>,
    kq: Vec<f64>,
}

impl UnconstrainedGain {
    /// Allocates for the sizes of `pred`; zero gain until
    /// [`UnconstrainedGain::update`].
    pub fn new(pred: &Prediction) -> Result<Self, Error> {
        let hz = pred.horizons();
        let dims = pred.dims();
        Ok(UnconstrainedGain {
            lambda: 0.0,
            status: HessianStatus::SingularHessian,
            s: dense_kernels::try_zeros(hz.hc, hz.hc)?,
            l: dense_kernels::try_zeros(hz.hc, hz.hc)?,
            z: dense_kernels::try_filled(hz.hc, 0.0)?,
            k: dense_kernels::try_filled(hz.hp(), 0.0)?,
            k_sum: 0.0,
            kp: dense_kernels::try_filled(dims.n_dv_past(), 0.0)?,
            kq: dense_kernels::try_filled(dims.n_y_past(), 0.0)?,
        })
    }

    /// Recomputes `S = HᵀH + λI`, its Cholesky factor and the gain row from
    /// `pred` (which must have the sizes given to `new`). λ must be finite
    /// and `≥ 0`; on `Err` nothing changes. Does not allocate.
    pub fn update(&mut self, pred: &Prediction, lambda: f64) -> Result<HessianStatus, Error> {
        if !lambda.is_finite() {
            return Err(Error::NonFinite { what: "lambda" });
        }
        if lambda < 0.0 {
            return Err(Error::InvalidWeight { what: "lambda < 0" });
        }
        let h = pred.h();
        check_len("prediction hc", self.s.nrows(), h.ncols())?;
        check_len("prediction hp", self.k.len(), h.nrows())?;
        self.lambda = lambda;
        let hp = h.nrows();
        for (j, hj) in h.as_slice().chunks_exact(hp).enumerate() {
            for (i, hi) in h.as_slice().chunks_exact(hp).enumerate().skip(j) {
                let v = dot(hi, hj) + if i == j { lambda } else { 0.0 };
                self.s[(i, j)] = v;
                self.s[(j, i)] = v;
            }
        }
        self.l.copy_from(&self.s);
        let hc = self.l.nrows();
        self.status = if cholesky::factor_mut(self.l.as_mut_slice(), hc) {
            HessianStatus::Ok
        } else {
            HessianStatus::SingularHessian
        };
        self.z.fill(0.0);
        if self.status == HessianStatus::Ok {
            self.z[0] = 1.0;
            cholesky_solve_in_place(self.l.as_slice(), hc, &mut self.z);
        }
        // k = H z, z = S⁻¹e₁ (S symmetric, so e₁ᵀS⁻¹Hᵀ = (H S⁻¹ e₁)ᵀ).
        self.k.fill(0.0);
        axpy_columns(h, &self.z, &mut self.k);
        self.k_sum = self.k.iter().sum();
        for (kp, col) in self.kp.iter_mut().zip(pred.p().as_slice().chunks_exact(hp)) {
            *kp = dot(col, &self.k);
        }
        for (kq, col) in self.kq.iter_mut().zip(pred.q().as_slice().chunks_exact(hp)) {
            *kq = dot(col, &self.k);
        }
        Ok(self.status)
    }

    /// `Δv(k)` for reference `w` over the window and the past vectors
    /// (lengths as in [`Prediction::free_response_to`]). Does not allocate.
    pub fn first_move(
        &self,
        w: Reference<'_>,
        dv_past: &[f64],
        y_past: &[f64],
    ) -> Result<f64, Error> {
        check_len("dv_past", self.kp.len(), dv_past.len())?;
        check_len("y_past", self.kq.len(), y_past.len())?;
        let mut dv = match w {
            Reference::Constant(w) => self.k_sum * w,
            Reference::Profile(w) => {
                check_len("reference profile", self.k.len(), w.len())?;
                self.k.iter().zip(w).map(|(a, b)| a * b).sum()
            }
        };
        dv -= self.kp.iter().zip(dv_past).map(|(a, b)| a * b).sum::<f64>();
        dv -= self.kq.iter().zip(y_past).map(|(a, b)| a * b).sum::<f64>();
        Ok(dv)
    }

    /// The gain row `k` (length hp): `Δv(k) = kᵀ(w − f)`.
    pub fn row(&self) -> &[f64] {
        &self.k
    }

    /// `Pᵀk`, the weights of `Δv_p` (with a minus sign) in the move.
    pub fn past_move_gain(&self) -> &[f64] {
        &self.kp
    }

    /// `Qᵀk`, the weights of `y_p` (with a minus sign) in the move.
    pub fn past_output_gain(&self) -> &[f64] {
        &self.kq
    }

    /// `S = HᵀH + λI` (hc × hc):
    /// `J = Δv_fᵀ S Δv_f − 2 Δv_fᵀ Hᵀ(w − f) + const` (4.52–4.54).
    pub fn hessian(&self) -> &DMatrix<f64> {
        &self.s
    }

    /// Overwrites `x` (length hc) with `S⁻¹x`; `false` (and `x` unchanged)
    /// when `S` is singular.
    pub(crate) fn solve_hessian_mut(&self, x: &mut [f64]) -> bool {
        if self.status != HessianStatus::Ok {
            return false;
        }
        cholesky_solve_in_place(self.l.as_slice(), self.l.nrows(), x);
        true
    }

    /// The λ of the last update.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Outcome of the last update.
    pub fn status(&self) -> HessianStatus {
        self.status
    }
}
