//! One chapter 5 scenario in closed loop, one sample per call, for the step
//! bench and the instruction-count example (`examples/profile_step.rs`).

use fhgpc::Controller;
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
    pub fn new(scenario: &'a Scenario) -> Self {
        ClosedLoop {
            scenario,
            plant: HammersteinPlant::new(&scenario.plant),
            controller: Controller::new(config_for(scenario)).expect("valid scenario"),
            k: 0,
        }
    }

    /// One sample: the controller's step on the plant's measurement, then
    /// the plant's update with the command; returns the command.
    pub fn sample(&mut self) -> f64 {
        let s = self.scenario;
        let r = s.reference.at(s.time(self.k % s.samples));
        let u = match self.controller.step(r, self.plant.y()) {
            Ok(out) => out.u,
            Err(e) => e.held.u,
        };
        self.plant.apply(u);
        self.k += 1;
        u
    }
}
