//! The adaptive inverse of section 4.6.1.3 (Fig 4.12–4.13).

use ts_fuzzy::{monotone_projection_mut, Direction, MonotoneWorkspace, Partition};

use crate::error::allocation;
use crate::{Error, ExactInverse, InverseSettings, Inversion, Shape};

/// Settings of [`AdaptiveInverse`]; every default is given beside its field.
///
/// ```
/// use fuzzy_inverse::AdaptiveSettings;
/// let s = AdaptiveSettings { xi: 0.8, ..AdaptiveSettings::default() };
/// assert_eq!(s.forgetting, 0.98);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Feedback error gain `ξ` (Fig 4.12). Dimensionless: the v-domain
    /// error is divided by the local gain before it is integrated, so the
    /// correction's error decays as `(1 − ξ)^k` near an exact inverse; it
    /// must be finite and in `[0, 2)` (at `ξ ≥ 2` the correction is
    /// unstable, see the crate docs). Default `0.6` (the seed's system A).
    pub xi: f64,
    /// RLS forgetting factor `λ ∈ (0, 1]`. The pairs come from a model, not
    /// from noisy measurements, so short memory costs no variance; it
    /// bounds how long data from before a model change is remembered.
    /// Default `0.98`.
    pub forgetting: f64,
    /// Initial covariance `P(0) = p0 · I` (and of a re-anchored set),
    /// finite and positive. The pairs are exact points of the inverse, so a
    /// vague prior costs no variance, while a tight one biases a set that
    /// has seen few, weakly weighted pairs towards its initial `θ_j`
    /// (crate docs). Default `1e4` (`= p_max`).
    pub p0: f64,
    /// Covariance bound, per set: set `j` forgets (its row and column of
    /// `P` are scaled by `1/√λ`) only as far as `P_jj ≤ p_max` allows, so
    /// an unexcited set neither winds up nor stops the others forgetting
    /// (crate docs). Finite, `≥ p0`. Default `1e4`.
    pub p_max: f64,
    /// Re-anchoring tolerance, a fraction of the reachable `v`-range: when
    /// [`AdaptiveInverse::set_forward`] has moved the core of set `j` by
    /// more than this since `θ_j` was last anchored, `θ_j` is reset to the
    /// new model's exact inverse `c_j` and its covariance to `p0` (crate
    /// docs). Not NaN, `≥ 0`; `f64::INFINITY` never re-anchors. Default
    /// `0`: any move of a core re-anchors its set, since what RLS learned
    /// for set `j` was learned for the old core.
    pub reanchor_tolerance: f64,
    /// Settings of the antecedent sets and the local gain.
    pub inverse: InverseSettings,
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        AdaptiveSettings {
            xi: 0.6,
            forgetting: 0.98,
            p0: 1e4,
            p_max: 1e4,
            reanchor_tolerance: 0.0,
            inverse: InverseSettings::default(),
        }
    }
}

impl AdaptiveSettings {
    fn validate(&self) -> Result<(), Error> {
        if !(self.xi >= 0.0 && self.xi < 2.0) {
            return Err(Error::InvalidSetting { name: "xi" });
        }
        if !(self.forgetting > 0.0 && self.forgetting <= 1.0) {
            return Err(Error::InvalidSetting { name: "forgetting" });
        }
        if !(self.p0.is_finite() && self.p0 > 0.0) {
            return Err(Error::InvalidSetting { name: "p0" });
        }
        if !(self.p_max.is_finite() && self.p_max >= self.p0) {
            return Err(Error::InvalidSetting { name: "p_max" });
        }
        if self.reanchor_tolerance.is_nan() || self.reanchor_tolerance < 0.0 {
            return Err(Error::InvalidSetting {
                name: "reanchor_tolerance",
            });
        }
        Ok(())
    }
}

/// A residual `|θ_j − c_j|` up to this fraction of the input span is
/// rounding (a long run at the exact inverse stays within 1e-15), not
/// something RLS learned.
const AT_CORE: f64 = 1e-12;

/// What one [`AdaptiveInverse::adapt`] did.
///
/// ```
/// use fuzzy_inverse::Adaptation;
/// let a = Adaptation {
///     rls_error: 0.0,
///     feedback_error: 0.0,
///     integrated: true,
///     covariance_reset: false,
/// };
/// assert!(a.integrated);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptation {
    /// `e = u_a − φ(v_m)ᵀθ`, the RLS prediction error before the update.
    pub rls_error: f64,
    /// `ε = v − v_m`, the v-domain error fed back.
    pub feedback_error: f64,
    /// Whether `ε` was integrated (false while anti-windup holds `z`).
    pub integrated: bool,
    /// Whether rounding had made the covariance indefinite, so that it was
    /// reset to `p0 I` before this step.
    pub covariance_reset: bool,
}

/// The adaptive fuzzy inverse with feedback-error correction (seed section
/// 4.6.1.3, Fig 4.12; after Tan & Lo's feedback-error learning).
///
/// `u = sat( g(v) + z )`, `g(v) = Σ_j μ̃_j(v) θ̄_j`, a 0th-order TS model
/// whose sets `μ̃_j` are those of [`ExactInverse`] (cores at the forward
/// consequents, refreshed by [`set_forward`](Self::set_forward)), whose
/// consequents `θ` are estimated by RLS and applied as their order
/// projection `θ̄`, and whose correction `z` integrates the fed-back error
/// with gain `ξ`. The update law is in the crate docs.
///
/// ```
/// use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings};
/// use ts_fuzzy::{Partition, SingletonModel};
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let f = SingletonModel::new(p.clone(), vec![0.0, 1.0, 4.0]).unwrap();
/// let mut inv = AdaptiveInverse::new(p, f.consequents(), AdaptiveSettings::default()).unwrap();
/// let v = 2.5;
/// let u = inv.invert(v).unwrap().u;
/// assert!((f.eval(u) - v).abs() < 1e-12); // starts at the exact inverse
/// let a = inv.adapt(v, u, f.eval(u)).unwrap();
/// assert!(a.rls_error.abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveInverse {
    settings: AdaptiveSettings,
    antecedents: ExactInverse,
    /// `θ_j`, the RLS estimate of the consequent of the set cored at
    /// forward consequent `j`.
    theta: Vec<f64>,
    /// `θ̄`, the order projection of `θ`: the consequents `g` applies.
    applied: Vec<f64>,
    /// The RLS covariance, `n × n` row-major.
    cov: Vec<f64>,
    /// The antecedent core of each set when its `θ_j` was last anchored.
    anchor: Vec<f64>,
    /// Workspace `P φ`.
    p_phi: Vec<f64>,
    /// Workspace: the per-set forgetting factors `s_j` (`P ← S P S`), then
    /// the weights `1/P_jj` of the order projection.
    scale: Vec<f64>,
    order_work: MonotoneWorkspace,
    /// The feedback correction `z` (u-units).
    z: f64,
}

impl AdaptiveInverse {
    /// Starts at the exact inverse of the forward model (`θ_j = c_j`,
    /// `P = p0 I`, `z = 0`); fails on a length mismatch, non-finite
    /// consequents or invalid settings.
    pub fn new(
        partition: Partition,
        forward_consequents: &[f64],
        settings: AdaptiveSettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        let antecedents = ExactInverse::new(partition, forward_consequents, settings.inverse)?;
        let n = antecedents.partition().len();
        let theta = dense_kernels::try_copy(antecedents.partition().cores())?;
        let anchor = dense_kernels::try_copy(antecedents.inverted_consequents())?;
        let mut inv = AdaptiveInverse {
            settings,
            antecedents,
            applied: dense_kernels::try_copy(&theta)?,
            theta,
            cov: dense_kernels::try_filled(dense_kernels::try_size(n, n)?, 0.0)?,
            anchor,
            p_phi: dense_kernels::try_filled(n, 0.0)?,
            scale: dense_kernels::try_filled(n, 0.0)?,
            order_work: MonotoneWorkspace::new(n).map_err(allocation)?,
            z: 0.0,
        };
        inv.reset_covariance();
        Ok(inv)
    }

    /// Moves the antecedent cores to new forward consequents (every sample,
    /// from the identifier). `z` is kept; so are `θ_j` and its covariance
    /// unless core `j` has moved by more than
    /// [`AdaptiveSettings::reanchor_tolerance`] of the range since `θ_j` was
    /// last anchored: then `θ_j = c_j`, the exact inverse of the new model
    /// there (kept bit for bit if already so to rounding), with row and
    /// column `j` of `P` reset to `p0 e_j` (crate docs).
    /// No allocation, `O(n)` plus `O(n)` per re-anchored set; on error
    /// nothing changes.
    pub fn set_forward(&mut self, consequents: &[f64]) -> Result<Shape, Error> {
        self.set_forward_counted(consequents)
            .map(|(shape, _)| shape)
    }

    /// [`set_forward`](Self::set_forward), also returning the number of
    /// re-anchored sets.
    pub fn set_forward_counted(&mut self, consequents: &[f64]) -> Result<(Shape, usize), Error> {
        let shape = self.antecedents.update(consequents)?;
        let count = self.reanchor();
        if count > 0 {
            self.project_order();
        }
        Ok((shape, count))
    }

    /// Re-anchors every set whose core moved by more than the tolerance
    /// since its anchor; returns how many. A set whose estimate already is
    /// the exact inverse `c_j` to rounding ([`AT_CORE`] of the input span)
    /// keeps its `θ_j` bit for bit (the C API promises θ kept when nothing
    /// was learned); its covariance is reset all the same.
    fn reanchor(&mut self) -> usize {
        let n = self.theta.len();
        let (lo, hi) = self.antecedents.range();
        let tol = self.settings.reanchor_tolerance * (hi - lo);
        let (_, p, c) = self.antecedents.d_p_and_cores();
        let at_core = AT_CORE * (c[n - 1] - c[0]);
        let mut count = 0;
        for j in 0..n {
            // False for a NaN tolerance (∞ · 0 on a constant model): an
            // infinite tolerance never fires.
            if (p[j] - self.anchor[j]).abs() > tol {
                self.anchor[j] = p[j];
                if (self.theta[j] - c[j]).abs() > at_core {
                    self.theta[j] = c[j];
                }
                for k in 0..n {
                    self.cov[j * n + k] = 0.0;
                    self.cov[k * n + j] = 0.0;
                }
                self.cov[j * n + j] = self.settings.p0;
                count += 1;
            }
        }
        count
    }

    /// Replaces `θ` (a prior or a cold start); resets neither `P` nor `z`.
    /// No allocation; on error nothing changes.
    pub fn set_consequents(&mut self, theta: &[f64]) -> Result<(), Error> {
        let n = self.theta.len();
        if theta.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                found: theta.len(),
            });
        }
        if let Some(index) = theta.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFiniteConsequent { index });
        }
        self.theta.copy_from_slice(theta);
        self.project_order();
        Ok(())
    }

    /// Appends the learned state — `θ` (n), `P` (n², row-major), `z` and the
    /// re-anchoring reference (n) — to `out`, for persisting a controller
    /// (not a per-sample call). The reference is state too: it lags the
    /// antecedent cores by up to the tolerance, and the next
    /// [`set_forward`](Self::set_forward) re-anchors against it.
    pub fn save_state(&self, out: &mut impl Extend<f64>) {
        out.extend(self.theta.iter().copied());
        out.extend(self.cov.iter().copied());
        out.extend([self.z]);
        out.extend(self.anchor.iter().copied());
    }

    /// Restores what [`save_state`](Self::save_state) wrote, taking
    /// `2n + n² + 1` words from `words`. Everything is checked (count,
    /// finite, `P` symmetric with a positive diagonal) before anything
    /// changes. The antecedents are not part of the state: set the forward
    /// model again after loading (it re-anchors as it would have live). Its
    /// one allocation, the staging buffer, is fallible ([`Error::OutOfMemory`],
    /// nothing changed).
    pub fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        let n = self.theta.len();
        let want = 2 * n + n * n + 1;
        // staged fallibly (Error::OutOfMemory), as a constructor allocates
        let got = dense_kernels::try_take(words, want)?;
        if got.len() != want {
            return Err(Error::LengthMismatch {
                expected: want,
                found: got.len(),
            });
        }
        if let Some(index) = got.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFiniteConsequent { index });
        }
        let (theta, rest) = got.split_at(n);
        let (cov, rest) = rest.split_at(n * n);
        let (z, anchor) = rest.split_at(1);
        let symmetric = (0..n)
            .all(|i| cov[i * n + i] > 0.0 && (0..n).all(|j| cov[i * n + j] == cov[j * n + i]));
        if !symmetric {
            return Err(Error::InvalidSetting {
                name: "saved covariance (not symmetric positive)",
            });
        }
        self.theta.copy_from_slice(theta);
        self.cov.copy_from_slice(cov);
        self.z = z[0];
        self.anchor.copy_from_slice(anchor);
        self.project_order();
        Ok(())
    }

    /// The feed-forward part `g(v) = Σ_j μ̃_j(v) θ̄_j`, with `θ̄` the order
    /// projection of the estimate (crate docs).
    #[inline]
    pub fn feedforward(&self, v: f64) -> Result<f64, Error> {
        if !v.is_finite() {
            return Err(Error::NonFiniteInput);
        }
        let (j, w) = self.antecedents.antecedent(v);
        Ok(w[0] * self.applied[j[0]] + w[1] * self.applied[j[1]])
    }

    /// The plant input `u = sat(g(v) + z)`, saturated to `[c_1, c_n]`;
    /// `clipped` when `v` is outside the reachable range or `u` saturated.
    /// Pure (the state changes only in [`adapt`](Self::adapt)).
    #[inline]
    pub fn invert(&self, v: f64) -> Result<Inversion, Error> {
        let raw = self.feedforward(v)? + self.z;
        let (lo, hi) = self.u_bounds();
        let (rlo, rhi) = self.antecedents.range();
        let u = raw.clamp(lo, hi);
        Ok(Inversion {
            u,
            clipped: u != raw || v < rlo || v > rhi,
        })
    }

    /// One adaptation step after `u_applied` (what the actuator really
    /// did) was applied for the demand `v`, with `v_model = f̂(u_applied)`
    /// from the forward model. RLS on `(φ(v_model), u_applied)`, then the
    /// feedback correction on `ε = v − v_model` (crate docs). No allocation,
    /// `O(n²)`.
    ///
    /// Errors: [`Error::NonFiniteInput`] if any argument is NaN or infinite;
    /// the state is then unchanged.
    pub fn adapt(&mut self, v: f64, u_applied: f64, v_model: f64) -> Result<Adaptation, Error> {
        if !(v.is_finite() && u_applied.is_finite() && v_model.is_finite()) {
            return Err(Error::NonFiniteInput);
        }
        let (rls_error, covariance_reset) = self.rls_step(v_model, u_applied);
        let feedback_error = v - v_model;
        let integrated = self.feedback_step(v, u_applied, feedback_error);
        Ok(Adaptation {
            rls_error,
            feedback_error,
            integrated,
            covariance_reset,
        })
    }

    /// Sparse RLS: `φ` has (at most) two non-zero entries. Returns the
    /// prediction error and whether the covariance had to be reset.
    ///
    /// `P` is kept bit-symmetric (the downdate is `g gᵀ` with `g = Pφ/√s`).
    /// If rounding has nevertheless made it lose definiteness — `s < λ`
    /// (impossible for `P ⪰ 0`), a non-positive diagonal or a non-finite
    /// result — it is reset to `p0 I` and the step is taken from there.
    fn rls_step(&mut self, v_model: f64, u_applied: f64) -> (f64, bool) {
        let (j, w) = self.antecedents.antecedent(v_model);
        let e = u_applied - (w[0] * self.theta[j[0]] + w[1] * self.theta[j[1]]);
        if self.try_rls_step(j, w, e) {
            return (e, false);
        }
        self.reset_covariance();
        let done = self.try_rls_step(j, w, e);
        debug_assert!(done, "a step from p0 I is well-defined");
        (e, true)
    }

    fn try_rls_step(&mut self, j: [usize; 2], w: [f64; 2], e: f64) -> bool {
        let n = self.theta.len();
        let lambda = self.settings.forgetting;
        // Rows of P and vectors of length n by slices, not `i * n + k`
        // indices: the loops carry no bounds checks (same operations in the
        // same order).
        let p = &mut self.cov[..n * n];
        let p_phi = &mut self.p_phi[..n];
        for (x, row) in p_phi.iter_mut().zip(p.chunks_exact(n)) {
            *x = w[0] * row[j[0]] + w[1] * row[j[1]];
        }
        let s = lambda + w[0] * p_phi[j[0]] + w[1] * p_phi[j[1]];
        if !(s >= lambda && s.is_finite()) {
            return false;
        }
        let inv_s = 1.0 / s;
        // The diagonal d_i of P − PφφᵀP/s gives set i's forgetting factor
        // s_i² = min(1/λ, p_max/d_i) ≥ 1, so that (SPS)_ii ≤ p_max.
        let forget = 1.0 / lambda;
        let p_max = self.settings.p_max;
        // Whether no set reaches its bound: then S = I/√λ, one scalar.
        let mut free = true;
        let diag = &mut self.scale[..n];
        for (i, ((d_i, &phi), row)) in diag
            .iter_mut()
            .zip(&*p_phi)
            .zip(p.chunks_exact(n))
            .enumerate()
        {
            let d = row[i] - phi * phi * inv_s;
            if !(d > 0.0 && d.is_finite()) {
                return false;
            }
            free &= d * forget <= p_max;
            *d_i = d;
        }
        // θ and its copy θ̄ in one pass, noting whether θ is ordered.
        let (theta, applied) = (&mut self.theta[..n], &mut self.applied[..n]);
        let mut ordered = true;
        let mut prev = f64::NEG_INFINITY;
        for ((t_i, a_i), &phi) in theta.iter_mut().zip(applied.iter_mut()).zip(&*p_phi) {
            let t = *t_i + phi * inv_s * e;
            *t_i = t;
            *a_i = t;
            ordered &= prev <= t;
            prev = t;
        }
        let root = inv_s.sqrt();
        p_phi.iter_mut().for_each(|x| *x *= root);
        let p_phi = &*p_phi;
        // (x − a b)·(s_i s_k) is the same product for (i, k) and (k, i):
        // P stays bit-symmetric.
        if free {
            for (row, &a) in p.chunks_exact_mut(n).zip(p_phi) {
                for (x, &b) in row.iter_mut().zip(p_phi) {
                    *x = (*x - a * b) * forget;
                }
            }
        } else {
            diag.iter_mut()
                .for_each(|s| *s = forget.min(p_max / *s).sqrt());
            let scale = &*diag;
            for ((row, &a), &si) in p.chunks_exact_mut(n).zip(p_phi).zip(scale) {
                for ((x, &b), &sk) in row.iter_mut().zip(p_phi).zip(scale) {
                    *x = (*x - a * b) * (si * sk);
                }
            }
        }
        self.project_copied(ordered);
        true
    }

    /// `θ̄ = clamp(argmin_{ϑ non-decreasing} Σ_j (ϑ_j − θ_j)² / P_jj, c_1, c_n)`:
    /// the exact inverse of a monotone model maps core `j` to `c_j`, so its
    /// consequents increase with `j` (for either direction of the model) and
    /// lie in `[c_1, c_n]`. Weighted pool-adjacent-violators; `θ̄ = θ`
    /// whenever `θ` already is so. `θ` itself is left to the RLS (crate
    /// docs: projecting the estimate fought the RLS).
    fn project_order(&mut self) {
        self.applied.copy_from_slice(&self.theta);
        let ordered = self.theta.windows(2).all(|w| w[0] <= w[1]);
        self.project_copied(ordered);
    }

    /// [`project_order`](Self::project_order) once `θ̄ = θ` has been copied
    /// and whether `θ` is non-decreasing is known.
    fn project_copied(&mut self, ordered: bool) {
        let n = self.theta.len();
        if !ordered {
            for i in 0..n {
                // Finite: P_ii > 0 was checked; a huge weight only pins θ_i.
                self.scale[i] = (1.0 / self.cov[i * n + i]).min(f64::MAX);
            }
            let projected = monotone_projection_mut(
                &mut self.applied,
                Some(&self.scale),
                Direction::Increasing,
                &mut self.order_work,
            );
            debug_assert!(projected.is_ok(), "finite θ, positive weights");
        }
        // Ordered now, so only the ends can be out of bounds, and clamping
        // keeps the order.
        let (lo, hi) = self.u_bounds();
        if self.applied[0] < lo || self.applied[n - 1] > hi {
            self.applied.iter_mut().for_each(|t| *t = t.clamp(lo, hi));
        }
    }

    fn reset_covariance(&mut self) {
        let n = self.theta.len();
        self.cov.fill(0.0);
        for i in 0..n {
            self.cov[i * n + i] = self.settings.p0;
        }
    }

    /// `z ← clamp(z + ξ ε / K(u_a), ±(c_n − c_1))`, held (anti-windup) when
    /// `v` is unreachable or `u_a` sits at a bound the step pushes past.
    fn feedback_step(&mut self, v: f64, u_applied: f64, eps: f64) -> bool {
        let (rlo, rhi) = self.antecedents.range();
        if v < rlo || v > rhi {
            return false;
        }
        let k = self
            .antecedents
            .gain_of_segment(self.antecedents.partition().segment(u_applied));
        let dz = self.settings.xi * eps / k;
        let (lo, hi) = self.u_bounds();
        if (u_applied >= hi && dz > 0.0) || (u_applied <= lo && dz < 0.0) {
            return false;
        }
        let span = hi - lo;
        self.z = (self.z + dz).clamp(-span, span);
        true
    }

    fn u_bounds(&self) -> (f64, f64) {
        let c = self.antecedents.partition().cores();
        (c[0], c[c.len() - 1])
    }

    /// The consequents the inverse applies, `θ̄_j` (core order of the
    /// forward model): the order projection of the estimate.
    pub fn consequents(&self) -> &[f64] {
        &self.applied
    }

    /// The RLS estimate `θ_j` before the order projection (what
    /// [`set_consequents`](Self::set_consequents) sets and
    /// [`save_state`](Self::save_state) saves).
    pub fn estimate(&self) -> &[f64] {
        &self.theta
    }

    /// The feedback correction `z`.
    pub fn correction(&self) -> f64 {
        self.z
    }

    /// The forward static map `f(u) = Σ d_j μ_j(u)` this inverse cancels,
    /// with its exact inverse (the consequents it was last given by
    /// [`set_forward`](Self::set_forward)).
    pub fn forward_model(&self) -> &ExactInverse {
        &self.antecedents
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &AdaptiveSettings {
        &self.settings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Partition, Vec<f64>) {
        (
            Partition::uniform(0.0, 1.0, 4).unwrap(),
            vec![0.0, 0.5, 0.7, 1.0],
        )
    }

    #[test]
    fn bad_input_leaves_the_state_unchanged() {
        let (p, d) = setup();
        let mut inv = AdaptiveInverse::new(p, &d, AdaptiveSettings::default()).unwrap();
        inv.adapt(0.6, 0.3, 0.55).unwrap();
        let before = inv.clone();
        for args in [
            (f64::NAN, 0.3, 0.5),
            (0.5, f64::NAN, 0.5),
            (0.5, 0.3, f64::INFINITY),
        ] {
            assert_eq!(
                inv.adapt(args.0, args.1, args.2),
                Err(Error::NonFiniteInput)
            );
        }
        assert_eq!(inv.invert(f64::NAN), Err(Error::NonFiniteInput));
        assert_eq!(
            inv.set_forward(&[0.0, f64::NAN, 1.0, 2.0]),
            Err(Error::NonFiniteConsequent { index: 1 })
        );
        assert_eq!(
            inv.set_consequents(&[0.0; 3]),
            Err(Error::LengthMismatch {
                expected: 4,
                found: 3
            })
        );
        assert_eq!(inv, before);
    }

    #[test]
    fn settings_are_validated() {
        for (s, name) in [
            (
                AdaptiveSettings {
                    xi: 2.0,
                    ..Default::default()
                },
                "xi",
            ),
            (
                AdaptiveSettings {
                    xi: f64::NAN,
                    ..Default::default()
                },
                "xi",
            ),
            (
                AdaptiveSettings {
                    forgetting: 0.0,
                    ..Default::default()
                },
                "forgetting",
            ),
            (
                AdaptiveSettings {
                    p0: -1.0,
                    ..Default::default()
                },
                "p0",
            ),
            (
                AdaptiveSettings {
                    p_max: 1.0,
                    ..Default::default()
                },
                "p_max",
            ),
            (
                AdaptiveSettings {
                    reanchor_tolerance: -1e-3,
                    ..Default::default()
                },
                "reanchor_tolerance",
            ),
            (
                AdaptiveSettings {
                    reanchor_tolerance: f64::NAN,
                    ..Default::default()
                },
                "reanchor_tolerance",
            ),
        ] {
            let (p, d) = setup();
            assert_eq!(
                AdaptiveInverse::new(p, &d, s).unwrap_err(),
                Error::InvalidSetting { name }
            );
        }
    }

    /// Exciting one set only (φ = e_1): the other sets' covariance grows by
    /// 1/λ per sample until their own bound stops it, never past it, while
    /// the excited set keeps forgetting: its P_11 tends to the fixed point
    /// of P ← (P − P²/(λ + P))/λ = P/(λ + P), which is 1 − λ. (With one
    /// bound for all sets, forgetting stopped once any set reached p_max
    /// and P_11 fell like 1/k.)
    #[test]
    fn covariance_bound_is_per_set() {
        let (p, d) = setup();
        let s = AdaptiveSettings {
            p0: 100.0,
            ..AdaptiveSettings::default()
        };
        let mut inv = AdaptiveInverse::new(p, &d, s).unwrap();
        for _ in 0..2000 {
            inv.adapt(0.5, 1.0 / 3.0, 0.5).unwrap();
        }
        let n = 4;
        let diag: Vec<f64> = (0..n).map(|i| inv.cov[i * n + i]).collect();
        assert!(diag.iter().all(|&x| x <= s.p_max), "{diag:?}");
        for i in [0, 2, 3] {
            assert!((diag[i] - s.p_max).abs() < 1e-9 * s.p_max, "{diag:?}");
        }
        assert!((diag[1] - (1.0 - s.forgetting)).abs() < 1e-12, "{diag:?}");
        assert!(inv.theta.iter().all(|x| x.is_finite()));
    }

    /// The applied consequents θ̄ are the projection of the estimate θ onto
    /// the non-decreasing sequences in [c_1, c_n] in the metric diag(P)⁻¹;
    /// here by hand: the violating pair (θ_2, θ_3) pools to its P-weighted
    /// mean and θ_0 is clamped to c_1. The estimate itself is the RLS's.
    #[test]
    fn consequents_are_projected_onto_the_order_of_the_cores() {
        let (p, d) = setup();
        let mut inv = AdaptiveInverse::new(p, &d, AdaptiveSettings::default()).unwrap();
        // Make set 2 (core 0.7) well determined first: P_22 small.
        for _ in 0..20 {
            inv.adapt(0.7, 2.0 / 3.0, 0.7).unwrap();
        }
        inv.set_consequents(&[-0.5, 1.0 / 3.0, 2.0 / 3.0, 0.2])
            .unwrap();
        // A pair on core 1 only: it moves θ_1 alone (P is diagonal here).
        inv.adapt(0.5, 1.0 / 3.0, 0.5).unwrap();
        assert_eq!(inv.estimate(), [-0.5, 1.0 / 3.0, 2.0 / 3.0, 0.2]);
        let n = 4;
        let (w2, w3) = (1.0 / inv.cov[2 * n + 2], 1.0 / inv.cov[3 * n + 3]);
        let pooled = (w2 * 2.0 / 3.0 + w3 * 0.2) / (w2 + w3);
        assert!(w2 > 100.0 * w3);
        let applied = inv.consequents();
        assert_eq!(applied[0], 0.0);
        assert!((applied[1] - 1.0 / 3.0).abs() < 1e-15);
        assert!((applied[2] - pooled).abs() < 1e-15, "{applied:?}");
        assert_eq!(applied[2], applied[3]);
        // g uses θ̄: on core 3 (v = 1) it gives the pooled value.
        assert!((inv.feedforward(1.0).unwrap() - pooled).abs() < 1e-15);
    }

    /// A set is re-anchored (θ_j = c_j, row and column j of P = p0 e_j)
    /// once its core has moved by more than the tolerance since its last
    /// anchor — by accumulated small moves too; the others keep θ and P.
    #[test]
    fn a_moved_core_re_anchors_its_set() {
        let (p, d) = setup();
        let s = AdaptiveSettings {
            reanchor_tolerance: 0.1,
            ..AdaptiveSettings::default()
        };
        let mut inv = AdaptiveInverse::new(p.clone(), &d, s).unwrap();
        for k in 0..40 {
            let v = 0.05 + 0.9 * ((k * 7) % 10) as f64 / 9.0;
            let u = inv.invert(v).unwrap().u;
            // Pairs from a model off the antecedents: θ learns a residual.
            inv.adapt(v, u, 0.9 * v + 0.05).unwrap();
        }
        let (theta, cov) = (inv.theta.clone(), inv.cov.clone());
        let c = p.cores();
        assert!((theta[2] - c[2]).abs() > 1e-3);
        // Range 1: core 2 moves by 0.06 (kept), then 0.06 more (0.12 > 0.1).
        assert_eq!(
            inv.set_forward_counted(&[0.0, 0.5, 0.76, 1.0]).unwrap().1,
            0
        );
        assert_eq!(inv.theta, theta);
        assert_eq!(inv.cov, cov);
        assert_eq!(
            inv.set_forward_counted(&[0.0, 0.5, 0.82, 1.0]).unwrap().1,
            1
        );
        let n = 4;
        for j in 0..n {
            let want = if j == 2 { c[2] } else { theta[j] };
            assert_eq!(inv.theta[j], want);
            for k in 0..n {
                let want = match (j == 2, k == 2) {
                    (true, true) => s.p0,
                    (true, false) | (false, true) => 0.0,
                    _ => cov[j * n + k],
                };
                assert_eq!(inv.cov[j * n + k], want, "P[{j}][{k}]");
            }
        }
        // At the exact inverse (to rounding, after consistent pairs) there
        // is no residual to drop: every core moves, θ stays bit for bit.
        let mut inv = AdaptiveInverse::new(p.clone(), &d, AdaptiveSettings::default()).unwrap();
        for k in 0..200 {
            let u = 0.05 + 0.9 * ((k * 37) % 101) as f64 / 100.0;
            inv.adapt(0.5, u, inv.forward_model().forward(u).unwrap())
                .unwrap();
        }
        let theta = inv.theta.clone();
        assert!(theta.iter().zip(c).any(|(t, c)| t != c), "rounding drift");
        assert!(theta.iter().zip(c).all(|(t, c)| (t - c).abs() < 1e-14));
        assert_eq!(inv.set_forward_counted(&[0.0, 0.1, 0.4, 1.0]).unwrap().1, 2);
        assert_eq!(inv.theta, theta);
        let never = AdaptiveSettings {
            reanchor_tolerance: f64::INFINITY,
            ..AdaptiveSettings::default()
        };
        let mut inv = AdaptiveInverse::new(p, &d, never).unwrap();
        inv.set_consequents(&[0.1, 0.2, 0.3, 0.4]).unwrap();
        assert_eq!(inv.set_forward_counted(&[1.0, 0.7, 0.5, 0.0]).unwrap().1, 0);
        assert_eq!(inv.set_forward_counted(&[0.3; 4]).unwrap().1, 0);
        assert_eq!(inv.theta, [0.1, 0.2, 0.3, 0.4]);
    }

    /// An indefinite covariance (as rounding could leave it) is detected,
    /// reset to p0 I and reported; the step is then the one from p0 I.
    #[test]
    fn indefinite_covariance_is_reset() {
        let (p, d) = setup();
        let mut inv = AdaptiveInverse::new(p.clone(), &d, AdaptiveSettings::default()).unwrap();
        let mut fresh = AdaptiveInverse::new(p, &d, AdaptiveSettings::default()).unwrap();
        inv.cov[5] = -50.0; // diag (1, 1) of the 4 × 4 matrix
        let a = inv.adapt(0.6, 0.4, 0.55).unwrap();
        assert!(a.covariance_reset);
        let b = fresh.adapt(0.6, 0.4, 0.55).unwrap();
        assert!(!b.covariance_reset);
        assert_eq!(inv.theta, fresh.theta);
        assert_eq!(inv.cov, fresh.cov);
    }

    /// One RLS step against the dense textbook formulas.
    #[test]
    fn rls_step_matches_the_dense_update() {
        // p0 = 100: no set reaches p_max; 9.9e3: some do on the third step.
        for (p0, binds) in [(100.0, false), (9.9e3, true)] {
            let (p, d) = setup();
            let s = AdaptiveSettings {
                p0,
                ..AdaptiveSettings::default()
            };
            let mut inv = AdaptiveInverse::new(p, &d, s).unwrap();
            inv.adapt(0.6, 0.3, 0.55).unwrap();
            inv.adapt(0.2, 0.9, 0.95).unwrap();
            let (n, lam) = (4, 0.98);
            let (cov, th0) = (inv.cov.clone(), inv.theta.clone());
            let (u_a, v_m) = (0.45, 0.62);
            let mut phi = [0.0; 4];
            let (j, w) = inv.antecedents.antecedent(v_m);
            phi[j[0]] += w[0];
            phi[j[1]] += w[1];
            let pphi: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|k| cov[i * n + k] * phi[k]).sum())
                .collect();
            let s = lam + (0..n).map(|i| phi[i] * pphi[i]).sum::<f64>();
            let e = u_a - (0..n).map(|i| phi[i] * th0[i]).sum::<f64>();
            inv.adapt(0.6, u_a, v_m).unwrap();
            let theta: Vec<f64> = (0..n).map(|i| th0[i] + pphi[i] / s * e).collect();
            // Monotone inside [0, 1], so the order projection leaves it alone.
            assert!(theta.windows(2).all(|w| w[0] <= w[1]) && theta[0] >= 0.0 && theta[3] <= 1.0);
            let down = |i: usize, k: usize| cov[i * n + k] - pphi[i] * pphi[k] / s;
            // Per-set forgetting: set i by 1/λ, or only up to p_max.
            let f: Vec<f64> = (0..n)
                .map(|i| (1.0 / lam).min(1e4 / down(i, i)).sqrt())
                .collect();
            assert_eq!(f.iter().any(|&x| x * x < 1.0 / lam - 1e-9), binds);
            assert!(f.iter().any(|&x| (x * x - 1.0 / lam).abs() < 1e-12));
            for i in 0..n {
                assert!((inv.theta[i] - theta[i]).abs() < 1e-12);
                for k in 0..n {
                    let want = down(i, k) * f[i] * f[k];
                    assert!((inv.cov[i * n + k] - want).abs() < 1e-9 * want.abs().max(1.0));
                }
            }
        }
    }
}

#[cfg(test)]
mod state_tests {
    use super::*;

    #[test]
    fn saved_state_restores_exactly_and_bad_state_changes_nothing() {
        let p = Partition::uniform(0.0, 1.0, 4).unwrap();
        let d = [0.0, 0.5, 0.7, 1.0];
        let mut a = AdaptiveInverse::new(p.clone(), &d, AdaptiveSettings::default()).unwrap();
        for k in 0..50 {
            let v = 0.1 + 0.8 * ((k * 37) % 17) as f64 / 16.0;
            let u = a.invert(v).unwrap().u;
            // A forward model slightly off the inverse's antecedents.
            a.adapt(v, u, 0.97 * v).unwrap();
        }
        let mut words = Vec::new();
        a.save_state(&mut words);
        // Restored into an inverse built on another forward model (a
        // controller restarts from its prior), then given a's forward model:
        // the re-anchoring reference comes from the state, so nothing
        // re-anchors that would not have live.
        let prior = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
        let mut b = AdaptiveInverse::new(p, &prior, AdaptiveSettings::default()).unwrap();
        b.load_state(&mut words.iter().copied()).unwrap();
        b.set_forward(&d).unwrap();
        assert_eq!(a.consequents(), b.consequents());
        assert_eq!(a.estimate(), b.estimate());
        assert_eq!(a.correction(), b.correction());
        // The continuation is identical (P included): one more step each.
        let (ra, rb) = (
            a.adapt(0.4, 0.3, 0.41).unwrap(),
            b.adapt(0.4, 0.3, 0.41).unwrap(),
        );
        assert_eq!(ra, rb);
        assert_eq!(a.consequents(), b.consequents());

        let before = b.clone();
        assert!(b
            .load_state(&mut words[..words.len() - 1].iter().copied())
            .is_err());
        let mut bad = words.clone();
        bad[5] = f64::NAN;
        assert!(b.load_state(&mut bad.iter().copied()).is_err());
        let mut asym = words.clone();
        asym[4 + 1] += 1.0; // P[0][1] without P[1][0]
        assert!(b.load_state(&mut asym.iter().copied()).is_err());
        assert_eq!(b.consequents(), before.consequents());
        assert_eq!(b.correction(), before.correction());
    }
}
