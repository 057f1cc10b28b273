//! The optimisation layer under the GPC and the actuator models.
//!
//! Owns a dense convex QP solver for real-time use, MIQP by branch-and-bound
//! over it, a Clarabel backend as reference and fallback, and the actuator
//! models (saturation, rate limit, backlash) with their constraints over a
//! horizon.
//!
//! # The QP (seed 4.7.3.2, (4.67)–(4.80))
//!
//! ```text
//! min ½xᵀHx + fᵀx   s.t.  A_eq x = b_eq,  A x <= b,  lb <= x <= ub
//! ```
//!
//! - [`QpProblem`]: borrowed column-major view (`h` n×n, `f`, `a` m×n, `b`,
//!   optional `a_eq`/`b_eq`, optional `lb`/`ub` with `±INFINITY` allowed).
//! - [`QpSolver::new`]`(n_max, m_max, QpSettings)`: the dual active-set solver,
//!   all workspace preallocated; `m_max` counts general plus equality rows.
//! - [`QpBackend::solve`]`(&problem, WarmStart) -> Result<QpStatus, QpError>`:
//!   `Err` is invalid use (dimensions, capacity, NaN, asymmetric `H`, bad
//!   warm-start index, data outside the domain of [`DATA_MAX`]), detected
//!   before any work; [`QpStatus`] is the numerical outcome. Every Optimal
//!   point passes an a-posteriori check of its feasibility in the data's own
//!   units, else the status is [`QpStatus::NumericalFailure`]. The solution, multipliers and objective are returned
//!   only after [`QpStatus::Optimal`]; a Farkas certificate after
//!   [`QpStatus::PrimalInfeasible`].
//! - The Cholesky factor of `H` and the transformed rows are kept while `H`,
//!   `A`, `A_eq` stay bitwise equal: a GPC with a fixed model just calls
//!   `solve` each sample with new `f`, `b`, bounds.
//! - The fastest per-sample path skips even that comparison:
//!   [`QpSolver::setup`]`(&problem)` once per model (takes `H`, `A`, `A_eq`),
//!   then [`QpSolver::solve_vectors`]`(&`[`QpVectors`]` { f, b, b_eq, lb, ub },
//!   warm)` per sample; results, statuses and warm starts as after `solve`.
//! - Constraint numbering (multipliers, active set, warm start):
//!   [`ConstraintIndex`].
//! - `ClarabelQp` (feature `clarabel`, off by default): the same
//!   [`QpBackend`] trait over Clarabel (interior point), the reference in
//!   tests; it allocates.
//!
//! # MIQP
//!
//! [`MiqpSolver::solve`]`(&problem, binaries, incumbent)` runs
//! branch-and-bound over [`QpSolver`] (warm-started children, depth-first
//! then best-bound, node/time limits, preallocated node storage) and returns
//! [`MiqpStatus`]: proven `Optimal`, `Feasible` (a limit stopped it),
//! `Infeasible`, `LimitNoSolution`, `NotConvex`.
//!
//! The backlash MIQP over a short horizon (up to [`MAX_MODE_MOVES`] moves)
//! also has an exact solver of its own, [`BacklashModes`]: a fixed mode
//! sequence (up, down or stay per move) makes the actuator output affine in
//! the commands, so each of the `3^hc` leaves is a small QP in the commands
//! alone, solved in closed form for `hc <= 2`, reached depth first over
//! the sequences' prefixes (an infeasible prefix drops its subtree) and
//! solved best bound first. Same optimum as [`MiqpSolver`] on the MLD rows,
//! 18 times faster at `hc = 2` on the instances of
//! `benches/backlash_modes.rs`.
//!
//! # Actuators
//!
//! Simulators [`Saturation`], [`RateLimit`], [`Backlash`] ([`Actuator`]
//! trait, state = output); [`amplitude_rate_rows_to`] writes saturation and
//! rate limits over a horizon as linear rows; [`BacklashMld`] writes the
//! backlash as mixed-logical rows with big-M from `[u_min, u_max]` and `w`,
//! and the GPC cost through it ([`BacklashMld::cost_to`]).
//!
//! # Benchmarks
//!
//! `cargo bench -p miqp-actuator --bench gpc_qp -- --warm-up-time 1 --measurement-time 3`
//! (the GPC QP instances of `benches/data/`, this solver and Clarabel, medians
//! and p99 per solve, answer differences),
//! `cargo bench -p miqp-actuator --bench backlash_miqp -- --warm-up-time 1 --measurement-time 3`
//! (the generic branch-and-bound on the backlash MIQP of `hc = 2`) and
//! `cargo bench -p miqp-actuator --bench backlash_modes -- --warm-up-time 1 --measurement-time 3`
//! (the same instances by [`BacklashModes`], against [`MiqpSolver`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![allow(non_snake_case)]
// Index loops mirror the subscripts of the factorisation formulas.
#![allow(clippy::needless_range_loop)]

mod actuator;
mod backlash_mld;
mod backlash_modes;
mod branch_and_bound;
#[cfg(feature = "clarabel")]
mod clarabel_backend;
mod dual_active_set;
mod gram_ldl;
mod qp;
mod settings;

pub use actuator::{
    amplitude_rate_rows_to, Actuator, ActuatorError, Backlash, RateLimit, Saturation,
};
pub use backlash_mld::{BacklashMld, ROWS_PER_MOVE};
pub use backlash_modes::{
    BacklashModes, Mode, ModeProblem, ModeStatus, ModesError, MAX_MODE_MOVES,
};
pub use branch_and_bound::{MiqpError, MiqpSettings, MiqpSolver, MiqpStatus, MAX_BINARIES};
#[cfg(feature = "clarabel")]
pub use clarabel_backend::{ClarabelQp, ClarabelSettings};
pub use dual_active_set::QpSolver;
pub use qp::{
    ConstraintIndex, QpBackend, QpError, QpProblem, QpStatus, QpVectors, WarmStart, DATA_MAX,
};
pub use settings::QpSettings;
