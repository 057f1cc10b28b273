//! Runs the `invert/N` case of `benches/inverse.rs` (or with `adapt` its
//! `adapt/N` case) many times, for instruction counts under callgrind
//! (repeatable on a loaded machine, unlike timings):
//!
//! `valgrind --tool=callgrind --branch-sim=yes <target>/release/examples/invert_kernel 6 1000000 [adapt]`
//!
//! Prints the median thread CPU time per call over 11 batches as well.

use std::hint::black_box;

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, ExactInverse, InverseSettings};
use ts_fuzzy::{Partition, SingletonModel};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: invert_kernel N CALLS [invert|adapt]";
    let (n, calls, kernel) = match &args[..] {
        [_, n, calls] => (n, calls, "invert"),
        [_, n, calls, k] if k == "invert" || k == "adapt" => (n, calls, k.as_str()),
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    };
    let n: usize = n.parse().expect(usage);
    let calls: usize = calls.parse().expect(usage);
    // The bench's model: system A's ln(30u + 1)/3.43 at n uniform cores,
    // demands cycling through 256 values over (and a little beyond) the range.
    let p = Partition::uniform(0.0, 1.0, n).unwrap();
    let d: Vec<f64> = p
        .cores()
        .iter()
        .map(|&c| (30.0 * c + 1.0).ln() / 3.43)
        .collect();
    let vs: Vec<f64> = (0..256)
        .map(|k| -0.05 + 1.1 * ((k * 97) % 256) as f64 / 255.0)
        .collect();
    let inv = ExactInverse::new(p.clone(), &d, InverseSettings::default()).unwrap();
    let f = SingletonModel::new(p.clone(), d.clone()).unwrap();
    let mut ad = AdaptiveInverse::new(p, &d, AdaptiveSettings::default()).unwrap();
    let batch = calls / 11 + 1;
    let mut ns: Vec<f64> = (0..11)
        .map(|_| {
            let t0 = cpu_clock::thread_cpu_ns();
            if kernel == "adapt" {
                run_adapt(&mut ad, &f, &vs, batch);
            } else {
                run(&inv, &vs, batch);
            }
            (cpu_clock::thread_cpu_ns() - t0) as f64 / batch as f64
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    println!("{kernel}/{n}: {:.2} ns/call (thread CPU time)", ns[5]);
}

/// The timed loop, not inlined so that its code is easy to find.
#[inline(never)]
fn run(inv: &ExactInverse, vs: &[f64], calls: usize) {
    for k in 0..calls {
        let _ = black_box(inv.invert(black_box(vs[k & 255])));
    }
}

/// The bench's `adapt/N` loop: invert, evaluate the forward model, adapt.
#[inline(never)]
fn run_adapt(ad: &mut AdaptiveInverse, f: &SingletonModel, vs: &[f64], calls: usize) {
    for k in 0..calls {
        let v = vs[k & 255];
        let u = ad.invert(black_box(v)).unwrap().u;
        let _ = black_box(ad.adapt(v, u, f.eval(u)));
    }
}
