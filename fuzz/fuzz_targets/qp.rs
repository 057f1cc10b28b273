//! The dense QP on arbitrary small problems: a typed error for invalid data,
//! otherwise a status, and a solution exactly when it is Optimal, feasible
//! to the data's scale.
#![no_main]

use fhgpc_fuzz::{problem, Bytes};
use libfuzzer_sys::fuzz_target;
use miqp_actuator::{QpBackend, QpSettings, QpSolver, QpStatus, WarmStart};

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let d = problem(&mut b);
    let mut s = QpSolver::new(d.n, d.m + d.m_eq, QpSettings::default()).expect("sizes");
    let p = d.problem();
    for warm in [WarmStart::Cold, WarmStart::Previous] {
        let Ok(status) = s.solve(&p, warm) else {
            return;
        };
        match status {
            QpStatus::Optimal => {
                let x = s.solution().expect("a solution after Optimal");
                d.check_feasible(x);
                assert!(s.objective().is_some_and(f64::is_finite));
            }
            _ => assert!(s.solution().is_none() && s.objective().is_none()),
        }
    }
});
