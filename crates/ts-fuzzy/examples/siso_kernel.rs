//! Runs one SISO kernel of `benches/eval.rs` many times, for instruction
//! counts under callgrind (repeatable on a loaded machine, unlike timings):
//!
//! `valgrind --tool=callgrind <target>/release/examples/siso_kernel nonuniform 6 eval 1000000`
//!
//! Prints the median thread CPU time per call over 11 batches as well.

use std::hint::black_box;

use ts_fuzzy::{Partition, SingletonModel};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: siso_kernel uniform|nonuniform N membership|eval|slope CALLS";
    let [_, kind, n, op, calls] = &args[..] else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let n: usize = n.parse().expect(usage);
    let calls: usize = calls.parse().expect(usage);
    let cores: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            match kind.as_str() {
                "uniform" => t,
                "nonuniform" => 0.5 * t + 0.5 * t * t,
                _ => panic!("{usage}"),
            }
        })
        .collect();
    let p = Partition::new(cores).unwrap();
    let d: Vec<f64> = p.cores().iter().map(|&u| u * (0.9 * u).exp()).collect();
    let m = SingletonModel::new(p.clone(), d).unwrap();
    // The bench's points: 1024 from a 64-bit LCG over [-0.05, 1.05).
    let mut state = 7u64;
    let xs: Vec<f64> = (0..1024)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            1.1 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.05
        })
        .collect();
    // Independent calls, each result to black_box, as criterion's loop.
    let run = |calls: usize| match op.as_str() {
        "membership" => (0..calls).for_each(|k| {
            black_box(p.membership(black_box(xs[k & 1023])));
        }),
        "eval" => (0..calls).for_each(|k| {
            black_box(m.eval(black_box(xs[k & 1023])));
        }),
        "slope" => (0..calls).for_each(|k| {
            black_box(m.slope(black_box(xs[k & 1023])));
        }),
        _ => panic!("{usage}"),
    };
    let mut batches: Vec<f64> = (0..11)
        .map(|_| {
            let t0 = cpu_clock::thread_cpu_ns();
            run(calls / 11 + 1);
            (cpu_clock::thread_cpu_ns() - t0) as f64 / (calls / 11 + 1) as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    println!(
        "{kind} {n} {op}: {:.2} ns/call (thread CPU time)",
        batches[5]
    );
}
