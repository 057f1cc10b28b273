//! Invalid use of the crate: the one error type every fallible call returns.

use core::fmt;

/// Why a constructor, an update or a per-sample call was rejected.
///
/// A rejected call changes nothing: the object keeps its previous model,
/// tuning and plan. Numerical outcomes of a valid call (a singular Hessian,
/// an infeasible constraint set, an iteration limit) are not errors; they are
/// reported in [`crate::QpStatus`] / [`crate::HessianStatus`].
///
/// ```
/// use gpc_toeplitz::{Error, Gpc, GpcSettings, Horizons, ModelDims};
/// let dims = ModelDims { na: 1, nb: 1, nd_max: 0 };
/// let bad = Horizons::after_dead_time(5, 6); // hc > hp
/// assert!(matches!(
///     Gpc::new(dims, bad, GpcSettings::default()),
///     Err(Error::InvalidHorizon { .. })
/// ));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A coefficient, weight, limit or signal was NaN or infinite where a
    /// finite number is required.
    NonFinite {
        /// The argument that was not finite.
        what: &'static str,
    },
    /// A slice had the wrong length.
    DimensionMismatch {
        /// The argument with the wrong length.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length passed.
        got: usize,
    },
    /// Horizons out of range: `hc = 0`, `hc > hp`, `N1 = 0` or `N2 < N1`.
    InvalidHorizon {
        /// Which rule was broken.
        what: &'static str,
    },
    /// A weight that must be non-negative (λ) or positive (slack penalties)
    /// was not.
    InvalidWeight {
        /// The weight.
        what: &'static str,
    },
    /// Limits that describe an empty or meaningless set: `y_min > y_max`,
    /// `v_min > v_max`, a negative or NaN `dv_max`.
    InvalidLimits {
        /// The limit pair at fault.
        what: &'static str,
    },
    /// A dead time above the `nd_max` the object was built for.
    DeadTimeTooLarge {
        /// The dead time requested.
        nd: usize,
        /// The capacity given at construction.
        nd_max: usize,
    },
    /// A polynomial whose leading coefficient is zero was to be inverted.
    ZeroLeadingCoefficient,
    /// A constructor could not allocate its buffers.
    OutOfMemory,
    /// Saved words that this object cannot have written (a corrupt state).
    InvalidState {
        /// The part of the state at fault.
        what: &'static str,
    },
}

impl From<dense_kernels::AllocError> for Error {
    fn from(_: dense_kernels::AllocError) -> Self {
        Error::OutOfMemory
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinite { what } => write!(f, "{what} must be finite"),
            Error::DimensionMismatch {
                what,
                expected,
                got,
            } => write!(f, "{what} has length {got}, expected {expected}"),
            Error::InvalidHorizon { what } => write!(f, "invalid horizon: {what}"),
            Error::InvalidWeight { what } => write!(f, "invalid weight: {what}"),
            Error::InvalidLimits { what } => write!(f, "invalid limits: {what}"),
            Error::DeadTimeTooLarge { nd, nd_max } => {
                write!(f, "dead time {nd} exceeds the capacity nd_max = {nd_max}")
            }
            Error::ZeroLeadingCoefficient => {
                write!(
                    f,
                    "polynomial with zero leading coefficient cannot be inverted"
                )
            }
            Error::OutOfMemory => write!(f, "a buffer could not be allocated"),
            Error::InvalidState { what } => write!(f, "{what}: not a state this object wrote"),
        }
    }
}

impl std::error::Error for Error {}
