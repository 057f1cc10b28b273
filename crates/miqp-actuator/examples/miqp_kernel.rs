//! Solves the backlash MIQP instances of `benches/backlash_miqp.rs` `reps`
//! times each, for instruction counts:
//! `valgrind --tool=callgrind target/release/examples/miqp_kernel 1` and `… 3`
//! (per MIQP solve = difference of the two `Ir` / 2000).

#[path = "../benches/common/mod.rs"]
mod common;

use miqp_actuator::{MiqpSettings, MiqpSolver, MiqpStatus, QpProblem};
use std::hint::black_box;

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .map_or(1, |v| v.parse().expect("a number"));
    let (mld, lb, ub, inst) = common::backlash::build();
    let (n, m) = (mld.n(), mld.m());
    let mut bins = [0usize; 4];
    mld.binaries_to(&mut bins);
    let mut s = MiqpSolver::new(n, m, MiqpSettings::default()).unwrap();
    let (mut optimal, mut nodes) = (0, 0);
    let t0 = std::time::Instant::now();
    for d in &inst {
        let p = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&d.a, &d.b)
            .with_bounds(&lb, &ub);
        for _ in 0..reps {
            if s.solve(black_box(&p), &bins, None).unwrap() == MiqpStatus::Optimal {
                optimal += 1;
            }
            nodes += s.nodes();
        }
    }
    let solves = inst.len() * reps;
    println!(
        "{optimal} of {solves} optimal, {:.2} nodes and {:.2} us per solve",
        nodes as f64 / solves as f64,
        t0.elapsed().as_secs_f64() * 1e6 / solves as f64
    );
}
