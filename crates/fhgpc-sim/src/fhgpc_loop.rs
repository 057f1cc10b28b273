//! The fuzzy Hammerstein GPC as a [`LoopController`] of the runner.

use super::{Identified, LoopController, Sample, Scenario, SimError};
use fhgpc::{Config, Controller, Tuning};

/// The controller configuration a scenario tells the controller: the
/// actuator limits, the structure, the dead time, the seed's tuning and the
/// backlash width — nothing about `f` or τ. Everything else is the
/// library's default.
pub fn config_for(scenario: &Scenario) -> Config {
    let c = &scenario.control;
    Config {
        sample_time: c.sample_time,
        n_sets: c.n_sets,
        u_min: c.u_min,
        u_max: c.u_max,
        du_max: c.du_max.unwrap_or(f64::INFINITY),
        na: c.na,
        nb: c.nb,
        nd: c.nd,
        nd_max: c.nd_max,
        hp: c.tuning.hp,
        hc: c.tuning.hc,
        lambda: c.tuning.lambda,
        dv_max: c.dv_max,
        xi: c.tuning.xi,
        backlash: c.backlash,
        u_init: c.u_init,
        ..Config::default()
    }
}

/// [`Controller`] driven by the runner, with its model exposed for logging.
pub struct FhgpcLoop {
    controller: Controller,
}

impl FhgpcLoop {
    /// The controller for `scenario` with the default tuning (with
    /// [`Tuning::actuator_move_penalty`] where the scenario puts the move
    /// penalty on the actuator).
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let tuning = Tuning {
            actuator_move_penalty: scenario.control.penalise_actuator,
            ..Tuning::default()
        };
        Self::with_config(scenario, config_for(scenario), tuning)
    }

    /// The controller for `scenario` with an explicit configuration (for
    /// variants such as backlash compensation off).
    pub fn with_config(
        scenario: &Scenario,
        config: Config,
        tuning: Tuning,
    ) -> Result<Self, SimError> {
        let controller =
            Controller::with_tuning(config, tuning).map_err(|_| SimError::InvalidScenario {
                scenario: scenario.name.clone(),
                field: "control",
                reason: "rejected by the controller's validation",
            })?;
        Ok(FhgpcLoop { controller })
    }

    /// The controller inside.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
}

impl LoopController for FhgpcLoop {
    fn step(&mut self, r: f64, y: f64) -> Sample {
        let out = match self.controller.step(r, y) {
            Ok(o) => o,
            Err(e) => e.held,
        };
        Sample {
            u: out.u,
            v: self.controller.diagnostics().v,
        }
    }

    fn identified(&self) -> Option<Identified<'_>> {
        let (a, b, d) = self.controller.model();
        Some(Identified {
            a,
            b,
            cores: self.controller.cores(),
            d,
            nd: self.controller.diagnostics().nd_estimate,
        })
    }
}
