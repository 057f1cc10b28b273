//! Runs one kernel of the benches a fixed number of times over the recorded
//! closed loop of `benches/scenario/mod.rs`, for instruction counts that do not
//! depend on the machine's load:
//!
//! ```text
//! cargo build --release -p gpc-toeplitz --example move_loop
//! valgrind --tool=callgrind --callgrind-out-file=/tmp/gpc.out \
//!     target/release/examples/move_loop unchanged 15 2 10000
//! callgrind_annotate /tmp/gpc.out
//! ```
//!
//! Kernels: `unchanged` (constrained move, fixed model), `changed` (model
//! update then constrained move), `update` (model update alone),
//! `unconstrained`. The record itself is built before the loop; subtract a
//! run with count 0 to leave it out.

use std::hint::black_box;

use gpc_toeplitz::{Gpc, GpcSettings, Horizons, QpStatus, Reference};

#[path = "../benches/scenario/mod.rs"]
mod scenario;
use scenario::{Record, DIMS, LIMITS, MODEL_A, MODEL_B};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: move_loop unchanged|changed|update|unconstrained HP HC COUNT";
    let [_, kernel, hp, hc, count] = &args[..] else {
        panic!("{usage}");
    };
    let (hp, hc, count): (usize, usize, usize) = (
        hp.parse().expect(usage),
        hc.parse().expect(usage),
        count.parse().expect(usage),
    );
    let hz = Horizons::after_dead_time(hp, hc);
    let rec = Record::new(hz);
    let mut gpc = Gpc::new(DIMS, hz, GpcSettings::default()).unwrap();
    gpc.update_model_and_dead_time(&MODEL_A.0, &MODEL_A.1, 10)
        .unwrap();
    let mut iterations = 0;
    let mut optimal = 0;
    for k in 0..count {
        let i = k % rec.len();
        let (a, b) = if k % 2 == 0 { &MODEL_B } else { &MODEL_A };
        let w = Reference::Constant(Record::set_point(i));
        match kernel.as_str() {
            "unchanged" | "changed" => {
                if kernel == "changed" {
                    gpc.update_model(black_box(a), black_box(b)).unwrap();
                }
                let out = gpc
                    .constrained_move(black_box(&rec.past(i)), w, &LIMITS)
                    .unwrap();
                iterations += out.iterations;
                optimal += usize::from(out.status == QpStatus::Optimal);
            }
            "update" => {
                gpc.update_model(black_box(a), black_box(b)).unwrap();
            }
            "unconstrained" => {
                black_box(gpc.unconstrained_move(black_box(&rec.past(i)), w).unwrap());
            }
            _ => panic!("{usage}"),
        }
    }
    println!(
        "{kernel} hp={hp} hc={hc}: {count} runs, {optimal} optimal, {iterations} QP iterations"
    );
}
