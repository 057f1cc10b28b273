//! Problems the fuzz targets (fuzz/, issue 17) found, kept as tests: the
//! status is always defined, and a solution comes only with an optimal
//! status, finite and feasible.

use miqp_actuator::{
    MiqpSettings, MiqpSolver, QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart,
};

/// `x` finite and within the box `[-1, 1]` (the only effective rows here:
/// the general rows are zero with `b = 0`).
fn in_box(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
}

/// `min ½ h x² + f x` over `-1 <= x <= 1` with `m` zero rows `0 x <= 0`.
fn solve_qp(h: f64, f: f64, m: usize) -> (QpStatus, Option<Vec<f64>>) {
    let (hh, ff) = ([h], [f]);
    let (a, b) = (vec![0.0; m], vec![0.0; m]);
    let (lb, ub) = ([-1.0], [1.0]);
    let p = QpProblem::new(&hh, &ff)
        .with_inequalities(&a, &b)
        .with_bounds(&lb, &ub);
    let mut s = QpSolver::new(1, m, QpSettings::default()).unwrap();
    let st = s.solve(&p, WarmStart::Cold).unwrap();
    (st, s.solution().map(<[f64]>::to_vec))
}

// Found by fuzz/qp: H = 5.5e-320 (subnormal, positive) passes the relative
// convexity test, its inverse overflows, and the solver returns Optimal with
// x = NaN. A defect of the dense QP (dual_active_set.rs, being reworked in
// parallel): a pivot whose reciprocal overflows must not count as positive.
#[test]
#[ignore = "fuzz finding of issue 17, open: Optimal with x = NaN for a subnormal H"]
fn a_subnormal_hessian_gives_no_nan_solution() {
    let (st, x) = solve_qp(5.4836e-320, 0.0, 4);
    if st == QpStatus::Optimal {
        let x = x.unwrap();
        assert!(in_box(&x), "Optimal with x = {x:?}");
    }
}

// Found by fuzz/miqp (and the same through the dense QP): H = 1.9e-197,
// f = 0.72: the unconstrained minimiser is 1e196 away, the bound rows are
// absorbed in the least-distance problem's right-hand side (d = 1.6e98 +
// 4e-99), and the solver returns Optimal with x = 4e180, outside [-1, 1].
// The answer is x = -1. Open, as above.
#[test]
#[ignore = "fuzz finding of issue 17, open: Optimal outside the bounds for a tiny H"]
fn a_tiny_hessian_keeps_the_bounds() {
    let (st, x) = solve_qp(1.9305918291899566e-197, 0.71875, 5);
    if st == QpStatus::Optimal {
        let x = x.unwrap();
        assert!(in_box(&x), "Optimal with x = {x:?}");
    }
    let (h, f) = ([1.9305918291899566e-197], [0.71875]);
    let (a, b) = ([0.0; 5], [0.0; 5]);
    let (lb, ub) = ([-1.0], [1.0]);
    let p = QpProblem::new(&h, &f)
        .with_inequalities(&a, &b)
        .with_bounds(&lb, &ub);
    let mut s = MiqpSolver::new(1, 5, MiqpSettings::default()).unwrap();
    let st = s.solve(&p, &[], None).unwrap();
    if let Some(x) = s.solution() {
        assert!(st.has_solution());
        assert!(in_box(x), "{st:?} with x = {x:?}");
    }
}
