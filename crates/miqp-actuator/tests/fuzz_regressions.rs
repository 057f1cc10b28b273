//! Problems the fuzz targets (fuzz/, issue 17) and the dense QP's own
//! a-posteriori check found, kept as tests: data
//! outside the domain of `DATA_MAX` is a typed error, and a solution comes
//! only with an optimal status, finite and feasible; Clarabel (the
//! dev-dependency's feature) is the independent reference where it solves.

use miqp_actuator::{
    ClarabelQp, ClarabelSettings, MiqpSettings, MiqpSolver, MiqpStatus, QpBackend, QpError,
    QpProblem, QpSettings, QpSolver, QpStatus, WarmStart,
};

/// `min ½ h x² + f x` over `-1 <= x <= 1` with `m` zero rows `0 x <= 0`.
fn box_problem<'a>(h: &'a [f64; 1], f: &'a [f64; 1], zeros: &'a [f64]) -> QpProblem<'a> {
    const LB: [f64; 1] = [-1.0];
    const UB: [f64; 1] = [1.0];
    QpProblem::new(h, f)
        .with_inequalities(zeros, zeros)
        .with_bounds(&LB, &UB)
}

/// Clarabel's status and point on `p`.
fn clarabel(p: &QpProblem<'_>) -> (QpStatus, Option<Vec<f64>>) {
    let mut c = ClarabelQp::new(ClarabelSettings::default());
    let st = c.solve(p, WarmStart::Cold).unwrap();
    (st, c.solution().map(<[f64]>::to_vec))
}

/// The dense QP's status and point on `p` (cold, then warm from it: both
/// must agree).
fn dense(p: &QpProblem<'_>) -> Result<(QpStatus, Option<Vec<f64>>), QpError> {
    let mut s = QpSolver::new(p.n(), p.m() + p.m_eq(), QpSettings::default()).unwrap();
    let st = s.solve(p, WarmStart::Cold)?;
    let x = s.solution().map(<[f64]>::to_vec);
    assert_eq!(s.solve(p, WarmStart::Previous)?, st);
    assert_eq!(s.solution().map(<[f64]>::to_vec), x);
    Ok((st, x))
}

fn miqp(p: &QpProblem<'_>, binaries: &[usize]) -> Result<(MiqpStatus, Option<Vec<f64>>), QpError> {
    miqp_nodes(p, binaries, MiqpSettings::default().max_nodes)
}

/// The MIQP's status and point on `p` with a node limit.
fn miqp_nodes(
    p: &QpProblem<'_>,
    binaries: &[usize],
    max_nodes: usize,
) -> Result<(MiqpStatus, Option<Vec<f64>>), QpError> {
    let settings = MiqpSettings {
        max_nodes,
        ..MiqpSettings::default()
    };
    let mut s = MiqpSolver::new(p.n(), p.m() + p.m_eq(), settings).unwrap();
    match s.solve(p, binaries, None) {
        Ok(st) => Ok((st, s.solution().map(<[f64]>::to_vec))),
        Err(miqp_actuator::MiqpError::Qp(e)) => Err(e),
        Err(e) => panic!("{e}"),
    }
}

// Found by fuzz/qp: H = 5.5e-320 (subnormal, positive) passed the relative
// convexity test, its inverse overflowed, and the solver returned Optimal
// with x = NaN. Outside the data domain now: a typed error, before any work.
#[test]
fn a_subnormal_hessian_is_out_of_range() {
    let zeros = [0.0; 4];
    let (h, f) = ([5.4836e-320], [0.0]);
    let p = box_problem(&h, &f, &zeros);
    let e = QpError::OutOfRange { what: "h" };
    assert_eq!(dense(&p).unwrap_err(), e);
    assert_eq!(miqp(&p, &[]).unwrap_err(), e);
}

// Found by fuzz/miqp (and the same through the dense QP): H = 1.9e-197,
// f = 0.72: the bound rows were absorbed in the least-distance problem's
// right-hand side (d = 1.6e98 + 4e-99) and the solver returned Optimal
// with x = 4e180, outside [-1, 1]. Out of the domain now; inside it, at
// H = 1e-40 with f = 1e10 (the unconstrained minimiser 1e50 away), the same
// absorption happens, and the a-posteriori check with its refinement step
// gives the answer x = -1 (Clarabel: the same).
#[test]
fn a_tiny_hessian_keeps_the_bounds() {
    let zeros = [0.0; 5];
    let (h, f) = ([1.9305918291899566e-197], [0.71875]);
    let p = box_problem(&h, &f, &zeros);
    let e = QpError::OutOfRange { what: "h" };
    assert_eq!(dense(&p).unwrap_err(), e);
    assert_eq!(miqp(&p, &[]).unwrap_err(), e);

    let (h, f) = ([1e-40], [1e10]);
    let p = box_problem(&h, &f, &zeros);
    let (st, x) = dense(&p).unwrap();
    assert_eq!(st, QpStatus::Optimal);
    assert_eq!(x.unwrap(), [-1.0]);
    let (st, x) = miqp(&p, &[]).unwrap();
    assert_eq!(st, MiqpStatus::Optimal);
    assert_eq!(x.unwrap(), [-1.0]);
    let (cst, cx) = clarabel(&p);
    assert_eq!(cst, QpStatus::Optimal);
    assert!((cx.unwrap()[0] + 1.0).abs() < 1e-6);
}

// Entries so large that the squared norm of a row overflowed (a row of
// norm MAX was taken for a zero row and dropped): out of the domain.
#[test]
fn entries_beyond_the_domain_are_refused() {
    let (h, f) = ([1.0], [0.0]);
    let (a, b) = ([1e200], [1.0]);
    let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
    assert_eq!(dense(&p).unwrap_err(), QpError::OutOfRange { what: "a" });
    let f = [f64::MAX];
    let p = QpProblem::new(&h, &f);
    assert_eq!(dense(&p).unwrap_err(), QpError::OutOfRange { what: "f" });
    // a row whose every entry is below 1/DATA_MAX cannot be normalised
    let (f, a, b) = ([0.0], [1e-60], [-1.0]);
    let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
    assert_eq!(dense(&p).unwrap_err(), QpError::OutOfRange { what: "a" });
}

// Found by fuzz/qp (the input is in fuzz/corpus/qp, crash-af66a2…):
// x = -1/32 and -1e12 x = 0 with f = -1e12, a box [-1, 1]: the dependent
// second equality was judged on the least-distance right-hand sides (both
// ~1.5e12, their rounding larger than the inconsistency) and dropped as
// redundant; Optimal x = -1/32 violated it
// by 3.1e10. Infeasible (Clarabel: the same).
#[test]
fn inconsistent_equalities_with_a_large_linear_term_are_infeasible() {
    let (h, f) = ([0.4375], [-1e12]);
    let (a_eq, b_eq) = ([1.0, -1e12], [-0.03125, 0.0]);
    let (lb, ub) = ([-1.0], [1.0]);
    let p = QpProblem::new(&h, &f)
        .with_equalities(&a_eq, &b_eq)
        .with_bounds(&lb, &ub);
    assert_eq!(dense(&p).unwrap().0, QpStatus::PrimalInfeasible);
    assert_eq!(miqp(&p, &[]).unwrap().0, MiqpStatus::Infeasible);
    assert_eq!(clarabel(&p).0, QpStatus::PrimalInfeasible);
    // consistent and redundant (x = 1/2 twice, scaled): still solved
    let b_eq = [0.5, -5e11];
    let p = QpProblem::new(&h, &f)
        .with_equalities(&a_eq, &b_eq)
        .with_bounds(&lb, &ub);
    assert_eq!(dense(&p).unwrap(), (QpStatus::Optimal, Some(vec![0.5])));
}

// Found by the smoke run of fuzz/miqp: -x/32 = -1/32 and 3.5625 x = 0.09375
// (x = 1 and x = 0.026) answered with a solution violating them by 3.5.
#[test]
fn two_inconsistent_equalities_have_no_solution() {
    let (h, f) = ([1.0], [0.0]);
    let (a_eq, b_eq) = ([-0.03125, 3.5625], [-0.03125, 0.09375]);
    let p = QpProblem::new(&h, &f).with_equalities(&a_eq, &b_eq);
    assert_eq!(dense(&p).unwrap().0, QpStatus::PrimalInfeasible);
    assert_eq!(miqp(&p, &[]).unwrap().0, MiqpStatus::Infeasible);
    assert_eq!(miqp(&p, &[0]).unwrap().0, MiqpStatus::Infeasible);
    assert_eq!(clarabel(&p).0, QpStatus::PrimalInfeasible);
}

// Found by fuzz/miqp (in fuzz/corpus/miqp, crash-38ce2217…): f = [5e-324,
// -1e12], an ill-conditioned H and a zero equality row: a point violating a row by 0.88
// was returned as optimal. The rows force x0 <= 0 and x1 <= 0.0082 x0, so
// the minimiser of -1e12 x1 is x = 0 (by hand; Clarabel stops at its
// iteration limit on this scaling): both solvers give it to 1e-12 (the
// MIQP with the crash's node limit, 1).
#[test]
fn a_large_linear_term_keeps_the_rows() {
    let h = [0.001953125, -0.041015625, -0.041015625, 1.72265625];
    let f = [5e-324, -1e12];
    let a = [
        -2.28125, -0.03125, 2.625, 0.5625, 1.0625, 3.8125, 2.301e-320, 0.0,
    ];
    let b = [0.0; 4];
    let (a_eq, b_eq) = ([0.0, 0.0], [0.0]);
    let (lb, ub) = ([-1.0, -1.0], [1.0, 1.0]);
    let p = QpProblem::new(&h, &f)
        .with_inequalities(&a, &b)
        .with_equalities(&a_eq, &b_eq)
        .with_bounds(&lb, &ub);
    let (st, x) = dense(&p).unwrap();
    assert_eq!(st, QpStatus::Optimal);
    let (mst, mx) = miqp_nodes(&p, &[], 1).unwrap();
    assert_eq!(mst, MiqpStatus::Optimal);
    for x in [x.unwrap(), mx.unwrap()] {
        assert!(x.iter().all(|v| v.abs() < 1e-12), "{x:?}");
    }
}

// Found by fuzz/miqp: a binary whose lower bound is 0.125 was fixed to 0
// and x = 0 returned as optimal. It can only be 1; with an upper bound
// below 1 as well, nothing is left (infeasible).
#[test]
fn a_binary_takes_only_the_values_its_bounds_admit() {
    // min ½x² + x/2: the relaxation's optimum on [0.125, 1] is 0.125, the
    // nearest binary 0 is excluded
    let (h, f) = ([1.0], [0.5]);
    let (lb, ub) = ([0.125], [1.0]);
    let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
    assert_eq!(
        miqp(&p, &[0]).unwrap(),
        (MiqpStatus::Optimal, Some(vec![1.0]))
    );
    let ub = [0.875];
    let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
    assert_eq!(miqp(&p, &[0]).unwrap(), (MiqpStatus::Infeasible, None));
    // an incumbent at the excluded value is refused too
    let mut s = MiqpSolver::new(1, 0, MiqpSettings::default()).unwrap();
    let ub = [1.0];
    let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
    assert_eq!(
        s.solve(&p, &[0], Some(&[0.0])).unwrap(),
        MiqpStatus::Optimal
    );
    assert_eq!(s.solution().unwrap(), &[1.0]);
}

// Found by fuzz/miqp after the fixes above (fuzz/corpus/miqp,
// crash-ffbf12e4…): -1e12 x = 0.4375 with x binary.
// The relaxation with x fixed at 0 is met at x = -4.4e-13 (within the
// tolerance of the bound), and writing the binary exactly broke the
// equality by 0.44: x = 0 was returned as optimal. Neither 0 nor 1 meets
// it (by 0.44 and 1e12): infeasible.
#[test]
fn an_exactly_written_binary_keeps_a_steep_equality() {
    let (h, f) = ([1.0009765625], [0.34375]);
    let (a_eq, b_eq) = ([-1e12], [0.4375]);
    let (lb, ub) = ([-2.662745098039216], [2.662745098039216]);
    let p = QpProblem::new(&h, &f)
        .with_equalities(&a_eq, &b_eq)
        .with_bounds(&lb, &ub);
    assert_eq!(miqp(&p, &[0]).unwrap(), (MiqpStatus::Infeasible, None));
    // the continuous problem is solved: x = -0.4375e-12
    let (st, x) = dense(&p).unwrap();
    assert_eq!(st, QpStatus::Optimal);
    assert!((x.unwrap()[0] + 4.375e-13).abs() < 1e-24);
}

// Found by the a-posteriori check itself, on chapter 5's backlash MIQPs
// (rows with ‖R⁻ᵀa‖ ≈ 2500 met to 2.2e-6 where it asks 1.9e-6): the dual
// iteration judges rows in the least-distance metric, so a row is met only
// to primal_tol · ‖R⁻ᵀa‖ in its own units. Here ‖R⁻ᵀa‖ = 1e4 and the
// unconstrained minimiser 0.020005 passes x <= 0.02 in that metric (5e-10 <
// 1e-9); main returned it as Optimal, 5e-6 beyond the row. Such a row now
// enters the working set: x = 0.02 (by hand: the parabola's vertex lies
// beyond the bound; Clarabel's tolerances, relative to an objective of
// 1e-12, leave its x loose here).
#[test]
fn a_row_is_met_in_its_own_units() {
    let (h, f) = ([1e-8], [-1e-8 * 0.020005]);
    let (a, b) = ([1.0], [0.02]);
    let p = QpProblem::new(&h, &f).with_inequalities(&a, &b);
    let (st, x) = dense(&p).unwrap();
    assert_eq!(st, QpStatus::Optimal);
    let x = x.unwrap()[0];
    assert!((x - 0.02).abs() <= 1e-15, "x = {x}");
}
