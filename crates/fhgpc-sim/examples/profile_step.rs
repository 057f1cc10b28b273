//! Runs one chapter 5 scenario in closed loop for instruction counts of the
//! controller's step, which are repeatable on a loaded machine where
//! wall-clock medians are not:
//!
//! `valgrind --tool=callgrind target/release/examples/profile_step SCENARIO [SAMPLES]`
//! (build with `cargo build --release -p fhgpc-sim --example profile_step`;
//! SAMPLES defaults to the scenario's length). Prints the number of
//! samples, to divide the total by.

#[path = "../benches/closed_loop/mod.rs"]
mod closed_loop;

use closed_loop::ClosedLoop;
use fhgpc_sim::chapter5;

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "system_a".into());
    let set = chapter5().expect("embedded scenarios");
    let scenario = set.get(&name).expect("a chapter 5 scenario name");
    let samples = args
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(scenario.samples);
    let mut lp = ClosedLoop::try_new(scenario).expect("valid scenario");
    let mut sum = 0.0;
    for _ in 0..samples {
        sum += lp.step().u;
    }
    println!("{name}: {samples} samples (sum of u {sum:.6})");
}
