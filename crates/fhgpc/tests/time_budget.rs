//! `Tuning::time_budget_us`: with a budget far below one sample's work
//! (1 µs) the optimisers stop at it, the statuses are the contract's (the
//! MIQP's best plan as `TimeLimit` at level 0; the QP's missing move as the
//! fallback ladder, `Numerical` with `FALLBACK`), every output still meets
//! the hard limits, and nothing allocates. No assertion on durations: the
//! test machine is shared.

use fhgpc::{flags, Config, Controller, StepOutput, StepStatus, Tuning};

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

/// Runs `cfg` with a 1 µs budget for 3000 samples on a first-order plant
/// with a square-law input; returns (TimeLimit samples, fallback samples).
fn run_with_tiny_budget(cfg: Config) -> (usize, usize) {
    let tuning = Tuning {
        time_budget_us: 1,
        ..Tuning::default()
    };
    let mut c = Controller::with_tuning(cfg, tuning).unwrap();
    let (mut x, a) = (0.0f64, (-1.0f64 / 20.0).exp());
    let mut line = [0.0f64; 4];
    let (mut timed_out, mut fell_back) = (0, 0);
    let mut u_prev = cfg.u_init;
    let mut outputs = vec![None::<StepOutput>; 3000];
    let n = allocations_in(|| {
        for (k, slot) in outputs.iter_mut().enumerate() {
            let r = if (k / 200) % 2 == 0 { 0.2 } else { 0.7 };
            let out = c.step(r, x).unwrap();
            *slot = Some(out);
            line.rotate_right(1);
            line[0] = out.u;
            x = a * x + (1.0 - a) * (line[3] * line[3] + 0.5 * line[3]);
        }
    });
    assert_eq!(n, 0, "{n} allocations with a budget, {cfg:?}");
    for (k, out) in outputs.iter().flatten().enumerate() {
        assert!(
            (cfg.u_min..=cfg.u_max).contains(&out.u),
            "sample {k}: u {} outside the limits, {cfg:?}",
            out.u
        );
        assert!(
            (out.u - u_prev).abs() <= cfg.du_max * (1.0 + 1e-9),
            "sample {k}: |Δu| {} > du_max, {cfg:?}",
            (out.u - u_prev).abs()
        );
        u_prev = out.u;
        let fallback = out.flags & flags::FALLBACK != 0;
        match out.status {
            StepStatus::TimeLimit => {
                assert!(!fallback && out.fallback_level == 0, "sample {k}: {out:?}");
                timed_out += 1;
            }
            StepStatus::Numerical => {
                assert!(fallback && out.fallback_level >= 1, "sample {k}: {out:?}");
                fell_back += 1;
            }
            StepStatus::Ok => assert!(!fallback, "sample {k}: {out:?}"),
            other => panic!("sample {k}: status {other:?}, {cfg:?}"),
        }
    }
    (timed_out, fell_back)
}

#[test]
fn a_tiny_budget_stops_the_optimisers_within_the_hard_limits() {
    let base = Config {
        nd: 3,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    // the QP alone: whatever stops, the limits hold
    run_with_tiny_budget(base);
    run_with_tiny_budget(Config { nd_max: 8, ..base });
    // 4 moves: the mode search; 6 moves: branch-and-bound. Both start
    // after the deadline, so every plan the MIQP gives is unproven.
    for du_max in [0.02, 0.01] {
        let cfg = Config {
            backlash: 0.04,
            du_max,
            ..base
        };
        let (timed_out, _) = run_with_tiny_budget(cfg);
        assert!(timed_out > 0, "no TimeLimit sample with {cfg:?}");
    }
}

#[test]
fn the_budget_is_kept_by_save_and_load() {
    let tuning = Tuning {
        time_budget_us: 250,
        ..Tuning::default()
    };
    let c = Controller::with_tuning(Config::default(), tuning).unwrap();
    let mut buf = vec![0u8; c.save_len()];
    c.save_into(&mut buf).unwrap();
    let loaded = Controller::load(&buf).unwrap();
    assert_eq!(loaded.tuning().time_budget_us, 250);
}
