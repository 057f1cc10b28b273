//! Online identification of the fuzzy Hammerstein model (seed chapter 3).
//!
//! Model (binding for the whole project and the C ABI):
//!
//! `y(k) = Σ_{i=1..na} a_i y(k−i) + Σ_{j=1..nb} b_j v(k−nd−j)`,
//! `v = f(u) = Σ_s d_s μ_s(u)`, with unity static gain `Σb = 1 − Σa` (3.15).
//!
//! - [`Rls`]: recursive least squares with forgetting (3.21–3.22) in UD
//!   form, a per-parameter covariance bound and an optional variable
//!   forgetting factor.
//! - [`FhIdentifier`]: the gFH regressor (3.19) from sparse memberships, the
//!   RLS step, optional bias compensation ([`BiasCompensation`]), the
//!   projection onto the FH structure (3.24–3.29, [`Rank1Projection`]),
//!   extraction of `a`, `b`, `d` (3.15, 3.27) and prediction.
//! - [`Estimator`]: least squares or recursive instrumental variables
//!   (consistent under output noise in closed loop), the estimate the
//!   projection starts from.
//! - [`DeadTimeBank`]: dead-time estimation by a bank of identifiers.
//! - [`Identifier`]: what the two have in common, the interface the
//!   controller learns through.
//! - [`batch_fit`]: batch least squares (QR) from a record, to start warm.
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// The kernels index like the equations they implement (θ_{j,s}, U_ij).
#![allow(clippy::needless_range_loop)]

mod batch;
mod bias;
mod deadtime;
mod error;
mod identifier;
mod iv;
mod online;
mod projection;
mod rls;

pub use batch::{batch_fit, BatchFit, BatchSettings};
pub use bias::{BiasCompensation, BiasStatus};
pub use deadtime::{BankReport, DeadTimeBank, DeadTimeSettings};
pub use error::Error;
pub use identifier::{FhIdentifier, IdentifierSettings, Structure, UnityGain, UpdateReport};
pub use iv::Estimator;
pub use online::Identifier;
pub use projection::{ProjectionSettings, ProjectionStatus, Rank1Projection};
pub use rls::{CovarianceBound, Rls, RlsSettings, RlsStep, VariableForgetting};
