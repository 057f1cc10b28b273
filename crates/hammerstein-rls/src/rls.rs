//! Recursive least squares with forgetting (3.21–3.22) in Bierman's UD form.
//!
//! The covariance is kept as `P = U D Uᵀ` (`U` unit upper triangular, `D`
//! diagonal and positive). Bierman's update propagates the factors, so `P`
//! stays symmetric by construction and positive definite as long as every
//! `D_j` stays positive, which the update guarantees (each `D_j` is multiplied
//! by a ratio of positive numbers). The plain form (3.22) loses symmetry and
//! definiteness after long runs with `λ < 1` on poorly exciting data; the
//! test `rls_ud_million_updates` shows the UD form does not.

use crate::Error;

/// How the covariance is kept from winding up under poor excitation.
///
/// ```
/// use hammerstein_rls::CovarianceBound;
/// let b = CovarianceBound::Diagonal { p_max: 100.0 };
/// assert_ne!(b, CovarianceBound::None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CovarianceBound {
    /// No safeguard: with `λ < 1` the unexcited directions grow as `λ^-k`.
    None,
    /// Caps every diagonal entry `P_ii` at `p_max` by the congruence
    /// `P ← S P S`, `S = diag(min(1, sqrt(p_max / P_ii)))`. Each parameter is
    /// bounded on its own: the entries of a fuzzy set that is never visited
    /// are capped without shrinking those of the visited sets (a trace bound
    /// would scale all of them down together). Since `λ_max(P) ≤ tr P`, all
    /// eigenvalues are bounded by `n · p_max`, and the congruence keeps `P`
    /// positive definite.
    Diagonal {
        /// The bound on each diagonal entry of `P`.
        p_max: f64,
    },
}

/// A forgetting factor that rises toward `lambda_max` while the prediction
/// error is at the noise level and falls to [`RlsSettings::lambda`] when the
/// error grows (the plant changed).
///
/// With `r = ē² / noise_std²`, where `ē²` is the exponentially weighted mean
/// square of the a-priori error over `window` samples,
/// `λ(k) = λ_max − (λ_max − λ_min) (1 − exp(−max(r − 2, 0)))`: up to twice
/// the noise variance counts as the noise level (the average of 50 squared
/// samples scatters by ±20 %, and the estimation error adds to it).
///
/// ```
/// use hammerstein_rls::{RlsSettings, VariableForgetting};
/// let s = RlsSettings {
///     lambda: 0.95,
///     variable_forgetting: Some(VariableForgetting { noise_std: 0.01, ..Default::default() }),
///     ..RlsSettings::default()
/// };
/// assert!(s.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariableForgetting {
    /// Upper bound of `λ(k)`, in `[lambda, 1]`. Default 0.9995.
    pub lambda_max: f64,
    /// Standard deviation of the measurement noise (> 0). Default 0.01.
    pub noise_std: f64,
    /// Length (samples, ≥ 1) of the error average. Default 50.
    pub window: f64,
}

impl Default for VariableForgetting {
    fn default() -> Self {
        VariableForgetting {
            lambda_max: 0.9995,
            noise_std: 0.01,
            window: 50.0,
        }
    }
}

/// Settings of [`Rls`].
///
/// ```
/// use hammerstein_rls::RlsSettings;
/// let s = RlsSettings::default();
/// assert_eq!(s.lambda, 0.998);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsSettings {
    /// Forgetting factor λ of (3.21–3.22), in [0.9, 1] (the seed's range);
    /// the lower bound when `variable_forgetting` is set. Default 0.998.
    pub lambda: f64,
    /// Initial covariance `P(0) = p0 · I` (> 0). Default 1000.
    pub p0: f64,
    /// Covariance safeguard. Default `Diagonal { p_max: 1000 }`.
    pub covariance_bound: CovarianceBound,
    /// Optional variable forgetting factor. Default `None`.
    pub variable_forgetting: Option<VariableForgetting>,
}

impl Default for RlsSettings {
    fn default() -> Self {
        RlsSettings {
            lambda: 0.998,
            p0: 1000.0,
            covariance_bound: CovarianceBound::Diagonal { p_max: 1000.0 },
            variable_forgetting: None,
        }
    }
}

fn check_lambda(lambda: f64) -> Result<(), Error> {
    if (0.9..=1.0).contains(&lambda) {
        Ok(())
    } else {
        Err(Error::ForgettingOutOfRange { lambda })
    }
}

impl RlsSettings {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), Error> {
        check_lambda(self.lambda)?;
        if !(self.p0 > 0.0 && self.p0.is_finite()) {
            return Err(Error::NonPositiveP0 { p0: self.p0 });
        }
        if let CovarianceBound::Diagonal { p_max } = self.covariance_bound {
            if !(p_max > 0.0 && p_max.is_finite()) {
                return Err(Error::InvalidSetting { name: "p_max" });
            }
        }
        if let Some(v) = self.variable_forgetting {
            check_lambda(v.lambda_max)?;
            if v.lambda_max < self.lambda {
                return Err(Error::InvalidSetting { name: "lambda_max" });
            }
            if !(v.noise_std > 0.0 && v.noise_std.is_finite()) {
                return Err(Error::InvalidSetting { name: "noise_std" });
            }
            if !(v.window >= 1.0 && v.window.is_finite()) {
                return Err(Error::InvalidSetting { name: "window" });
            }
        }
        Ok(())
    }
}

/// A checked RLS step waiting to be committed ([`Rls::prepare`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Prepared {
    eps: f64,
    lambda: f64,
    err_ms: f64,
}

impl Prepared {
    /// The a-priori error `ε = y − φᵀθ(k−1)` of the unconstrained estimate (3.21).
    pub(crate) fn prior_error(&self) -> f64 {
        self.eps
    }
}

/// What one RLS step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsStep {
    /// A-priori error `y − φᵀθ(k−1)`.
    pub prior_error: f64,
    /// The forgetting factor used in this step.
    pub lambda: f64,
    /// Whether the covariance bound was active.
    pub capped: bool,
}

/// Recursive least squares (3.21–3.22) in UD form with forgetting and a
/// covariance safeguard. Owns all its workspace: [`Rls::update`] allocates nothing.
///
/// ```
/// use hammerstein_rls::{CovarianceBound, Rls, RlsSettings};
/// // A vague prior (p0 = 1e8, not capped) so that 50 samples pin θ down to 1e-6.
/// let bound = CovarianceBound::Diagonal { p_max: 1e8 };
/// let s = RlsSettings { lambda: 1.0, p0: 1e8, covariance_bound: bound, ..Default::default() };
/// let mut rls = Rls::new(2, s).unwrap();
/// for k in 0..50 {
///     let x = (k as f64 * 0.7).sin();
///     rls.update(&[x, 1.0], 2.0 * x - 0.5).unwrap();
/// }
/// assert!((rls.theta()[0] - 2.0).abs() < 1e-6 && (rls.theta()[1] + 0.5).abs() < 1e-6);
/// ```
#[derive(Debug, Clone)]
pub struct Rls {
    n: usize,
    settings: RlsSettings,
    theta: Vec<f64>,
    /// `U` by columns: `u[j n + i] = U_ij` for `i < j` (the rest unused),
    /// so that column `j`, which Bierman's update sweeps, is contiguous.
    u: Vec<f64>,
    d: Vec<f64>,
    /// Workspace: the diagonal of `P = U D Uᵀ`, accumulated by Bierman's
    /// sweep for the covariance bound (the sweep touches every `U_ij` anyway).
    p_diag: Vec<f64>,
    /// The information matrix `W = P⁻¹`, row-major, propagated alongside
    /// while `w_kept`.
    w: Vec<f64>,
    /// Whether `w` is the information matrix of the current factors. A step
    /// whose `W` is not read before the next ([`Rls::commit`] without
    /// `information`: a dead-time bank's candidate the choice does not read)
    /// leaves it behind, and [`Rls::refresh_information`] rebuilds it from
    /// `U`, `D` when it is read again.
    w_kept: bool,
    /// Workspace of that rebuild: `U⁻¹`.
    u_inv: Vec<f64>,
    /// Indices of the non-zero entries of φ (the gFH regressor is sparse),
    /// the first `nz_len` of a buffer of length `n`: a full-length buffer,
    /// not a cleared one refilled by `push`, because a clone (of the
    /// estimator, or of a controller holding it) keeps lengths, not
    /// capacities, and its refill would allocate on the per-sample path.
    nz: Vec<usize>,
    nz_len: usize,
    /// `1 / s_i` of the covariance bound's scaling.
    inv_scale: Vec<f64>,
    f: Vec<f64>,
    g: Vec<f64>,
    k: Vec<f64>,
    /// The scale factors `s_i` of the covariance bound.
    scale: Vec<f64>,
    /// Exponentially weighted mean square a-priori error (variable forgetting).
    err_ms: f64,
    /// Weighted least-squares loss `V(k) = λ V(k−1) + λ ε² / (λ + φᵀPφ)`.
    loss: f64,
    /// Weighted sample count `N(k) = λ N(k−1) + 1`.
    n_eff: f64,
    lambda: f64,
}

impl Rls {
    /// `n` parameters, `θ(0) = 0`, `P(0) = p0 I`.
    pub fn new(n: usize, settings: RlsSettings) -> Result<Self, Error> {
        settings.validate()?;
        if n == 0 {
            return Err(Error::ZeroOrder { name: "n" });
        }
        let mut rls = Rls {
            n,
            settings,
            theta: dense_kernels::try_filled(n, 0.0)?,
            u: dense_kernels::try_filled(dense_kernels::try_size(n, n)?, 0.0)?,
            d: dense_kernels::try_filled(n, settings.p0)?,
            p_diag: dense_kernels::try_filled(n, settings.p0)?,
            w: {
                let mut w = dense_kernels::try_filled(dense_kernels::try_size(n, n)?, 0.0)?;
                w.iter_mut()
                    .step_by(n + 1)
                    .for_each(|x| *x = 1.0 / settings.p0);
                w
            },
            w_kept: true,
            u_inv: dense_kernels::try_filled(dense_kernels::try_size(n, n)?, 0.0)?,
            nz: dense_kernels::try_filled(n, 0)?,
            nz_len: 0,
            inv_scale: dense_kernels::try_filled(n, 1.0)?,
            f: dense_kernels::try_filled(n, 0.0)?,
            g: dense_kernels::try_filled(n, 0.0)?,
            k: dense_kernels::try_filled(n, 0.0)?,
            scale: dense_kernels::try_filled(n, 1.0)?,
            err_ms: 0.0,
            loss: 0.0,
            n_eff: 0.0,
            lambda: settings.lambda,
        };
        if let Some(v) = settings.variable_forgetting {
            rls.lambda = v.lambda_max;
            rls.err_ms = v.noise_std * v.noise_std;
        }
        Ok(rls)
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (a zero-parameter estimator cannot be built).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &RlsSettings {
        &self.settings
    }

    /// The estimate θ.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// The forgetting factor of the last step.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Weighted least-squares loss and weighted sample count `(V, N)`; `V / N`
    /// estimates the mean square residual (used by bias compensation).
    pub fn loss(&self) -> (f64, f64) {
        (self.loss, self.n_eff)
    }

    /// `1 / s_i` of the last step's covariance bound, when it capped
    /// ([`RlsStep::capped`]): the information matrix was scaled by it on both sides.
    pub(crate) fn bound_scaling(&self) -> &[f64] {
        &self.inv_scale
    }

    /// The UD factors: `U` column-major `n × n` (`U_ij` at `j n + i`; unit
    /// diagonal implied, strict upper triangle used) and `D`.
    pub fn ud(&self) -> (&[f64], &[f64]) {
        (&self.u, &self.d)
    }

    /// Appends the whole estimator state (θ, the U-D factors, the information
    /// matrix, the error and loss averages, λ) to `out`, for persistence.
    /// An information matrix not kept is written as zeros (no information
    /// matrix is zero: `λ^k P(0)⁻¹` and every regressor's `φφᵀ` add to it),
    /// so that a restored estimator rebuilds it from `U`, `D` when the
    /// original would, and continues bit for bit.
    pub fn save_state(&self, out: &mut impl Extend<f64>) {
        out.extend(self.theta.iter().copied());
        // U row-major, the layout of states saved before U was kept by columns.
        let n = self.n;
        out.extend((0..n * n).map(|rc| self.u[(rc % n) * n + rc / n]));
        out.extend(self.d.iter().copied());
        let kept = if self.w_kept { 1.0 } else { 0.0 };
        out.extend(self.w.iter().map(|w| w * kept));
        out.extend([self.err_ms, self.loss, self.n_eff, self.lambda]);
    }

    /// Restores what [`Rls::save_state`] wrote. Checks everything (count,
    /// finite, `D > 0`, λ in range) before changing anything; its one
    /// allocation, the staging buffer, is fallible ([`Error::OutOfMemory`]).
    pub fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        let saved = self.read_state(words)?;
        self.apply_state(&saved);
        Ok(())
    }

    /// The fallible half of [`Rls::load_state`]: this estimator's saved
    /// words, taken from `words` and checked, nothing changed.
    pub(crate) fn read_state(
        &self,
        words: &mut dyn Iterator<Item = f64>,
    ) -> Result<Vec<f64>, Error> {
        let n = self.n;
        let got = take_words("saved state", words, 2 * n + 2 * n * n + 4)?;
        let d = &got[n + n * n..2 * n + n * n];
        let rest = &got[2 * n + 2 * n * n..];
        if d.iter().any(|&x| x <= 0.0) || rest[0] < 0.0 || rest[1] < 0.0 || rest[2] < 0.0 {
            return Err(Error::InvalidSetting {
                name: "saved state (covariance not positive)",
            });
        }
        check_lambda(rest[3])?;
        Ok(got)
    }

    /// The infallible half: installs words [`Rls::read_state`] returned.
    pub(crate) fn apply_state(&mut self, saved: &[f64]) {
        let n = self.n;
        let (theta, rest) = saved.split_at(n);
        let (u, rest) = rest.split_at(n * n);
        let (d, rest) = rest.split_at(n);
        let (w, rest) = rest.split_at(n * n);
        self.theta.copy_from_slice(theta);
        for (rc, v) in u.iter().enumerate() {
            self.u[(rc % n) * n + rc / n] = *v;
        }
        self.d.copy_from_slice(d);
        self.w.copy_from_slice(w);
        self.w_kept = w.iter().any(|&x| x != 0.0);
        self.err_ms = rest[0];
        self.loss = rest[1];
        self.n_eff = rest[2];
        self.lambda = rest[3];
    }

    /// Covariance resetting (Goodwin & Sin, *Adaptive Filtering, Prediction
    /// and Control*): `P ← p I` (then the covariance bound), `θ` kept. After a detected change of
    /// the plant the accumulated information describes the old plant; a
    /// fresh `P` lets every parameter move again at the rate of the start-up
    /// estimator, without the long, noise-amplifying windows of a low
    /// forgetting factor. Allocates nothing; `p` must be positive and finite.
    pub fn reset_covariance(&mut self, p: f64) -> Result<(), Error> {
        if !(p > 0.0 && p.is_finite()) {
            return Err(Error::NonPositiveP0 { p0: p });
        }
        let n = self.n;
        self.u.iter_mut().for_each(|x| *x = 0.0);
        self.d.fill(p);
        self.p_diag.fill(p);
        for (i, x) in self.w.iter_mut().enumerate() {
            *x = if i % (n + 1) == 0 { 1.0 / p } else { 0.0 };
        }
        self.w_kept = true;
        if self.apply_bound() {
            let t = &self.inv_scale;
            for (row, ti) in self.w.chunks_exact_mut(n).zip(t) {
                for (w, tj) in row.iter_mut().zip(t) {
                    *w *= ti * tj;
                }
            }
        }
        Ok(())
    }

    /// One step of (3.21–3.22) with the regressor `φ` and the measurement `y`.
    ///
    /// Bierman's UD update (Åström & Wittenmark, *Adaptive Control*, 2nd ed.,
    /// §11.4); then the covariance bound. Allocates nothing. Non-finite input
    /// is rejected and the estimator is unchanged; so is a step that would
    /// overflow ([`Error::Overflow`]): everything that can fail is checked
    /// before the state is touched.
    pub fn update(&mut self, phi: &[f64], y: f64) -> Result<RlsStep, Error> {
        let step = self.prepare(phi, y)?;
        Ok(self.commit(phi, step, true))
    }

    /// The fallible half of [`Rls::update`]: checks the sample and computes
    /// the a-priori error, λ and `f = Uᵀφ`, `g = D f` into the workspace,
    /// without changing the estimate. A [`Prepared`] step must be committed
    /// with the same `φ` before anything else touches the estimator.
    pub(crate) fn prepare(&mut self, phi: &[f64], y: f64) -> Result<Prepared, Error> {
        let n = self.n;
        if phi.len() != n {
            return Err(Error::LengthMismatch {
                name: "phi",
                expected: n,
                found: phi.len(),
            });
        }
        // One pass for the indices of φ's non-zeros (the gFH regressor has
        // na + 2 nb of na + nb N) and its finiteness, without a branch per
        // entry: every index is written, only the non-zeros' kept, and
        // Σ φ_i · 0 is NaN exactly when some φ_i is not finite.
        self.nz_len = 0;
        let mut zero = 0.0;
        for (i, &p) in phi.iter().enumerate() {
            self.nz[self.nz_len] = i;
            self.nz_len += usize::from(p != 0.0);
            zero += p * 0.0;
        }
        if zero.is_nan() {
            if let Some(index) = phi.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite { name: "phi", index });
            }
        }
        if !y.is_finite() {
            return Err(Error::NonFinite {
                name: "y",
                index: 0,
            });
        }
        let nz = &self.nz[..self.nz_len];
        let eps = y - nz.iter().map(|&i| phi[i] * self.theta[i]).sum::<f64>();
        // Variable forgetting reacts to the a-priori error of this sample.
        let (lambda, err_ms) = match self.settings.variable_forgetting {
            Some(v) => {
                let rho = 1.0 - 1.0 / v.window;
                let err_ms = rho * self.err_ms + (1.0 - rho) * eps * eps;
                let r = err_ms / (v.noise_std * v.noise_std);
                let lam = v.lambda_max
                    - (v.lambda_max - self.settings.lambda) * (1.0 - (-(r - 2.0).max(0.0)).exp());
                if !(err_ms.is_finite() && lam.is_finite()) {
                    return Err(Error::Overflow);
                }
                (lam, err_ms)
            }
            None => (self.settings.lambda, self.err_ms),
        };
        // f = Uᵀφ (f_j = φ_j + Σ_{i<j} U_ij φ_i), g = D f, α = λ + φᵀPφ =
        // λ + fᵀg; the update divides by α and scales by ε / α. Only the
        // non-zeros of φ enter the products: row i of U for each, added in
        // ascending i (each f_j's sum in the order of a column's dot product).
        let nz = &self.nz[..self.nz_len];
        self.f.copy_from_slice(phi);
        for &i in nz {
            let pi = phi[i];
            // U_ij for j > i: row i of the column-major U.
            let mut at = (i + 1) * n + i;
            for fj in &mut self.f[i + 1..] {
                *fj += self.u[at] * pi;
                at += n;
            }
        }
        let mut fg = 0.0;
        for ((gj, fj), dj) in self.g.iter_mut().zip(&self.f).zip(&self.d) {
            *gj = dj * fj;
            fg += fj * *gj;
        }
        let alpha = lambda + fg;
        if !alpha.is_finite() || !(eps * eps).is_finite() {
            return Err(Error::Overflow);
        }
        Ok(Prepared {
            eps,
            lambda,
            err_ms,
        })
    }

    /// The infallible half of [`Rls::update`], after [`Rls::prepare`] with the
    /// same `φ`. With `information` the information matrix, if kept, is
    /// propagated; without it (nobody reads it before the next step) it is
    /// left to [`Rls::refresh_information`].
    pub(crate) fn commit(&mut self, phi: &[f64], step: Prepared, information: bool) -> RlsStep {
        let Prepared {
            eps,
            lambda,
            err_ms,
        } = step;
        self.err_ms = err_ms;
        let alpha = bierman_sweep(
            lambda,
            &mut self.u,
            &mut self.d,
            (&self.f, &self.g),
            &mut self.k,
            &mut self.p_diag,
        );
        let scale = eps / alpha;
        for (t, k) in self.theta.iter_mut().zip(&self.k) {
            *t += k * scale;
        }
        self.loss = lambda * self.loss + lambda * eps * eps / alpha;
        self.n_eff = lambda * self.n_eff + 1.0;
        self.lambda = lambda;
        let capped = self.apply_bound();
        let step = RlsStep {
            prior_error: eps,
            lambda,
            capped,
        };
        self.w_kept &= information;
        if !self.w_kept {
            return step;
        }
        // W ← S⁻¹ (λ W + φφᵀ) S⁻¹: the information form of (3.22) and the
        // congruence of the bound. With S = I (nothing capped) the rank-one
        // term touches only the non-zeros of φ.
        let n = self.n;
        if capped {
            let t = &self.inv_scale;
            for ((row, pi), ti) in self.w.chunks_exact_mut(n).zip(phi).zip(t) {
                for ((w, pj), tj) in row.iter_mut().zip(phi).zip(t) {
                    *w = (lambda * *w + pi * pj) * (ti * tj);
                }
            }
        } else {
            self.w.iter_mut().for_each(|w| *w *= lambda);
            let nz = &self.nz[..self.nz_len];
            for &i in nz {
                let row = &mut self.w[i * n..(i + 1) * n];
                for &j in nz {
                    row[j] += phi[i] * phi[j];
                }
            }
        }
        step
    }

    /// The covariance bound on the U-D factors: `P ← S P S` is
    /// `U ← S U S⁻¹` and `D ← S² D` (`W ← S⁻¹ W S⁻¹` is left to the caller,
    /// with `1 / s_i` in `inv_scale`), `s_i` from the diagonal of `P` in
    /// `p_diag`. Returns whether any entry was capped.
    fn apply_bound(&mut self) -> bool {
        let p_max = match self.settings.covariance_bound {
            CovarianceBound::None => return false,
            CovarianceBound::Diagonal { p_max } => p_max,
        };
        if self.p_diag.iter().all(|&p| p <= p_max) {
            return false;
        }
        for ((s, t), &p) in self
            .scale
            .iter_mut()
            .zip(&mut self.inv_scale)
            .zip(&self.p_diag)
        {
            (*s, *t) = if p > p_max {
                ((p_max / p).sqrt(), (p / p_max).sqrt())
            } else {
                (1.0, 1.0)
            };
        }
        let n = self.n;
        for (j, col) in self.u.chunks_exact_mut(n).enumerate() {
            let tj = self.inv_scale[j];
            let (uj, sj) = (&mut col[..j], &self.scale[..j]);
            for i in 0..j {
                uj[i] *= sj[i] * tj;
            }
        }
        for (d, s) in self.d.iter_mut().zip(&self.scale) {
            *d *= s * s;
        }
        true
    }

    /// The dense covariance `P = U D Uᵀ` into `out` (row-major `n × n`).
    pub fn covariance_into(&self, out: &mut [f64]) -> Result<(), Error> {
        let n = self.n;
        check_len("out", out, n * n)?;
        for r in 0..n {
            for c in r..n {
                // P_rc = Σ_{k ≥ max(r,c)} U_rk D_k U_ck.
                let mut s = 0.0;
                for k in c..n {
                    let urk = if k == r { 1.0 } else { self.u[k * n + r] };
                    let uck = if k == c { 1.0 } else { self.u[k * n + c] };
                    s += urk * self.d[k] * uck;
                }
                out[r * n + c] = s;
                out[c * n + r] = s;
            }
        }
        Ok(())
    }

    /// Column `col` of `P` into `out` (length `n`). Allocates nothing.
    pub fn covariance_column_into(&self, col: usize, out: &mut [f64]) -> Result<(), Error> {
        let n = self.n;
        check_len("out", out, n)?;
        if col >= n {
            return Err(Error::LengthMismatch {
                name: "col",
                expected: n,
                found: col,
            });
        }
        // P e_c = U D (Uᵀ e_c), and (Uᵀ e_c)_k = U_ck is nonzero for k ≥ c only.
        for (r, o) in out.iter_mut().enumerate() {
            let mut s = 0.0;
            for k in r.max(col)..n {
                let urk = if k == r { 1.0 } else { self.u[k * n + r] };
                let uck = if k == col { 1.0 } else { self.u[k * n + col] };
                s += urk * self.d[k] * uck;
            }
            *o = s;
        }
        Ok(())
    }

    /// The information matrix `W = P⁻¹` (row-major), propagated by
    /// `W ← λ W + φφᵀ` and the congruence of the covariance bound rather than
    /// by inverting `P` (O(n²) per update instead of O(n³)); agrees with
    /// [`Rls::information_into`] to rounding. Current after every
    /// [`Rls::update`] and for every [`FhIdentifier`](crate::FhIdentifier)
    /// used on its own; for the candidates of a
    /// [`DeadTimeBank`](crate::DeadTimeBank) only for those whose FH model
    /// is current ([`DeadTimeBank::identifiers`](crate::DeadTimeBank::identifiers)).
    pub fn information(&self) -> &[f64] {
        &self.w
    }

    /// The information matrix, first rebuilt from `U`, `D`
    /// (`W = U⁻ᵀ D⁻¹ U⁻¹`, as [`Rls::information_into`]) if steps that
    /// nobody read left it behind; it is then propagated from the rebuilt
    /// one. Allocates nothing.
    pub(crate) fn refresh_information(&mut self) -> &[f64] {
        if !self.w_kept {
            information(self.n, (&self.u, &self.d), &mut self.w, &mut self.u_inv);
            self.w_kept = true;
        }
        &self.w
    }

    /// The information matrix `W = P⁻¹ = U⁻ᵀ D⁻¹ U⁻¹` computed from the UD
    /// factors into `out` (row-major
    /// `n × n`), using `scratch` (length `n²`) for `U⁻¹`. Allocates nothing.
    pub fn information_into(&self, out: &mut [f64], scratch: &mut [f64]) -> Result<(), Error> {
        let n = self.n;
        check_len("out", out, n * n)?;
        check_len("scratch", scratch, n * n)?;
        information(n, (&self.u, &self.d), out, scratch);
        Ok(())
    }

    /// Replaces θ and `P` (row-major, symmetric positive definite), e.g. to
    /// start warm from a batch fit. On error (also [`Error::OutOfMemory`]
    /// for its workspace) the estimator is unchanged.
    pub fn set_state(&mut self, theta: &[f64], p: &[f64]) -> Result<(), Error> {
        let state = self.factor_state(theta, p)?;
        self.install_state(&state);
        Ok(())
    }

    /// The fallible half of [`Rls::set_state`]: checks θ and `P` and
    /// factors them, allocating fallibly, with the estimator unchanged. The
    /// result fits every estimator of this one's length, each of which
    /// [`Rls::install_state`] can then take it infallibly.
    pub(crate) fn factor_state(&self, theta: &[f64], p: &[f64]) -> Result<Factored, Error> {
        let n = self.n;
        check_len("theta", theta, n)?;
        check_len("p", p, n * n)?;
        if let Some(index) = theta.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                name: "theta",
                index,
            });
        }
        if let Some(index) = p.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { name: "p", index });
        }
        // UD factorisation P = U D Uᵀ, from the last column backwards.
        let mut u = dense_kernels::try_filled(n * n, 0.0)?;
        let mut d = dense_kernels::try_filled(n, 0.0)?;
        for j in (0..n).rev() {
            let mut s = p[j * n + j];
            for k in j + 1..n {
                s -= d[k] * u[k * n + j] * u[k * n + j];
            }
            if !(s > 0.0 && s.is_finite()) {
                return Err(Error::InvalidSetting {
                    name: "p (not positive definite)",
                });
            }
            d[j] = s;
            for i in 0..j {
                let mut t = p[i * n + j];
                for k in j + 1..n {
                    t -= d[k] * u[k * n + i] * u[k * n + j];
                }
                u[j * n + i] = t / s;
            }
        }
        let mut w = dense_kernels::try_filled(n * n, 0.0)?;
        let mut scratch = dense_kernels::try_filled(n * n, 0.0)?;
        information(n, (&u, &d), &mut w, &mut scratch);
        Ok(Factored {
            theta: dense_kernels::try_copy(theta)?,
            u,
            d,
            w,
        })
    }

    /// The infallible half of [`Rls::set_state`]: installs what
    /// [`Rls::factor_state`] computed (for an estimator of this length).
    pub(crate) fn install_state(&mut self, state: &Factored) {
        self.u.copy_from_slice(&state.u);
        self.d.copy_from_slice(&state.d);
        self.w.copy_from_slice(&state.w);
        self.w_kept = true;
        self.theta.copy_from_slice(&state.theta);
    }

    /// Sets the weighted loss and sample count (warm start from a batch fit).
    pub(crate) fn set_loss(&mut self, loss: f64, n_eff: f64) {
        self.loss = loss;
        self.n_eff = n_eff;
    }
}

/// θ and `P` checked and factored by [`Rls::factor_state`], not yet installed.
#[derive(Debug)]
pub(crate) struct Factored {
    theta: Vec<f64>,
    u: Vec<f64>,
    d: Vec<f64>,
    w: Vec<f64>,
}

impl Factored {
    /// The checked θ.
    pub(crate) fn theta(&self) -> &[f64] {
        &self.theta
    }
}

/// `W = P⁻¹ = U⁻ᵀ D⁻¹ U⁻¹` from the UD factors `(u, d)` of length `n² , n`
/// into `out` (`n²`), `scratch` (`n²`) holding `U⁻¹`: [`Rls::information_into`]
/// without its length checks, shared with [`Rls::factor_state`].
fn information(n: usize, (u, d): (&[f64], &[f64]), out: &mut [f64], scratch: &mut [f64]) {
    let v = scratch;
    // V = U⁻¹ by back substitution, column by column (unit upper triangular).
    for j in 0..n {
        v[j * n + j] = 1.0;
        for i in (0..j).rev() {
            let mut s = u[j * n + i];
            for k in i + 1..j {
                s += u[k * n + i] * v[k * n + j];
            }
            v[i * n + j] = -s;
        }
    }
    for k in 0..n {
        for l in k..n {
            let mut s = 0.0;
            for i in 0..=k {
                s += v[i * n + k] * v[i * n + l] / d[i];
            }
            out[k * n + l] = s;
            out[l * n + k] = s;
        }
    }
}

/// The next `want` words of a saved state, staged in a fallibly allocated
/// buffer ([`Error::OutOfMemory`]); fewer words ([`Error::LengthMismatch`])
/// or a non-finite one ([`Error::NonFinite`]) are refused, both named `name`.
pub(crate) fn take_words(
    name: &'static str,
    words: &mut dyn Iterator<Item = f64>,
    want: usize,
) -> Result<Vec<f64>, Error> {
    let got = dense_kernels::try_take(words, want)?;
    check_len(name, &got, want)?;
    if let Some(index) = got.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { name, index });
    }
    Ok(got)
}

/// Bierman's sweep (3.22 on the factors) over the columns of `U`
/// (column-major, `n × n`) and `D`, with `f = Uᵀφ` and `g = D f`; returns
/// `α = λ + φᵀPφ`. Leaves the gain before its division by α, `P φ`, in `k`
/// and the diagonal of the updated `U D Uᵀ` in `p_diag`, which the
/// covariance bound reads.
///
/// Column `j` of the sweep takes `α_j = α_{j-1} + f_j g_j`,
/// `D_j ← D_j α_{j-1} / (α_j λ)` and `p_j = −f_j / α_{j-1}`, then for each
/// row `i < j`: `U_ij ← U_ij + p_j k_i`, `k_i ← k_i + U_ij g_j` (the old
/// `U_ij`), `P_ii ← P_ii + U_ij² D_j` (the new one), from `k_i = g_i` and
/// `P_ii = D_i`. Row `i` reads only its own running `k_i` and `P_ii` and the
/// column scalars, so the sweep runs in two passes: the scalar chain, then
/// the rows in blocks of [`SWEEP_ROWS`] whose running values stay in
/// registers across the columns. Every entry sees the same operations in
/// the same order as in the column-by-column sweep: the result is
/// bit-identical to it. Not inlined, and its slices separate arguments: so
/// the compiler knows they do not overlap.
#[inline(never)]
fn bierman_sweep(
    lambda: f64,
    u: &mut [f64],
    d: &mut [f64],
    (f, g): (&[f64], &[f64]),
    k: &mut [f64],
    p_diag: &mut [f64],
) -> f64 {
    let n = d.len();
    // The scalar chain; p_j is staged in p_diag[j] until row j's P_jj
    // replaces it (rows run in ascending order, and row i reads p_j for
    // j > i only).
    let mut alpha = lambda;
    for (((dj, &fj), &gj), pj) in d.iter_mut().zip(f).zip(g).zip(p_diag.iter_mut()) {
        let alpha_prev = alpha;
        alpha += fj * gj;
        *dj *= alpha_prev / (alpha * lambda);
        *pj = -fj / alpha_prev;
    }
    let d = &*d;
    let mut i0 = 0;
    while i0 + SWEEP_ROWS <= n {
        sweep_rows::<SWEEP_ROWS>(i0, u, d, g, k, p_diag);
        i0 += SWEEP_ROWS;
    }
    while i0 + 2 <= n {
        sweep_rows::<2>(i0, u, d, g, k, p_diag);
        i0 += 2;
    }
    if i0 < n {
        sweep_rows::<1>(i0, u, d, g, k, p_diag);
    }
    alpha
}

/// Rows of `U` swept together by [`bierman_sweep`]: their twelve running
/// `k_i` and `P_ii` take six of the sixteen SSE registers, leaving room for
/// the column scalars. Of 2, 4, 6 and 8 rows, 6 costs the fewest
/// instructions at the dead-time bank's `n = 13` (callgrind, `profile_step`).
const SWEEP_ROWS: usize = 6;

/// Rows `i0..i0 + W` of [`bierman_sweep`], after its scalar chain (`d`
/// updated, `p_j` staged in `p_diag[j]` for `j ≥ i0`); writes their `k_i`
/// and `P_ii`.
#[inline(always)]
fn sweep_rows<const W: usize>(
    i0: usize,
    u: &mut [f64],
    d: &[f64],
    g: &[f64],
    k: &mut [f64],
    p_diag: &mut [f64],
) {
    let n = d.len();
    let (g, p_diag) = (&g[..n], &mut p_diag[..n]);
    let mut kr = [0.0; W];
    kr.copy_from_slice(&g[i0..i0 + W]);
    let mut pr = [0.0; W];
    pr.copy_from_slice(&d[i0..i0 + W]);
    // Columns i0 + 1..i0 + W hold the block's upper triangle: column j has
    // rows i0..j above its diagonal; the later columns have all W.
    for c in 1..W {
        let j = i0 + c;
        let col = (p_diag[j], g[j], d[j]);
        let rows = &mut u[j * n + i0..j * n + j];
        for r in 0..c {
            sweep_entry(&mut rows[r], &mut kr[r], &mut pr[r], col);
        }
    }
    for j in i0 + W..n {
        let col = (p_diag[j], g[j], d[j]);
        let rows = &mut u[j * n + i0..j * n + i0 + W];
        for r in 0..W {
            sweep_entry(&mut rows[r], &mut kr[r], &mut pr[r], col);
        }
    }
    k[i0..i0 + W].copy_from_slice(&kr);
    p_diag[i0..i0 + W].copy_from_slice(&pr);
}

/// One entry `U_ij` of [`bierman_sweep`] with the column scalars
/// `(p_j, g_j, D_j)`.
#[inline(always)]
fn sweep_entry(uij: &mut f64, ki: &mut f64, pii: &mut f64, (pj, gj, dj): (f64, f64, f64)) {
    let old = *uij;
    let new = old + pj * *ki;
    *uij = new;
    *ki += old * gj;
    *pii += new * new * dj;
}

pub(crate) fn check_len(name: &'static str, s: &[f64], expected: usize) -> Result<(), Error> {
    if s.len() == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            name,
            expected,
            found: s.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dense_kernels::dot;

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The UD update against the printed recursion (3.21–3.22) in dense form,
    /// for every split of the rows into the sweep's blocks (full blocks, a
    /// pair, a single row); the diagonal the sweep leaves for the covariance
    /// bound is that of `P`.
    #[test]
    fn ud_matches_dense_recursion() {
        for n in 1..=2 * SWEEP_ROWS + 3 {
            ud_matches_dense_recursion_at(n);
        }
    }

    fn ud_matches_dense_recursion_at(n: usize) {
        let lambda = 0.95;
        let settings = RlsSettings {
            lambda,
            p0: 10.0,
            covariance_bound: CovarianceBound::None,
            variable_forgetting: None,
        };
        let mut rls = Rls::new(n, settings).unwrap();
        let mut p = vec![0.0; n * n];
        for i in 0..n {
            p[i * n + i] = 10.0;
        }
        let mut theta = vec![0.0; n];
        let mut rng = Lcg(7);
        for _ in 0..40 {
            let phi: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            let y = rng.next();
            rls.update(&phi, y).unwrap();
            let pphi: Vec<f64> = (0..n).map(|r| dot(&p[r * n..r * n + n], &phi)).collect();
            let den = lambda + dot(&phi, &pphi);
            let eps = y - dot(&phi, &theta);
            for r in 0..n {
                theta[r] += pphi[r] * eps / den;
            }
            for r in 0..n {
                for c in 0..n {
                    p[r * n + c] = (p[r * n + c] - pphi[r] * pphi[c] / den) / lambda;
                }
            }
        }
        let mut pud = vec![0.0; n * n];
        rls.covariance_into(&mut pud).unwrap();
        for i in 0..n * n {
            assert!(
                (pud[i] - p[i]).abs() < 1e-9 * (1.0 + p[i].abs()),
                "n {n}: P[{i}]"
            );
        }
        for i in 0..n {
            assert!((rls.theta()[i] - theta[i]).abs() < 1e-9, "n {n}: θ[{i}]");
            let pii = p[i * n + i];
            assert!(
                (rls.p_diag[i] - pii).abs() < 1e-9 * (1.0 + pii),
                "n {n}: P_ii[{i}]"
            );
        }
        let c = 3.min(n - 1);
        let mut col = vec![0.0; n];
        rls.covariance_column_into(c, &mut col).unwrap();
        for r in 0..n {
            assert!((col[r] - pud[r * n + c]).abs() < 1e-12 * (1.0 + col[r].abs()));
        }
    }

    /// Steps whose information matrix nobody reads leave it behind; it is
    /// rebuilt from `U`, `D` when read, agrees with the one propagated
    /// throughout to rounding, and a restore in between (the saved matrix
    /// marked as not kept) continues bit for bit, also when the restored
    /// estimator's next step reads it.
    #[test]
    fn information_left_behind_is_rebuilt_and_restored_exactly() {
        let n = 5;
        let settings = RlsSettings {
            lambda: 0.95,
            ..RlsSettings::default()
        };
        let mut eager = Rls::new(n, settings).unwrap();
        let mut lazy = eager.clone();
        let mut rng = Lcg(5);
        let mut sample =
            || -> (Vec<f64>, f64) { ((0..n).map(|_| rng.next()).collect(), rng.next()) };
        for k in 0..60 {
            let (phi, y) = sample();
            eager.update(&phi, y).unwrap();
            let step = lazy.prepare(&phi, y).unwrap();
            lazy.commit(&phi, step, k % 20 == 19);
        }
        // Left behind by the 60th step (19 unread before it).
        let mut saved = Vec::new();
        lazy.save_state(&mut saved);
        let mut restored = Rls::new(n, settings).unwrap();
        restored.load_state(&mut saved.iter().copied()).unwrap();
        let (phi, y) = sample();
        eager.update(&phi, y).unwrap();
        for rls in [&mut lazy, &mut restored] {
            let step = rls.prepare(&phi, y).unwrap();
            rls.commit(&phi, step, true);
        }
        let scale = eager
            .information()
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        for ((l, r), e) in lazy
            .refresh_information()
            .iter()
            .zip(restored.refresh_information())
            .zip(eager.information())
        {
            assert_eq!(l.to_bits(), r.to_bits());
            assert!((l - e).abs() <= 1e-12 * scale, "{l} vs {e}");
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        lazy.save_state(&mut a);
        restored.save_state(&mut b);
        assert_eq!(a, b);
        assert_eq!(lazy.ud(), eager.ud());
    }

    #[test]
    fn information_is_inverse_and_set_state_round_trips() {
        let n = 4;
        let mut rls = Rls::new(n, RlsSettings::default()).unwrap();
        let mut rng = Lcg(3);
        for _ in 0..30 {
            let phi: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            rls.update(&phi, rng.next()).unwrap();
        }
        let mut p = vec![0.0; n * n];
        let mut w = vec![0.0; n * n];
        let mut s = vec![0.0; n * n];
        rls.covariance_into(&mut p).unwrap();
        rls.information_into(&mut w, &mut s).unwrap();
        for r in 0..n {
            for c in 0..n {
                let pw: f64 = (0..n).map(|k| p[r * n + k] * w[k * n + c]).sum();
                let id = if r == c { 1.0 } else { 0.0 };
                assert!((pw - id).abs() < 1e-9, "PW[{r},{c}] = {pw}");
            }
        }
        // The propagated information matrix agrees with the inverse of the UD factors.
        for (tracked, computed) in rls.information().iter().zip(&w) {
            assert!((tracked - computed).abs() < 1e-9 * (1.0 + computed.abs()));
        }
        let mut other = Rls::new(n, RlsSettings::default()).unwrap();
        other.set_state(rls.theta(), &p).unwrap();
        let mut p2 = vec![0.0; n * n];
        other.covariance_into(&mut p2).unwrap();
        for i in 0..n * n {
            assert!((p2[i] - p[i]).abs() < 1e-12 * (1.0 + p[i].abs()));
        }
    }

    #[test]
    fn diagonal_bound_caps_unexcited_directions_only() {
        let settings = RlsSettings {
            lambda: 0.9,
            p0: 1.0,
            covariance_bound: CovarianceBound::Diagonal { p_max: 5.0 },
            variable_forgetting: None,
        };
        let mut rls = Rls::new(3, settings).unwrap();
        // Only parameter 0 is excited: 1 and 2 would grow as 0.9^-k.
        for _ in 0..200 {
            rls.update(&[1.0, 0.0, 0.0], 1.0).unwrap();
        }
        let mut p = vec![0.0; 9];
        rls.covariance_into(&mut p).unwrap();
        assert!((p[4] - 5.0).abs() < 1e-12 && (p[8] - 5.0).abs() < 1e-12);
        // The excited direction keeps the steady state of λ-forgetting:
        // P00 = (1 − λ) / 1, untouched by the caps of the others.
        assert!((p[0] - 0.1).abs() < 1e-9, "P00 = {}", p[0]);
        // The propagated W follows the congruence of the caps.
        let (mut w, mut scratch) = (vec![0.0; 9], vec![0.0; 9]);
        rls.information_into(&mut w, &mut scratch).unwrap();
        for (tracked, computed) in rls.information().iter().zip(&w) {
            assert!((tracked - computed).abs() < 1e-9 * (1.0 + computed.abs()));
        }
    }

    #[test]
    fn rejects_bad_settings_and_samples() {
        let ok = RlsSettings::default();
        assert!(matches!(
            Rls::new(2, RlsSettings { lambda: 1.01, ..ok }),
            Err(Error::ForgettingOutOfRange { .. })
        ));
        assert!(matches!(
            Rls::new(2, RlsSettings { p0: 0.0, ..ok }),
            Err(Error::NonPositiveP0 { .. })
        ));
        assert!(matches!(Rls::new(0, ok), Err(Error::ZeroOrder { .. })));
        let mut rls = Rls::new(2, ok).unwrap();
        rls.update(&[1.0, 0.5], 1.0).unwrap();
        let before = rls.clone();
        assert!(rls.update(&[f64::NAN, 0.5], 1.0).is_err());
        assert!(rls.update(&[1.0, 0.5], f64::INFINITY).is_err());
        assert!(rls.update(&[1e300, 1e300], 1.0).is_err());
        assert_eq!(rls.theta(), before.theta());
        assert_eq!(rls.ud(), before.ud());
    }

    #[test]
    fn variable_forgetting_rises_at_noise_level_and_falls_after_a_change() {
        let settings = RlsSettings {
            lambda: 0.95,
            variable_forgetting: Some(VariableForgetting {
                noise_std: 0.01,
                ..Default::default()
            }),
            ..RlsSettings::default()
        };
        let mut rls = Rls::new(2, settings).unwrap();
        let mut rng = Lcg(11);
        let mut run = |rls: &mut Rls, gain: f64, k: usize| {
            let mut lam = 0.0;
            for _ in 0..k {
                let x = rng.next();
                let e = 0.02 * rng.next() * 3f64.sqrt(); // std 0.01
                lam = rls.update(&[x, 1.0], gain * x + e).unwrap().lambda;
            }
            lam
        };
        let settled = run(&mut rls, 1.0, 2000);
        assert!(settled > 0.998, "λ at the noise level: {settled}");
        let after_change = run(&mut rls, 3.0, 5);
        assert!(after_change < 0.96, "λ after the change: {after_change}");
    }
}
