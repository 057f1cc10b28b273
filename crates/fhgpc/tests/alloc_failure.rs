//! Construction allocates fallibly: with the `n`-th allocation refused, for
//! every `n` the constructor makes, [`Controller::with_tuning`] returns
//! [`fhgpc::ConfigError::out_of_memory`] (and the process does not abort),
//! for a fixed and an estimated dead time, the mirrored identifier of the
//! direction probe, and the backlash plan.

use alloc_count::{allocations_in, failing_at};
use fhgpc::{Config, Controller, Tuning};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn every_refused_allocation_of_a_constructor_is_out_of_memory() {
    let base = Config {
        nd: 3,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    let probe_off = Tuning {
        probe_amplitude: 0.0,
        ..Tuning::default()
    };
    for (cfg, tuning) in [
        (base, Tuning::default()),
        (base, probe_off),
        (Config { nd_max: 8, ..base }, Tuning::default()),
        // 4 moves: the mode search with its QP leaves
        (
            Config {
                backlash: 0.04,
                du_max: 0.02,
                ..base
            },
            Tuning::default(),
        ),
        // 6 moves: branch-and-bound
        (
            Config {
                backlash: 0.04,
                du_max: 0.01,
                ..base
            },
            Tuning::default(),
        ),
    ] {
        let total = allocations_in(|| drop(Controller::with_tuning(cfg, tuning).unwrap()));
        assert!(total > 10, "{total} allocations");
        for n in 1..=total {
            match failing_at(n, || Controller::with_tuning(cfg, tuning).map(drop)) {
                Err(e) => assert!(e.is_out_of_memory(), "allocation {n} of {total}: {e}"),
                Ok(()) => panic!("allocation {n} of {total} refused, yet built: {cfg:?}"),
            }
        }
        // and the allocator is back to normal
        assert!(Controller::with_tuning(cfg, tuning).is_ok());
    }
}
