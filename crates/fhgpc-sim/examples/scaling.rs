//! Scaling laws of the controller's per-sample cost (issue 18): the step's
//! CPU time in closed loop against one structural parameter at a time.
//!
//! ```text
//! cargo run --release -p fhgpc-sim --example scaling -- [OPTIONS]
//!   --hc LIST      control horizon Hc (system_a, Hp = 40)   default 1,2,3,4,6,8,11,15,20,25,30
//!   --hp LIST      prediction horizon Hp (system_a)         default 5,8,12,15,20,30,45,70,100,140,200
//!   --sets LIST    fuzzy sets (system_a)                    default 3,4,6,8,12,16,20,25,32,40,50
//!   --na LIST      denominator order (system_a)             default 1,2,3,4
//!   --nb LIST      numerator order (system_a)               default 1,2,3,4
//!   --bank LIST    dead-time candidates (system_c_deadtime) default 1,2,4,8,12,16,24,32
//!   --samples N    timed samples per run                    default 10000
//!   --warmup N     untimed samples before them              default 2000
//!   --repeats R    runs per point, interleaved              default 5
//!   --out DIR      CSV and SVG                              default out/scaling
//! ```
//!
//! About a minute with the defaults. An empty LIST (`--na ''`) skips that
//! sweep. Each point is the system_a (or, for the bank, system_c_deadtime)
//! loop of `chapter5.toml` with the one parameter changed; the bank of `B`
//! candidates is `nd ..= nd + B − 1` holding the plant's dead time (see
//! [`bank`]). A run builds the loop, steps it `warmup` times untimed
//! (identification from cold, the first set-point changes), then times
//! every one of `samples` steps with the thread's CPU clock
//! (`CLOCK_THREAD_CPUTIME_ID`, which a loaded machine's waits do not
//! advance), less the median of an empty clock pair (a system call here,
//! ~1 µs, printed). The runs go round-robin over every point `repeats`
//! times, so a change of the machine's load falls on all points alike; a
//! point's figure is the smallest of its runs (see [`Point`]).
//!
//! Three figures per point: the median of every timed step, the median of
//! the steps that updated the identifier (no `ADAPTATION_FROZEN`: between
//! set-point changes learning freezes for want of excitation, and those
//! steps skip the identification), and the mean. Per sweep and figure,
//! `t ≈ c·x^α` is fitted by least squares on `(ln x, ln t)` over the upper
//! part of the range (`x ≥ √(x_min·x_max)`), and `t ≈ t₀ + c·x^β` over
//! every point ([`Growth`]: the parameter-independent rest of the step and
//! what the parameter adds to it); the relative residuals `t / (c·x^α) − 1` of every
//! point are printed, inside the fit and (in brackets) below it, with the
//! slope between the two largest sizes. Writes `scaling.csv` (one row per
//! point) and `scaling.svg` (one log-log panel per sweep: the three figures
//! and their fitted lines).

#[path = "../benches/closed_loop/mod.rs"]
mod closed_loop;

use std::error::Error;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;

use closed_loop::ClosedLoop;
use cpu_clock::thread_cpu_ns;
use fhgpc::flags;
use fhgpc_sim::plot::{colour, figure, Panel, Series, Stroke};
use fhgpc_sim::{chapter5, ControlSpec, Scenario};

/// The Hc sweep's prediction horizon: system_a's Hp = 15 cannot hold
/// Hc = 30 (`hc <= hp`).
const HC_SWEEP_HP: usize = 40;

/// One parameter varied around a scenario.
struct Sweep {
    /// Command-line option and CSV name.
    option: &'static str,
    /// Axis label.
    symbol: &'static str,
    /// The scenario it varies.
    base: &'static str,
    defaults: &'static [usize],
    /// Sets the parameter in the controller's configuration.
    apply: fn(&mut ControlSpec, usize),
}

const SWEEPS: [Sweep; 6] = [
    Sweep {
        option: "hc",
        symbol: "Hc",
        base: "system_a",
        defaults: &[1, 2, 3, 4, 6, 8, 11, 15, 20, 25, 30],
        apply: |c, v| {
            c.tuning.hp = HC_SWEEP_HP;
            c.tuning.hc = v;
        },
    },
    Sweep {
        option: "hp",
        symbol: "Hp",
        base: "system_a",
        defaults: &[5, 8, 12, 15, 20, 30, 45, 70, 100, 140, 200],
        apply: |c, v| c.tuning.hp = v,
    },
    Sweep {
        option: "sets",
        symbol: "n_sets",
        base: "system_a",
        defaults: &[3, 4, 6, 8, 12, 16, 20, 25, 32, 40, 50],
        apply: |c, v| c.n_sets = v,
    },
    Sweep {
        option: "na",
        symbol: "na",
        base: "system_a",
        defaults: &[1, 2, 3, 4],
        apply: |c, v| c.na = v,
    },
    Sweep {
        option: "nb",
        symbol: "nb",
        base: "system_a",
        defaults: &[1, 2, 3, 4],
        apply: |c, v| c.nb = v,
    },
    Sweep {
        option: "bank",
        symbol: "bank size",
        base: "system_c_deadtime",
        defaults: &[1, 2, 4, 8, 12, 16, 24, 32],
        apply: |c, v| {
            let (nd, nd_max) = bank(c.nd, v);
            c.nd = nd;
            c.nd_max = nd_max;
        },
    },
];

/// The plant's dead time in system_c_deadtime (chapter5.toml's default
/// `delay`).
const PLANT_DELAY: usize = 10;

/// The bank of `size` candidates `nd ..= nd_max`: the scenario's
/// `nd ..= nd + size − 1`, moved up where that would miss the plant's dead
/// time, so every bank holds it and the loop runs as it does with the right
/// model (size 1: `nd = nd_max` = the plant's, fixed; 16: system_c_deadtime's
/// 5 ..= 20).
fn bank(nd: usize, size: usize) -> (usize, usize) {
    let size = size.max(1);
    let nd = nd.max((PLANT_DELAY + 1).saturating_sub(size));
    (nd, nd + size - 1)
}

struct Options {
    values: Vec<Vec<usize>>,
    samples: usize,
    warmup: usize,
    repeats: usize,
    out: PathBuf,
}

fn parse_list(option: &str, text: &str) -> Result<Vec<usize>, String> {
    text.split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| match t.trim().parse::<usize>() {
            Ok(v) if v > 0 => Ok(v),
            _ => Err(format!("--{option}: {t:?} is not a positive integer")),
        })
        .collect()
}

fn parse_options() -> Result<Options, String> {
    let mut o = Options {
        values: SWEEPS.iter().map(|s| s.defaults.to_vec()).collect(),
        samples: 10_000,
        warmup: 2000,
        repeats: 5,
        out: PathBuf::from("out/scaling"),
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let name = flag
            .strip_prefix("--")
            .ok_or_else(|| format!("unexpected argument {flag:?}"))?;
        let value = args.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let count = |v: &str| -> Result<usize, String> {
            match v.parse::<usize>() {
                Ok(n) if n > 0 => Ok(n),
                _ => Err(format!("{flag}: {v:?} is not a positive integer")),
            }
        };
        match name {
            "samples" => o.samples = count(&value)?,
            "warmup" => o.warmup = value.parse().map_err(|_| format!("{flag}: {value:?}"))?,
            "repeats" => o.repeats = count(&value)?,
            "out" => o.out = PathBuf::from(value),
            _ => {
                let i = SWEEPS
                    .iter()
                    .position(|s| s.option == name)
                    .ok_or_else(|| format!("unknown option {flag}"))?;
                o.values[i] = parse_list(name, &value)?;
            }
        }
    }
    Ok(o)
}

/// Median of a slice, sorting it in place.
fn median(t: &mut [u64]) -> u64 {
    t.sort_unstable();
    t[t.len() / 2]
}

/// The CPU time the clock reads of one timed sample add (median of empty
/// pairs), in ns.
fn clock_overhead(buf: &mut [u64]) -> u64 {
    for slot in buf.iter_mut() {
        let start = thread_cpu_ns();
        *slot = black_box(thread_cpu_ns()) - start;
    }
    median(buf)
}

/// The figures a sweep fits, per point.
const FIGURES: [&str; 3] = ["median", "learning median", "mean"];

/// One run's figures, CPU ns per step.
#[derive(Clone, Copy)]
struct Run {
    /// [`FIGURES`]: median of every timed step, median of the steps that
    /// updated the identifier (no `ADAPTATION_FROZEN`), mean.
    figures: [f64; 3],
    p99: f64,
    /// Share of timed steps with `ADAPTATION_FROZEN` (the identifier not
    /// updated: too little excitation, bad data, a rejected model).
    frozen: f64,
    /// Union of the timed steps' `StepOutput::flags`.
    flags: u32,
    /// Share of timed steps with a fallback (`fallback_level > 0`).
    fallbacks: f64,
}

/// One run: warm-up, then every timed step's CPU time less the clock's
/// overhead; `learning` collects the steps that updated the identifier.
fn run(
    scenario: &Scenario,
    o: &Options,
    overhead: u64,
    buf: &mut [u64],
    learning: &mut Vec<u64>,
) -> Result<Run, Box<dyn Error>> {
    let mut lp = ClosedLoop::try_new(scenario)?;
    for _ in 0..o.warmup {
        black_box(lp.step());
    }
    learning.clear();
    let (mut flags, mut fallbacks) = (0, 0usize);
    for slot in buf.iter_mut() {
        let start = thread_cpu_ns();
        let out = black_box(lp.step());
        *slot = (thread_cpu_ns() - start).saturating_sub(overhead);
        flags |= out.flags;
        fallbacks += usize::from(out.fallback_level > 0);
        if out.flags & flags::ADAPTATION_FROZEN == 0 {
            learning.push(*slot);
        }
    }
    let n = buf.len() as f64;
    let mean = buf.iter().sum::<u64>() as f64 / n;
    let learned = learning.len() as f64;
    let learning_median = if learning.is_empty() {
        f64::NAN
    } else {
        median(learning) as f64
    };
    Ok(Run {
        figures: [median(buf) as f64, learning_median, mean],
        p99: buf[(buf.len() - 1) * 99 / 100] as f64,
        frozen: 1.0 - learned / n,
        flags,
        fallbacks: fallbacks as f64 / n,
    })
}

/// `ln t = ln c + α ln x` by least squares over `points`; returns `(α, c)`.
fn fit_power(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, t)| (a + x.ln(), b + t.ln()));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), &(x, t)| {
        let dx = x.ln() - mx;
        (a + dx * (t.ln() - my), b + dx * dx)
    });
    let alpha = sxy / sxx;
    (alpha, (my - alpha * mx).exp())
}

/// A power law fitted over the upper part of a sweep.
struct Fit {
    /// The fit takes the points from this threshold (`√(x_min·x_max)`) on;
    /// `first` is the smallest of them, `to` the largest (`x_max`).
    from: f64,
    first: f64,
    to: f64,
    points: usize,
    alpha: f64,
    c: f64,
    /// Of the relative residuals `t / (c·x^α) − 1` inside the range.
    rms: f64,
    worst: f64,
    /// `Δ ln t / Δ ln x` between the two largest sizes.
    top_slope: f64,
}

impl Fit {
    /// The fit of `(x, t)`, sorted by `x`; `None` with fewer than two points
    /// in the upper part or a non-positive time.
    fn upper(xt: &[(f64, f64)]) -> Option<Fit> {
        let (lo, hi) = (xt.first()?.0, xt.last()?.0);
        let from = (lo * hi).sqrt();
        let upper: Vec<(f64, f64)> = xt.iter().copied().filter(|p| p.0 >= from).collect();
        if upper.len() < 2 || upper.iter().any(|p| p.1 <= 0.0 || p.0 <= 0.0) {
            return None;
        }
        let (alpha, c) = fit_power(&upper);
        let res: Vec<f64> = upper
            .iter()
            .map(|&(x, t)| t / (c * x.powf(alpha)) - 1.0)
            .collect();
        let [a, b] = [upper[upper.len() - 2], upper[upper.len() - 1]];
        Some(Fit {
            from,
            first: upper[0].0,
            to: hi,
            points: upper.len(),
            alpha,
            c,
            rms: (res.iter().map(|r| r * r).sum::<f64>() / res.len() as f64).sqrt(),
            worst: res.iter().fold(0.0f64, |m, r| m.max(r.abs())),
            top_slope: (b.1 / a.1).ln() / (b.0 / a.0).ln(),
        })
    }

    fn residual(&self, x: f64, t: f64) -> f64 {
        t / (self.c * x.powf(self.alpha)) - 1.0
    }

    fn law(&self, symbol: &str) -> String {
        format!(
            "∝ {symbol}^{:.2} over {symbol} {:.0}..{:.0} ({} points; residual rms {:.1} %, max {:.1} %; slope between the two largest {:.2})",
            self.alpha,
            self.first,
            self.to,
            self.points,
            100.0 * self.rms,
            100.0 * self.worst,
            self.top_slope
        )
    }

    /// The fitted line's ends, in log10 for the plot.
    fn line(&self) -> (Vec<f64>, Vec<f64>) {
        let ends = [self.first, self.to];
        (
            ends.iter().map(|x| x.log10()).collect(),
            ends.iter()
                .map(|&x| (self.c * x.powf(self.alpha)).log10())
                .collect(),
        )
    }
}

/// `t ≈ t₀ + c·x^β` over every point of a sweep: `t₀` the part of the step
/// the parameter leaves alone, `β` the growth of the rest, which the
/// log-log line of [`Fit`] understates while `t₀` dominates.
struct Growth {
    t0: f64,
    c: f64,
    beta: f64,
    points: usize,
    rms: f64,
    worst: f64,
}

/// The grid of [`Growth::fit`]'s `β`, in hundredths.
const BETA_GRID: std::ops::RangeInclusive<u32> = 5..=400;

impl Growth {
    /// Least squares in the relative residuals `(t₀ + c·x^β − t) / t`, with
    /// `t₀, c ≥ 0`: for each `β` of [`BETA_GRID`] the best `(t₀, c)` (two
    /// normal equations), then the best `β`. `None` with fewer than three
    /// points.
    fn fit(xt: &[(f64, f64)]) -> Option<Growth> {
        if xt.len() < 3 {
            return None;
        }
        let residuals = |t0: f64, c: f64, beta: f64| {
            xt.iter()
                .map(move |&(x, t)| (t0 + c * x.powf(beta)) / t - 1.0)
        };
        let mut best: Option<Growth> = None;
        for k in BETA_GRID {
            let beta = f64::from(k) / 100.0;
            let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for &(x, t) in xt {
                // Rows (1/t, x^β/t) against the target 1.
                let (u, v) = (1.0 / t, x.powf(beta) / t);
                s11 += u * u;
                s12 += u * v;
                s22 += v * v;
                r1 += u;
                r2 += v;
            }
            let det = s11 * s22 - s12 * s12;
            let (mut t0, mut c) = ((r1 * s22 - r2 * s12) / det, (s11 * r2 - s12 * r1) / det);
            if !(t0 >= 0.0 && c >= 0.0) {
                // The bound that binds: one term alone.
                (t0, c) = if r2 * r2 / s22 > r1 * r1 / s11 {
                    (0.0, r2 / s22)
                } else {
                    (r1 / s11, 0.0)
                };
            }
            let ss: f64 = residuals(t0, c, beta).map(|r| r * r).sum();
            let rms = (ss / xt.len() as f64).sqrt();
            if best.as_ref().map_or(true, |b| rms < b.rms) {
                let worst = residuals(t0, c, beta).fold(0.0f64, |m, r| m.max(r.abs()));
                best = Some(Growth {
                    t0,
                    c,
                    beta,
                    points: xt.len(),
                    rms,
                    worst,
                });
            }
        }
        best
    }

    fn law(&self, symbol: &str) -> String {
        let edge = if [BETA_GRID.start(), BETA_GRID.end()]
            .contains(&&((self.beta * 100.0).round() as u32))
            || self.c == 0.0
        {
            " (β at the grid's edge or no growth term: not determined)"
        } else {
            ""
        };
        format!(
            "≈ {:.2} µs + {:.3e} µs·{symbol}^{:.2} over all {} points (residual rms {:.1} %, max {:.1} %){edge}",
            self.t0,
            self.c,
            self.beta,
            self.points,
            100.0 * self.rms,
            100.0 * self.worst
        )
    }
}

/// One measured point of a sweep, µs per step. The runs of a point repeat
/// the same deterministic loop (the plant's noise is seeded), so they differ
/// only by what the machine adds (other jobs' cache and core contention
/// slow a run, nothing speeds it): each time is the smallest over the runs.
struct Point {
    x: f64,
    figures: [f64; 3],
    p99: f64,
    /// (largest − smallest run median) / smallest.
    spread: f64,
    frozen: f64,
    fallbacks: f64,
    flags: u32,
}

impl Point {
    fn of(x: f64, runs: &[Run]) -> Point {
        let least = |f: &dyn Fn(&Run) -> f64| runs.iter().map(f).fold(f64::INFINITY, f64::min);
        let most = runs.iter().map(|r| r.figures[0]).fold(0.0, f64::max);
        let median = least(&|r| r.figures[0]);
        Point {
            x,
            figures: [0, 1, 2].map(|k| least(&|r| r.figures[k]) * 1e-3),
            p99: least(&|r| r.p99) * 1e-3,
            spread: (most - median) / median.max(1.0),
            frozen: runs[0].frozen,
            fallbacks: runs[0].fallbacks,
            flags: runs.iter().fold(0, |f, r| f | r.flags),
        }
    }
}

fn main() {
    if let Err(e) = scaling() {
        eprintln!("scaling: {e}");
        std::process::exit(1);
    }
}

fn scaling() -> Result<(), Box<dyn Error>> {
    let o = parse_options()?;
    let set = chapter5()?;
    // Every (sweep, value) scenario, checked by the controller before any
    // timing so that a bad size fails fast.
    let mut jobs: Vec<(usize, usize, Scenario)> = Vec::new();
    for (i, sweep) in SWEEPS.iter().enumerate() {
        let mut values = o.values[i].clone();
        values.sort_unstable();
        values.dedup();
        for v in values {
            let mut s = set.get(sweep.base)?.clone();
            (sweep.apply)(&mut s.control, v);
            ClosedLoop::try_new(&s)
                .map_err(|e| format!("--{} {v}: configuration refused: {e}", sweep.option))?;
            jobs.push((i, v, s));
        }
    }
    let mut buf = vec![0u64; o.samples];
    let mut learning = Vec::with_capacity(o.samples);
    let mut runs: Vec<Vec<Run>> = vec![Vec::with_capacity(o.repeats); jobs.len()];
    let mut overheads = Vec::with_capacity(o.repeats);
    for _ in 0..o.repeats {
        let overhead = clock_overhead(&mut buf);
        overheads.push((overhead, buf[buf.len() / 10], buf[buf.len() * 9 / 10]));
        for ((_, _, s), result) in jobs.iter().zip(runs.iter_mut()) {
            result.push(run(s, &o, overhead, &mut buf, &mut learning)?);
        }
    }
    println!(
        "per-sample step CPU time (CLOCK_THREAD_CPUTIME_ID), {} timed samples after {} untimed, \
         {} runs per point; clock overhead subtracted per round, median (p10..p90) ns: {}",
        o.samples,
        o.warmup,
        o.repeats,
        overheads
            .iter()
            .map(|(m, a, b)| format!("{m} ({a}..{b})"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut csv = String::from(
        "parameter,base,value,median_us,learning_median_us,mean_us,p99_us,spread,frozen_share,fallback_share,flags\n",
    );
    let mut plotted = Vec::new();
    for (i, sweep) in SWEEPS.iter().enumerate() {
        let pts: Vec<Point> = jobs
            .iter()
            .zip(&runs)
            .filter(|(job, _)| job.0 == i)
            .map(|(job, r)| Point::of(job.1 as f64, r))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let series = |k: usize| -> Vec<(f64, f64)> {
            pts.iter()
                .map(|p| (p.x, p.figures[k]))
                .filter(|p| p.1.is_finite())
                .collect()
        };
        let fits = [0, 1, 2].map(|k| Fit::upper(&series(k)));
        let growth = [0, 1, 2].map(|k| Growth::fit(&series(k)));
        println!("\n{} ({}):", sweep.symbol, sweep.base);
        for ((name, fit), growth) in FIGURES.iter().zip(&fits).zip(&growth) {
            let law = fit.as_ref().map_or(
                "no fit (fewer than 2 points in the upper half)".into(),
                |f| f.law(sweep.symbol),
            );
            let grows = growth
                .as_ref()
                .map_or("no fit".into(), |g| g.law(sweep.symbol));
            println!("  {name:<15} t {law}");
            println!("  {:<15} t {grows}", "");
        }
        println!(
            "| {} | median µs | residual | learning median µs | residual | mean µs | residual | p99 µs | spread of run medians (max/min − 1) | frozen share | fallback share | flags seen |",
            sweep.symbol
        );
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for p in &pts {
            let mut row = format!("| {} ", p.x);
            for (fit, t) in fits.iter().zip(p.figures) {
                let r = match fit {
                    Some(f) if p.x >= f.from => format!("{:+.1} %", 100.0 * f.residual(p.x, t)),
                    Some(f) => format!("({:+.0} %)", 100.0 * f.residual(p.x, t)),
                    None => "-".into(),
                };
                write!(row, "| {t:.2} | {r} ")?;
            }
            println!(
                "{row}| {:.1} | {:.0} % | {:.2} | {:.3} | {:#x} |",
                p.p99,
                100.0 * p.spread,
                p.frozen,
                p.fallbacks,
                p.flags
            );
            let [median, learn, mean] = p.figures;
            writeln!(
                csv,
                "{},{},{},{median:.4},{learn:.4},{mean:.4},{:.4},{:.4},{:.4},{:.4},{}",
                sweep.option, sweep.base, p.x, p.p99, p.spread, p.frozen, p.fallbacks, p.flags
            )?;
        }
        let title = format!(
            "{} ({}): {}",
            sweep.symbol,
            sweep.base,
            FIGURES
                .iter()
                .zip(&fits)
                .filter_map(|(n, f)| f.as_ref().map(|f| format!("{n} ∝ x^{:.2}", f.alpha)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let lx: Vec<f64> = pts.iter().map(|p| p.x.log10()).collect();
        let lt = [0, 1, 2].map(|k| pts.iter().map(|p| p.figures[k].log10()).collect::<Vec<_>>());
        let lines = fits.map(|f| f.map(|f| (f.alpha, f.line())));
        plotted.push((title, sweep.symbol, lx, lt, lines));
    }
    let panels: Vec<Panel> = plotted
        .iter()
        .map(|(title, symbol, lx, lt, lines)| {
            let mut p = Panel::new(title, &format!("log10 {symbol}"), "log10 µs per step");
            for (k, (name, t)) in FIGURES.iter().zip(lt).enumerate() {
                p.series
                    .push(Series::new(name, lx, t, Stroke::Solid).coloured(colour(k)));
            }
            for (k, line) in lines.iter().enumerate() {
                if let Some((alpha, (fx, ft))) = line {
                    let label = format!("fit ∝ x^{alpha:.2}");
                    p.series
                        .push(Series::new(&label, fx, ft, Stroke::Dashed).coloured(colour(k)));
                }
            }
            p
        })
        .collect();
    std::fs::create_dir_all(&o.out)?;
    std::fs::write(o.out.join("scaling.csv"), csv)?;
    let svg = figure(
        "controller step CPU time against structure (log-log)",
        &panels,
    )?;
    std::fs::write(o.out.join("scaling.svg"), svg)?;
    println!("\nwrote {}/scaling.csv and scaling.svg", o.out.display());
    Ok(())
}
