//! Takagi-Sugeno fuzzy models on triangular Ruspini partitions.
//!
//! This crate owns the modelling base of the fuzzy Hammerstein controller
//! (seed sections 3.3, 3.4.1 and 4.6.1), and is usable on its own:
//!
//! - [`Partition`]: triangular sets with a partition of unity (3.10), flat
//!   shoulders outside the outer cores; O(1) lookup for evenly spaced cores,
//!   O(log n) otherwise, exact at the cores either way.
//! - [`SingletonModel`]: the 0th-order SISO model (3.12) used as the static
//!   nonlinearity `v = f(u)`: evaluation, slope, range, monotonicity and the
//!   monotone projection of its consequents.
//! - [`GridModel`]: grid MISO models with the product t-norm (3.9), 0th- or
//!   1st-order consequents (3.2–3.3), and partial input reduction (4.5–4.12).
//! - [`monotone_projection_into`]: weighted pool-adjacent-violators.
//!
//! The primary evaluation API is sparse: a point has at most two non-zero
//! memberships, returned as a [`Membership`] (index plus two weights).
//!
//! Conventions. Constructors validate and return [`Error`] naming the
//! offending index. The per-sample calls (`membership`, `eval`, `slope`,
//! `*_into`, `*_mut`) allocate nothing and never panic: a NaN input gives a
//! NaN result, and the `try_` forms return [`Error::NanInput`] instead. With
//! the `serde` feature, models are (de)serialised as their defining data and
//! validated by their constructors on load.
//!
//! ```
//! use ts_fuzzy::{Direction, Partition, SingletonModel};
//! let p = Partition::uniform(0.0, 1.0, 5).unwrap();
//! let d: Vec<f64> = p.cores().iter().map(|u| u * (0.9 * u).exp()).collect();
//! let f = SingletonModel::new(p, d).unwrap();
//! assert!(f.is_monotone(Direction::Increasing, true));
//! assert_eq!(f.eval(1.0), (0.9f64).exp());
//! assert!(f.slope(0.5) > 0.0);
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod error;
mod grid;
mod monotone;
mod partition;
#[cfg(feature = "serde")]
mod serde_impl;
mod singleton;

pub use error::Error;
pub use grid::GridModel;
pub use monotone::{
    monotone_projection, monotone_projection_into, monotone_projection_mut, monotonicity,
    Direction, MonotoneWorkspace, Monotonicity,
};
pub use partition::{knot_segment, Membership, Partition};
pub use singleton::SingletonModel;

/// The most antecedent inputs a grid model may have: a point activates
/// `2^n` rules, and the evaluation keeps their memberships on the stack.
pub const MAX_ANTECEDENTS: usize = 16;
