//! The backlash MIQP of DESIGN.md with hc = 2 (4 binaries), on instances
//! built from the Hp = 15, Hc = 2 GPC QPs of `data/gpc_qp_instances.txt`
//! (System A's tuning: a = exp(−1/120), λ = 0.4): the GPC's `H_g`, `f_g`,
//! `u_a(−1) = vprev`, `u_c(−1) = vprev + dprev·w/2` (the command at the edge
//! of the dead band in the last move's direction), `w = 0.04`, command rate
//! limit `du_max = 0.05` (comparable to w, where the MIQP matters), and
//! `K = f'(u_a(−1))` of System A's `f(u) = ln(30u + 1)/3.43`.
//!
//! Prints median and p99 per solve and checks each optimum against the
//! enumeration of all 16 binary fixings; then criterion over the sweep. Two
//! timings per instance: repeated solves of the same instance (`H` and the
//! rows factored by the first, reused by the others), and one solve right
//! after a different instance (factored afresh, as in the controller, whose
//! `K` and so `H` change every sample). Run:
//! `cargo bench -p miqp-actuator --bench backlash_miqp -- --warm-up-time 1 --measurement-time 3`

mod common;

use common::backlash::build;
use common::fixings::min_over_fixings;
use common::{median_p99, time_per_call};
use criterion::{black_box, Criterion};
use miqp_actuator::{MiqpSettings, MiqpSolver, MiqpStatus, QpProblem, QpSettings, QpSolver};

fn main() {
    let (mld, lb, ub, inst) = build();
    let (n, m) = (mld.n(), mld.m());
    let mut bins = [0usize; 4];
    mld.binaries_to(&mut bins);
    let mut s = MiqpSolver::new(n, m, MiqpSettings::default()).unwrap();
    let mut qp = QpSolver::new(n, m, QpSettings::default()).unwrap();
    let mut times = Vec::new();
    let mut fresh = Vec::new();
    let mut nodes = Vec::new();
    let mut worst = 0.0f64;
    for d in &inst {
        let p = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&d.a, &d.b)
            .with_bounds(&lb, &ub);
        // the solver holds the previous instance's matrices here
        fresh.push(time_per_call(1, || {
            black_box(s.solve(black_box(&p), &bins, None).unwrap());
        }));
        times.push(time_per_call(20, || {
            black_box(s.solve(black_box(&p), &bins, None).unwrap());
        }));
        assert_eq!(s.solve(&p, &bins, None).unwrap(), MiqpStatus::Optimal);
        nodes.push(s.nodes() as f64);
        // enumeration of the 16 fixings
        let best = min_over_fixings(&d.h, &d.f, &d.a, &d.b, &lb, &ub, &bins, &mut qp)
            .unwrap_or(f64::INFINITY);
        let o = s.objective().unwrap();
        worst = worst.max((o - best).abs() / best.abs().max(1e-12));
    }
    let (tm, t99) = median_p99(&mut times);
    let (fm, f99) = median_p99(&mut fresh);
    let (nm, n99) = median_p99(&mut nodes);
    println!(
        "backlash MIQP hc=2 (4 binaries), {} instances: median {:.2} us, p99 {:.2} us (matrices factored by an earlier solve); median {:.2} us, p99 {:.2} us (factored in the solve); nodes median {} p99 {}; max rel. objective difference to enumeration {:.1e}",
        inst.len(),
        tm * 1e6,
        t99 * 1e6,
        fm * 1e6,
        f99 * 1e6,
        nm,
        n99,
        worst
    );
    let mut c = Criterion::default().configure_from_args();
    c.bench_function("backlash_miqp_hc2_sweep", |bench| {
        bench.iter(|| {
            for d in &inst {
                let p = QpProblem::new(&d.h, &d.f)
                    .with_inequalities(&d.a, &d.b)
                    .with_bounds(&lb, &ub);
                black_box(s.solve(&p, &bins, None).unwrap());
            }
        })
    });
    c.final_summary();
}
