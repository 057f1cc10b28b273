//! Soak: a long run of a noisy Hammerstein plant with set-point changes
//! every 500 samples (issue 17), shared by `examples/soak.rs` (10⁷ samples,
//! by hand) and `tests/soak_short.rs` (the test command). Checks, over the
//! whole run: every call accepted, every `u` a number within its limits and
//! every diagnostic finite, no allocation in the loop (the caller's binary
//! installs [`alloc_count::Counting`]) and flat memory (peak RSS after the
//! first chunk and at the end), and no model drift beyond the noise (the
//! static map at the cores the loop visits, and the settled tracking error,
//! in the first and the last stretch). Counts the samples the outlier test
//! held (`flags::OUTLIER`: this plant has no outliers, so each is a false
//! alarm).

use std::time::Instant;

use fhgpc::{flags, Config, Controller};

/// The plant's static map.
fn f(u: f64) -> f64 {
    u * u + 0.5 * u
}

/// Standard deviation of the measurement noise.
pub const SOAK_SIGMA: f64 = 0.002;

/// Samples per set-point period.
const PERIOD: u64 = 500;

/// y(k+1) = a y(k) + (1 − a) f(u(k − 4)), measured with N(0, σ²) noise.
struct Plant {
    a: f64,
    x: f64,
    line: [f64; 5],
    rng: u64,
}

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
        self.x + SOAK_SIGMA * s
    }
    fn apply(&mut self, u: f64) {
        self.line.rotate_right(1);
        self.line[0] = u;
        self.x = self.a * self.x + (1.0 - self.a) * f(self.line[4]);
    }
}

/// Peak and current resident set (kB) from /proc/self/status (0 where the
/// system has none).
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

/// What a soak run saw.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakReport {
    /// Samples run.
    pub samples: u64,
    /// Samples of the first and of the last stretch compared for drift:
    /// 10⁶, or half the run if shorter.
    pub stretch: u64,
    /// Wall-clock seconds (on a shared machine it counts waits for a core).
    pub wall_s: f64,
    /// The thread's CPU seconds.
    pub cpu_s: f64,
    /// Calls that returned an error.
    pub rejected: u64,
    /// Outputs outside `[u_min, u_max]` or NaN.
    pub outside: u64,
    /// Samples with a diagnostic that is not finite.
    pub not_finite: u64,
    /// Samples held as outliers.
    pub held: u64,
    /// Allocations inside the loop, after construction.
    pub allocations: usize,
    /// Peak and current RSS (kB) after the first chunk of 10⁵ samples.
    pub rss_start: (u64, u64),
    /// The same at the end.
    pub rss_end: (u64, u64),
    /// Static map error at the visited cores after the first stretch.
    pub map_early: f64,
    /// The same at the end.
    pub map_late: f64,
    /// Mean |x − r| over the last 100 samples of each period, first stretch.
    pub settled_first: f64,
    /// The same, last stretch.
    pub settled_last: f64,
    /// The controller's own sample count at the end.
    pub steps: u64,
}

impl SoakReport {
    /// Every check: no rejection, no output outside its limits, every
    /// diagnostic finite, no allocation, the sample count exact, the peak
    /// RSS within 64 kB of its value after the first chunk, and no drift
    /// beyond the noise: the map no more than 5σ and the settled error no
    /// more than 2σ worse in the last stretch than in the first.
    pub fn passed(&self) -> bool {
        self.rejected == 0
            && self.outside == 0
            && self.not_finite == 0
            && self.allocations == 0
            && self.steps == self.samples
            && self.rss_end.0 <= self.rss_start.0 + 64
            && self.map_late <= self.map_early + 5.0 * SOAK_SIGMA
            && self.settled_last <= self.settled_first + 2.0 * SOAK_SIGMA
    }
}

impl std::fmt::Display for SoakReport {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.samples;
        writeln!(
            out,
            "soak: {n} samples in {:.1} s wall, {:.1} s CPU ({:.2} µs/sample CPU)",
            self.wall_s,
            self.cpu_s,
            self.cpu_s * 1e6 / n.max(1) as f64
        )?;
        writeln!(out, "  rejected calls {}, outputs outside [u_min, u_max] or NaN {}, samples with a diagnostic not finite {}", self.rejected, self.outside, self.not_finite)?;
        writeln!(
            out,
            "  samples held as outliers (false alarms: the plant has none) {} ({:.1e} of the samples)",
            self.held,
            self.held as f64 / n.max(1) as f64
        )?;
        writeln!(
            out,
            "  allocations in the loop {} (after construction)",
            self.allocations
        )?;
        writeln!(
            out,
            "  peak RSS {} kB after the first chunk, {} kB at the end (current {} -> {} kB)",
            self.rss_start.0, self.rss_end.0, self.rss_start.1, self.rss_end.1
        )?;
        writeln!(
            out,
            "  static map error at the visited cores: {:.5} after {} samples, {:.5} at the end (noise sigma {SOAK_SIGMA})",
            self.map_early, self.stretch, self.map_late
        )?;
        writeln!(
            out,
            "  settled tracking error (mean |y - r|, last 100 of each {PERIOD}): {:.5} in the first {}, {:.5} in the last {}",
            self.settled_first, self.stretch, self.settled_last, self.stretch
        )?;
        write!(out, "  steps counted {}", self.steps)
    }
}

/// Runs `samples` samples (`samples >= 2·PERIOD` for both stretches to hold
/// a period).
pub fn soak(samples: u64) -> SoakReport {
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
    let stretch = 1_000_000.min(samples / 2);
    let mut r = levels[2];
    let mut report = SoakReport {
        samples,
        stretch,
        wall_s: 0.0,
        cpu_s: 0.0,
        rejected: 0,
        outside: 0,
        not_finite: 0,
        held: 0,
        allocations: 0,
        rss_start: (0, 0),
        rss_end: (0, 0),
        map_early: f64::NAN,
        map_late: f64::NAN,
        settled_first: 0.0,
        settled_last: 0.0,
        steps: 0,
    };
    let (mut first, mut last) = ((0.0, 0u64), (0.0, 0u64));
    let mut period_err = 0.0;
    let start = Instant::now();
    let cpu_start = cpu_clock::thread_cpu_ns();
    let chunk = 100_000u64.min(stretch.max(1));
    let mut k = 0u64;
    while k < samples {
        let n = chunk.min(samples - k);
        report.allocations += alloc_count::allocations_in(|| {
            for _ in 0..n {
                if k % PERIOD == 0 {
                    r = levels[(p.uniform() * levels.len() as f64) as usize % levels.len()];
                    period_err = 0.0;
                }
                let y = p.measure();
                let u = match c.step(r, y) {
                    Ok(out) => {
                        report.held += u64::from(out.flags & flags::OUTLIER != 0);
                        out.u
                    }
                    Err(e) => {
                        report.rejected += 1;
                        e.held.u
                    }
                };
                if !(u >= cfg.u_min && u <= cfg.u_max) {
                    report.outside += 1;
                }
                let d = c.diagnostics();
                if ![d.w, d.v, d.dv, d.u, d.y_pred, d.prediction_error]
                    .iter()
                    .all(|x| x.is_finite())
                {
                    report.not_finite += 1;
                }
                p.apply(u);
                if k % PERIOD >= PERIOD - 100 {
                    period_err += (p.x - r).abs() / 100.0;
                }
                if k % PERIOD == PERIOD - 1 {
                    if k < stretch {
                        first.0 += period_err;
                        first.1 += 1;
                    }
                    if k >= samples - stretch {
                        last.0 += period_err;
                        last.1 += 1;
                    }
                }
                k += 1;
            }
        });
        if k == chunk {
            report.rss_start = rss_kb();
        }
        if k == stretch {
            report.map_early = map_error(&c, u_lo, u_hi);
        }
    }
    report.wall_s = start.elapsed().as_secs_f64();
    report.cpu_s = (cpu_clock::thread_cpu_ns() - cpu_start) as f64 * 1e-9;
    report.rss_end = rss_kb();
    report.map_late = map_error(&c, u_lo, u_hi);
    report.settled_first = first.0 / first.1.max(1) as f64;
    report.settled_last = last.0 / last.1.max(1) as f64;
    report.steps = c.diagnostics().steps;
    report
}
