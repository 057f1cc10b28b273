//! Exact and adaptive inversion of the static nonlinearity (seed 4.6–4.6.1.3).
//!
//! Turns the GPC's virtual input `v` into the plant input `u = f⁻¹(v)` so that
//! the loop sees approximately linear dynamics.
//!
//! # Exact inverse (4.10–4.13, Fig 4.10–4.11)
//!
//! [`ExactInverse`] inverts the singleton model `f(u) = Σ_j μ_j(u) d_j` on the
//! cores `c_1 < … < c_n`: the inverse's fuzzy sets have their cores at the
//! consequents and its consequents are the forward cores, so `u = f⁻¹(v)` is
//! piecewise linear through the knots `(d_j, c_j)`. Increasing and decreasing
//! models are both handled; outside the reachable range `v` is clipped to the
//! extreme core and [`Inversion::clipped`] is set. The controller refreshes it
//! every sample with [`ExactInverse::update`], which allocates nothing.
//!
//! # Non-monotone consequents
//!
//! Identified consequents need not be monotone (the seed's are not). The
//! policy is deterministic:
//!
//! - default, [`ExactInverse::invert`]: invert the weighted least-squares
//!   monotone projection `p = argmin Σ_j w_j (p_j − d_j)²` (pool-adjacent-
//!   violators, `ts_fuzzy::monotone_projection_into`), in the direction set by
//!   [`InverseSettings::direction`] (by default the direction with the smaller
//!   residual; ties increasing). The projection has flat segments; on one, the
//!   plateau end with the larger knot index in increasing-`v` order is
//!   returned (largest `u` for an increasing model), and no division by the
//!   zero width ever happens.
//! - option, [`ExactInverse::invert_nearest`]: on the original consequents,
//!   among all branches that reach `v`, the `u` nearest the previous input
//!   (ties: the smaller `u`; a flat segment at `v` offers `u_prev` clamped
//!   to it).
//!
//! # Local gain (4.82–4.85)
//!
//! [`ExactInverse::local_gain`] gives `K(u) = f'(u)` of the inverted model,
//! with `|K| ≥ K_min` ([`InverseSettings::min_gain_fraction`],
//! [`InverseSettings::min_gain_abs`]) so a rate limit never maps to `Δv = 0`.

//!
//! # Adaptive inverse (4.6.1.3, Fig 4.12–4.13)
//!
//! [`AdaptiveInverse`] is a 0th-order TS inverse whose sets `μ̃_j` are those
//! of the exact inverse (cores at the forward consequents, refreshed every
//! sample by [`AdaptiveInverse::set_forward`]) and whose consequents `θ` are
//! estimated online, plus a feedback correction `z` with error gain `ξ`
//! (Fig 4.12, after Tan & Lo's feedback-error learning). Per sample `k`,
//! with demand `v(k)`:
//!
//! ```text
//! u(k)   = sat( g_θ(v(k)) + z(k) ),   g_θ(v) = Σ_j μ̃_j(v) θ_j,   sat to [c_1, c_n]
//! ```
//!
//! The actuator applies `u_a(k)` (= `u(k)` unless it saturates or lags),
//! the forward model gives `v_m(k) = f̂(u_a(k))`, and
//! [`AdaptiveInverse::adapt`] performs
//!
//! ```text
//! φ      = μ̃(v_m(k))                         (two non-zero entries)
//! e      = u_a(k) − φᵀ θ                      (RLS error: applied input vs the inverse's output)
//! θ     ← θ + P φ e / (λ + φᵀ P φ)
//! P     ← (P − P φ φᵀ P / (λ + φᵀ P φ)) / λ    (the 1/λ is skipped while it would push diag P above p_max)
//! ε      = v(k) − v_m(k)                      (fed-back error, v-domain)
//! z     ← clamp( z + ξ ε / K(u_a(k)), ±(c_n − c_1) )
//! ```
//!
//! with `K` the floored local gain above. The integration of `z` is held
//! (anti-windup) while `v(k)` lies outside the reachable range or `u_a` sits at
//! a bound that the step would push past.
//!
//! Properties that follow, and that the tests check:
//!
//! - Because the antecedent cores are the forward consequents, the exact
//!   inverse `θ_j = c_j` is a fixed point of the RLS for any monotone forward
//!   model (the pairs `(u_a, f̂(u_a))` lie on it). A jump of the forward
//!   consequents that is passed on through `set_forward` therefore needs no
//!   re-learning; RLS work is needed after a cold start (`θ` far from `c`),
//!   while the antecedents lag the forward model, or for non-monotone
//!   models, where `θ` tends to a least-squares inverse over the excited
//!   region instead of the projection's inverse.
//! - Near an exact `θ`, `ε ≈ −K z`, so `z(k+1) ≈ (1 − ξ) z(k)`: the
//!   correction converges for `0 < ξ < 2`, fastest at `ξ = 1`, rings with
//!   the slowly decaying factor `|1 − ξ|` as `ξ → 2` and is unstable beyond
//!   (a limit cycle bounded by the clamps). This is the mechanism behind
//!   the seed's observation (section 5.2.1) that a large error gain causes
//!   slow drifts; `ξ ≥ 2` is rejected by [`AdaptiveSettings`]. The seed's
//!   values 0.6–0.8 are in the well-damped range. Without the division by
//!   the local gain (a fixed `ξ` in u-per-v units) the factor would be
//!   `1 − ξ K(u)`, which varies with the operating point: a `ξ` tuned where
//!   the nonlinearity is flat rings or diverges where it is steep. For the
//!   seed's system A (`ln(30u + 1)/3.43`, six sets on [0, 1]) the steepest
//!   segment has `K = 2.84`, so an un-normalised correction would be
//!   unstable there for `ξ > 2/2.84 = 0.705` — between the seed's well-behaved
//!   `ξ = 0.6` and its drifting `ξ = 0.8`, which suggests that mechanism
//!   for the observation (the test `feedback_gain_xi_and_the_slow_drift`
//!   computes the figure).

mod adaptive;
mod branch;
mod error;
mod exact;
mod gain;

pub use adaptive::{Adaptation, AdaptiveInverse, AdaptiveSettings};
pub use error::Error;
pub use exact::{DirectionPolicy, ExactInverse, InverseSettings, Inversion, Shape};
pub use ts_fuzzy::Direction;
