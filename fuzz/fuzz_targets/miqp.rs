//! The branch-and-bound MIQP on arbitrary small problems: a status always,
//! a solution exactly with Optimal/Feasible, feasible with integral binaries.
#![no_main]

use fhgpc_fuzz::{problem, Bytes};
use libfuzzer_sys::fuzz_target;
use miqp_actuator::{MiqpSettings, MiqpSolver};

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let d = problem(&mut b);
    let nb = b.range(0, d.n);
    let binaries: Vec<usize> = (0..nb).collect();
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
