use core::fmt;

/// Why an inverse could not be built, refreshed or evaluated.
///
/// Every `Err` leaves the object exactly as it was before the call.
///
/// ```
/// use fuzzy_inverse::{Error, ExactInverse, InverseSettings};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let e = ExactInverse::new(p, &[0.0, 1.0], InverseSettings::default()).unwrap_err();
/// assert_eq!(e, Error::LengthMismatch { expected: 3, found: 2 });
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A slice had the wrong length (one value per fuzzy set is expected).
    LengthMismatch {
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// Consequent `index` is NaN or infinite.
    NonFiniteConsequent {
        /// Position of the consequent.
        index: usize,
    },
    /// Weight `index` of a weighted refresh is not finite and positive.
    BadWeight {
        /// Position of the weight.
        index: usize,
    },
    /// An input of a per-sample call (`v`, `u`, the previous input or the
    /// forward model's value) is NaN or infinite.
    NonFiniteInput,
    /// A setting is out of its documented range.
    InvalidSetting {
        /// The setting's field name.
        name: &'static str,
    },
    /// A constructor could not allocate its buffers.
    OutOfMemory,
}

impl From<dense_kernels::AllocError> for Error {
    fn from(_: dense_kernels::AllocError) -> Self {
        Error::OutOfMemory
    }
}

/// The error of a `ts-fuzzy` constructor that can only fail to allocate
/// (a workspace, a copy of a partition).
pub(crate) fn allocation(_: ts_fuzzy::Error) -> Error {
    Error::OutOfMemory
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::LengthMismatch { expected, found } => {
                write!(f, "expected {expected} values, got {found}")
            }
            Error::NonFiniteConsequent { index } => {
                write!(f, "consequent {index} is not finite")
            }
            Error::BadWeight { index } => write!(f, "weight {index} is not finite and positive"),
            Error::NonFiniteInput => write!(f, "input is NaN or infinite"),
            Error::InvalidSetting { name } => write!(f, "setting `{name}` is out of range"),
            Error::OutOfMemory => write!(f, "a buffer could not be allocated"),
        }
    }
}

impl std::error::Error for Error {}
