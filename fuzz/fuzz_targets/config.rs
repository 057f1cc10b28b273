//! Config and Tuning from arbitrary doubles and integers: construction is a
//! typed error or a controller whose outputs stay within the limits.
#![no_main]

use fhgpc::{BacklashCompensation, Config, Controller, Tuning};
use fhgpc_fuzz::{run_clean, Bytes};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    // small integers mostly, now and then anything
    let int = |b: &mut Bytes, hi: usize| {
        if b.u8() < 16 {
            b.u32() as usize
        } else {
            b.range(0, hi)
        }
    };
    let cfg = Config {
        sample_time: b.f64(),
        n_sets: int(&mut b, 70),
        u_min: b.f64(),
        u_max: b.f64(),
        du_max: b.f64(),
        na: int(&mut b, 9),
        nb: int(&mut b, 9),
        nd: int(&mut b, 20),
        nd_max: int(&mut b, 24),
        forgetting: b.f64(),
        p0: b.f64(),
        hp: int(&mut b, 40),
        hc: int(&mut b, 6),
        lambda: b.f64(),
        dv_max: b.f64(),
        y_min: b.f64(),
        y_max: b.f64(),
        xi: b.f64(),
        ref_filter_pole: b.f64(),
        backlash: b.f64(),
        u_init: b.f64(),
    };
    let tuning = if b.u8() % 2 == 0 {
        Tuning::default()
    } else {
        Tuning {
            output_penalty: b.f64(),
            qp_max_iter: int(&mut b, 200),
            mip_max_nodes: int(&mut b, 100),
            prior_time_constant: b.f64(),
            covariance_max: b.f64(),
            forgetting_max: b.f64(),
            noise_std: b.f64(),
            excitation_threshold: b.f64(),
            accept_window: int(&mut b, 100),
            dither_amplitude: b.f64(),
            probe_amplitude: b.f64(),
            oscillation_monitor: b.u8() & 1 == 1,
            actuator_move_penalty: b.u8() & 1 == 1,
            backlash_compensation: BacklashCompensation::from_code(u32::from(b.u8() % 3))
                .unwrap_or(BacklashCompensation::Plan),
            // small budgets reach the deadline paths of the QP and the MIQP
            time_budget_us: u32::from(b.u8()),
        }
    };
    if let Ok(mut c) = Controller::with_tuning(cfg, tuning) {
        run_clean(&mut c, 40);
    }
});
