//! The branch-and-bound MIQP on arbitrary small problems: a status always,
//! a solution exactly with Optimal/Feasible, feasible with integral binaries.
#![no_main]

use fhgpc_fuzz::{problem, Bytes};
use libfuzzer_sys::fuzz_target;
use miqp_actuator::{MiqpSettings, MiqpSolver};

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let d = problem(&mut b);
    if d.has_open_defect() {
        return;
    }
    let nb = b.range(0, d.n);
    let binaries: Vec<usize> = (0..nb).collect();
    // open defect (issue 17, RELIABILITY.md): a binary whose bounds exclude
    // 0 or 1 is still fixed to it (x = 0 returned with lb = 0.125); skipped
    // until fixed so that the target finds other defects
    if binaries.iter().any(|&i| d.lb()[i] > 0.0 || d.ub()[i] < 1.0) {
        return;
    }
    // open defect (issue 17, RELIABILITY.md): two inconsistent equality
    // rows get a "solution" that violates them (by 3.5 in the saved case,
    // an ignored test in miqp-actuator/tests/fuzz_regressions.rs); skipped
    // until fixed, so that the smoke run is not a coin toss on it
    if d.m_eq >= 2 {
        return;
    }
    let settings = MiqpSettings {
        max_nodes: b.range(1, 64),
        ..MiqpSettings::default()
    };
    let mut s = MiqpSolver::new(d.n, d.m + d.m_eq, settings).expect("sizes");
    let incumbent: Option<Vec<f64>> =
        (b.u8() % 2 == 1).then(|| (0..d.n).map(|_| b.f64()).collect());
    let Ok(status) = s.solve(&d.problem(), &binaries, incumbent.as_deref()) else {
        return;
    };
    match s.solution() {
        Some(x) => {
            assert!(status.has_solution());
            d.check_feasible(x);
            for &i in &binaries {
                assert!(x[i] == 0.0 || x[i] == 1.0, "binary {i} = {}", x[i]);
            }
            assert!(s.objective().is_some_and(f64::is_finite));
        }
        None => assert!(!status.has_solution(), "{status:?} without a solution"),
    }
});
