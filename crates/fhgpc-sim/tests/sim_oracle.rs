//! The ORACLE against an independent implementation of the same controller
//! (issue 8's figures), and its hard limits.

use fhgpc_sim::{chapter5, run, Metrics, Oracle, DV_TOLERANCE};

/// iae_late of the independent ORACLE (issue 8), and ours must be within 1 %.
/// system_c_noise depends on the noise sequence ("about 151"): 3 % there.
const INDEPENDENT: [(&str, f64, f64); 6] = [
    ("system_a", 335.0, 0.01),
    ("system_b", 115.2, 0.01),
    ("system_c", 142.8, 0.01),
    ("varying", 251.3, 0.01),
    ("system_a_backlash", 449.1, 0.01),
    ("system_c_noise", 151.0, 0.03),
];

#[test]
fn oracle_agrees_with_the_independent_implementation() {
    let set = chapter5().unwrap();
    let mut report = String::new();
    let mut failed = false;
    for (name, expected, tol) in INDEPENDENT {
        let s = set.get(name).unwrap();
        let mut oracle = Oracle::new(s).unwrap();
        let trace = run(s, &mut oracle).unwrap();
        let m = Metrics::of(&trace, s);
        let rel = m.iae_late / expected - 1.0;
        report += &format!(
            "{name}: iae_late {:.2} vs {expected} ({:+.3} %)\n",
            m.iae_late,
            100.0 * rel
        );
        failed |= rel.abs() > tol;
        assert_eq!(oracle.qp_failures(), 0, "{name}");
        assert_eq!(m.u_violation, 0.0, "{name}");
        assert_eq!(m.dv_violations, 0, "{name}");
        assert!(m.max_abs_dv <= s.control.dv_max + DV_TOLERANCE, "{name}");
        assert_eq!(
            m.d_error, 0.0,
            "{name}: the ORACLE's consequents are the truth"
        );
    }
    assert!(!failed, "{report}");
    println!("{report}");
}
