//! The GPC QPs of `data/gpc_qp_instances.txt`, solved cold (empty working set
//! before each solve; `H` and the rows are set up once per size with
//! `QpSolver::setup`, each instance is a `solve_vectors` with its `f` and `b`,
//! as in any QP solver's set-up/update split) by the dual active-set solver
//! and by Clarabel.
//!
//! Prints per size the median and p99 time per solve (each instance timed
//! over repeated cold solves) and the largest difference of the answers, then
//! runs criterion over whole sweeps. Run:
//! `cargo bench -p miqp-actuator --bench gpc_qp -- --warm-up-time 1 --measurement-time 3`

// Index loops mirror the subscripts of the KKT conditions.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{load, median_p99, time_per_call, Size};
use criterion::{black_box, Criterion};
use miqp_actuator::{
    ClarabelQp, ClarabelSettings, QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, QpVectors,
    WarmStart,
};

fn vectors<'a>(s: &'a Size, k: usize, b: &'a [f64]) -> QpVectors<'a> {
    QpVectors {
        f: &s.inst[k].0,
        b,
        b_eq: &[],
        lb: Some(&s.lb),
        ub: Some(&s.ub),
    }
}

fn problem<'a>(s: &'a Size, k: usize, b: &'a [f64]) -> QpProblem<'a> {
    QpProblem::new(&s.h, &s.inst[k].0)
        .with_inequalities(&s.a, b)
        .with_bounds(&s.lb, &s.ub)
}

/// Worst absolute KKT residual (4.74) of `(x, y)`: stationarity, primal
/// and dual feasibility, complementarity (the instances are well scaled:
/// |f| ~ 1e-2, |x| <= 0.1).
fn kkt_residual(p: &QpProblem<'_>, x: &[f64], y: &[f64]) -> f64 {
    let (n, m) = (p.n(), p.m());
    let lb = p.lb.unwrap();
    let ub = p.ub.unwrap();
    let mut worst = p.max_violation(x);
    for i in 0..n {
        let mut g = p.f[i] + y[m + n + i] - y[m + i];
        for j in 0..n {
            g += p.h[i + j * n] * x[j];
        }
        for r in 0..m {
            g += p.a[r + i * m] * y[r];
        }
        worst = worst.max(g.abs());
        worst = worst.max((y[m + i] * (lb[i] - x[i])).abs());
        worst = worst.max((y[m + n + i] * (x[i] - ub[i])).abs());
    }
    for r in 0..m {
        let ax: f64 = (0..n).map(|j| p.a[r + j * m] * x[j]).sum();
        worst = worst.max((y[r] * (ax - p.b[r])).abs());
    }
    worst.max(-y.iter().fold(0.0f64, |s, v| s.min(*v)))
}

fn report(sizes: &[Size]) {
    println!(
        "{:>3} {:>3} | {:>10} {:>10} | {:>10} {:>10} | {:>7} | {:>9} {:>9} | {:>9}",
        "Hp",
        "Hc",
        "DAS med",
        "DAS p99",
        "Cla med",
        "Cla p99",
        "ratio",
        "max|dx|",
        "max|dJ|r",
        "DAS KKT"
    );
    for s in sizes {
        let n = s.hc;
        let mut das = QpSolver::new(n, 2 * n, QpSettings::default()).unwrap();
        let mut cla = ClarabelQp::new(ClarabelSettings::default());
        let mut b = vec![0.0; 2 * n];
        let (mut td, mut tc) = (Vec::new(), Vec::new());
        let (mut dx, mut dj, mut kkt) = (0.0f64, 0.0f64, 0.0f64);
        let reps = 200 / n.max(1) + 10;
        s.rhs_to(0, &mut b);
        das.setup(&problem(s, 0, &b)).unwrap();
        for k in 0..s.inst.len() {
            s.rhs_to(k, &mut b);
            let p = problem(s, k, &b);
            let v = vectors(s, k, &b);
            td.push(time_per_call(reps, || {
                black_box(das.solve_vectors(black_box(&v), WarmStart::Cold).unwrap());
            }));
            assert_eq!(
                das.solve_vectors(&v, WarmStart::Cold).unwrap(),
                QpStatus::Optimal
            );
            tc.push(time_per_call(1, || {
                black_box(cla.solve(black_box(&p), WarmStart::Cold).unwrap());
            }));
            assert!(
                cla.solution().is_some(),
                "Clarabel did not solve instance {k}"
            );
            let (x1, x2) = (das.solution().unwrap(), cla.solution().unwrap());
            for (a, c) in x1.iter().zip(x2) {
                dx = dx.max((a - c).abs());
            }
            kkt = kkt.max(kkt_residual(&p, x1, das.multipliers().unwrap()));
            let (j1, j2) = (das.objective().unwrap(), cla.objective().unwrap());
            dj = dj.max((j1 - j2).abs() / j2.abs().max(1e-12));
        }
        let (dm, d99) = median_p99(&mut td);
        let (cm, c99) = median_p99(&mut tc);
        println!(
            "{:>3} {:>3} | {:>8.1}ns {:>8.1}ns | {:>8.2}us {:>8.2}us | {:>7.0} | {:>9.1e} {:>9.1e} | {:>9.1e}",
            s.hp,
            s.hc,
            dm * 1e9,
            d99 * 1e9,
            cm * 1e6,
            c99 * 1e6,
            cm / dm,
            dx,
            dj,
            kkt
        );
    }
}

fn main() {
    let sizes = load();
    report(&sizes);
    let mut c = Criterion::default().configure_from_args();
    for s in &sizes {
        let n = s.hc;
        let mut g = c.benchmark_group(format!("gpc_qp_hp{}_hc{}", s.hp, s.hc));
        g.throughput(criterion::Throughput::Elements(s.inst.len() as u64));
        let mut b = vec![0.0; 2 * n];
        let mut das = QpSolver::new(n, 2 * n, QpSettings::default()).unwrap();
        s.rhs_to(0, &mut b);
        das.setup(&problem(s, 0, &b)).unwrap();
        g.bench_function("dual_active_set_cold_sweep", |bench| {
            bench.iter(|| {
                for k in 0..s.inst.len() {
                    s.rhs_to(k, &mut b);
                    black_box(
                        das.solve_vectors(&vectors(s, k, &b), WarmStart::Cold)
                            .unwrap(),
                    );
                }
            })
        });
        // the same through `QpBackend::solve` (compares H and A to its cache)
        g.bench_function("dual_active_set_cold_sweep_solve", |bench| {
            bench.iter(|| {
                for k in 0..s.inst.len() {
                    s.rhs_to(k, &mut b);
                    let p = problem(s, k, &b);
                    black_box(das.solve(&p, WarmStart::Cold).unwrap());
                }
            })
        });
        g.finish();
    }
    c.final_summary();
}
