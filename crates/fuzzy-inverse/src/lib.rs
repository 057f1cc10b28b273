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

mod branch;
mod error;
mod exact;
mod gain;

pub use error::Error;
pub use exact::{DirectionPolicy, ExactInverse, InverseSettings, Inversion, Shape};
pub use ts_fuzzy::Direction;
