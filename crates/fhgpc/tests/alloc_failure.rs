//! Construction allocates fallibly: with the `n`-th allocation refused, for
//! every `n` the constructor makes, [`Controller::with_tuning`] returns
//! [`fhgpc::ConfigError::out_of_memory`] (and the process does not abort),
//! for a fixed and an estimated dead time, the mirrored identifier of the
//! direction probe, and the backlash plan. So does loading a state saved
//! mid-run: [`Controller::load`] returns [`LoadError::OutOfMemory`] for each
//! of its allocations refused, and once none is, the loaded controller
//! continues bit for bit as the saved one.

use alloc_count::{allocations_in, failing_at};
use fhgpc::{Config, Controller, LoadError, Tuning};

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

/// A closed loop on `y(k+1) = 0.9 y(k) + 0.1 f(u(k − 2))`, `f(u) = u² + 0.5u`,
/// with a set-point step at sample 100: `samples` steps of `c` from the plant
/// state `(y, line)`, which is updated.
fn run(c: &mut Controller, plant: &mut (f64, [f64; 3]), from: usize, samples: usize) -> Vec<u64> {
    let mut us = Vec::new();
    for k in from..from + samples {
        let r = if k < 100 { 0.3 } else { 0.6 };
        let u = c.step(r, plant.0).unwrap().u;
        let (y, line) = plant;
        *y = 0.9 * *y + 0.1 * (line[1] * line[1] + 0.5 * line[1]);
        *line = [u, line[0], line[1]];
        us.push(u.to_bits());
    }
    us
}

fn saved(c: &Controller) -> Vec<u8> {
    let mut buf = vec![0u8; c.save_len()];
    let n = c.save_into(&mut buf).expect("save_len bytes suffice");
    buf.truncate(n);
    buf
}

#[test]
fn every_refused_allocation_of_a_load_is_out_of_memory() {
    let base = Config {
        nd: 2,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    for cfg in [
        base,
        Config { nd_max: 6, ..base },
        // 4 moves: the mode search with its QP leaves
        Config {
            backlash: 0.04,
            du_max: 0.02,
            ..base
        },
        // 6 moves: branch-and-bound
        Config {
            backlash: 0.04,
            du_max: 0.01,
            ..base
        },
    ] {
        let mut a = Controller::new(cfg).unwrap();
        let mut plant = (0.0, [0.0; 3]);
        // past the set-point step: a state with something learned
        run(&mut a, &mut plant, 0, 150);
        let buf = saved(&a);
        let total = allocations_in(|| drop(Controller::load(&buf).unwrap()));
        assert!(total > 10, "{total} allocations");
        for n in 1..=total {
            match failing_at(n, || Controller::load(&buf).map(drop)) {
                Err(LoadError::OutOfMemory) => {}
                Err(e) => panic!("allocation {n} of {total} refused: {e}, not out of memory"),
                Ok(()) => panic!("allocation {n} of {total} refused, yet loaded: {cfg:?}"),
            }
        }
        // and the allocator is back to normal: the load continues as the original
        let mut b = Controller::load(&buf).unwrap();
        assert_eq!(saved(&b), buf, "{cfg:?}");
        let mut twin = plant;
        assert_eq!(
            run(&mut a, &mut plant, 150, 200),
            run(&mut b, &mut twin, 150, 200),
            "{cfg:?}"
        );
        assert_eq!(a.diagnostics(), b.diagnostics(), "{cfg:?}");
    }
}

/// A retune is atomic under a refused allocation too: out of memory for
/// each of its allocations refused, the controller unchanged (its saved
/// state bit for bit); then the same as a retune of its saved twin. With the
/// control horizon kept (the fallback's plan carried over) and changed.
#[test]
fn every_refused_allocation_of_a_retune_is_out_of_memory() {
    let cfg = Config {
        nd: 2,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    let mut c = Controller::new(cfg).unwrap();
    let mut plant = (0.0, [0.0; 3]);
    run(&mut c, &mut plant, 0, 150);
    let before = saved(&c);
    for retuned in [
        Config { lambda: 0.4, ..cfg },
        Config {
            hp: 15,
            hc: 3,
            ..cfg
        },
    ] {
        let retune = |c: &mut Controller| c.retune(retuned, Tuning::default());
        let mut twin = Controller::load(&before).unwrap();
        let total = allocations_in(|| retune(&mut twin).unwrap());
        assert!(total > 10, "{total} allocations");
        let mut c = Controller::load(&before).unwrap();
        for n in 1..=total {
            match failing_at(n, || retune(&mut c)) {
                Err(e) => assert!(e.is_out_of_memory(), "allocation {n} of {total}: {e}"),
                Ok(()) => panic!("allocation {n} of {total} refused, yet retuned: {retuned:?}"),
            }
            assert_eq!(saved(&c), before, "allocation {n} of {total} refused");
        }
        retune(&mut c).unwrap();
        assert_eq!(saved(&c), saved(&twin), "{retuned:?}");
    }
}
