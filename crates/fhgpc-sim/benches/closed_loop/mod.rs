//! One chapter 5 scenario in closed loop, one sample per call, for the step
//! bench, the instruction-count example (`examples/profile_step.rs`) and the
//! scaling laws (`examples/scaling.rs`).

use fhgpc::{ConfigError, Controller, StepOutput};
use fhgpc_sim::{config_for, HammersteinPlant, Scenario};

/// The plant and the controller of `scenario`; it keeps running past the
/// scenario's end (its reference repeats), so a long measurement never
/// rebuilds anything.
pub struct ClosedLoop<'a> {
    scenario: &'a Scenario,
    plant: HammersteinPlant,
    controller: Controller,
    k: usize,
}

impl<'a> ClosedLoop<'a> {
    /// The loop of `scenario`, or the controller's refusal of its
    /// configuration.
    pub fn try_new(scenario: &'a Scenario) -> Result<Self, ConfigError> {
        Ok(ClosedLoop {
            scenario,
            plant: HammersteinPlant::new(&scenario.plant),
            controller: Controller::new(config_for(scenario))?,
            k: 0,
        })
    }

    /// One sample: the controller's step on the plant's measurement, then
    /// the plant's update with the command; returns the controller's output
    /// (the held one when it rejected the measurement).
    pub fn step(&mut self) -> StepOutput {
        let s = self.scenario;
        let r = s.reference.at(s.time(self.k % s.samples));
        let out = match self.controller.step(r, self.plant.y()) {
            Ok(out) => out,
            Err(e) => e.held,
        };
        self.plant.apply(out.u);
        self.k += 1;
        out
    }
}
