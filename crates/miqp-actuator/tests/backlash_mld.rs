//! Driving the backlash MLD constraints with a fixed command sequence gives
//! exactly the output sequence of the backlash simulator.

use miqp_actuator::{
    Actuator, Backlash, BacklashMld, MiqpSettings, MiqpSolver, MiqpStatus, QpProblem,
};
use proptest::prelude::*;

const W: f64 = 0.04;

/// Solves the MLD system with `u_c` fixed; returns the outputs `u_a`.
fn mld_outputs(u_c: &[f64], u_c_prev: f64, u_a_prev: f64, du_max: f64) -> Option<Vec<f64>> {
    let hc = u_c.len();
    let mld = BacklashMld::new(hc, 0.0, 1.0, W, du_max).unwrap();
    let (n, m) = (mld.n(), mld.m());
    let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
    mld.rows_to(u_c_prev, u_a_prev, &mut a, &mut b).unwrap();
    let (mut lb, mut ub) = (vec![0.0; n], vec![0.0; n]);
    mld.bounds_to(&mut lb, &mut ub).unwrap();
    for (i, &u) in u_c.iter().enumerate() {
        lb[mld.command(i)] = u;
        ub[mld.command(i)] = u;
    }
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        h[i + i * n] = 1.0;
    }
    let f = vec![0.0; n];
    let mut bins = vec![0; 2 * hc];
    mld.binaries_to(&mut bins);
    let p = QpProblem::new(&h, &f)
        .with_inequalities(&a, &b)
        .with_bounds(&lb, &ub);
    let mut s = MiqpSolver::new(n, m, MiqpSettings::default()).unwrap();
    match s.solve(&p, &bins, None).unwrap() {
        MiqpStatus::Optimal => {
            let x = s.solution().unwrap();
            Some((0..hc).map(|i| x[mld.output(i)]).collect())
        }
        MiqpStatus::Infeasible => None,
        other => panic!("unexpected {other:?}"),
    }
}

fn simulate(u_c: &[f64], u_a_prev: f64) -> Vec<f64> {
    let mut sim = Backlash::new(0.0, 1.0, W).unwrap();
    sim.reset(u_a_prev);
    u_c.iter().map(|&u| sim.step(u)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(200), failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mld_reproduces_simulator(
        u_a_prev in 0.0f64..1.0,
        start in -0.05f64..0.05,
        steps in proptest::collection::vec(-0.03f64..0.03, 1..=6),
    ) {
        let du_max = 0.03;
        let u_c_prev = (u_a_prev + start).clamp(0.0, 1.0);
        let mut u = u_c_prev;
        let u_c: Vec<f64> = steps.iter().map(|d| { u = (u + d).clamp(0.0, 1.0); u }).collect();
        let got = mld_outputs(&u_c, u_c_prev, u_a_prev, du_max).expect("feasible");
        let want = simulate(&u_c, u_a_prev);
        for (g, w) in got.iter().zip(&want) {
            prop_assert!((g - w).abs() <= 1e-12, "MLD {} vs simulator {}", g, w);
        }
    }
}

#[test]
fn ties_at_the_edges_of_the_dead_band() {
    // commands exactly at u_a ± w/2: up/neither (down/neither) meet there
    let u_a_prev = 0.5;
    let u_c = [0.52, 0.52, 0.48, 0.46, 0.46, 0.48];
    let got = mld_outputs(&u_c, 0.5, u_a_prev, f64::INFINITY).unwrap();
    let want = simulate(&u_c, u_a_prev);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-12, "{got:?} vs {want:?}");
    }
}

#[test]
fn commands_beyond_the_rate_limit_are_infeasible() {
    assert!(mld_outputs(&[0.5, 0.7], 0.5, 0.5, 0.1).is_none());
}
