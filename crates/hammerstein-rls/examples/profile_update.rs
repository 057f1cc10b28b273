//! Runs many steady-state updates of the benchmark cases, for instruction
//! counts (`valgrind --tool=callgrind --toggle-collect='*steady*'`), which
//! are repeatable on a loaded machine where wall-clock medians are not.
//!
//! `cargo run --release -p hammerstein-rls --example profile_update -- CASE N`
//! with CASE `small` (na=1 nb=2 6 sets), `large` (na=2 nb=3 10 sets) or
//! `bank` (16 candidates); prints the projection's iteration histogram.

use hammerstein_rls::{
    DeadTimeBank, DeadTimeSettings, FhIdentifier, IdentifierSettings, ProjectionStatus, Structure,
    UpdateReport,
};
use ts_fuzzy::Partition;

#[path = "../benches/record/mod.rs"]
mod record;
use record::record;

fn tally(hist: &mut [usize; 52], r: &UpdateReport) {
    let slot = match r.projection {
        Some(ProjectionStatus::Converged { iterations }) => iterations.min(49),
        Some(ProjectionStatus::MaxIterations { .. }) => 50,
        _ => 51,
    };
    hist[slot] += 1;
}

#[inline(never)]
fn steady_identifier(id: &mut FhIdentifier, u: &[f64], y: &[f64], n: usize) -> [usize; 52] {
    let mut hist = [0; 52];
    let mut k = 3000;
    let mut times = Vec::with_capacity(n);
    for _ in 0..n {
        let start = std::time::Instant::now();
        let r = id.update(u[k - 1], y[k]).unwrap();
        times.push(start.elapsed().as_nanos() as u64);
        tally(&mut hist, &r);
        k = if k + 1 < u.len() { k + 1 } else { 3000 };
    }
    // Wall clock per update (with ~20 ns of clock reads); on a loaded
    // machine only the comparison of two builds run alternately means much.
    times.sort_unstable();
    let mean = times.iter().sum::<u64>() as f64 / n.max(1) as f64;
    println!("ns per update: median {} mean {mean:.0}", times[n / 2]);
    hist
}

#[inline(never)]
fn steady_bank(bank: &mut DeadTimeBank, u: &[f64], y: &[f64], n: usize) -> [usize; 52] {
    let mut hist = [0; 52];
    let mut k = 3000;
    for _ in 0..n {
        let r = bank.update(u[k - 1], y[k]).unwrap();
        tally(&mut hist, &r.chosen);
        k = if k + 1 < u.len() { k + 1 } else { 3000 };
    }
    hist
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map_or("small", String::as_str);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let (u, y) = record(4000, 10);
    let hist = match case {
        "bank" => {
            let p = Partition::uniform(0.0, 1.0, 6).unwrap();
            let dt = DeadTimeSettings {
                nd_min: 0,
                nd_max: 15,
                ..DeadTimeSettings::default()
            };
            let mut bank = DeadTimeBank::new(p, 1, 2, IdentifierSettings::default(), dt).unwrap();
            for k in 1..3000 {
                bank.update(u[k - 1], y[k]).unwrap();
            }
            let hist = steady_bank(&mut bank, &u, &y, n);
            let id = bank.chosen();
            println!(
                "nd {} a {:?} b {:?} d {:?}",
                bank.nd(),
                id.a(),
                id.b(),
                id.d()
            );
            hist
        }
        _ => {
            let (na, nb, ns) = if case == "large" {
                (2, 3, 10)
            } else {
                (1, 2, 6)
            };
            let p = Partition::uniform(0.0, 1.0, ns).unwrap();
            let s = Structure { na, nb, nd: 10 };
            let mut id = FhIdentifier::new(p, s, IdentifierSettings::default()).unwrap();
            for k in 1..3000 {
                id.update(u[k - 1], y[k]).unwrap();
            }
            let hist = steady_identifier(&mut id, &u, &y, n);
            println!("a {:?} b {:?} d {:?}", id.a(), id.b(), id.d());
            hist
        }
    };
    // Slot i < 50: converged in i iterations; 50: the cap; 51: stalled or degenerate.
    let seen: Vec<(usize, usize)> = hist
        .iter()
        .copied()
        .enumerate()
        .filter(|h| h.1 > 0)
        .collect();
    println!("projection (iterations or 50 = cap, 51 = other, count): {seen:?}");
}
