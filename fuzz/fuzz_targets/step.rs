//! step_ex sequences of arbitrary doubles and modes/qualities around a
//! closed loop: every call returns (Ok or a typed error), `u` is always a
//! number within [u_min, u_max], and a save/load in the middle continues.
#![no_main]

use fhgpc::{Config, Controller, Mode, Quality, StepInput, Tuning};
use fhgpc_fuzz::{check_output, Bytes};
use libfuzzer_sys::fuzz_target;

fn config(b: &mut Bytes) -> Config {
    let base = Config {
        nd: 2,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.2,
        ..Config::default()
    };
    match b.u8() % 6 {
        0 => base,
        1 => Config {
            backlash: 0.05,
            du_max: 0.1,
            ..base
        },
        2 => Config {
            nd_max: 5,
            y_min: 0.0,
            y_max: 0.8,
            ..base
        },
        3 => Config {
            u_min: -2.0,
            u_max: 3.0,
            u_init: 0.5,
            ref_filter_pole: 0.8,
            xi: 0.5,
            ..base
        },
        4 => Config {
            hc: 1,
            hp: 3,
            nd: 0,
            lambda: 0.0,
            dv_max: f64::INFINITY,
            ..base
        },
        _ => Config {
            backlash: 0.1,
            hc: 3,
            forgetting: 1.0,
            ..base
        },
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let cfg = config(&mut b);
    let tuning = Tuning {
        forgetting_max: cfg.forgetting.max(Tuning::default().forgetting_max),
        ..Tuning::default()
    };
    let Ok(mut c) = Controller::with_tuning(cfg, tuning) else {
        panic!("the fixed configuration is valid");
    };
    // the loop: a first-order plant, unless the fuzzer overrides y
    let (mut y, mut u) = (0.0, cfg.u_init);
    let mut k = 0usize;
    while !b.is_empty() && k < 400 {
        k += 1;
        let op = b.u8();
        let y_in = if op & 1 == 0 { y } else { b.f64() };
        let setpoint = if op & 2 == 0 {
            cfg.u_min + 0.6 * (cfg.u_max - cfg.u_min)
        } else {
            b.f64()
        };
        let quality = match (op >> 2) & 3 {
            0 | 3 => Quality::Good,
            1 => Quality::Uncertain,
            _ => Quality::Bad,
        };
        let mode = match (op >> 4) & 3 {
            0 | 3 => Mode::Auto,
            1 => Mode::Manual,
            _ => Mode::Track,
        };
        let u_applied = if op & 64 == 0 { f64::NAN } else { b.f64() };
        let input = StepInput {
            setpoint,
            y: y_in,
            quality,
            mode,
            u_applied,
        };
        match c.step_ex(&input) {
            Ok(out) => {
                check_output(&cfg, &out);
                u = out.u;
            }
            Err(e) => check_output(&cfg, &e.held),
        }
        if op & 128 != 0 && b.u8() < 8 {
            let mut buf = vec![0u8; c.save_len()];
            let len = c.save_into(&mut buf).expect("save_len bytes suffice");
            c = Controller::load(&buf[..len]).expect("a saved state loads");
        }
        let u_plant = if u_applied.is_finite() && mode != Mode::Auto {
            u_applied.clamp(cfg.u_min, cfg.u_max)
        } else {
            u
        };
        y = 0.9 * y + 0.1 * u_plant;
    }
    let d = c.diagnostics();
    assert!(
        d.u >= cfg.u_min && d.u <= cfg.u_max,
        "diagnostics u {}",
        d.u
    );
});
