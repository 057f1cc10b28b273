//! Takagi-Sugeno fuzzy models on triangular Ruspini partitions.
//!
//! This crate owns the modelling base of the fuzzy Hammerstein controller
//! (seed sections 3.3, 3.4.1 and 4.6.1): triangular membership functions that
//! form a partition of unity (3.10), the 0th-order (singleton) SISO model
//! (3.12) used as the static nonlinearity `v = f(u)`, and the tools that the
//! identifier and the inverse need from it.
//!
//! The primary evaluation API is sparse: a point has at most two non-zero
//! memberships, returned as a [`Membership`] (index plus two weights).

mod error;
mod grid;
mod monotone;
mod partition;
mod singleton;

pub use error::Error;
pub use grid::GridModel;
pub use monotone::{
    monotone_projection, monotone_projection_into, monotone_projection_mut, monotonicity,
    Direction, MonotoneWorkspace, Monotonicity,
};
pub use partition::{Membership, Partition};
pub use singleton::SingletonModel;

/// The most antecedent inputs a grid model may have: a point activates
/// `2^n` rules, and the evaluation keeps their memberships on the stack.
pub const MAX_ANTECEDENTS: usize = 16;
