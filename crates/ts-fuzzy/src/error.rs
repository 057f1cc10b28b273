use core::fmt;

/// Why a fuzzy model, partition or call was rejected.
///
/// Every variant that concerns one element names its index, so the caller
/// can point at the offending core, consequent, weight or input.
///
/// ```
/// use ts_fuzzy::{Error, Partition};
/// let e = Partition::new(vec![0.0, 1.0, 1.0]).unwrap_err();
/// assert_eq!(e, Error::NotIncreasing { index: 2 });
/// assert_eq!(e.to_string(), "cores must be strictly increasing (index 2)");
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A partition needs at least two fuzzy sets.
    TooFewSets {
        /// The number of sets given.
        found: usize,
    },
    /// The value at `index` is NaN or infinite.
    NonFinite {
        /// Position of the value.
        index: usize,
    },
    /// `cores[index]` is not strictly greater than `cores[index - 1]`.
    NotIncreasing {
        /// Position of the core.
        index: usize,
    },
    /// `cores[index] - cores[index - 1]` overflows to infinity.
    SpanOverflow {
        /// Position of the core.
        index: usize,
    },
    /// `cores[index] - cores[index - 1]` is so small (subnormal) that its
    /// reciprocal overflows.
    TooNarrow {
        /// Position of the core.
        index: usize,
    },
    /// A slice had the wrong length.
    LengthMismatch {
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// `weights[index]` is not a finite positive number.
    BadWeight {
        /// Position of the weight.
        index: usize,
    },
    /// Input `index` of an evaluation is NaN (checked API only).
    NanInput {
        /// Position of the input.
        index: usize,
    },
    /// Input `index` does not exist (the model has `inputs` of that kind) or
    /// is named twice.
    BadInputIndex {
        /// The input index named.
        index: usize,
        /// How many inputs of that kind the model has.
        inputs: usize,
    },
    /// A grid model over more than [`crate::MAX_ANTECEDENTS`] antecedent
    /// inputs (it would have `2^found` active rules per point).
    TooManyInputs {
        /// The number of antecedent inputs given.
        found: usize,
    },
    /// The grid has more rules than `usize` can count.
    TooManyRules,
    /// A conversion needed a model of a different shape (for example a
    /// single-input 0th-order model for [`crate::SingletonModel`]).
    WrongShape,
    /// A constructor could not allocate its buffers.
    OutOfMemory,
}

impl From<dense_kernels::AllocError> for Error {
    fn from(_: dense_kernels::AllocError) -> Self {
        Error::OutOfMemory
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::TooFewSets { found } => {
                write!(f, "a partition needs at least 2 fuzzy sets, got {found}")
            }
            Error::NonFinite { index } => write!(f, "value at index {index} is not finite"),
            Error::NotIncreasing { index } => {
                write!(f, "cores must be strictly increasing (index {index})")
            }
            Error::SpanOverflow { index } => {
                write!(f, "distance from core {index} to the one before overflows")
            }
            Error::TooNarrow { index } => {
                write!(
                    f,
                    "distance from core {index} to the one before is too small"
                )
            }
            Error::LengthMismatch { expected, found } => {
                write!(f, "expected {expected} values, got {found}")
            }
            Error::BadWeight { index } => {
                write!(f, "weight at index {index} is not finite and positive")
            }
            Error::NanInput { index } => write!(f, "input {index} is NaN"),
            Error::BadInputIndex { index, inputs } => {
                write!(f, "input index {index} is repeated or not below {inputs}")
            }
            Error::TooManyInputs { found } => write!(
                f,
                "{found} antecedent inputs, at most {} supported",
                crate::MAX_ANTECEDENTS
            ),
            Error::TooManyRules => write!(f, "the rule grid is too large to index"),
            Error::WrongShape => write!(f, "the model does not have the required shape"),
            Error::OutOfMemory => write!(f, "a buffer could not be allocated"),
        }
    }
}

impl std::error::Error for Error {}
