//! Fuzzy Hammerstein model based GPC with actuator constraints: the whole loop.
//!
//! Composes identification (`hammerstein-rls`), inversion (`fuzzy-inverse`),
//! prediction and optimisation (`gpc-toeplitz`, `miqp-actuator`) into the
//! controller of the seed's Fig 4.1, with measurement validation, fallbacks,
//! bumpless transfer and state persistence; `sim` runs it against plants.

mod config;
pub mod sim;
mod step;

pub use config::{Config, ConfigError, Tuning, MAX_MAGNITUDE};
pub use step::{flags, Diagnostics, InputError, Mode, Quality, StepInput, StepOutput, StepStatus};
