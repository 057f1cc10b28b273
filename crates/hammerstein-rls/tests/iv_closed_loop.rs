//! Instrumental variables against least squares on closed-loop data (issue
//! 15 item 1): a second-order and an inverse-response plant behind a static
//! map, under a fixed PI controller, white output noise of 1 % of the output
//! range. The equation-error LS estimate is biased (the noise enters the
//! regressor through `y(k−i)` and, in closed loop, through `u`); the IV
//! estimate's error shrinks with the number of samples. The figures are
//! printed (`cargo test -- --nocapture`).

mod support;

use hammerstein_rls::{
    BiasStatus, CovarianceBound, Estimator, FhIdentifier, IdentifierSettings, RlsSettings,
    Structure,
};
use support::Rng;
use ts_fuzzy::Partition;

/// A plant `x(k) = Σ a_i x(k−i) + Σ b_j f(u(k−nd−j))` with `Σb = 1 − Σa`
/// and `f` piecewise linear through `(c_s, D_TRUE[s])` on the model's
/// partition: the model class holds the truth, so both errors can reach 0.
struct Plant {
    name: &'static str,
    a: [f64; 2],
    b: [f64; 2],
    nd: usize,
    /// PI gains (proportional, integral) that keep the loop stable.
    kp: f64,
    ki: f64,
}

const D_TRUE: [f64; 5] = [0.0, 0.15, 0.4, 0.7, 1.0];
/// 1 % of the output range [0, 1].
const NOISE: f64 = 0.01;
const CHECKPOINTS: [usize; 3] = [2000, 8000, 32000];
const SEEDS: u64 = 4;
/// Amplitude of a dither added to the PI output, levels held 3–8 samples:
/// excitation from outside the loop (independent of the noise).
const DITHER: f64 = 0.1;

const PLANTS: [Plant; 2] = [
    // Poles 0.75 ± 0.37i.
    Plant {
        name: "second order",
        a: [1.5, -0.7],
        b: [0.1, 0.1],
        nd: 0,
        kp: 0.3,
        ki: 0.1,
    },
    // Poles 0.6 ± 0.2i, zero at 3: the step response starts the wrong way.
    Plant {
        name: "inverse response",
        a: [1.2, -0.4],
        b: [-0.1, 0.3],
        nd: 1,
        kp: 0.1,
        ki: 0.05,
    },
];

fn partition() -> Partition {
    Partition::uniform(0.0, 1.0, D_TRUE.len()).unwrap()
}

fn f_true(p: &Partition, u: f64) -> f64 {
    let m = p.membership(u);
    m.weights[0] * D_TRUE[m.index] + m.weights[1] * D_TRUE[m.index + 1]
}

fn identifier(plant: &Plant, estimator: Estimator) -> FhIdentifier {
    let settings = IdentifierSettings {
        rls: RlsSettings {
            lambda: 1.0,
            // A vague prior: its pull toward θ = 0 is below the errors checked.
            p0: 1e6,
            covariance_bound: CovarianceBound::Diagonal { p_max: 1e6 },
            ..RlsSettings::default()
        },
        estimator,
        ..IdentifierSettings::default()
    };
    let s = Structure {
        na: 2,
        nb: 2,
        nd: plant.nd,
    };
    FhIdentifier::new(partition(), s, settings).unwrap()
}

/// `(parameter error, static-map error)`: the largest deviation of `a, b`
/// and of `d` from the truth.
fn errors(id: &FhIdentifier, plant: &Plant) -> (f64, f64) {
    let dev = |x: &[f64], t: &[f64]| {
        x.iter()
            .zip(t)
            .fold(0.0f64, |m, (x, t)| m.max((x - t).abs()))
    };
    let p = dev(id.a(), &plant.a).max(dev(id.b(), &plant.b));
    (p, dev(id.d(), &D_TRUE))
}

/// The loop: at sample `k` the identifiers see `(u(k−1), y(k))`, then the PI
/// controller sets `u(k)` from `r(k) − y(k)`. The reference holds levels
/// uniform on [0.1, 0.9] for 20–100 samples. Returns, per checkpoint,
/// the errors of LS and IV, and whether IV was in use at the end.
fn run(plant: &Plant, noise: f64, seed: u64) -> (Vec<[(f64, f64); 2]>, bool) {
    let p = partition();
    let mut rng = Rng(seed);
    let mut ids = [
        identifier(plant, Estimator::LeastSquares),
        identifier(plant, Estimator::InstrumentalVariables),
    ];
    let n = *CHECKPOINTS.last().unwrap();
    let mut x = [0.0f64; 2];
    let mut u = vec![0.0f64; n + 1];
    let (mut r, mut hold, mut e_prev, mut pi) = (0.5, 0usize, 0.0, 0.0);
    let (mut dither, mut dither_hold) = (0.0, 0usize);
    let mut out = Vec::new();
    let mut iv_used = false;
    for k in 0..n {
        let y = x[0] + noise * rng.normal();
        let u_prev = if k > 0 { u[k - 1] } else { 0.0 };
        for (i, id) in ids.iter_mut().enumerate() {
            let rep = id.update(u_prev, y).unwrap();
            if i == 1 {
                iv_used = rep.bias == BiasStatus::Instrumental;
            }
        }
        if hold == 0 {
            r = 0.1 + 0.8 * rng.uniform();
            hold = rng.int(20, 100);
        }
        hold -= 1;
        let e = r - y;
        if dither_hold == 0 {
            dither = DITHER * (2.0 * rng.uniform() - 1.0);
            dither_hold = rng.int(3, 8);
        }
        dither_hold -= 1;
        pi = (pi + plant.kp * (e - e_prev) + plant.ki * e).clamp(0.0, 1.0);
        u[k] = (pi + dither).clamp(0.0, 1.0);
        e_prev = e;
        // x(k+1) from x(k), x(k−1) and u(k−nd), u(k−nd−1).
        let uj = |j: usize| (k + 1).checked_sub(j + plant.nd).map_or(0.0, |t| u[t]);
        let next = plant.a[0] * x[0]
            + plant.a[1] * x[1]
            + plant.b[0] * f_true(&p, uj(1))
            + plant.b[1] * f_true(&p, uj(2));
        x = [next, x[0]];
        if CHECKPOINTS.contains(&(k + 1)) {
            out.push([errors(&ids[0], plant), errors(&ids[1], plant)]);
        }
    }
    (out, iv_used)
}

/// Errors at each checkpoint averaged over the seeds: `[LS, IV]`.
fn averaged(plant: &Plant, noise: f64) -> Vec<[(f64, f64); 2]> {
    let mut sum = vec![[(0.0, 0.0); 2]; CHECKPOINTS.len()];
    for seed in 0..SEEDS {
        let (e, iv_used) = run(plant, noise, 1000 + seed);
        assert!(iv_used, "{}: IV not in use at the end", plant.name);
        for (s, e) in sum.iter_mut().zip(e) {
            for m in 0..2 {
                s[m].0 += e[m].0 / SEEDS as f64;
                s[m].1 += e[m].1 / SEEDS as f64;
            }
        }
    }
    sum
}

#[test]
fn iv_is_consistent_in_closed_loop_where_least_squares_is_biased() {
    for plant in &PLANTS {
        let e = averaged(plant, NOISE);
        for (n, [ls, iv]) in CHECKPOINTS.iter().zip(&e) {
            println!(
                "{:16} N = {n:5}: parameter error LS {:.4} IV {:.4}; static-map error LS {:.4} IV {:.4}",
                plant.name, ls.0, iv.0, ls.1, iv.1
            );
        }
        let (first, last) = (e[0], e[e.len() - 1]);
        let [ls0, iv0] = first;
        let [ls, iv] = last;
        assert!(
            iv.0 < 0.5 * iv0.0,
            "{}: IV parameter error does not shrink",
            plant.name
        );
        assert!(
            iv.1 < 0.5 * iv0.1,
            "{}: IV static-map error does not shrink",
            plant.name
        );
        assert!(
            iv.0 < ls.0 && iv.1 < ls.1,
            "{}: IV not below LS",
            plant.name
        );
        // LS stays biased: at N = 32k its error is still most of that at 2k
        // (a consistent estimator's would be near a quarter of it).
        assert!(
            ls.0 > 0.5 * ls0.0,
            "{}: LS parameter error shrinks",
            plant.name
        );
    }
}

#[test]
fn without_noise_both_agree_with_the_truth() {
    for plant in &PLANTS {
        let (e, iv_used) = run(plant, 0.0, 7);
        assert!(iv_used, "{}: IV not in use", plant.name);
        let [ls, iv] = e[1];
        println!(
            "{:16} noise 0, N = 8000: parameter error LS {:.2e} IV {:.2e}; static-map error LS {:.2e} IV {:.2e}",
            plant.name, ls.0, iv.0, ls.1, iv.1
        );
        for (what, err) in [("LS", ls), ("IV", iv)] {
            assert!(
                err.0 < 1e-4 && err.1 < 1e-4,
                "{}: {what} {err:?}",
                plant.name
            );
        }
    }
}
