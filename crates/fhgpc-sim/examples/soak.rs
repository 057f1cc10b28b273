//! Soak: 10⁷ samples of a noisy Hammerstein plant with set-point changes
//! every 500 samples (issue 17); the run and its checks are
//! `fhgpc_sim::soak`. Exits non-zero when a check fails.
//!
//! `nice -n 19 cargo run --release -p fhgpc-sim --example soak [-- SAMPLES]`

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

fn main() {
    let samples: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000_000);
    let report = fhgpc_sim::soak(samples);
    println!("{report}");
    if !report.passed() {
        eprintln!("soak: a check FAILED");
        std::process::exit(1);
    }
    println!("soak: all checks passed");
}
