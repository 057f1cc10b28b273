//! The error type of the simulator.

use std::fmt;

/// Invalid use of the simulator: a scenario file that does not parse or
/// describes an impossible plant, an unknown scenario, a controller that
/// refuses a scenario or returns a non-finite command.
///
/// ```
/// use fhgpc_sim::{ScenarioSet, SimError};
/// let err = ScenarioSet::parse("[defaults]\nsample_time = -1.0\n[[scenario]]\nname = \"x\"")
///     .unwrap_err();
/// assert!(matches!(err, SimError::MissingField { .. } | SimError::InvalidScenario { .. }));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The text is not TOML of the scenario format (syntax, type or unknown key).
    Parse(String),
    /// A scenario gives neither its own value nor a default for a field.
    MissingField {
        /// The scenario's name.
        scenario: String,
        /// The missing field.
        field: &'static str,
    },
    /// A field's value is out of its domain.
    InvalidScenario {
        /// The scenario's name.
        scenario: String,
        /// The offending field.
        field: &'static str,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// Two scenarios share a name.
    DuplicateScenario(String),
    /// No scenario has this name.
    UnknownScenario(String),
    /// A controller cannot be built for a scenario.
    Controller {
        /// The controller's registered name.
        controller: String,
        /// Why, in the controller's words.
        reason: String,
    },
    /// A controller returned a non-finite command.
    NonFiniteCommand {
        /// The sample at which it happened.
        sample: usize,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Parse(msg) => write!(f, "scenario file: {msg}"),
            Self::MissingField { scenario, field } => {
                write!(
                    f,
                    "scenario {scenario}: no value and no default for `{field}`"
                )
            }
            Self::InvalidScenario {
                scenario,
                field,
                reason,
            } => write!(f, "scenario {scenario}: `{field}` {reason}"),
            Self::DuplicateScenario(name) => write!(f, "scenario {name} is defined twice"),
            Self::UnknownScenario(name) => write!(f, "no scenario named {name}"),
            Self::Controller { controller, reason } => {
                write!(f, "controller {controller}: {reason}")
            }
            Self::NonFiniteCommand { sample } => {
                write!(
                    f,
                    "the controller returned a non-finite command at sample {sample}"
                )
            }
        }
    }
}

impl std::error::Error for SimError {}
