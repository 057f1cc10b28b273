use core::fmt;

/// Why a fuzzy model or partition could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A partition needs at least two fuzzy sets.
    TooFewSets { found: usize },
    /// The value at `index` is NaN or infinite.
    NonFinite { index: usize },
    /// `cores[index]` is not strictly greater than `cores[index - 1]`.
    NotIncreasing { index: usize },
    /// A slice had the wrong length.
    LengthMismatch { expected: usize, found: usize },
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
            Error::LengthMismatch { expected, found } => {
                write!(f, "expected {expected} values, got {found}")
            }
        }
    }
}

impl std::error::Error for Error {}
