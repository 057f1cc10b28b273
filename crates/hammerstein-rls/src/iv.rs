//! Recursive simplified refined instrumental variables (SRIV, Young) on the
//! gFH regressor (3.19): a consistent alternative to equation-error least
//! squares under output noise, also in closed loop.
//!
//! With `y(k) = x(k) + e(k)`, `e` white, the ARX form `A(q) y = Σ_j B_j
//! f(u(k−nd−j)) + A(q) e` (`A(q) = 1 − Σ a_i q^{−i}`) has the equation error
//! `A(q) e`, a moving average over `e(k−na) … e(k)`: least squares is biased
//! because `y(k−i)` in φ contains `e(k−i)`, and in closed loop, where `u(t)`
//! depends on `y(t)`, so does every input with `t ≥ k − na`. Filtering the
//! regression by `1/Â(q)`, the current estimate of `1/A`, leaves the white
//! `e(k)` as its error once `Â = A`:
//!
//! `y_f(k) = φ_f(k)ᵀ θ + e(k)`, `y_f = y / Â(q)`, `φ_f = φ / Â(q)`,
//!
//! each entry of the regressor φ (3.19) filtered as its own channel, so
//! that the filtered residual is exactly the raw residual filtered, also
//! while `Â` changes (filtering one membership history and reading it at
//! several lags would not commute with a changing filter: on the slow
//! chapter 5 plants, `a ≈ 0.99`, that broke the estimate). The instruments
//! `z_f = z / Â(q)`, `z(k) = [x̂(k−1) … x̂(k−na), μ(u(k−nd−1)) … μ(u(k−nd−nb))]`,
//! hold only data up to `k − 1` (`x̂`, the noise-free output of the identified
//! FH model simulated on `u`, Young's auxiliary model
//! `x̂(k) = Σ a_i x̂(k−i) + Σ b_j f(u(k−nd−j))`), so they are uncorrelated with
//! `e(k)` whatever the controller does with the measurements, and correlated
//! with φ_f through the plant. The recursive IV estimate (Söderström & Stoica,
//! *System Identification*, 1989, §8; Ljung, *System Identification*, 2nd
//! ed., (11.40)) solves `Σ λ^{k−t} z_f(t) (y_f(t) − φ_f(t)ᵀ θ) = 0`:
//!
//! `θ ← θ + P z_f (y_f − φ_fᵀθ) / (λ + φ_fᵀ P z_f)`,
//! `P ← (P − P z_f φ_fᵀ P / (λ + φ_fᵀ P z_f)) / λ`,
//!
//! `P` the (non-symmetric) inverse of `Σ λ^{k−t} z_f φ_fᵀ`. The memberships of
//! each lag sum to one (Ruspini), so adding `c` to block 1 of θ and
//! subtracting it from block `j ≥ 2` leaves the predictions unchanged; the
//! gauge is fixed, `θ_{j,N} = 0` for `j ≥ 2` (those entries of φ and z, and
//! the rows and columns of `P`, are zero), so the recursion cannot wander
//! along that direction; the projection, in the metric `W` that cannot see
//! it either, picks the rank-one point of the class. `Â` follows the
//! identified `a` whenever that is stable (Schur–Cohn); the auxiliary model
//! needs a model to simulate, so the recursion starts from the least-squares
//! state after a number of samples per parameter (`IV_START` in the
//! identifier), a start whose weight decays with the samples. θ_IV is
//! handed to the same projection onto the FH structure (in the RLS metric
//! `W`) and unity-gain extraction as θ_LS: a consistent θ on the FH set
//! projects onto itself.

use ts_fuzzy::Partition;

use crate::rls::{CovarianceBound, Rls};
use crate::Error;

/// Which estimate of the gFH parameters the projection starts from.
///
/// ```
/// use hammerstein_rls::{BiasCompensation, Estimator, IdentifierSettings};
/// assert_eq!(Estimator::default(), Estimator::LeastSquares);
/// let iv = IdentifierSettings { estimator: Estimator::InstrumentalVariables, ..Default::default() };
/// assert!(iv.validate().is_ok());
/// // Bias compensation corrects least squares; with IV it is refused.
/// let both = IdentifierSettings { bias_compensation: BiasCompensation::EstimatedNoise, ..iv };
/// assert!(both.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Estimator {
    /// Equation-error least squares (the RLS estimate, optionally bias
    /// compensated by [`crate::BiasCompensation`]).
    #[default]
    LeastSquares,
    /// Recursive instrumental variables with auxiliary-model instruments (see
    /// the module documentation); consistent under white output noise in
    /// open and closed loop. Excludes bias compensation.
    InstrumentalVariables,
}

/// A simulated output beyond this multiple of `1 + max |d|` means the
/// auxiliary model is unstable: its history restarts from the measurement.
const DIVERGED: f64 = 100.0;

/// The recursive SRIV estimator's state and workspace, all allocated by
/// [`Instruments::new`].
#[derive(Debug, Clone)]
pub(crate) struct Instruments {
    na: usize,
    nb: usize,
    nd: usize,
    ns: usize,
    /// Whether θ, `P` hold the IV recursion (else it waits for the LS start).
    active: bool,
    /// Whether the last step fell back to the LS state (reported, not saved).
    fell_back: bool,
    theta: Vec<f64>,
    /// Row-major `n × n`.
    p: Vec<f64>,
    phi: Vec<f64>,
    z: Vec<f64>,
    pz: Vec<f64>,
    phi_p: Vec<f64>,
    /// The prefilter's `â_1 … â_na` (the last stable identified `a`).
    af: Vec<f64>,
    /// Schur–Cohn workspace (`2 na`).
    schur: Vec<f64>,
    /// `u(k−1) … u(k−nd−nb)`, `y(k) … y(k−na+1)` and `x̂(k) … x̂(k−na)`
    /// after the push of sample `k`.
    u_hist: Vec<f64>,
    y_hist: Vec<f64>,
    x_hist: Vec<f64>,
    /// Rows `φ_f(k) … φ_f(k−na)` and `z(k) …` of `n` filtered channels,
    /// and `y_f(k) … y_f(k−na)`, after the push of sample `k`.
    phif_hist: Vec<f64>,
    zf_hist: Vec<f64>,
    yf_hist: Vec<f64>,
}

impl Instruments {
    pub(crate) fn new(na: usize, nb: usize, nd: usize, ns: usize) -> Result<Self, Error> {
        let n = na + nb * ns;
        let rows = dense_kernels::try_size(na + 1, n)?;
        let filled = |len| dense_kernels::try_filled(len, 0.0);
        Ok(Instruments {
            na,
            nb,
            nd,
            ns,
            active: false,
            fell_back: false,
            theta: filled(n)?,
            p: filled(dense_kernels::try_size(n, n)?)?,
            phi: filled(n)?,
            z: filled(n)?,
            pz: filled(n)?,
            phi_p: filled(n)?,
            af: filled(na)?,
            schur: filled(2 * na)?,
            u_hist: filled(nd + nb)?,
            y_hist: filled(na)?,
            x_hist: filled(na + 1)?,
            phif_hist: filled(rows)?,
            zf_hist: filled(rows)?,
            yf_hist: filled(na + 1)?,
        })
    }

    pub(crate) fn is_active(&self) -> bool {
        self.active
    }

    pub(crate) fn fell_back(&self) -> bool {
        self.fell_back
    }

    /// Waits for the next LS start.
    pub(crate) fn stop(&mut self) {
        self.active = false;
    }

    pub(crate) fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// Sample `k`: `u = u(k−1)`, `y = y(k)`, and the model `(a, b, d)`
    /// identified up to `k − 1`, which the prefilter (when stable) and the
    /// auxiliary model follow. Builds the raw regressor φ(k) (3.19) and
    /// instruments `z(k)`, filters them channel by channel, and shifts in
    /// `x̂(k)` and the filtered rows.
    pub(crate) fn push(
        &mut self,
        u: f64,
        y: f64,
        (a, b, d): (&[f64], &[f64], &[f64]),
        partition: &Partition,
    ) {
        if is_stable(a, &mut self.schur) {
            self.af.copy_from_slice(a);
        }
        let (na, ns, n) = (self.na, self.ns, self.theta.len());
        shift_in(&mut self.u_hist, u);
        self.phi.fill(0.0);
        self.z.fill(0.0);
        self.phi[..na].copy_from_slice(&self.y_hist);
        self.z[..na].copy_from_slice(&self.x_hist[..na]);
        for j in 1..=self.nb {
            let m = partition.membership(self.u_hist[self.nd + j - 1]);
            let base = na + (j - 1) * ns + m.index;
            for v in [&mut self.phi, &mut self.z] {
                v[base] = m.weights[0];
                v[base + 1] = m.weights[1];
            }
        }
        for i in gauge(na, self.nb, ns) {
            self.phi[i] = 0.0;
            self.z[i] = 0.0;
        }
        let f = |v: f64| {
            let m = partition.membership(v);
            m.weights[0] * d[m.index] + m.weights[1] * d[m.index + 1]
        };
        let mut x = dense_kernels::dot(a, &self.x_hist[..na]);
        for (j, bj) in b.iter().enumerate() {
            x += bj * f(self.u_hist[self.nd + j]);
        }
        let scale = 1.0 + d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !(x.is_finite() && x.abs() <= DIVERGED * scale) {
            // Restarted from the measurement, an instrument only from k + 1
            // on, where e(k) is past: it stays uncorrelated with the error.
            self.x_hist.fill(y);
            x = y;
        }
        shift_in(&mut self.x_hist, x);
        // Each channel is filtered as its own signal, so that the filtered
        // residual is the raw residual filtered, also while Â changes (a
        // filtered history shifted would not commute with a changing filter).
        for (hist, raw) in [
            (&mut self.phif_hist, &self.phi),
            (&mut self.zf_hist, &self.z),
        ] {
            let len = hist.len();
            hist.copy_within(0..len - n, n);
            let (row, older) = hist.split_at_mut(n);
            row.copy_from_slice(raw);
            for (ai, prev) in self.af.iter().zip(older.chunks_exact(n)) {
                dense_kernels::axpy(*ai, prev, row);
            }
        }
        let yf = y + dense_kernels::dot(&self.af, &self.yf_hist[..na]);
        shift_in(&mut self.yf_hist, yf);
        shift_in(&mut self.y_hist, y);
    }

    /// Starts the recursion from the least-squares state of `rls`.
    /// Starts the recursion from the least-squares state of `rls`, moved
    /// to the gauge `θ_{j,N} = 0` (`j ≥ 2`) along the directions that do not
    /// change its predictions.
    pub(crate) fn start(&mut self, rls: &Rls) {
        self.theta.copy_from_slice(rls.theta());
        // Cannot fail: the sizes are fixed at construction.
        self.active = rls.covariance_into(&mut self.p).is_ok();
        let (na, ns, n) = (self.na, self.ns, self.theta.len());
        for i in gauge(self.na, self.nb, self.ns) {
            let c = self.theta[i];
            self.theta[i + 1 - ns..=i].iter_mut().for_each(|t| *t -= c);
            self.theta[na..na + ns].iter_mut().for_each(|t| *t += c);
            for r in 0..n {
                self.p[r * n + i] = 0.0;
                self.p[i * n + r] = 0.0;
            }
        }
    }

    /// `P ← p I` after a detected change of the plant, θ kept (and the gauge).
    pub(crate) fn reset_covariance(&mut self, p: f64) {
        let n = self.theta.len();
        for (i, x) in self.p.iter_mut().enumerate() {
            *x = if i % (n + 1) == 0 { p } else { 0.0 };
        }
        for i in gauge(self.na, self.nb, self.ns) {
            self.p[i * n + i] = 0.0;
        }
    }

    /// One step of the recursion on the sample pushed last; falls back to
    /// the LS state of `rls` (already updated with the sample) when the step
    /// is singular or overflows.
    pub(crate) fn step(&mut self, lambda: f64, bound: CovarianceBound, rls: &Rls) {
        let n = self.theta.len();
        self.phi.copy_from_slice(&self.phif_hist[..n]);
        self.z.copy_from_slice(&self.zf_hist[..n]);
        self.fell_back = true;
        let (p, z) = (&self.p, &self.z);
        for (o, row) in self.pz.iter_mut().zip(p.chunks_exact(n)) {
            *o = dense_kernels::dot(row, z);
        }
        self.phi_p.fill(0.0);
        for (fr, row) in self.phi.iter().zip(p.chunks_exact(n)) {
            if *fr != 0.0 {
                dense_kernels::axpy(*fr, row, &mut self.phi_p);
            }
        }
        let den = lambda + dense_kernels::dot(&self.phi, &self.pz);
        let eps = self.yf_hist[0] - dense_kernels::dot(&self.phi, &self.theta);
        // A denominator near zero: the instruments have (nearly) lost their
        // correlation with φ_f in the direction of z, and the gain would be unbounded.
        if !(den.is_finite() && den.abs() > 1e-9 * lambda && eps.is_finite()) {
            self.start(rls);
            return;
        }
        dense_kernels::axpy(eps / den, &self.pz, &mut self.theta);
        let inv_lambda = 1.0 / lambda;
        for (row, k) in self.p.chunks_exact_mut(n).zip(&self.pz) {
            let c = k / den;
            for (x, q) in row.iter_mut().zip(&self.phi_p) {
                *x = (*x - c * q) * inv_lambda;
            }
        }
        if let CovarianceBound::Diagonal { p_max } = bound {
            self.apply_bound(p_max);
        }
        if self.theta.iter().chain(&self.p).any(|x| !x.is_finite()) {
            self.start(rls);
            return;
        }
        self.fell_back = false;
    }

    /// The RLS's diagonal cap by the congruence `P ← S P S`,
    /// `s_i = min(1, sqrt(p_max / |P_ii|))`: the inverse of scaling the
    /// accumulated `Σ z φ_fᵀ` up by `S⁻¹` on both sides, so an unexcited
    /// direction cannot wind up under forgetting. Uses `pz` as workspace.
    fn apply_bound(&mut self, p_max: f64) {
        let n = self.theta.len();
        let mut capped = false;
        for (i, s) in self.pz.iter_mut().enumerate() {
            let pii = self.p[i * n + i].abs();
            *s = if pii > p_max {
                capped = true;
                (p_max / pii).sqrt()
            } else {
                1.0
            };
        }
        if capped {
            for (row, sr) in self.p.chunks_exact_mut(n).zip(&self.pz) {
                for (x, sc) in row.iter_mut().zip(&self.pz) {
                    *x *= sr * sc;
                }
            }
        }
    }

    fn words_mut(&mut self) -> [&mut Vec<f64>; 9] {
        [
            &mut self.theta,
            &mut self.p,
            &mut self.af,
            &mut self.u_hist,
            &mut self.y_hist,
            &mut self.x_hist,
            &mut self.phif_hist,
            &mut self.zf_hist,
            &mut self.yf_hist,
        ]
    }

    /// The saved vectors, in the order of [`Instruments::words_mut`].
    fn words(&self) -> [&[f64]; 9] {
        [
            &self.theta,
            &self.p,
            &self.af,
            &self.u_hist,
            &self.y_hist,
            &self.x_hist,
            &self.phif_hist,
            &self.zf_hist,
            &self.yf_hist,
        ]
    }

    /// Words: the active flag, θ, `P`, the prefilter and the histories.
    pub(crate) fn save_state(&self, out: &mut impl Extend<f64>) {
        out.extend([if self.active { 1.0 } else { 0.0 }]);
        for v in self.words() {
            out.extend(v.iter().copied());
        }
    }

    /// The first half of restoring what [`Instruments::save_state`] wrote:
    /// the saved words, taken from `words` (staged fallibly,
    /// [`Error::OutOfMemory`]) and checked, nothing changed.
    pub(crate) fn read_state(
        &self,
        words: &mut dyn Iterator<Item = f64>,
    ) -> Result<Vec<f64>, Error> {
        let want = 1 + self.words().iter().map(|v| v.len()).sum::<usize>();
        let got = crate::rls::take_words("saved instrumental variables", words, want)?;
        if got[0] != 0.0 && got[0] != 1.0 {
            return Err(Error::InvalidSetting {
                name: "saved instrumental variables (flag)",
            });
        }
        Ok(got)
    }

    /// The infallible half: installs words [`Instruments::read_state`] returned.
    pub(crate) fn apply_state(&mut self, saved: &[f64]) {
        self.active = saved[0] == 1.0;
        let mut rest = &saved[1..];
        for v in self.words_mut() {
            let (head, tail) = rest.split_at(v.len());
            v.copy_from_slice(head);
            rest = tail;
        }
    }
}

/// The entries `θ_{j,N}`, `j ≥ 2`, held at zero (see the module documentation).
fn gauge(na: usize, nb: usize, ns: usize) -> impl Iterator<Item = usize> {
    (2..=nb).map(move |j| na + j * ns - 1)
}

/// Shifts `v` by one and puts `x` first.
fn shift_in(v: &mut [f64], x: f64) {
    let len = v.len();
    v.copy_within(0..len - 1, 1);
    v[0] = x;
}

/// Whether `A(z) = 1 − Σ a_i z^{−i}` has all its roots inside the unit
/// circle: the Schur–Cohn step-down recursion, whose reflection coefficients
/// `κ_m` (the last coefficient of the degree-`m` polynomial) must all satisfy
/// `|κ_m| < 1`; `c_i ← (c_i − κ_m c_{m−i}) / (1 − κ_m²)`. `work` holds `2 na`.
fn is_stable(a: &[f64], work: &mut [f64]) -> bool {
    let na = a.len();
    let (c, next) = work.split_at_mut(na);
    for (ci, ai) in c.iter_mut().zip(a) {
        *ci = -ai;
    }
    for m in (1..=na).rev() {
        let k = c[m - 1];
        if k.is_nan() || k.abs() >= 1.0 {
            return false;
        }
        let den = 1.0 - k * k;
        for i in 1..m {
            next[i - 1] = (c[i - 1] - k * c[m - i - 1]) / den;
        }
        c[..m - 1].copy_from_slice(&next[..m - 1]);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::{is_stable, Instruments};
    use crate::rls::{CovarianceBound, Rls, RlsSettings};
    use ts_fuzzy::Partition;

    /// The recursion against the normal equations it solves, by a dense LU:
    /// `(λ^k P0⁻¹ + Σ λ^{k−t} z φ_fᵀ) θ = Σ λ^{k−t} z y_f` from θ(0) = 0.
    #[test]
    fn recursion_solves_the_weighted_iv_equations() {
        let (na, nb, nd) = (2, 1, 1);
        let part = Partition::uniform(0.0, 1.0, 4).unwrap();
        let n = na + nb * 4;
        let (lambda, p0) = (0.99, 100.0);
        let settings = RlsSettings {
            lambda,
            p0,
            covariance_bound: CovarianceBound::None,
            variable_forgetting: None,
        };
        let rls = Rls::new(n, settings).unwrap();
        let mut iv = Instruments::new(na, nb, nd, 4).unwrap();
        iv.start(&rls);
        let model = ([0.5, 0.2], [0.3], [0.0, 0.3, 0.5, 1.0]);
        let mut m = nalgebra::DMatrix::<f64>::identity(n, n) / p0;
        let mut r = nalgebra::DVector::<f64>::zeros(n);
        let mut seed = 1u64;
        for k in 0..300 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            let y = (k as f64 * 0.1).sin() + u * 0.3;
            iv.push(u, y, (&model.0, &model.1, &model.2), &part);
            iv.step(lambda, CovarianceBound::None, &rls);
            assert!(!iv.fell_back());
            let z = nalgebra::DVector::from_column_slice(&iv.z);
            let phi = nalgebra::DVector::from_column_slice(&iv.phi);
            m = m * lambda + &z * phi.transpose();
            r = r * lambda + &z * iv.yf_hist[0];
        }
        let theta = m.lu().solve(&r).unwrap();
        for (got, want) in iv.theta().iter().zip(theta.iter()) {
            assert!(
                (got - want).abs() < 1e-8 * (1.0 + want.abs()),
                "{got} vs {want}"
            );
        }
    }

    #[test]
    fn schur_cohn_agrees_with_the_roots() {
        let mut w = [0.0; 4];
        // Roots 0.75 ± 0.37i (|z| = 0.84), 0.6 ± 0.2i; 1.1 and 0.5; z = 1.
        assert!(is_stable(&[1.5, -0.7], &mut w));
        assert!(is_stable(&[1.2, -0.4], &mut w));
        assert!(!is_stable(&[1.6, -0.55], &mut w));
        assert!(!is_stable(&[1.0], &mut w[..2]));
        assert!(is_stable(&[0.992], &mut w[..2]));
        assert!(!is_stable(&[-1.2], &mut w[..2]));
        // Complex pair of modulus sqrt(1.05) > 1.
        assert!(!is_stable(&[1.0, -1.05], &mut w));
    }
}
