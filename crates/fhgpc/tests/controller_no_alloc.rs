//! After construction, no per-sample call allocates — on success, on
//! rejected input, in every mode, with dead-time estimation and backlash.

use fhgpc::{Config, Controller, Mode, Quality, StepInput, Tuning};

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn the_counter_counts() {
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 64]))) > 0);
}

#[test]
fn per_sample_calls_allocate_nothing() {
    let base = Config {
        nd: 3,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    for (cfg, tuning) in [
        base,
        Config { nd_max: 8, ..base },
        // a plan of 3 moves: the exact mode search in closed form
        Config {
            backlash: 0.04,
            ..base
        },
        // 4 moves: the mode search with its QP leaves
        Config {
            backlash: 0.04,
            du_max: 0.02,
            ..base
        },
        // rate limit comparable to the dead band, 6 moves: branch-and-bound
        Config {
            backlash: 0.04,
            du_max: 0.01,
            ..base
        },
        Config { y_max: 0.6, ..base },
    ]
    .into_iter()
    .flat_map(|cfg| {
        // the move penalty on the actuator: the GPC's weight follows the slope
        [false, true].map(|on| {
            let tuning = Tuning {
                actuator_move_penalty: on,
                ..Tuning::default()
            };
            (cfg, tuning)
        })
    }) {
        let mut c = Controller::with_tuning(cfg, tuning).unwrap();
        let (mut x, a) = (0.0f64, (-1.0f64 / 20.0).exp());
        let mut line = [0.0f64; 4];
        let mut mip_nodes = 0u32;
        let n = allocations_in(|| {
            for k in 0..3000 {
                let r = if (k / 200) % 2 == 0 { 0.2 } else { 0.7 };
                let mode = match k % 700 {
                    600..=649 => Mode::Manual,
                    650..=669 => Mode::Track,
                    _ => Mode::Auto,
                };
                let quality = if k % 97 == 0 {
                    Quality::Bad
                } else {
                    Quality::Good
                };
                let u_applied = if mode == Mode::Auto { f64::NAN } else { 0.4 };
                let y = if k % 131 == 0 { f64::NAN } else { x };
                let out = match c.step_ex(&StepInput {
                    setpoint: r,
                    y,
                    quality,
                    mode,
                    u_applied,
                }) {
                    Ok(o) => o,
                    Err(e) => e.held,
                };
                let _ = c.set_applied_input(f64::INFINITY);
                mip_nodes = mip_nodes.max(c.diagnostics().mip_nodes);
                line.rotate_right(1);
                line[0] = out.u;
                x = a * x + (1.0 - a) * (line[3] * line[3] + 0.5 * line[3]);
            }
        });
        assert_eq!(
            n, 0,
            "{n} allocations in 3000 samples with {cfg:?}, {tuning:?}"
        );
        // backlash with a finite rate limit runs the MIQP
        assert_eq!(mip_nodes > 0, cfg.backlash > 0.0, "{cfg:?}");
    }
}

#[test]
fn the_direction_probe_allocates_nothing() {
    // A reverse-acting plant: the probe fires and the identifier is swapped
    // for the one started from the mirrored prior, with a fixed and with an
    // estimated dead time.
    let base = Config {
        nd: 2,
        hp: 12,
        dv_max: 0.1,
        ..Config::default()
    };
    for cfg in [base, Config { nd_max: 6, ..base }] {
        let mut c = Controller::new(cfg).unwrap();
        let (mut x, a) = (1.0f64, (-1.0f64 / 20.0).exp());
        let mut line = [0.0f64; 3];
        let mut probed = false;
        let n = allocations_in(|| {
            for _ in 0..1500 {
                let out = c.step(0.4, x).unwrap();
                probed |= out.flags & fhgpc::flags::PROBING != 0;
                line.rotate_right(1);
                line[0] = out.u;
                x = a * x + (1.0 - a) * (1.0 - line[2]);
            }
        });
        assert_eq!(n, 0, "{n} allocations with {cfg:?}");
        assert!(probed, "{cfg:?}");
        let d = c.model().2;
        assert!(d[d.len() - 1] < d[0], "{cfg:?}: {d:?}");
    }
}

#[test]
fn a_loaded_or_cloned_controller_allocates_nothing_per_sample() {
    // A warm restart (load) and a clone go through the estimator's clone;
    // its scratch buffers must keep their lengths (a cleared, refilled one
    // lost its capacity there and allocated on the next samples).
    for nd_max in [0, 8] {
        let cfg = Config {
            nd: 3,
            nd_max,
            hp: 12,
            dv_max: 0.1,
            ..Config::default()
        };
        let mut c = Controller::new(cfg).unwrap();
        let (mut x, mut line) = (0.0f64, [0.0f64; 4]);
        let mut drive = |c: &mut Controller, n: usize| {
            for k in 0..n {
                let r = if (k / 200) % 2 == 0 { 0.2 } else { 0.7 };
                let u = c.step(r, x).unwrap().u;
                line.rotate_right(1);
                line[0] = u;
                x = 0.95 * x + 0.05 * line[3] * line[3];
            }
        };
        drive(&mut c, 500);
        let mut buf = vec![0u8; c.save_len()];
        c.save_into(&mut buf).unwrap();
        let mut loaded = Controller::load(&buf).unwrap();
        let mut twin = c.clone();
        assert_eq!(
            allocations_in(|| drive(&mut loaded, 500)),
            0,
            "loaded, nd_max {nd_max}"
        );
        assert_eq!(
            allocations_in(|| drive(&mut twin, 500)),
            0,
            "cloned, nd_max {nd_max}"
        );
    }
}
