//! Branch-and-bound against exhaustive enumeration of the binaries on random
//! small MIQPs (up to 12 binaries), and feasibility of the point returned
//! under a node limit.

// Index loops mirror the subscripts of the constraint rows.
#![allow(clippy::needless_range_loop)]

use miqp_actuator::{
    ClarabelQp, ClarabelSettings, MiqpSettings, MiqpSolver, MiqpStatus, QpBackend, QpProblem,
    QpSettings, QpSolver, QpStatus, WarmStart,
};
use proptest::prelude::*;

mod support;
use support::{random_spd, Rng};

struct Miqp {
    n: usize,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    binaries: Vec<usize>,
}

impl Miqp {
    fn problem(&self) -> QpProblem<'_> {
        QpProblem::new(&self.h, &self.f)
            .with_inequalities(&self.a, &self.b)
            .with_bounds(&self.lb, &self.ub)
    }
}

/// `nb` binaries (scattered among `nb + nc` variables), `m` random rows that
/// a random binary point satisfies unless `infeasible`.
fn random_miqp(seed: u64, nb: usize, nc: usize, m: usize, infeasible: bool) -> Miqp {
    let mut r = Rng(seed ^ 0x2545f4914f6cdd1d);
    let n = nb + nc;
    let h = random_spd(&mut r, n, n + 1, 0.05);
    let f: Vec<f64> = (0..n).map(|_| 2.0 * r.normal()).collect();
    // binaries at a random subset of the positions
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (r.uniform() * (i + 1) as f64) as usize;
        idx.swap(i, j.min(i));
    }
    let mut binaries: Vec<usize> = idx[..nb].to_vec();
    binaries.sort_unstable();
    let mut x0: Vec<f64> = (0..n).map(|_| r.normal()).collect();
    for &i in &binaries {
        x0[i] = if r.uniform() < 0.5 { 0.0 } else { 1.0 };
    }
    let mut a: Vec<f64> = (0..m * n).map(|_| r.normal()).collect();
    let mut b: Vec<f64> = (0..m)
        .map(|i| (0..n).map(|j| a[i + j * m] * x0[j]).sum::<f64>() + 0.3 * r.uniform())
        .collect();
    if infeasible && m >= 2 {
        // row 1 := −row 0 with a right-hand side leaving no room
        for j in 0..n {
            a[1 + j * m] = -a[j * m];
        }
        b[1] = -b[0] - 0.5;
    }
    let lb: Vec<f64> = (0..n).map(|_| -3.0).collect();
    let ub: Vec<f64> = (0..n).map(|_| 3.0).collect();
    Miqp {
        n,
        h,
        f,
        a,
        b,
        lb,
        ub,
        binaries,
    }
}

/// Best objective over all 2^nb fixings (`Some(None)`: all infeasible), each
/// QP by `backend`; `None` if some QP was inconclusive.
fn enumerate(d: &Miqp, backend: &mut dyn QpBackend) -> Option<Option<f64>> {
    let nb = d.binaries.len();
    let mut best: Option<f64> = None;
    for mask in 0u32..(1 << nb) {
        let (mut lb, mut ub) = (d.lb.clone(), d.ub.clone());
        for (t, &i) in d.binaries.iter().enumerate() {
            let v = (mask >> t & 1) as f64;
            lb[i] = v;
            ub[i] = v;
        }
        let p = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&d.a, &d.b)
            .with_bounds(&lb, &ub);
        match backend.solve(&p, WarmStart::Cold).unwrap() {
            QpStatus::Optimal => {
                let o = backend.objective().unwrap();
                best = Some(best.map_or(o, |b: f64| b.min(o)));
            }
            QpStatus::PrimalInfeasible => {}
            _ => return None,
        }
    }
    Some(best)
}

fn assert_feasible(d: &Miqp, x: &[f64]) -> Result<(), TestCaseError> {
    for &i in &d.binaries {
        prop_assert!(x[i] == 0.0 || x[i] == 1.0, "binary x[{}] = {}", i, x[i]);
    }
    let v = d.problem().max_violation(x);
    prop_assert!(v <= 1e-8, "violation {}", v);
    Ok(())
}

fn check(seed: u64, nb: usize, nc: usize, m: usize, infeasible: bool) -> Result<(), TestCaseError> {
    let d = random_miqp(seed, nb, nc, m, infeasible);
    let mut qp = QpSolver::new(d.n, m, QpSettings::default()).unwrap();
    let reference = enumerate(&d, &mut qp).expect("every fixed QP concludes");
    if nb <= 4 {
        // the enumeration itself against Clarabel, where Clarabel concludes
        // (it can stall on the thin feasible sets left by fixed binaries)
        let mut cla = ClarabelQp::new(ClarabelSettings::default());
        match (reference, enumerate(&d, &mut cla)) {
            (Some(a), Some(Some(b))) => prop_assert!((a - b).abs() <= 1e-8 * b.abs().max(1.0)),
            (a, Some(b)) => prop_assert_eq!(a.is_some(), b.is_some()),
            (_, None) => {}
        }
    }
    let mut bnb = MiqpSolver::new(d.n, m, MiqpSettings::default()).unwrap();
    let st = bnb.solve(&d.problem(), &d.binaries, None).unwrap();
    match reference {
        None => prop_assert_eq!(st, MiqpStatus::Infeasible),
        Some(best) => {
            prop_assert_eq!(st, MiqpStatus::Optimal);
            let o = bnb.objective().unwrap();
            prop_assert!(
                (o - best).abs() <= 1e-9 * best.abs().max(1.0),
                "B&B {} vs enumeration {}",
                o,
                best
            );
            let x = bnb.solution().unwrap().to_vec();
            assert_feasible(&d, &x)?;
            prop_assert!((d.problem().objective(&x) - o).abs() <= 1e-9 * o.abs().max(1.0));
            prop_assert!(bnb.nodes() <= MiqpSettings::default().max_nodes);
            // Room for 40 variables makes the store of the open nodes' factors
            // (1001 nodes × 861 numbers) exceed its 2^18 limit: this solver
            // refactors every node it returns to from the node's active set.
            let mut refactoring = MiqpSolver::new(40, m, MiqpSettings::default()).unwrap();
            let st_r = refactoring.solve(&d.problem(), &d.binaries, None).unwrap();
            prop_assert_eq!(st_r, MiqpStatus::Optimal);
            let o_r = refactoring.objective().unwrap();
            prop_assert!((o_r - best).abs() <= 1e-9 * best.abs().max(1.0));
            // the optimum as incumbent: still optimal, same value
            let st2 = bnb.solve(&d.problem(), &d.binaries, Some(&x)).unwrap();
            prop_assert_eq!(st2, MiqpStatus::Optimal);
            prop_assert!((bnb.objective().unwrap() - o).abs() <= 1e-9 * o.abs().max(1.0));
        }
    }
    // node-limited: whatever comes back is feasible and no better than the optimum
    let limited = MiqpSettings {
        max_nodes: 3,
        ..MiqpSettings::default()
    };
    let mut small = MiqpSolver::new(d.n, m, limited).unwrap();
    let st = small.solve(&d.problem(), &d.binaries, None).unwrap();
    match st {
        MiqpStatus::Optimal | MiqpStatus::Feasible => {
            let x = small.solution().unwrap().to_vec();
            assert_feasible(&d, &x)?;
            let best = reference.expect("a feasible point exists");
            prop_assert!(small.objective().unwrap() >= best - 1e-9 * best.abs().max(1.0));
        }
        MiqpStatus::Infeasible => prop_assert!(reference.is_none()),
        MiqpStatus::LimitNoSolution => prop_assert!(small.solution().is_none()),
        other => prop_assert!(false, "unexpected status {other:?}"),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(60), failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn branch_and_bound_equals_enumeration(
        seed in any::<u64>(), nb in 1usize..=12, nc in 0usize..=4, m in 0usize..=10,
        infeasible in proptest::bool::weighted(0.15)
    ) {
        check(seed, nb, nc, m, infeasible)?;
    }
}

#[test]
fn twelve_binaries_explicitly() {
    for seed in 0..4 {
        check(seed, 12, 3, 8, false).unwrap();
    }
}

#[test]
fn bad_input_is_an_error() {
    use miqp_actuator::MiqpError;
    let d = random_miqp(1, 3, 1, 2, false);
    let mut s = MiqpSolver::new(d.n, 2, MiqpSettings::default()).unwrap();
    assert_eq!(
        s.solve(&d.problem(), &[0, 0], None).unwrap_err(),
        MiqpError::DuplicateBinary { index: 0 }
    );
    assert_eq!(
        s.solve(&d.problem(), &[0], Some(&[0.0])).unwrap_err(),
        MiqpError::Incumbent
    );
    let fnan = vec![f64::NAN; d.n];
    let p = QpProblem {
        f: &fnan,
        ..d.problem()
    };
    assert!(matches!(
        s.solve(&p, &[0], None).unwrap_err(),
        MiqpError::Qp(miqp_actuator::QpError::NonFinite { what: "f" })
    ));
    assert!(matches!(
        MiqpSolver::new(
            2,
            0,
            MiqpSettings {
                max_nodes: 0,
                ..MiqpSettings::default()
            }
        ),
        Err(MiqpError::InvalidSettings { what: "max_nodes" })
    ));
    let many: Vec<usize> = (0..65).collect();
    assert!(matches!(
        s.solve(&d.problem(), &many, None).unwrap_err(),
        MiqpError::TooManyBinaries { got: 65 }
    ));
}

/// A fresh-seed finding (PROPTEST_RNG_SEED=5505426820684135998, multiplier
/// 10): five fixings of this case ended in IterationLimit after 23-27
/// iterations, all three refactor restarts spent on a row 4.0e-6 from the
/// span of the 13 working rows (dependent by `singular_tol` on ‖r‖², not by
/// the certificate's ‖r‖ <= `null_tol`·‖p‖₁). Clarabel proves each of them
/// infeasible; so must the dual method, and the whole case must then pass.
#[test]
fn nearly_dependent_row_case_18161112328527609253() {
    let d = random_miqp(18161112328527609253, 11, 3, 6, false);
    let mut qp = QpSolver::new(d.n, 6, QpSettings::default()).unwrap();
    let mut cla = ClarabelQp::new(ClarabelSettings::default());
    for mask in [0x23fu32, 0x26f, 0x34f, 0x55b, 0x75b] {
        let (mut lb, mut ub) = (d.lb.clone(), d.ub.clone());
        for (t, &i) in d.binaries.iter().enumerate() {
            let v = (mask >> t & 1) as f64;
            lb[i] = v;
            ub[i] = v;
        }
        let p = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&d.a, &d.b)
            .with_bounds(&lb, &ub);
        assert_eq!(
            cla.solve(&p, WarmStart::Cold).unwrap(),
            QpStatus::PrimalInfeasible
        );
        assert_eq!(
            qp.solve(&p, WarmStart::Cold).unwrap(),
            QpStatus::PrimalInfeasible,
            "mask {mask:#x}"
        );
    }
    check(18161112328527609253, 11, 3, 6, false).unwrap();
}
