//! Plants and faults beyond chapter 5: the controller, with its defaults, on
//! other nonlinearities, second-order and inverse-response dynamics, unknown
//! dead time, a drifting gain, measurement noise and sensor dropouts.
//!
//! ```text
//! cargo run --release -p fhgpc-sim --example robustness [SEEDS]
//! ROBUSTNESS_TRACE="sqrt, noise 0.01" cargo run --release -p fhgpc-sim --example robustness 1
//! ```
//!
//! The second form also prints, every 25 samples of the named case (seed 1,
//! or `ROBUSTNESS_SEED`), the set point, output, input, `v`, the flags and
//! the model in use. `ROBUSTNESS_CASE="<part of a name>"` runs only the
//! cases whose name contains it.
//!
//! Every case is a Hammerstein plant `y = B(q)/A(q) q^-(1+delay) f(u) + noise`
//! with unity static gain of the linear part, driven through a sequence of
//! set-point levels spread over the reachable output range. A level counts
//! as settled when the mean |e| over its last 100 samples is below 2 % of
//! that range. The table gives, per case, the settled fraction of the levels
//! in the second half of the run, the mean |e| there relative to the range,
//! and the worst seed. Nothing here is tuned per case beyond what a user
//! states about the plant: model orders, known or bounded dead time,
//! actuator limits.

use fhgpc::{Config, Controller, Quality, StepInput};
use fhgpc_sim::GaussianNoise;

/// The static nonlinearity of a case.
type Map = fn(f64) -> f64;

struct Case {
    name: &'static str,
    f: Map,
    /// `x(k) = Σ alpha_i x(k−i) + Σ beta_j v(k−1−delay−j)`, scaled to unity
    /// static gain.
    alpha: &'static [f64],
    /// Numerator shape (scaled so that Σβ = 1 − Σα).
    beta_shape: &'static [f64],
    delay: usize,
    noise: f64,
    /// Probability per sample that the measurement is lost (NaN).
    dropout: f64,
    /// Outages: every `.0` samples the measurement is lost for `.1` samples
    /// (quality BAD).
    outage: Option<(usize, usize)>,
    /// Gain multiplier of the plant at sample k over a run of n samples.
    drift: fn(usize, usize) -> f64,
    /// What the user tells the controller: `na`, `nb`, `nd`, `nd_max`.
    orders: (usize, usize, usize, usize),
}

fn steady(_: usize, _: usize) -> f64 {
    1.0
}

fn gain_ramp(k: usize, n: usize) -> f64 {
    // The gain rises by 50 % over the run (a fall would take the upper set
    // points out of reach).
    1.0 + 0.5 * k as f64 / n as f64
}

fn gain_fall(k: usize, n: usize) -> f64 {
    // The set points are scaled by the lowest gain of the run, so all stay
    // within reach.
    1.0 - 0.25 * k as f64 / n as f64
}

fn sqrt_map(u: f64) -> f64 {
    u.max(0.0).sqrt()
}

fn sigmoid(u: f64) -> f64 {
    let s = |x: f64| 1.0 / (1.0 + (-8.0 * (x - 0.5)).exp());
    (s(u) - s(0.0)) / (s(1.0) - s(0.0))
}

fn convex(u: f64) -> f64 {
    ((3.0 * u).exp() - 1.0) / (3f64.exp() - 1.0)
}

fn decreasing(u: f64) -> f64 {
    1.0 - u.powf(1.5)
}

fn dead_zone(u: f64) -> f64 {
    ((u - 0.15) / 0.85).max(0.0)
}

fn linear(u: f64) -> f64 {
    u
}

const FIRST: &[f64] = &[0.96];
const SECOND: &[f64] = &[1.85, -0.855]; // poles 0.95 and 0.9
const ONE_TAP: &[f64] = &[1.0];
const TWO_TAPS: &[f64] = &[1.0, 0.5];
const INVERSE: &[f64] = &[-1.5, 2.5]; // zero at z = 1.67: inverse response

fn cases() -> Vec<Case> {
    let base = Case {
        name: "",
        f: sqrt_map,
        alpha: FIRST,
        beta_shape: ONE_TAP,
        delay: 3,
        noise: 0.0,
        dropout: 0.0,
        outage: None,
        drift: steady,
        orders: (1, 2, 3, 3),
    };
    let second = |name, f: Map| Case {
        name,
        f,
        alpha: SECOND,
        beta_shape: TWO_TAPS,
        delay: 2,
        orders: (2, 3, 2, 2),
        ..base
    };
    vec![
        Case {
            name: "sqrt, 1st order",
            ..base
        },
        Case {
            name: "sigmoid, 1st order",
            f: sigmoid,
            ..base
        },
        Case {
            name: "convex, 1st order",
            f: convex,
            ..base
        },
        Case {
            name: "decreasing, 1st order",
            f: decreasing,
            ..base
        },
        Case {
            name: "dead zone, 1st order",
            f: dead_zone,
            ..base
        },
        second("sqrt, 2nd order", sqrt_map),
        second("sigmoid, 2nd order", sigmoid),
        Case {
            name: "linear, inverse response",
            f: linear,
            beta_shape: INVERSE,
            ..second("", linear)
        },
        Case {
            name: "sqrt, inverse response",
            beta_shape: INVERSE,
            ..second("", sqrt_map)
        },
        Case {
            name: "sqrt, dead time 7 in 0..15",
            delay: 7,
            orders: (1, 2, 0, 15),
            ..base
        },
        Case {
            name: "sqrt, dead time 5 not told (nd 0)",
            delay: 5,
            orders: (1, 2, 0, 0),
            ..base
        },
        Case {
            name: "sqrt, gain drifts -25 %",
            drift: gain_fall,
            ..base
        },
        Case {
            name: "sqrt, gain drifts +50 %",
            drift: gain_ramp,
            ..base
        },
        Case {
            name: "sqrt, noise 0.01",
            noise: 0.01,
            ..base
        },
        Case {
            name: "convex, noise 0.01",
            f: convex,
            noise: 0.01,
            ..base
        },
        Case {
            name: "sqrt, 2nd order, noise 0.01",
            noise: 0.01,
            ..second("", sqrt_map)
        },
        Case {
            name: "linear, inverse response, noise 0.005",
            f: linear,
            beta_shape: INVERSE,
            noise: 0.005,
            ..second("", linear)
        },
        Case {
            name: "sigmoid, 2nd order, dead time 4 in 0..10, noise 0.005",
            delay: 4,
            noise: 0.005,
            orders: (2, 3, 0, 10),
            ..second("", sigmoid)
        },
        Case {
            name: "sqrt, dropouts 5 %",
            dropout: 0.05,
            ..base
        },
        Case {
            name: "sqrt, outage 60 of every 700",
            outage: Some((700, 60)),
            ..base
        },
        Case {
            name: "sigmoid, noise + dropouts",
            f: sigmoid,
            noise: 0.005,
            dropout: 0.02,
            ..base
        },
    ]
}

const LEVEL_SAMPLES: usize = 400;
const LEVELS: [f64; 12] = [
    0.5, 0.2, 0.8, 0.35, 0.65, 0.1, 0.9, 0.3, 0.7, 0.45, 0.15, 0.85,
];

struct Outcome {
    settled: usize,
    levels: usize,
    mean_abs_e: f64,
}

fn run(case: &Case, seed: u64) -> Outcome {
    let (na, nb, nd, nd_max) = case.orders;
    let cfg = Config {
        na,
        nb,
        nd,
        nd_max,
        hp: 15,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.1,
        ..Config::default()
    };
    let mut c = Controller::new(cfg).expect("valid configuration");
    let (lo, hi) = {
        let (a, b) = ((case.f)(0.0), (case.f)(1.0));
        (a.min(b), a.max(b))
    };
    let span = hi - lo;
    let sum_alpha: f64 = case.alpha.iter().sum();
    let sum_shape: f64 = case.beta_shape.iter().sum();
    let beta: Vec<f64> = case
        .beta_shape
        .iter()
        .map(|b| b * (1.0 - sum_alpha) / sum_shape)
        .collect();
    let mut x_hist = vec![0.0; case.alpha.len()];
    let v0 = (case.f)(0.0);
    let mut v_hist = vec![v0; case.delay + beta.len() + 1];
    // Start at rest at the output of u = 0.
    x_hist.iter_mut().for_each(|x| *x = v0);
    let trace = std::env::var("ROBUSTNESS_TRACE").ok();
    let trace_seed: u64 = std::env::var("ROBUSTNESS_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut noise = GaussianNoise::new(case.noise, seed);
    let mut coin = Coin(seed ^ 0x9e37_79b9_7f4a_7c15);
    let n = LEVELS.len() * LEVEL_SAMPLES;
    let reach = (0..n).map(|k| (case.drift)(k, n)).fold(1.0, f64::min);
    let mut u = 0.0;
    let (mut settled, mut levels, mut sum_e, mut count) = (0, 0, 0.0, 0);
    let mut level_e = 0.0;
    for k in 0..n {
        let level = k / LEVEL_SAMPLES;
        let r = lo + span * reach * LEVELS[level];
        // Plant: v(k−1) enters; x(k) from the past.
        v_hist.rotate_right(1);
        v_hist[0] = (case.drift)(k, n) * (case.f)(u) + (1.0 - (case.drift)(k, n)) * v0;
        let x = case
            .alpha
            .iter()
            .zip(&x_hist)
            .map(|(a, x)| a * x)
            .sum::<f64>()
            + beta
                .iter()
                .enumerate()
                .map(|(j, b)| b * v_hist[case.delay + j])
                .sum::<f64>();
        x_hist.rotate_right(1);
        x_hist[0] = x;
        let lost = (case.dropout > 0.0 && coin.next() < case.dropout)
            || case
                .outage
                .is_some_and(|(every, length)| k % every >= every - length);
        let y = x + noise.sample();
        let input = StepInput {
            setpoint: r,
            y: if lost { f64::NAN } else { y },
            quality: if lost { Quality::Bad } else { Quality::Good },
            ..StepInput::default()
        };
        u = match c.step_ex(&input) {
            Ok(out) => out.u,
            Err(e) => e.held.u,
        };
        if trace.as_deref() == Some(case.name) && seed == trace_seed && k % 25 == 0 {
            let (a, b, d) = c.model();
            let dg = c.diagnostics();
            eprintln!(
                "{k} r {r:.3} y {y:.3} u {u:.3} v {:.3} fl {} a {:.4?} b {:.4?} d {:.3?}",
                dg.v, dg.flags, a, b, d
            );
        }
        let e = (r - x).abs() / span;
        let in_level = k % LEVEL_SAMPLES;
        if in_level >= LEVEL_SAMPLES - 100 {
            level_e += e;
        }
        if level >= LEVELS.len() / 2 {
            sum_e += e;
            count += 1;
            if in_level == LEVEL_SAMPLES - 1 {
                levels += 1;
                if level_e / 100.0 < 0.02 {
                    settled += 1;
                }
            }
        }
        if in_level == LEVEL_SAMPLES - 1 {
            level_e = 0.0;
        }
    }
    Outcome {
        settled,
        levels,
        mean_abs_e: sum_e / count as f64,
    }
}

/// Uniform draws on [0, 1) for the dropouts (xorshift64).
struct Coin(u64);

impl Coin {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    println!(
        "| case | settled (2nd half) | mean abs(e)/range | worst seed: settled, mean |\n|---|---|---|---|"
    );
    let only = std::env::var("ROBUSTNESS_CASE").ok();
    for case in cases()
        .into_iter()
        .filter(|c| only.as_deref().map_or(true, |o| c.name.contains(o)))
    {
        let outcomes: Vec<Outcome> = (1..=seeds).map(|s| run(&case, s)).collect();
        let settled: usize = outcomes.iter().map(|o| o.settled).sum();
        let levels: usize = outcomes.iter().map(|o| o.levels).sum();
        let mean = outcomes.iter().map(|o| o.mean_abs_e).sum::<f64>() / seeds as f64;
        let (worst_seed, worst) = outcomes
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.mean_abs_e.total_cmp(&b.1.mean_abs_e))
            .expect("at least one seed");
        println!(
            "| {} | {settled}/{levels} | {mean:.4} | {}: {}/{}, {:.4} |",
            case.name,
            worst_seed + 1,
            worst.settled,
            worst.levels,
            worst.mean_abs_e
        );
    }
}
