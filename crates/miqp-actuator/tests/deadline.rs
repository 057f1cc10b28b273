//! Deadlines (`set_deadline`) on the dense QP, the branch-and-bound and the
//! mode search: one already passed stops each at its first clock read with
//! the documented status; the MIQP still returns its feasible incumbent.
//! No durations are asserted (the test machine is shared).

use miqp_actuator::{
    BacklashModes, MiqpSettings, MiqpSolver, MiqpStatus, Mode, ModeProblem, ModeStatus, QpBackend,
    QpProblem, QpSettings, QpSolver, QpStatus, WarmStart,
};
use std::time::Instant;

/// `min ½‖x − 1‖²` s.t. `x <= 0`: one iteration per bound that binds.
fn ten_bounds() -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = 10;
    let mut h = vec![0.0; n * n];
    (0..n).for_each(|i| h[i * n + i] = 1.0);
    (h, vec![-1.0; n], vec![-10.0; n], vec![0.0; n])
}

#[test]
fn a_passed_deadline_stops_the_qp_as_time_limit() {
    let (h, f, lb, ub) = ten_bounds();
    let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
    let mut s = QpSolver::new(10, 0, QpSettings::default()).unwrap();
    assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
    assert!(s.iterations() > 4);
    s.set_deadline(Some(Instant::now()));
    assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::TimeLimit);
    // the clock is read every 4 iterations
    assert_eq!(s.iterations(), 4);
    assert!(s.solution().is_none());
    s.set_deadline(None);
    assert_eq!(s.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
}

#[test]
fn a_passed_deadline_stops_branch_and_bound_at_its_incumbent() {
    // min ½‖x − 0.6‖² over binary x: the optimum is all ones, the root
    // relaxation is fractional, the incumbent all zeros.
    let n = 8;
    let mut h = vec![0.0; n * n];
    (0..n).for_each(|i| h[i * n + i] = 1.0);
    let f = vec![-0.6; n];
    let (lb, ub) = (vec![0.0; n], vec![1.0; n]);
    let p = QpProblem::new(&h, &f).with_bounds(&lb, &ub);
    let binaries: Vec<usize> = (0..n).collect();
    let zeros = vec![0.0; n];
    let mut s = MiqpSolver::new(n, 0, MiqpSettings::default()).unwrap();
    assert_eq!(
        s.solve(&p, &binaries, Some(&zeros)).unwrap(),
        MiqpStatus::Optimal
    );
    let optimum = s.objective().unwrap();
    assert!((optimum - n as f64 * (0.5 - 0.6)).abs() < 1e-9);
    s.set_deadline(Some(Instant::now()));
    assert_eq!(
        s.solve(&p, &binaries, Some(&zeros)).unwrap(),
        MiqpStatus::Feasible
    );
    let x = s.solution().unwrap();
    assert!(x.iter().all(|&v| v == 0.0 || v == 1.0), "{x:?}");
    assert!(s.objective().unwrap() >= optimum - 1e-12);
}

#[test]
fn a_passed_deadline_stops_the_mode_search_after_its_incumbent() {
    // 4 moves, a cost pulling the output up from 0.5: the optimum moves up
    // at once; the incumbent stays put (feasible, worse).
    let (u_min, u_max, w, du_max) = (0.0, 1.0, 0.04, 0.02);
    let mut modes = BacklashModes::new(4, u_min, u_max, w, du_max).unwrap();
    let n = modes.n();
    let mut h = vec![0.0; n * n];
    (0..n).for_each(|i| h[i * n + i] = 1e-6);
    for i in 4..8 {
        h[i * n + i] = 1.0;
    }
    let mut f = vec![0.0; n];
    f[4..8].iter_mut().for_each(|v| *v = -0.9);
    let p = ModeProblem::new(&h, &f, 0.52, 0.5);
    let stay = [Mode::Stay; 4];
    assert_eq!(modes.solve(&p, Some(&stay)).unwrap(), ModeStatus::Optimal);
    let best = modes.objective().unwrap();
    modes.set_deadline(Some(Instant::now()));
    assert_eq!(modes.solve(&p, Some(&stay)).unwrap(), ModeStatus::TimeLimit);
    let x = modes.x().unwrap();
    // the plan respects the command's limits and rate
    let mut prev = 0.52;
    for &u in &x[..4] {
        assert!((u_min..=u_max).contains(&u) && (u - prev).abs() <= du_max * (1.0 + 1e-9));
        prev = u;
    }
    assert!(modes.objective().unwrap() >= best - 1e-12);
}
