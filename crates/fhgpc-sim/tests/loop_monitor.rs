//! The loop monitor on a plant of the family that limit-cycles without it:
//! seed 166 (tuning half), a first-order plant with a nearly linear map,
//! dead time 11 told and an actuator lag of 8.6 samples nobody tells the
//! controller about. The ORACLE settles every level of the second half.

use fhgpc::{flags, Tuning};
use fhgpc_sim::{family_controller, run_family, FamilyActuator, FamilyPlant};

const SEED: u64 = 166;

fn plant() -> FamilyPlant {
    let p = FamilyPlant::draw(SEED);
    assert!(
        matches!(p.actuator, FamilyActuator::Lag(_)),
        "{}",
        p.describe()
    );
    p
}

/// The outcome, the monitor's episode count and whether the flag is up at
/// the last sample.
fn run(monitor: bool) -> (fhgpc_sim::FamilyOutcome, u32, bool) {
    let p = plant();
    let mut c = family_controller(
        &p,
        Tuning {
            oscillation_monitor: monitor,
            ..Tuning::default()
        },
        None,
    );
    let outcome = run_family(&p, &mut c, &mut |_, _, _, _| {});
    let d = c.diagnostics();
    (outcome, d.oscillations, d.flags & flags::OSCILLATION != 0)
}

#[test]
fn the_oracle_settles_this_plant() {
    let p = plant();
    let best = run_family(&p, &mut p.oracle(), &mut |_, _, _, _| {});
    assert!(
        !best.oscillating && best.settled.iter().all(|&s| s),
        "{best:?}"
    );
}

#[test]
fn without_the_monitor_the_loop_ends_in_a_limit_cycle() {
    let (out, episodes, _) = run(false);
    assert!(out.oscillating, "{out:?}");
    assert_eq!(episodes, 0);
}

#[test]
fn the_monitor_detects_acts_and_the_loop_settles() {
    let (out, episodes, flagged_at_end) = run(true);
    assert!(episodes >= 1, "the monitor never fired");
    assert!(!flagged_at_end);
    assert!(!out.oscillating, "{out:?}");
    assert!(out.settled.iter().all(|&s| s), "{out:?}");
}
