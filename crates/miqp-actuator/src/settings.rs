//! Settings of the dense QP solver, beside the problem, status and error
//! types of `qp.rs`; their defaults are written once, in
//! [`QpSettings::DEFAULT`].

use crate::qp::QpError;

/// Settings of [`QpSolver`](crate::QpSolver); the defaults are
/// [`QpSettings::DEFAULT`] (also [`QpSettings::default`]).
///
/// ```
/// use miqp_actuator::QpSettings;
/// let s = QpSettings { max_iter: 50, ..QpSettings::default() };
/// assert_eq!(s.primal_tol, QpSettings::DEFAULT.primal_tol);
/// assert!(s.validate().is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSettings {
    /// Iteration limit (each add or drop of a constraint is one).
    pub max_iter: usize,
    /// Primal feasibility tolerance of the iteration on the normalised rows
    /// (distance in the `z = Rx + R⁻ᵀf` metric: a row `a` is met to
    /// `primal_tol · ‖R⁻ᵀa‖` in its own units). Every Optimal point also
    /// meets each constraint to `1e-6 · (1 + |b_j| + Σ_i |a_ji x_i|)` in
    /// its own units, checked after the iteration (else
    /// [`QpStatus::NumericalFailure`](crate::QpStatus::NumericalFailure)).
    pub primal_tol: f64,
    /// A multiplier counts as negative below `−dual_tol` (normalised rows).
    pub dual_tol: f64,
    /// A new row is dependent on the working set when its pivot (the squared
    /// distance of the unit row from their span) is below this.
    pub singular_tol: f64,
    /// Components of the null direction `p` of a dependent working set
    /// smaller than `null_tol · max|p|` are rounding noise, not blocking
    /// multipliers; an infeasibility certificate needs `dᵀp < −null_tol ·
    /// Σ|p_i d_i|`.
    pub null_tol: f64,
    /// `H` is not convex when a Cholesky pivot falls below
    /// `pd_tol · max_i H_ii`.
    pub pd_tol: f64,
    /// `H` is rejected as not symmetric when `|H_ij − H_ji| > sym_tol · max|H|`.
    pub sym_tol: f64,
}

impl QpSettings {
    /// The defaults, one value per field.
    pub const DEFAULT: QpSettings = QpSettings {
        max_iter: 1000,
        primal_tol: 1e-9,
        dual_tol: 1e-12,
        singular_tol: 1e-10,
        null_tol: 1e-10,
        pd_tol: 1e-13,
        sym_tol: 1e-10,
    };

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), QpError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.max_iter == 0 {
            return Err(QpError::InvalidSettings { what: "max_iter" });
        }
        if !pos(self.primal_tol) {
            return Err(QpError::InvalidSettings { what: "primal_tol" });
        }
        if !pos(self.dual_tol) {
            return Err(QpError::InvalidSettings { what: "dual_tol" });
        }
        if !pos(self.singular_tol) || self.singular_tol >= 1.0 {
            return Err(QpError::InvalidSettings {
                what: "singular_tol",
            });
        }
        if !pos(self.null_tol) || self.null_tol >= 1.0 {
            return Err(QpError::InvalidSettings { what: "null_tol" });
        }
        if !pos(self.pd_tol) || self.pd_tol >= 1.0 {
            return Err(QpError::InvalidSettings { what: "pd_tol" });
        }
        if !pos(self.sym_tol) {
            return Err(QpError::InvalidSettings { what: "sym_tol" });
        }
        Ok(())
    }
}

impl Default for QpSettings {
    /// [`QpSettings::DEFAULT`].
    fn default() -> Self {
        Self::DEFAULT
    }
}
