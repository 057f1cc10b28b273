//! Simulation of the chapter 5 plants of the seed, and reference controllers.
//!
//! - [`scenario`]: the scenario file format ([`chapter5`] embeds the
//!   project's `scenarios/chapter5.toml`), resolved into [`Scenario`]s.
//! - [`HammersteinPlant`]: actuator (saturation, rate limit, backlash) →
//!   nonlinearity `f` → first-order lag with dead time → noise.
//! - [`run`] drives any [`LoopController`] against a scenario and records a
//!   [`Trace`]; [`Metrics`] are the figures of merit chapter5.toml defines.
//! - [`plot`]: SVG line charts for the main job.
//! - [`soak`]: a long noisy run with its checks (issue 17).
//! - Reference controllers for honest comparison: [`Oracle`] (the same GPC
//!   with the true plant), [`Linear`] (adaptive linear GPC on `u`) and
//!   [`Pi`] (SIMC-tuned).

mod actuator;
mod error;
mod family;
mod fhgpc_loop;
mod history;
mod linear;
mod metrics;
mod noise;
mod nonlinearity;
mod oracle;
mod pi;
mod plant;
pub mod plot;
mod runner;
pub mod scenario;
mod soak;

pub use actuator::Actuator;
pub use error::SimError;
pub use family::{
    family_controller, run_family, Actuator as FamilyActuator, Dynamics, FamilyLoop, FamilyOracle,
    FamilyOutcome, FamilyPlant, FamilySimulation, Map, FAMILY_TUNING, MAX_UNDERSHOOT,
    OSCILLATION_WINDOW,
};
pub use fhgpc_loop::{config_for, FhgpcLoop};
pub use linear::{Linear, LinearSettings};
pub use metrics::{LevelError, Metrics, SettledLevels, DV_TOLERANCE, LEVEL_TAIL};
pub use noise::GaussianNoise;
pub use nonlinearity::{invert_increasing, Nonlinearity};
pub use oracle::{ExactGpc, Oracle};
pub use pi::{Pi, PiGains};
pub use plant::{Applied, HammersteinPlant};
pub use runner::{
    reference_controllers, run, Build, ControllerEntry, Identified, LoopController, ModelLog,
    Sample, Trace,
};
pub use scenario::{
    chapter5, Change, ControlSpec, PlantSpec, Reference, Scenario, ScenarioSet, SeedIdentified,
    Tuning, CHAPTER5_TOML,
};
pub use soak::{soak, SoakReport, SOAK_SIGMA};
