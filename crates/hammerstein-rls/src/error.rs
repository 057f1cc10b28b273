use core::fmt;

/// Invalid use of the identifier: bad settings, bad dimensions or bad samples.
///
/// Numerical outcomes (projection not converged, gain undefined) are not
/// errors; they are reported in [`crate::UpdateReport`].
///
/// ```
/// use hammerstein_rls::{Error, RlsSettings, Rls};
/// let bad = RlsSettings { lambda: 0.5, ..RlsSettings::default() };
/// assert!(matches!(Rls::new(3, bad), Err(Error::ForgettingOutOfRange { .. })));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The forgetting factor (or a bound of the variable one) is outside [0.9, 1].
    ForgettingOutOfRange {
        /// The value given.
        lambda: f64,
    },
    /// The initial covariance `p0` is not a finite positive number.
    NonPositiveP0 {
        /// The value given.
        p0: f64,
    },
    /// A setting is out of its documented range.
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
    },
    /// `na`, `nb` (or the parameter count) is zero.
    ZeroOrder {
        /// The order's name.
        name: &'static str,
    },
    /// The fuzzy partition could not be built from the given cores.
    InvalidCores(ts_fuzzy::Error),
    /// Two objects that must share the same cores do not.
    InconsistentCores,
    /// A sample (`u` or `y`) is NaN or infinite; the estimator is unchanged.
    NonFinite {
        /// Which sample or slice.
        name: &'static str,
        /// Position in it (0 for a scalar).
        index: usize,
    },
    /// A slice had the wrong length.
    LengthMismatch {
        /// Which slice.
        name: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// The dead-time range is empty (`nd_min > nd_max`).
    EmptyDeadTimeRange {
        /// The smallest dead time asked for.
        nd_min: usize,
        /// The largest dead time asked for.
        nd_max: usize,
    },
    /// The record is too short for the model structure.
    NotEnoughData {
        /// Samples needed.
        needed: usize,
        /// Samples given.
        found: usize,
    },
    /// The update overflowed (samples of absurd magnitude); the estimator is unchanged.
    Overflow,
    /// A constructor could not allocate its buffers.
    OutOfMemory,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::ForgettingOutOfRange { lambda } => {
                write!(f, "forgetting factor {lambda} is outside [0.9, 1]")
            }
            Error::NonPositiveP0 { p0 } => write!(f, "initial covariance p0 = {p0} must be > 0"),
            Error::InvalidSetting { name } => write!(f, "setting `{name}` is out of range"),
            Error::ZeroOrder { name } => write!(f, "`{name}` must be at least 1"),
            Error::InvalidCores(e) => write!(f, "invalid fuzzy partition: {e}"),
            Error::InconsistentCores => write!(f, "the fuzzy partitions differ"),
            Error::NonFinite { name, index } => {
                write!(f, "`{name}` at index {index} is NaN or infinite")
            }
            Error::LengthMismatch {
                name,
                expected,
                found,
            } => write!(f, "`{name}`: expected length {expected}, got {found}"),
            Error::EmptyDeadTimeRange { nd_min, nd_max } => {
                write!(f, "empty dead-time range {nd_min}..={nd_max}")
            }
            Error::NotEnoughData { needed, found } => {
                write!(f, "need at least {needed} samples, got {found}")
            }
            Error::Overflow => write!(f, "the update overflowed; estimator unchanged"),
            Error::OutOfMemory => write!(f, "a buffer could not be allocated"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::InvalidCores(e) => Some(e),
            _ => None,
        }
    }
}

impl From<ts_fuzzy::Error> for Error {
    fn from(e: ts_fuzzy::Error) -> Self {
        match e {
            ts_fuzzy::Error::OutOfMemory => Error::OutOfMemory,
            e => Error::InvalidCores(e),
        }
    }
}

impl From<dense_kernels::AllocError> for Error {
    fn from(_: dense_kernels::AllocError) -> Self {
        Error::OutOfMemory
    }
}
