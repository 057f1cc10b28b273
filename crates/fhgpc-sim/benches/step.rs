//! One sample of the whole controller in closed loop: measurement check,
//! identification, supervisor, constrained GPC (MIQP with backlash),
//! inverse, clipping. The plant's own update is in the figure (a few ns).
//!
//! `cargo bench -p fhgpc-sim --bench step -- --warm-up-time 1 --measurement-time 3`
//!
//! First prints, per scenario, the distribution of single-sample times over
//! at least [`DISTRIBUTION_SAMPLES`] closed-loop samples (the scenario
//! repeated; median, p99, max; wall clock, so a loaded machine shows in the
//! tail, and this thread's CPU time, which leaves the preemptions out); then criterion's median under `wall/` and `cpu/` (this
//! thread's CPU time, `cpu_clock::ThreadCpuTime`). Instruction counts of
//! the same loop: `examples/profile_step.rs`.

use std::hint::black_box;
use std::time::Instant;

use criterion::measurement::Measurement;
use criterion::Criterion;
use fhgpc_sim::{chapter5, Scenario};

mod closed_loop;
use closed_loop::ClosedLoop;

/// Fixed dead time; the dead-time bank over nd 5..=20; the backlash MIQP
/// under a command rate limit.
const SCENARIOS: [&str; 3] = ["system_a", "system_c_deadtime", "system_a_backlash_rate"];

/// Samples of the wall-time distribution: enough for a worst case a PLC
/// task can budget (issue 18).
const DISTRIBUTION_SAMPLES: usize = 100_000;

fn distribution(scenario: &Scenario) {
    let mut lp = ClosedLoop::try_new(scenario).expect("valid scenario");
    let n = scenario.samples.max(DISTRIBUTION_SAMPLES);
    let (mut wall, mut cpu) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let (start, cpu_start) = (Instant::now(), cpu_clock::thread_cpu_ns());
        black_box(lp.step().u);
        cpu.push((cpu_clock::thread_cpu_ns() - cpu_start) as f64 * 1e-9);
        wall.push(start.elapsed().as_secs_f64());
    }
    // this thread's CPU time leaves out the time the thread was preempted,
    // which on a loaded machine is most of the wall-clock tail
    for (clock, t) in [("wall", &mut wall), ("CPU", &mut cpu)] {
        t.sort_by(f64::total_cmp);
        let at = |q: f64| t[((t.len() - 1) as f64 * q) as usize] * 1e6;
        println!(
            "{}: {} samples, single-sample {clock} time median {:.2} us, p99 {:.2} us, max {:.2} us",
            scenario.name,
            t.len(),
            at(0.5),
            at(0.99),
            at(1.0)
        );
    }
}

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
    let set = chapter5().expect("embedded scenarios");
    for name in SCENARIOS {
        let scenario = set.get(name).expect("known scenario");
        if clock == "wall" {
            distribution(scenario);
        }
        let mut lp = ClosedLoop::try_new(scenario).expect("valid scenario");
        c.bench_function(&format!("{clock}/step/{name}"), |b| {
            b.iter(|| black_box(lp.step().u))
        });
    }
}

cpu_clock::wall_and_cpu_main!(bench);
