//! After construction, neither a QP solve (cold, warm, infeasible, cached or
//! refactored H) nor a MIQP solve allocates: counted by a global allocator.

use miqp_actuator::{
    BacklashMld, MiqpSettings, MiqpSolver, MiqpStatus, QpBackend, QpProblem, QpSettings, QpSolver,
    QpStatus, WarmStart,
};

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn solves_do_not_allocate() {
    // the counter sees allocations (so a zero below means something)
    assert!(
        allocations_in(|| {
            std::hint::black_box(vec![1u8; 10]);
        }) >= 1
    );
    // a GPC-like QP: box bounds and cumulative amplitude rows
    let n = 5;
    let m = 2 * n;
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            h[i + j * n] =
                1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { 0.5 } else { 0.0 };
        }
    }
    let mut a = vec![0.0; m * n];
    for i in 0..n {
        for j in 0..=i {
            a[i + j * m] = 1.0;
            a[n + i + j * m] = -1.0;
        }
    }
    let (lb, ub) = (vec![-0.1; n], vec![0.1; n]);
    let mut qp = QpSolver::new(n, m, QpSettings::default()).unwrap();
    let fs: Vec<Vec<f64>> = (0..20)
        .map(|k| {
            (0..n)
                .map(|i| ((k * 7 + i * 3) % 11) as f64 * 0.2 - 1.0)
                .collect()
        })
        .collect();
    let bs: Vec<Vec<f64>> = (0..20)
        .map(|k| {
            (0..m)
                .map(|i| if i < n { 0.05 + 0.01 * k as f64 } else { 0.3 })
                .collect()
        })
        .collect();
    let h2: Vec<f64> = h.iter().map(|v| v * 1.5).collect();
    let bad_b = vec![-1.0; m]; // amplitude rows contradict: infeasible
                               // first solve outside the count (nothing is lazily allocated, but keep
                               // the test about the per-sample path)
    qp.solve(
        &QpProblem::new(&h, &fs[0])
            .with_inequalities(&a, &bs[0])
            .with_bounds(&lb, &ub),
        WarmStart::Cold,
    )
    .unwrap();
    let count = allocations_in(|| {
        for k in 0..20 {
            let hk = if k % 5 == 4 { &h2 } else { &h };
            let p = QpProblem::new(hk, &fs[k])
                .with_inequalities(&a, &bs[k])
                .with_bounds(&lb, &ub);
            let warm = if k % 2 == 0 {
                WarmStart::Cold
            } else {
                WarmStart::Previous
            };
            assert_eq!(qp.solve(&p, warm).unwrap(), QpStatus::Optimal);
            let _ = qp.solution();
            let _ = qp.multipliers();
        }
        let p = QpProblem::new(&h, &fs[0])
            .with_inequalities(&a, &bad_b)
            .with_bounds(&lb, &ub);
        assert_eq!(
            qp.solve(&p, WarmStart::Cold).unwrap(),
            QpStatus::PrimalInfeasible
        );
        assert!(qp.farkas_certificate().is_some());
        // the set-up/update split
        let p0 = QpProblem::new(&h, &fs[0])
            .with_inequalities(&a, &bs[0])
            .with_bounds(&lb, &ub);
        qp.setup(&p0).unwrap();
        for k in 0..20 {
            let p = QpProblem::new(&h, &fs[k])
                .with_inequalities(&a, &bs[k])
                .with_bounds(&lb, &ub);
            let st = qp.solve_vectors(&p.vectors(), WarmStart::Cold).unwrap();
            assert_eq!(st, QpStatus::Optimal);
        }
    });
    assert_eq!(count, 0, "QP solves allocated {count} times");

    // the backlash MIQP, hc = 3 (6 binaries)
    let mld = BacklashMld::new(3, 0.0, 1.0, 0.04, 0.03).unwrap();
    let (nm, mm) = (mld.n(), mld.m());
    let (mut am, mut bm) = (vec![0.0; mm * nm], vec![0.0; mm]);
    let (mut lbm, mut ubm) = (vec![0.0; nm], vec![0.0; nm]);
    mld.bounds_to(&mut lbm, &mut ubm).unwrap();
    let (mut hm, mut fm) = (vec![0.0; nm * nm], vec![0.0; nm]);
    let hg = [2.0, 0.5, 0.1, 0.5, 2.0, 0.5, 0.1, 0.5, 2.0];
    let mut bins = vec![0; 6];
    mld.binaries_to(&mut bins);
    let mut miqp = MiqpSolver::new(nm, mm, MiqpSettings::default()).unwrap();
    let inputs: Vec<(f64, [f64; 3])> = (0..10)
        .map(|k| (0.2 + 0.05 * k as f64, [-0.3 + 0.07 * k as f64, 0.1, -0.05]))
        .collect();
    let count = allocations_in(|| {
        for (ua, fg) in &inputs {
            mld.rows_to(*ua + 0.02, *ua, &mut am, &mut bm).unwrap();
            mld.cost_to(&hg, fg, 1.3, *ua + 0.02, *ua, 1e-3, 1e-6, &mut hm, &mut fm)
                .unwrap();
            let p = QpProblem::new(&hm, &fm)
                .with_inequalities(&am, &bm)
                .with_bounds(&lbm, &ubm);
            let st = miqp.solve(&p, &bins, None).unwrap();
            assert_eq!(st, MiqpStatus::Optimal);
            let _ = miqp.solution();
        }
    });
    assert_eq!(count, 0, "MIQP solves allocated {count} times");
}
