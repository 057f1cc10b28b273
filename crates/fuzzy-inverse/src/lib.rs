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
#![forbid(unsafe_code)]
#![warn(missing_docs)]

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
//! u(k)   = sat( g(v(k)) + z(k) ),   g(v) = Σ_j μ̃_j(v) θ̄_j,   sat to [c_1, c_n]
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
//! P'     = P − P φ φᵀ P / (λ + φᵀ P φ)
//! P     ← S P' S,   S = diag(s_j),   s_j² = min(1/λ, p_max / P'_jj)      (per-set forgetting)
//! θ̄      = clamp( argmin_{ϑ_1 ≤ … ≤ ϑ_n} Σ_j (ϑ_j − θ_j)² / P_jj, c_1, c_n )  (order projection, what g applies)
//! ε      = v(k) − v_m(k)                      (fed-back error, v-domain)
//! z     ← clamp( z + ξ ε / K(u_a(k)), ±(c_n − c_1) )
//! ```
//!
//! with `K` the floored local gain above. The integration of `z` is held
//! (anti-windup) while `v(k)` lies outside the reachable range or `u_a` sits at
//! a bound that the step would push past. `P(0) = p0 I`. And
//! [`AdaptiveInverse::set_forward`], after moving the antecedent cores to the
//! new (projected) forward consequents `p_j`, re-anchors every set whose core
//! has moved since its anchor `a_j` by more than the tolerance `τ`
//! ([`AdaptiveSettings::reanchor_tolerance`], default 0) of the range:
//!
//! ```text
//! |p_j − a_j| > τ (max p − min p)   ⇒   θ_j ← c_j,   P_j· = P_·j ← p0 e_jᵀ,   a_j ← p_j
//! ```
//!
//! (a `θ_j` within `10⁻¹² (c_n − c_1)` of `c_j` is rounding, not a residual,
//! and is kept bit for bit).
//!
//! Why these changes to plain RLS. The regressor `μ̃(v_m)` has at most
//! two non-zero weights, on adjacent sets, so the estimation problem
//! decouples nearly per set: set `j` learns only from pairs with `v_m`
//! beside its core, and how often that happens depends on the demand and
//! on where `u` lands, not on the law. Each change removes a way in which
//! one set's lack of data held up the whole inverse (measured over demand
//! seeds 1–50 in `tests/adaptive.rs`). The figures of the present law,
//! and of the lagging −20 % jump without re-anchoring (124–670), are
//! printed by `cargo test -p fuzzy-inverse --test adaptive -- --nocapture`;
//! the others describe the laws that were replaced (the +20 % case without
//! re-anchoring, `τ > 0`, projecting `θ` itself, `p0 = 100`, the unordered
//! cold start) and were measured once on that code: no command of this
//! tree reruns them.
//!
//! - *Re-anchoring.* What RLS learned for set `j` is the residual
//!   `θ_j − c_j` of the pairs against the antecedent model with the core
//!   where it was. When the identifier moves that core, the new model's
//!   exact inverse there is `c_j` again — the inverse knows this without
//!   data — and the old residual is stale: it was largely the very error
//!   the identifier has now corrected, and keeping it counts it twice.
//!   Without re-anchoring the residual learned while the antecedents
//!   lagged a 20 % jump had to be unlearned from data after they arrived,
//!   which waited for the demand to revisit each segment: 124–670 samples
//!   over the seeds for −20 % with the demand held 10 (up to 661 for
//!   +20 %); with it 77–98 in every case (the lag's own decay). A positive `τ`
//!   keeps residuals through small moves, but they go stale as the
//!   antecedents creep on (worst over the same cases: 129 samples at
//!   `τ = 10⁻⁴`, 481 at `10⁻³`).
//! - *Per-set forgetting.* Plain exponential forgetting inflates the
//!   covariance of an unexcited set without bound; suspending the `1/λ`
//!   for all sets once any diagonal would pass `p_max` (the previous law)
//!   stops the excited sets forgetting too, so their gain decays like
//!   `1/k` while one set waits for data. The congruence `S P' S` keeps `P`
//!   symmetric positive definite, forgets set `j` at rate `λ` exactly while
//!   `P_jj < p_max` and caps it there (for `φ = e_j` alone, `P_jj → 1 − λ`,
//!   the fixed point of `P ← P/(λ + P)`).
//! - *Order projection and a vague prior.* The exact inverse maps core `j`
//!   to `c_j`, so its consequents increase with `j` for either direction
//!   of the model, and lie in `[c_1, c_n]`. A set without data can violate
//!   that and then block its own excitation: from a cold start
//!   `θ = 0.5`, once `θ_5 ≈ c_5 = 0.8` the top set's `θ_6 = 0.5` kept
//!   `g < 0.8` on the whole top segment, so only `z` could push `u` into
//!   the top set's support (745 samples at seed 1). The projection, in the
//!   metric of the estimator's own information `1/P_jj` (weighted
//!   pool-adjacent-violators), lifts the uncertain `θ̄_6` to the well
//!   determined `θ_5` instead of dragging it down, so a top demand now
//!   reaches the top set and its pairs correct `θ_6`; `θ̄ = θ` whenever
//!   `θ` is already ordered (the exact inverse included). The projection
//!   shapes what is *applied*, not the estimate: projecting `θ` itself
//!   fought the RLS, whose correlated step the diagonal projection undoes
//!   (in the controller's chapter 5 run of system_a_backlash `θ` stuck at
//!   `[0, 1, 1, 1, 1, 1]` with a persistent RLS error of −0.08 that the
//!   clamped steps no longer removed, and `max |Δu|` rose from 0.24 to
//!   0.92). With `p0 = 100` a set that got few, weakly weighted pairs
//!   `(μ̃_j ≈ 0.1)`
//!   kept an estimate halfway to its initial value — one such pair carries
//!   information `μ̃_j² = 0.01 = 1/p0` — and kept it until the demand came
//!   back (932 samples at seed 30, demand held 10). The pairs are exact
//!   points of the inverse, so a vague prior `p0 = p_max = 10⁴` costs no
//!   variance. Cold starts now take at most 438 (held 1) and 382 (held 10)
//!   samples over the seeds.
//!
//! Properties that follow, and that the tests check:
//!
//! - Because the antecedent cores are the forward consequents, the exact
//!   inverse `θ_j = c_j` is a fixed point of the whole update (RLS,
//!   forgetting, projection, re-anchoring) for any monotone forward model
//!   whose pairs `(u_a, f̂(u_a))` are the ones the antecedents describe —
//!   as in the controller, which takes `v_m` from the same model. A jump
//!   of the forward consequents passed on through `set_forward` therefore
//!   needs no re-learning; RLS work is needed after a cold start (`θ` far
//!   from `c`), while the pairs come from a model other than the
//!   antecedents' (an identifier that lags), or on flat (pooled) segments
//!   of a projected model, where a `v_m` on the plateau stands for any `u`
//!   of it.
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
