//! Generalized Predictive Control from Toeplitz/Hankel matrices (seed 4.7).
//!
//! The model is `y(k) = Σᵢ aᵢ y(k−i) + Σⱼ bⱼ v(k−nd−j)` with
//! `A(q⁻¹) = 1 − Σ aᵢ q⁻ⁱ`, used as CARIMA `A Δ y = q⁻ⁿᵈ B̄ Δv` (4.19, 4.42).
//! The predictions over the window `ŷ(k+N1) … ŷ(k+N2)` are
//! `ŷ = H Δv_f + P Δv_p + Q y_p` with `Δv_f = (Δv(k), …, Δv(k+hc−1))` and the
//! past vectors newest first, `Δv_p = (Δv(k−1), …)`, `y_p = (y(k), …)`.
//!
//! - [`toeplitz`]: `C_v`, `Γ_v`, `H_v` and the Toeplitz inverse (4.34–4.41);
//! - [`Prediction`]: `H`, `P`, `Q` from them (4.42–4.49, 4.57–4.58);
//! - [`DiophantinePredictor`]: the same from the Diophantine recursion
//!   (4.20–4.33), as a cross-check;
//! - [`UnconstrainedGain`]: the first row of `(HᵀH + λI)⁻¹Hᵀ` (4.56 with the
//!   sign of DESIGN.md);
//! - [`Gpc`]: the controller object — unconstrained and constrained moves
//!   (4.59–4.66) in the v-domain of the Hammerstein model (4.81–4.86);
//! - [`ReferenceFilter`]: `w(k) = p w(k−1) + (1−p) r(k)` (section 4.4.1).
#![allow(non_snake_case)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod cholesky;
mod constraints;
mod diophantine;
mod error;
mod gain;
mod gpc;
mod model;
mod prediction;
mod reference;
mod settings;
pub mod toeplitz;

pub use diophantine::DiophantinePredictor;
pub use error::Error;
pub use gain::{HessianStatus, UnconstrainedGain};
pub use gpc::{Gpc, MoveOutcome};
pub use miqp_actuator::{QpSettings, QpStatus};
pub use model::{Horizons, ModelDims, Window};
pub use prediction::Prediction;
pub use reference::{Reference, ReferenceFilter};
pub use settings::{GpcSettings, Limits, Past};
