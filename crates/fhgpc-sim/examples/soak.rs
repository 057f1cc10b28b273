//! Soak: 10⁷ samples of a noisy Hammerstein plant with set-point changes
//! every 500 samples (issue 17). Checks, over the whole run: every call
//! accepted, every `u` a number within its limits and every diagnostic
//! finite, no allocation in the loop (counting allocator) and flat memory
//! (peak RSS after the warm-up and at the end), and no model drift beyond
//! the noise (the static map at the cores the loop visits, and the settled
//! tracking error, in the first and the last million samples). Reports the
//! samples the outlier test held (`flags::OUTLIER`: on this plant, which has
//! no outliers, every one is a false alarm). Exits non-zero when a check
//! fails.
//!
//! `nice -n 19 cargo run --release -p fhgpc-sim --example soak [-- SAMPLES]`

use std::time::Instant;

use fhgpc::{flags, Config, Controller};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

/// The plant's static map.
fn f(u: f64) -> f64 {
    u * u + 0.5 * u
}

/// y(k+1) = a y(k) + (1 − a) f(u(k − 4)), measured with N(0, σ²) noise.
struct Plant {
    a: f64,
    x: f64,
    line: [f64; 5],
    rng: u64,
}

const SIGMA: f64 = 0.002;

impl Plant {
    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }
    fn measure(&mut self) -> f64 {
        // sum of 12 uniforms: N(0, 1) to a good approximation
        let s: f64 = (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0;
        self.x + SIGMA * s
    }
    fn apply(&mut self, u: f64) {
        self.line.rotate_right(1);
        self.line[0] = u;
        self.x = self.a * self.x + (1.0 - self.a) * f(self.line[4]);
    }
}

/// Peak and current resident set (kB) from /proc/self/status.
fn rss_kb() -> (u64, u64) {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        s.lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmHWM:"), field("VmRSS:"))
}

/// Largest |d_s − f(core_s)| over the cores inside the visited input range.
fn map_error(c: &Controller, lo: f64, hi: f64) -> f64 {
    let (_, _, d) = c.model();
    c.cores()
        .iter()
        .zip(d)
        .filter(|(&u, _)| u >= lo && u <= hi)
        .fold(0.0f64, |m, (&u, &ds)| m.max((ds - f(u)).abs()))
}

/// Statistics of one stretch of the run.
#[derive(Default)]
struct Stretch {
    /// Mean |y − r| over the last 100 samples of each set-point period.
    settled_error: f64,
    periods: u64,
}

fn main() {
    let samples: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000_000);
    let cfg = Config {
        nd: 4,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.1,
        du_max: 0.2,
        ..Config::default()
    };
    let mut c = Controller::new(cfg).expect("a valid configuration");
    let mut p = Plant {
        a: (-1.0f64 / 30.0).exp(),
        x: 0.0,
        line: [0.0; 5],
        rng: 0x9e37_79b9_7f4a_7c15,
    };
    let levels = [0.2, 0.35, 0.5, 0.65, 0.8];
    // the input range the levels need (f⁻¹), where the map is learned
    let (u_lo, u_hi) = (0.28, 0.70);
    let mut r = levels[2];
    let (mut rejected, mut outside, mut not_finite, mut held) = (0u64, 0u64, 0u64, 0u64);
    let mut first = Stretch::default();
    let mut last = Stretch::default();
    let mut period_err = 0.0;
    let mut map_early = f64::NAN;
    let mut rss_start = (0, 0);
    let mut allocations = 0usize;
    let start = Instant::now();
    // the wall clock counts the waits for a core on a shared machine
    let cpu_start = cpu_clock::thread_cpu_ns();
    let chunk = 100_000u64;
    let mut k = 0u64;
    while k < samples {
        let n = chunk.min(samples - k);
        allocations += alloc_count::allocations_in(|| {
            for _ in 0..n {
                if k % 500 == 0 {
                    r = levels[(p.uniform() * levels.len() as f64) as usize % levels.len()];
                    period_err = 0.0;
                }
                let y = p.measure();
                let u = match c.step(r, y) {
                    Ok(out) => {
                        held += u64::from(out.flags & flags::OUTLIER != 0);
                        out.u
                    }
                    Err(e) => {
                        rejected += 1;
                        e.held.u
                    }
                };
                if !(u >= cfg.u_min && u <= cfg.u_max) {
                    outside += 1;
                }
                let d = c.diagnostics();
                if ![d.w, d.v, d.dv, d.u, d.y_pred, d.prediction_error]
                    .iter()
                    .all(|x| x.is_finite())
                {
                    not_finite += 1;
                }
                p.apply(u);
                if k % 500 >= 400 {
                    period_err += (p.x - r).abs() / 100.0;
                }
                if k % 500 == 499 {
                    let s = if k < 1_000_000 {
                        Some(&mut first)
                    } else if k >= samples.saturating_sub(1_000_000) {
                        Some(&mut last)
                    } else {
                        None
                    };
                    if let Some(s) = s {
                        s.settled_error += period_err;
                        s.periods += 1;
                    }
                }
                k += 1;
            }
        });
        if k == chunk {
            rss_start = rss_kb();
        }
        if k == 1_000_000.min(samples) {
            map_early = map_error(&c, u_lo, u_hi);
        }
    }
    let elapsed = start.elapsed();
    let cpu_s = (cpu_clock::thread_cpu_ns() - cpu_start) as f64 * 1e-9;
    let rss_end = rss_kb();
    let map_late = map_error(&c, u_lo, u_hi);
    let mean = |s: &Stretch| s.settled_error / s.periods.max(1) as f64;
    println!(
        "soak: {samples} samples in {:.1} s wall, {cpu_s:.1} s CPU ({:.2} µs/sample CPU)",
        elapsed.as_secs_f64(),
        cpu_s * 1e6 / samples as f64
    );
    println!("  rejected calls {rejected}, outputs outside [u_min, u_max] or NaN {outside}, samples with a diagnostic not finite {not_finite}");
    println!(
        "  samples held as outliers (false alarms: the plant has none) {held} ({:.1e} of the samples)",
        held as f64 / samples as f64
    );
    println!("  allocations in the loop {allocations} (after construction)");
    println!(
        "  peak RSS {} kB after {chunk} samples, {} kB at the end (current {} -> {} kB)",
        rss_start.0, rss_end.0, rss_start.1, rss_end.1
    );
    println!(
        "  static map error at the visited cores: {map_early:.5} after 1e6 samples, {map_late:.5} at the end (noise sigma {SIGMA})"
    );
    println!(
        "  settled tracking error (mean |y - r|, last 100 of each 500): {:.5} in the first 1e6, {:.5} in the last 1e6",
        mean(&first),
        mean(&last)
    );
    println!("  steps counted {}", c.diagnostics().steps);
    let mut ok = rejected == 0 && outside == 0 && not_finite == 0 && allocations == 0;
    ok &= c.diagnostics().steps == samples;
    ok &= rss_end.0 <= rss_start.0 + 64;
    // drift beyond the noise: the map and the tracking no worse at the end
    // than after the first million samples by more than a few noise levels
    ok &= map_late <= map_early + 5.0 * SIGMA;
    ok &= mean(&last) <= mean(&first) + 2.0 * SIGMA;
    if !ok {
        eprintln!("soak: a check FAILED");
        std::process::exit(1);
    }
    println!("soak: all checks passed");
}
