//! Runs one size of `benches/data/gpc_qp_instances.txt` cold (matrices set
//! up once, `solve_vectors` per instance), `reps` times over all its
//! instances, for instruction counts:
//! `valgrind --tool=callgrind --toggle-collect='*kernel_sweep*' target/release/examples/qp_kernel 15 2 1`
//! (per solve = `Ir / ((reps + 1) · 1000)`: the toggle collects the first
//! sweep, which fills the Gram cache, too).

#[path = "../benches/common/mod.rs"]
mod common;

use miqp_actuator::{QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, QpVectors, WarmStart};
use std::hint::black_box;

#[inline(never)]
fn kernel_sweep(s: &common::Size, das: &mut QpSolver, b: &mut [f64], reps: usize) -> usize {
    let mut optimal = 0;
    for _ in 0..reps {
        for k in 0..s.inst.len() {
            s.rhs_to(k, b);
            let v = QpVectors {
                f: &s.inst[k].0,
                b,
                b_eq: &[],
                lb: Some(&s.lb),
                ub: Some(&s.ub),
            };
            if das.solve_vectors(black_box(&v), WarmStart::Cold).unwrap() == QpStatus::Optimal {
                optimal += 1;
            }
        }
    }
    optimal
}

fn main() {
    let arg = |i: usize, d: usize| {
        std::env::args()
            .nth(i)
            .map_or(d, |v| v.parse().expect("a number"))
    };
    let (hp, hc, reps) = (arg(1, 15), arg(2, 2), arg(3, 1));
    let sizes = common::load();
    let s = sizes
        .iter()
        .find(|s| s.hp == hp && s.hc == hc)
        .expect("a size of the instance file");
    let mut das = QpSolver::new(hc, 2 * hc, QpSettings::default()).unwrap();
    let mut b = vec![0.0; 2 * hc];
    s.rhs_to(0, &mut b);
    let setup = QpProblem::new(&s.h, &s.inst[0].0)
        .with_inequalities(&s.a, &b)
        .with_bounds(&s.lb, &s.ub);
    das.setup(&setup).unwrap();
    // the first sweep fills the Gram cache; the second measures solves
    kernel_sweep(s, &mut das, &mut b, 1);
    let t0 = std::time::Instant::now();
    let opt = kernel_sweep(s, &mut das, &mut b, reps);
    let dt = t0.elapsed().as_secs_f64() / (reps * s.inst.len()) as f64;
    let (mut it, mut act, mut it_max) = (0, 0, 0);
    for k in 0..s.inst.len() {
        s.rhs_to(k, &mut b);
        let p = QpProblem::new(&s.h, &s.inst[k].0)
            .with_inequalities(&s.a, &b)
            .with_bounds(&s.lb, &s.ub);
        das.solve(&p, WarmStart::Cold).unwrap();
        it += das.iterations();
        it_max = it_max.max(das.iterations());
        act += das.active_set().len();
    }
    let per = |v: usize| v as f64 / s.inst.len() as f64;
    println!(
        "Hp={hp} Hc={hc}: {opt} optimal, {:.1} ns per solve, {:.2} iterations (max {it_max}), {:.2} active",
        dt * 1e9,
        per(it),
        per(act)
    );
}
