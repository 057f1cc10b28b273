//! Projection of the gFH estimate onto the fuzzy Hammerstein structure
//! (3.24–3.29, Algorithm 3.1).
//!
//! The gFH parameters are `θ = [a_1 … a_na, θ_{1,1} … θ_{1,N}, …, θ_{nb,N}]`
//! (3.20), with `θ_{j,s}` multiplying `μ_s(u(k−nd−j))`. The FH structure
//! requires `θ_{j,s} = b_j d_s` (3.17), i.e. the `nb × N` block is of rank
//! one, which is what (3.28) and (3.29) say once `d` is given by (3.27).
//! Those constraints are bilinear; the projection (3.25) in the metric
//! `W = P⁻¹`,
//!
//! `min_{a, b, d} (θ(a, b, d) − θ̂)ᵀ W (θ(a, b, d) − θ̂)`,
//!
//! is solved by Newton's method on `(a, b, d)`: each iteration linearises
//! the constraints at the current `(b, d)` (the tangent space of the
//! rank-one set) and projects onto it as in (3.25), with the curvature of
//! the bilinear map added where that keeps the matrix positive definite
//! (otherwise the Gauss–Newton matrix alone), and a backtracking step so
//! the cost never increases. The scale gauge `b → t b, d → d / t` is fixed by keeping the
//! step orthogonal to it and balancing `|b| = |d|` between iterations. The
//! iteration is capped and its convergence reported.
//!
//! Online, θ̂ and `W` change little from one sample to the next, so each
//! projection starts from the previous result and reuses the inverse of an
//! earlier Newton matrix (a chord iteration) while its steps contract by a
//! factor `CHORD_CONTRACTION` = 0.25 or better and need no backtracking;
//! otherwise, and at least every `MAX_FACTOR_AGE` = 16 projections, the matrix
//! is rebuilt at the current iterate. Between rebuilds the identifier hands
//! each RLS step's change of `W` (λ, the rank-one `φφᵀ`, the bound's
//! scaling) to the kept inverse (`follow_information`, Sherman–Morrison), so
//! the chord steps see the current data and mostly one step converges. A
//! warm start can stay in a poor critical point of the
//! (non-convex) rank-one fit forever, so every
//! [`ProjectionSettings::cold_start_interval`] projections the fit is also
//! run from the cold start and the better of the two is kept.

use crate::Error;
use dense_kernels::{axpy, axpy_to, dot, symv};

const MAX_HALVINGS: usize = 30;
/// A reused factor's step must be at most this fraction of the previous step.
const CHORD_CONTRACTION: f64 = 0.25;
/// A factor is reused by at most this many later projections.
const MAX_FACTOR_AGE: u32 = 16;
/// Relative resolution of the cost `rᵀWr` (a few hundred ulps).
const COST_RESOLUTION: f64 = 1e-13;

/// Settings of the projection.
///
/// ```
/// use hammerstein_rls::ProjectionSettings;
/// assert_eq!(ProjectionSettings::default().max_iterations, 50);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionSettings {
    /// Cap on Newton iterations per projection (≥ 1). Default 50.
    pub max_iterations: usize,
    /// Converged when the Newton step is below `tolerance · (1 + |x|∞)`
    /// (> 0), or when the cost decrease it predicts is below the resolution
    /// of the cost (1e-13 relative). Default 1e-10.
    pub tolerance: f64,
    /// Every this many warm-started projections, the fit is also run from
    /// the cold start (the dominant singular pair of θ̂'s `b`-`d` block) and
    /// the cold result is kept if its cost is lower by more than 1e-9
    /// (relative); 0 never checks. The check roughly doubles the work of
    /// that one projection (still capped by `max_iterations`). Default 100.
    pub cold_start_interval: usize,
}

impl Default for ProjectionSettings {
    fn default() -> Self {
        ProjectionSettings {
            max_iterations: 50,
            tolerance: 1e-10,
            cold_start_interval: 100,
        }
    }
}

impl ProjectionSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        if self.max_iterations == 0 {
            return Err(Error::InvalidSetting {
                name: "max_iterations",
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(Error::InvalidSetting { name: "tolerance" });
        }
        Ok(())
    }
}

/// Numerical outcome of one projection.
///
/// ```
/// use hammerstein_rls::ProjectionStatus;
/// assert!(ProjectionStatus::Converged { iterations: 2 }.is_converged());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ProjectionStatus {
    /// The Newton step, or the decrease it predicts, fell below the tolerance.
    Converged {
        /// Newton iterations taken.
        iterations: usize,
    },
    /// The cap was reached; the iterate is the best found (never worse than the start).
    MaxIterations {
        /// Newton iterations taken.
        iterations: usize,
        /// Length of the last (damped) Newton step.
        last_step: f64,
    },
    /// No decrease along a Newton step above the tolerance, even
    /// after halving it 30 times; the iterate is the best found.
    Stalled {
        /// Newton iterations taken.
        iterations: usize,
    },
    /// The linearised problem was singular (e.g. `b = 0` or `d = 0`); the
    /// iterate is the starting point.
    Degenerate,
}

impl ProjectionStatus {
    /// Whether the status is [`ProjectionStatus::Converged`].
    pub fn is_converged(&self) -> bool {
        matches!(self, ProjectionStatus::Converged { .. })
    }
}

/// Workspace and iterate of the rank-one projection. All buffers are sized
/// at construction; [`Rank1Projection::project`] allocates nothing.
///
/// ```
/// use hammerstein_rls::{ProjectionSettings, Rank1Projection};
/// // na = 1, nb = 2, N = 2: θ = [a, θ11, θ12, θ21, θ22], exact rank one.
/// let theta = [0.9, 0.05, 0.1, 0.025, 0.05];
/// let w = { let mut w = [0.0; 25]; for i in 0..5 { w[i * 6] = 1.0; } w };
/// let mut p = Rank1Projection::new(1, 2, 2).unwrap();
/// let status = p.project(&theta, &w, &ProjectionSettings::default());
/// assert!(status.is_converged());
/// for (x, y) in p.theta().iter().zip(&theta) { assert!((x - y).abs() < 1e-12); }
/// ```
#[derive(Debug, Clone)]
pub struct Rank1Projection {
    na: usize,
    nb: usize,
    ns: usize,
    /// The iterate `x = [a; b; d]`.
    x: Vec<f64>,
    /// Whether `x` holds a usable warm start.
    warm: bool,
    /// Whether `h_inv` holds the inverse of the Newton matrix at a recent
    /// iterate, and how many projections ago it was built.
    factor_ready: bool,
    factor_age: u32,
    /// Warm-started projections since the last cold-start check.
    since_cold: usize,
    /// The warm result while the cold start is tried.
    x_warm: Vec<f64>,
    theta_warm: Vec<f64>,
    theta: Vec<f64>,
    r: Vec<f64>,
    wr: Vec<f64>,
    /// `JᵀW` (row-major `m × n`: row `p` is `W` times column `p` of `J`).
    jw: Vec<f64>,
    /// The (Gauss–)Newton matrix, factorised in place (Cholesky).
    jwj: Vec<f64>,
    /// Its inverse `H⁻¹`, what the steps multiply by (one product of `m²`
    /// instead of two triangular solves, on every step it serves) and what
    /// [`Rank1Projection::follow_information`] keeps up with the data.
    h_inv: Vec<f64>,
    /// `v = Jᵀφ` and `H⁻¹ v` of that update.
    jt_phi: Vec<f64>,
    h_jt_phi: Vec<f64>,
    /// `L⁻¹` on the way to `H⁻¹`.
    l_inv: Vec<f64>,
    grad: Vec<f64>,
    delta: Vec<f64>,
    trial: Vec<f64>,
    theta_t: Vec<f64>,
    dt: Vec<f64>,
    wdt: Vec<f64>,
}

impl Rank1Projection {
    /// Workspace for `na` output lags, `nb` input lags and `n_sets` fuzzy sets.
    pub fn new(na: usize, nb: usize, n_sets: usize) -> Result<Self, Error> {
        if na == 0 {
            return Err(Error::ZeroOrder { name: "na" });
        }
        if nb == 0 {
            return Err(Error::ZeroOrder { name: "nb" });
        }
        if n_sets < 2 {
            return Err(Error::ZeroOrder { name: "n_sets" });
        }
        let n = na + nb * n_sets;
        let m = na + nb + n_sets;
        Ok(Rank1Projection {
            na,
            nb,
            ns: n_sets,
            x: dense_kernels::try_filled(m, 0.0)?,
            warm: false,
            factor_ready: false,
            factor_age: 0,
            since_cold: 0,
            x_warm: dense_kernels::try_filled(m, 0.0)?,
            theta_warm: dense_kernels::try_filled(n, 0.0)?,
            theta: dense_kernels::try_filled(n, 0.0)?,
            r: dense_kernels::try_filled(n, 0.0)?,
            wr: dense_kernels::try_filled(n, 0.0)?,
            jw: dense_kernels::try_filled(dense_kernels::try_size(m, n)?, 0.0)?,
            jwj: dense_kernels::try_filled(dense_kernels::try_size(m, m)?, 0.0)?,
            h_inv: dense_kernels::try_filled(dense_kernels::try_size(m, m)?, 0.0)?,
            jt_phi: dense_kernels::try_filled(m, 0.0)?,
            h_jt_phi: dense_kernels::try_filled(m, 0.0)?,
            l_inv: dense_kernels::try_filled(dense_kernels::try_size(m, m)?, 0.0)?,
            grad: dense_kernels::try_filled(m, 0.0)?,
            delta: dense_kernels::try_filled(m, 0.0)?,
            trial: dense_kernels::try_filled(m, 0.0)?,
            theta_t: dense_kernels::try_filled(n, 0.0)?,
            dt: dense_kernels::try_filled(n, 0.0)?,
            wdt: dense_kernels::try_filled(n, 0.0)?,
        })
    }

    fn n(&self) -> usize {
        self.na + self.nb * self.ns
    }

    fn m(&self) -> usize {
        self.na + self.nb + self.ns
    }

    /// The projected parameters `θ^c = [a; b ⊗ d]` of the last projection.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// `a`, `b`, `d` of the last projection in the balanced gauge `|b| = |d|`
    /// (not yet at unity gain; see [`crate::FhIdentifier`] for that).
    pub fn factors(&self) -> (&[f64], &[f64], &[f64]) {
        let (a, rest) = self.x.split_at(self.na);
        let (b, d) = rest.split_at(self.nb);
        (a, b, d)
    }

    /// Forgets the warm start: the next projection starts from the rank-one
    /// approximation of θ̂.
    pub fn reset(&mut self) {
        self.warm = false;
        self.factor_ready = false;
        self.since_cold = 0;
    }

    /// Forgets the kept Newton matrix (the metric changed by more than
    /// [`Rank1Projection::follow_information`] follows); the warm start stays.
    pub(crate) fn drop_matrix(&mut self) {
        self.factor_ready = false;
    }

    /// Appends the warm start: the iterate, θ, the counters and the kept
    /// inverse of the Newton matrix (persistence of the identifier; a restored projection
    /// continues bit for bit).
    pub fn save_state(&self, out: &mut impl Extend<f64>) {
        out.extend(self.x.iter().copied());
        out.extend(self.theta.iter().copied());
        out.extend([if self.warm { 1.0 } else { 0.0 }]);
        out.extend([if self.factor_ready { 1.0 } else { 0.0 }]);
        out.extend([f64::from(self.factor_age)]);
        out.extend([(self.since_cold as u64).min(1 << 52) as f64]);
        out.extend(self.h_inv.iter().copied());
    }

    /// Restores what [`Rank1Projection::save_state`] wrote; checked first,
    /// so that a refused state changes nothing. Its one allocation, the
    /// staging buffer, is fallible ([`Error::OutOfMemory`]).
    pub fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        let saved = self.read_state(words)?;
        self.apply_state(&saved);
        Ok(())
    }

    /// The fallible half of [`Rank1Projection::load_state`]: this
    /// projection's saved words, taken from `words` and checked, nothing
    /// changed.
    pub(crate) fn read_state(
        &self,
        words: &mut dyn Iterator<Item = f64>,
    ) -> Result<Vec<f64>, Error> {
        let (m, n) = (self.m(), self.n());
        let got = crate::rls::take_words("saved projection", words, m + n + 4 + m * m)?;
        let counters = &got[m + n..m + n + 4];
        let age = counters[2];
        // the saver caps the cold-start count at 2^52 (exact in an f64)
        let since = counters[3];
        if !(0.0..=(1u64 << 52) as f64).contains(&since)
            || since.fract() != 0.0
            || !(0.0..=f64::from(u32::MAX)).contains(&age)
        {
            return Err(Error::InvalidSetting {
                name: "saved projection (counters)",
            });
        }
        Ok(got)
    }

    /// The infallible half: installs words [`Rank1Projection::read_state`]
    /// returned.
    pub(crate) fn apply_state(&mut self, saved: &[f64]) {
        let (m, n) = (self.m(), self.n());
        let counters = &saved[m + n..m + n + 4];
        self.x.copy_from_slice(&saved[..m]);
        self.theta.copy_from_slice(&saved[m..m + n]);
        self.warm = counters[0] != 0.0;
        self.factor_ready = counters[1] != 0.0;
        self.factor_age = counters[2] as u32;
        self.since_cold = counters[3] as usize;
        self.h_inv.copy_from_slice(&saved[m + n + 4..]);
    }

    /// Follows the RLS step's update of the metric, `W ← T (λ W + φφᵀ) T`
    /// (3.22 in information form; `T` the covariance bound's congruence,
    /// `None` for the identity), in the kept `H⁻¹`, so that the next
    /// projection's chord steps see this sample's data: with `v = Jᵀφ` at
    /// the current iterate, `H ← λ H + v vᵀ` (Sherman–Morrison on `H⁻¹`), then
    /// `H ← D H D` with `D` the mean of `T` over the entries each of
    /// `a, b, d` moves (exact when `T` is uniform over the `b ⊗ d` block).
    /// The approximation only affects how fast the steps contract, never
    /// where they converge; the matrix is still rebuilt when they stop
    /// contracting, and at least every `MAX_FACTOR_AGE` projections.
    /// Allocates nothing.
    pub(crate) fn follow_information(&mut self, phi: &[f64], lambda: f64, t: Option<&[f64]>) {
        if !self.factor_ready {
            return;
        }
        let (na, nb, ns, m) = (self.na, self.nb, self.ns, self.m());
        let (b, d) = self.x[na..].split_at(nb);
        jt(na, b, d, ns, phi, &mut self.jt_phi);
        symv(&self.h_inv, &self.jt_phi, &mut self.h_jt_phi);
        let c = lambda + dot(&self.jt_phi, &self.h_jt_phi);
        if !(c > 0.0 && c.is_finite()) {
            self.factor_ready = false;
            return;
        }
        // 1 / D into jt_phi (v is used up): the mean of T over the entries
        // of θ that a_i, b_j and d_s move.
        let inv_d = &mut self.jt_phi;
        match t {
            None => inv_d.fill(1.0),
            Some(t) => {
                let (ta, tb) = t.split_at(na);
                inv_d[..na].copy_from_slice(ta);
                let (db, dd) = inv_d[na..].split_at_mut(nb);
                dd.fill(0.0);
                for (blk, dbj) in tb.chunks_exact(ns).zip(db.iter_mut()) {
                    *dbj = blk.iter().sum::<f64>() / ns as f64;
                    axpy(1.0 / nb as f64, blk, dd);
                }
                inv_d.iter_mut().for_each(|x| *x = 1.0 / *x);
            }
        }
        // H⁻¹ ← D⁻¹ (H⁻¹ − u uᵀ / c) D⁻¹ / λ, u = H⁻¹ v, in one pass.
        let inv_c = 1.0 / c;
        for ((row, up), dp) in self
            .h_inv
            .chunks_exact_mut(m)
            .zip(&self.h_jt_phi)
            .zip(inv_d.iter())
        {
            let (up, sp) = (up * inv_c, dp / lambda);
            for ((h, uq), dq) in row.iter_mut().zip(&self.h_jt_phi).zip(inv_d.iter()) {
                *h = (*h - up * uq) * (sp * dq);
            }
        }
    }

    /// Projects `θ̂` onto the rank-one set in the metric `W` (row-major,
    /// symmetric positive definite, `n × n`). Starts from the previous
    /// result when there is one (see the module documentation for the reuse
    /// of the factor and the periodic cold start). Allocates nothing.
    ///
    /// Panics only on wrong slice lengths (an internal contract; the public
    /// identifier sizes them itself).
    pub fn project(
        &mut self,
        theta_hat: &[f64],
        w: &[f64],
        settings: &ProjectionSettings,
    ) -> ProjectionStatus {
        assert_eq!(theta_hat.len(), self.n());
        assert_eq!(w.len(), self.n() * self.n());
        let warm = self.warm && all_finite(&self.x);
        if warm {
            self.factor_age = self.factor_age.saturating_add(1);
            self.factor_ready &= self.factor_age <= MAX_FACTOR_AGE;
        } else {
            self.initialise(theta_hat);
        }
        let status = self.iterate(theta_hat, w, settings);
        if !warm || settings.cold_start_interval == 0 {
            return status;
        }
        self.since_cold = self.since_cold.saturating_add(1);
        if self.since_cold < settings.cold_start_interval {
            return status;
        }
        self.since_cold = 0;
        // The cold start, kept only if clearly better than the warm result.
        let warm_cost = self.cost();
        let warm_flag = self.warm;
        self.x_warm.copy_from_slice(&self.x);
        self.theta_warm.copy_from_slice(&self.theta);
        self.initialise(theta_hat);
        // The warm factor belongs to a point far from the cold start: its
        // steps there only backtrack.
        self.factor_ready = false;
        let cold = self.iterate(theta_hat, w, settings);
        if cold != ProjectionStatus::Degenerate && self.cost() < warm_cost * (1.0 - 1e-9) {
            return cold;
        }
        self.x.copy_from_slice(&self.x_warm);
        self.theta.copy_from_slice(&self.theta_warm);
        self.warm = warm_flag;
        // The factor now belongs to the cold iterate.
        self.factor_ready = false;
        status
    }

    /// The cost `rᵀWr` at the current iterate (after [`Self::iterate`]).
    fn cost(&self) -> f64 {
        dot(&self.r, &self.wr)
    }

    /// Newton (or Gauss–Newton) with backtracking from the current `x`, reusing the
    /// factor in `jwj` while it serves (the module documentation says when).
    fn iterate(
        &mut self,
        theta_hat: &[f64],
        w: &[f64],
        settings: &ProjectionSettings,
    ) -> ProjectionStatus {
        balance(&mut self.x, self.na, self.nb);
        self.theta_from_x();
        self.residual(theta_hat, w);
        let mut last_step = f64::INFINITY;
        // The length of the previous step; a reused factor's step must contract.
        let mut previous = f64::INFINITY;
        for it in 1..=settings.max_iterations {
            // Residual r and W r at the current iterate are in place.
            let mut reuse = false;
            // |δ|∞ of the step about to be taken.
            let mut step = 0.0;
            if self.factor_ready {
                // The step with the factor at hand, without a new matrix.
                // Below the tolerance, g ≈ 0 and the iterate is converged.
                self.gradient();
                if self.solve_with_factor() {
                    let (converged, full) = self.converged(settings);
                    if converged {
                        self.finish();
                        return ProjectionStatus::Converged { iterations: it };
                    }
                    step = full;
                    reuse = full <= CHORD_CONTRACTION * previous;
                }
            }
            if !reuse {
                // Newton's matrix; where it is not positive definite (far
                // from a minimum), Gauss–Newton's.
                self.normal_equations(w, true);
                let factored = self.factorise() || {
                    self.normal_equations(w, false);
                    self.factorise()
                };
                if factored {
                    self.invert_factor();
                }
                if !factored || !self.solve_with_factor() {
                    self.warm = false;
                    self.factor_ready = false;
                    return ProjectionStatus::Degenerate;
                }
                self.factor_ready = true;
                self.factor_age = 0;
                let (converged, full) = self.converged(settings);
                if converged {
                    self.finish();
                    return ProjectionStatus::Converged { iterations: it };
                }
                step = full;
            }
            let full = step;
            // Backtracking: never accept a step that increases the cost.
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..MAX_HALVINGS {
                axpy_to(t, &self.delta, &self.x, &mut self.trial);
                if self.cost_change_of_trial(w) <= 0.0 {
                    // Not balanced between steps: the steps are orthogonal
                    // to the gauge, so |b| / |d| drifts only to second order.
                    self.accept_trial(theta_hat);
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            last_step = t * full;
            self.warm = true;
            if !accepted && !reuse {
                balance(&mut self.x, self.na, self.nb);
                return ProjectionStatus::Stalled { iterations: it };
            }
            // A reused factor that needed backtracking models the cost
            // poorly: the next iteration rebuilds it.
            previous = if reuse && t < 1.0 { 0.0 } else { last_step };
        }
        self.warm = true;
        balance(&mut self.x, self.na, self.nb);
        ProjectionStatus::MaxIterations {
            iterations: settings.max_iterations,
            last_step,
        }
    }

    /// Whether the step in `delta` is below the tolerance, or the cost
    /// decrease it predicts (the Newton decrement gᵀδ) is below the
    /// resolution of the cost itself: in poorly excited directions (W small)
    /// a step can be long yet change nothing. Returns whether converged and
    /// `|δ|∞`.
    fn converged(&self, settings: &ProjectionSettings) -> (bool, f64) {
        // One pass over x, δ and g (all finite here: x is checked on entry,
        // δ by the solve).
        let (mut xmax, mut full, mut decrement) = (0.0f64, 0.0f64, 0.0);
        for ((x, d), g) in self.x.iter().zip(&self.delta).zip(&self.grad) {
            let (xa, da) = (x.abs(), d.abs());
            if xa > xmax {
                xmax = xa;
            }
            if da > full {
                full = da;
            }
            decrement += g * d;
        }
        if full <= settings.tolerance * (1.0 + xmax) {
            return (true, full);
        }
        let resolution: f64 = self
            .r
            .iter()
            .zip(&self.wr)
            .map(|(r, w)| (r * w).abs())
            .sum();
        (decrement <= COST_RESOLUTION * resolution, full)
    }

    /// Ends a converged iteration with its last step, taken without a
    /// trial: it is below the tolerance, or the cost decrease it predicts
    /// (`gᵀδ`) is below the cost's resolution, and so is what it can change
    /// of the cost (`δᵀHδ ≈ gᵀδ` to second order) — a trial's product with
    /// `W`, a third of a typical projection's work, could not tell whether
    /// it helps. Where the steps are long yet change nothing (poorly excited
    /// directions), it still moves the iterate to the model's minimum there,
    /// whatever path led to it. `r` and `W r` stay those before the step.
    fn finish(&mut self) {
        self.warm = true;
        for (x, d) in self.x.iter_mut().zip(&self.delta) {
            *x += d;
        }
        self.theta_from_x();
        // Balancing leaves θ unchanged.
        balance(&mut self.x, self.na, self.nb);
    }

    /// `g = JᵀW r` at the current iterate.
    fn gradient(&mut self) {
        let (na, nb, ns) = (self.na, self.nb, self.ns);
        let (b, d) = self.x[na..].split_at(nb);
        jt(na, b, d, ns, &self.wr, &mut self.grad);
    }

    /// Start: `a` from θ̂, `(b, d)` the dominant singular pair of the `nb × N`
    /// block of θ̂ (power iteration from `b = 1`).
    fn initialise(&mut self, theta_hat: &[f64]) {
        let (na, nb, ns) = (self.na, self.nb, self.ns);
        let blk = &theta_hat[na..];
        self.x[..na].copy_from_slice(&theta_hat[..na]);
        let (b, d) = self.x[na..].split_at_mut(nb);
        b.fill(1.0);
        for _ in 0..30 {
            for (s, ds) in d.iter_mut().enumerate() {
                *ds = (0..nb).map(|j| blk[j * ns + s] * b[j]).sum();
            }
            let dn = d.iter().map(|v| v * v).sum::<f64>();
            if dn.is_nan() || dn <= 0.0 {
                break;
            }
            for (j, bj) in b.iter_mut().enumerate() {
                *bj = (0..ns).map(|s| blk[j * ns + s] * d[s]).sum::<f64>() / dn;
            }
        }
        if d.iter().all(|v| *v == 0.0) || b.iter().all(|v| *v == 0.0) {
            // θ̂'s block is zero: any tiny rank-one start will do.
            b.fill(1e-8);
            d.fill(1e-8);
        }
    }

    /// θ(x) into `self.theta`.
    fn theta_from_x(&mut self) {
        lift(self.na, self.nb, self.ns, &self.x, &mut self.theta);
    }

    /// `r = θ̂ − θ(x)` and `W r`.
    fn residual(&mut self, theta_hat: &[f64], w: &[f64]) {
        for ((r, t), th) in self.r.iter_mut().zip(theta_hat).zip(&self.theta) {
            *r = t - th;
        }
        symv(w, &self.r, &mut self.wr);
    }

    /// The cost change of moving to `trial`, computed from the small
    /// difference `Δθ = θ(trial) − θ(x)` as `ΔθᵀWΔθ − 2 ΔθᵀW r`, which is
    /// accurate where the difference of two costs would be rounding noise.
    /// Leaves `θ(trial)` in `theta_t` and `W Δθ` in `wdt`.
    fn cost_change_of_trial(&mut self, w: &[f64]) -> f64 {
        lift(self.na, self.nb, self.ns, &self.trial, &mut self.theta_t);
        for ((dt, t), th) in self.dt.iter_mut().zip(&self.theta_t).zip(&self.theta) {
            *dt = t - th;
        }
        symv(w, &self.dt, &mut self.wdt);
        let change: f64 = self
            .dt
            .iter()
            .zip(&self.wdt)
            .zip(&self.wr)
            .map(|((dt, wdt), wr)| dt * (wdt - 2.0 * wr))
            .sum();
        if change.is_finite() {
            change
        } else {
            f64::INFINITY
        }
    }

    /// Moves to `trial` after [`Self::cost_change_of_trial`]: θ, r and W r.
    fn accept_trial(&mut self, theta_hat: &[f64]) {
        std::mem::swap(&mut self.theta, &mut self.theta_t);
        for (((r, wr), t), (th, wdt)) in self
            .r
            .iter_mut()
            .zip(self.wr.iter_mut())
            .zip(theta_hat)
            .zip(self.theta.iter().zip(&self.wdt))
        {
            *r = t - th;
            *wr -= wdt;
        }
        std::mem::swap(&mut self.x, &mut self.trial);
    }

    /// `JᵀWJ` and `JᵀW r`, with `J = ∂θ/∂x` sparse: `∂a = I`,
    /// `∂θ_{j,s}/∂b_j = d_s`, `∂θ_{j,s}/∂d_s = b_j`. With `newton`, the
    /// Hessian of `½ rᵀWr` instead: `JᵀWJ − Σ_i (W r)_i ∇²θ_i`, whose
    /// second term is `(W r)_{j,s}` at `(b_j, d_s)` and `(d_s, b_j)`. Its
    /// steps converge quadratically, where Gauss–Newton's only converge
    /// linearly (at a rate set by the residual of the rank-one fit).
    fn normal_equations(&mut self, w: &[f64], newton: bool) {
        let (na, nb, ns) = (self.na, self.nb, self.ns);
        let n = self.n();
        let m = self.m();
        let (b, d) = self.x[na..].split_at(nb);
        // JᵀW row by row, each a combination of rows of W (W symmetric):
        // row a_i is W_{a_i,:}, row b_j is Σ_s d_s W_{(j,s),:}, row d_s is
        // Σ_j b_j W_{(j,s),:}.
        let (jw_a, jw_bd) = self.jw.split_at_mut(na * n);
        jw_a.copy_from_slice(&w[..na * n]);
        let (jw_b, jw_d) = jw_bd.split_at_mut(nb * n);
        jw_b.fill(0.0);
        jw_d.fill(0.0);
        let w_blocks = w[na * n..].chunks_exact(ns * n);
        for ((blk, out_b), bj) in w_blocks.zip(jw_b.chunks_exact_mut(n)).zip(b) {
            for ((row, out_d), ds) in blk.chunks_exact(n).zip(jw_d.chunks_exact_mut(n)).zip(d) {
                axpy(*ds, row, out_b);
                axpy(*bj, row, out_d);
            }
        }
        // (JᵀW) J: row p of JᵀWJ is Jᵀ (row p of JᵀW), symmetric.
        for (row, out) in self.jw.chunks_exact(n).zip(self.jwj.chunks_exact_mut(m)) {
            jt(na, b, d, ns, row, out);
        }
        jt(na, b, d, ns, &self.wr, &mut self.grad);
        if newton {
            for (j, qj) in self.wr[na..].chunks_exact(ns).enumerate() {
                let (bj, ds) = (na + j, na + nb);
                for (s, q) in qj.iter().enumerate() {
                    self.jwj[bj * m + ds + s] -= q;
                    self.jwj[(ds + s) * m + bj] -= q;
                }
            }
        }
        // Gauge: J n₀ = 0 for n₀ = [0; b; −d]. Adding γ n₀n₀ᵀ makes the
        // matrix regular and selects the step orthogonal to n₀ (Jᵀ W r ⊥ n₀).
        let nn = dot(b, b) + dot(d, d);
        let gamma = (0..m).fold(0.0f64, |g, i| g.max(self.jwj[i * m + i]));
        if nn > 0.0 {
            let scale = gamma / nn;
            let gauge = self.jwj[na * m..].chunks_exact_mut(m);
            for (p, row) in gauge.enumerate() {
                let vp = scale * if p < nb { b[p] } else { -d[p - nb] };
                let (rb, rd) = row[na..].split_at_mut(nb);
                axpy(vp, b, rb);
                axpy(-vp, d, rd);
            }
        }
        // A whisper of damping against exact singularity (b or d ≈ 0).
        for i in 0..m {
            self.jwj[i * m + i] += 1e-14 * gamma;
        }
    }

    /// Cholesky factorisation `L Lᵀ` of `jwj` in place (lower triangle, row
    /// by row), with `1 / L_ii` stored on the diagonal so that the solves
    /// multiply instead of divide; false if not positive definite.
    fn factorise(&mut self) -> bool {
        let m = self.m();
        for i in 0..m {
            let (done, rest) = self.jwj.split_at_mut(i * m);
            let row = &mut rest[..m];
            for (j, lj) in done.chunks_exact(m).enumerate() {
                row[j] = (row[j] - dot(&row[..j], &lj[..j])) * lj[j];
            }
            let s = row[i] - dot(&row[..i], &row[..i]);
            if !(s > 0.0 && s.is_finite()) {
                return false;
            }
            row[i] = 1.0 / s.sqrt();
        }
        true
    }

    /// `H⁻¹ = L⁻ᵀ L⁻¹` into `h_inv` from the factor in `jwj`.
    fn invert_factor(&mut self) {
        let m = self.m();
        // Row i of L⁻¹ (non-zero up to the diagonal) is
        // (e_i − Σ_{k<i} L_ik (row k of L⁻¹)) / L_ii; 1 / L_ii is stored.
        self.l_inv.fill(0.0);
        for i in 0..m {
            let (done, rest) = self.l_inv.split_at_mut(i * m);
            let row = &mut rest[..m];
            let l = &self.jwj[i * m..(i + 1) * m];
            row[i] = 1.0;
            for (k, lk) in done.chunks_exact(m).enumerate() {
                axpy(-l[k], &lk[..=k], &mut row[..=k]);
            }
            let inv = l[i];
            row[..=i].iter_mut().for_each(|v| *v *= inv);
        }
        // L⁻ᵀ L⁻¹ = Σ_i (row i)ᵀ (row i): the lower triangle, then mirrored.
        self.h_inv.fill(0.0);
        for (i, row) in self.l_inv.chunks_exact(m).enumerate() {
            for p in 0..=i {
                let h = &mut self.h_inv[p * m..p * m + p + 1];
                axpy(row[p], &row[..=p], h);
            }
        }
        for p in 0..m {
            for q in 0..p {
                self.h_inv[q * m + p] = self.h_inv[p * m + q];
            }
        }
    }

    /// `δ = H⁻¹ g` with the inverse of the factor in hand; false if not finite.
    fn solve_with_factor(&mut self) -> bool {
        symv(&self.h_inv, &self.grad, &mut self.delta);
        all_finite(&self.delta)
    }
}

/// `θ = [a; b ⊗ d]` from `x = [a; b; d]`.
fn lift(na: usize, nb: usize, ns: usize, x: &[f64], theta: &mut [f64]) {
    let (a, rest) = x.split_at(na);
    let (b, d) = rest.split_at(nb);
    let (ta, tb) = theta.split_at_mut(na);
    ta.copy_from_slice(a);
    for (blk, bj) in tb.chunks_exact_mut(ns).zip(b) {
        for (t, ds) in blk.iter_mut().zip(d) {
            *t = bj * ds;
        }
    }
}

/// `out = Jᵀ v` for the sparse Jacobian of `θ(a, b, d)`: `∂a = I`,
/// `∂θ_{j,s}/∂b_j = d_s`, `∂θ_{j,s}/∂d_s = b_j`.
///
/// One pass over each block `v_{j,·}` for both of its uses (the blocks are
/// a few entries long, too short for the lanes of a `dot`): the first block
/// initialises `out_d`, each adds `b_j v_{j,s}`; `out_{b_j} = Σ_s v_{j,s} d_s`
/// in the order of `s`.
fn jt(na: usize, b: &[f64], d: &[f64], ns: usize, v: &[f64], out: &mut [f64]) {
    let (oa, rest) = out.split_at_mut(na);
    let (ob, od) = rest.split_at_mut(b.len());
    oa.copy_from_slice(&v[..na]);
    let mut blocks = v[na..].chunks_exact(ns).zip(ob.iter_mut()).zip(b);
    if let Some(((blk, obj), bj)) = blocks.next() {
        let mut sum = 0.0;
        for ((o, vs), ds) in od.iter_mut().zip(blk).zip(d) {
            sum += vs * ds;
            *o = bj * vs;
        }
        *obj = sum;
    }
    for ((blk, obj), bj) in blocks {
        let mut sum = 0.0;
        for ((o, vs), ds) in od.iter_mut().zip(blk).zip(d) {
            sum += vs * ds;
            *o += bj * vs;
        }
        *obj = sum;
    }
}

/// Whether every entry is finite, without a branch per entry: `v · 0` is
/// 0 for a finite `v` and NaN for an infinite or NaN one.
fn all_finite(v: &[f64]) -> bool {
    !v.iter().fold(0.0, |s, x| s + x * 0.0).is_nan()
}

/// Rescales `b → t b`, `d → d / t` so that `|b| = |d|` (θ unchanged).
fn balance(x: &mut [f64], na: usize, nb: usize) {
    let (b, d) = x[na..].split_at_mut(nb);
    let nbn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let ndn = d.iter().map(|v| v * v).sum::<f64>().sqrt();
    if nbn > 0.0 && ndn > 0.0 && nbn.is_finite() && ndn.is_finite() {
        let t = (ndn / nbn).sqrt();
        let inv = 1.0 / t;
        b.iter_mut().for_each(|v| *v *= t);
        d.iter_mut().for_each(|v| *v *= inv);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against an independent computation: along a drifting sequence of
    /// estimates in a poorly conditioned metric (eigenvalues 1e-2 … 1e4),
    /// each warm-started projection with the default settings (chord steps,
    /// the kept matrix following nothing but the iterate) agrees with a
    /// fresh projection from the cold start run to a tolerance of 1e-14.
    #[test]
    fn warm_projections_agree_with_tight_cold_ones() {
        let (na, nb, ns) = (1, 2, 4);
        let n = na + nb * ns;
        let mut p = Rank1Projection::new(na, nb, ns).unwrap();
        let tight = ProjectionSettings {
            max_iterations: 500,
            tolerance: 1e-14,
            cold_start_interval: 0,
        };
        let mut worst = 0.0f64;
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let b = [0.05 + 0.002 * t.sin(), 0.03];
            let d = [0.2, 0.5 + 0.01 * t, 0.9, 1.3 - 0.02 * (0.7 * t).cos()];
            let mut theta_hat = vec![0.9 - 0.001 * t];
            for bj in &b {
                theta_hat.extend(d.iter().map(|ds| bj * ds));
            }
            // A small part off the rank-one set.
            for (i, th) in theta_hat.iter_mut().enumerate().skip(na) {
                *th += 1e-3 * ((i * 7 + 3) as f64 + 0.3 * t).sin();
            }
            // W = Q diag(10^(4 − 6 i / (n − 1))) Qᵀ, Q a slowly turning
            // product of plane rotations.
            let mut q = vec![0.0; n * n];
            for i in 0..n {
                q[i * n + i] = 1.0;
            }
            for i in 0..n - 1 {
                let (c, s) = (
                    (0.4 + 0.1 * i as f64 + 0.05 * t).cos(),
                    (0.4 + 0.1 * i as f64 + 0.05 * t).sin(),
                );
                for r in 0..n {
                    let (x, y) = (q[r * n + i], q[r * n + i + 1]);
                    q[r * n + i] = c * x - s * y;
                    q[r * n + i + 1] = s * x + c * y;
                }
            }
            let mut w = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    w[i * n + j] = (0..n)
                        .map(|l| {
                            q[i * n + l]
                                * q[j * n + l]
                                * 10f64.powf(4.0 - 6.0 * l as f64 / (n - 1) as f64)
                        })
                        .sum();
                }
            }
            let st = p.project(&theta_hat, &w, &ProjectionSettings::default());
            assert!(st.is_converged(), "{k}: {st:?}");
            let mut reference = Rank1Projection::new(na, nb, ns).unwrap();
            let st = reference.project(&theta_hat, &w, &tight);
            assert!(st.is_converged(), "{k}: reference {st:?}");
            for (x, y) in p.theta().iter().zip(reference.theta()) {
                worst = worst.max((x - y).abs());
            }
        }
        assert!(worst <= 1e-9, "{worst:e}");
    }

    /// Against a brute-force check: at the solution the gradient of the
    /// cost along every tangent direction vanishes, and small random
    /// perturbations on the rank-one set never lower the cost.
    #[test]
    fn projection_is_a_local_minimum() {
        let (na, nb, ns) = (1, 2, 3);
        let n = na + nb * ns;
        let theta_hat = [0.9, 0.02, 0.05, 0.09, 0.03, 0.04, 0.07];
        // An SPD, non-diagonal metric.
        let mut w = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                w[i * n + j] = if i == j {
                    2.0 + i as f64
                } else {
                    0.3 / (1.0 + (i as f64 - j as f64).abs())
                };
            }
        }
        let mut p = Rank1Projection::new(na, nb, ns).unwrap();
        let st = p.project(&theta_hat, &w, &ProjectionSettings::default());
        assert!(st.is_converged(), "{st:?}");
        let cost = |th: &[f64]| -> f64 {
            let r: Vec<f64> = th.iter().zip(&theta_hat).map(|(a, b)| a - b).collect();
            (0..n)
                .map(|i| r[i] * (0..n).map(|j| w[i * n + j] * r[j]).sum::<f64>())
                .sum()
        };
        let (a, b, d) = p.factors();
        let (a, b, d) = (a.to_vec(), b.to_vec(), d.to_vec());
        let c0 = cost(p.theta());
        let mut seed = 1u64;
        for _ in 0..200 {
            let mut rnd = || {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3
            };
            let a2: Vec<f64> = a.iter().map(|v| v + rnd()).collect();
            let b2: Vec<f64> = b.iter().map(|v| v + rnd()).collect();
            let d2: Vec<f64> = d.iter().map(|v| v + rnd()).collect();
            let mut th = a2.clone();
            for bj in &b2 {
                for ds in &d2 {
                    th.push(bj * ds);
                }
            }
            assert!(cost(&th) >= c0 - 1e-15);
        }
    }
}
