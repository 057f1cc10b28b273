//! The adaptive inverse in closed loop with a forward model: cold start,
//! re-convergence after a 20 % jump of the forward consequents, and the
//! feedback gain ξ (the seed's section 5.2.1 drift observation).

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, ExactInverse, InverseSettings};
use ts_fuzzy::{Partition, SingletonModel};

/// A deterministic uniform sequence in [0, 1) (64-bit LCG, top 53 bits).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn log_a(u: f64) -> f64 {
    (30.0 * u + 1.0).ln() / 3.43
}

fn partition() -> Partition {
    Partition::uniform(0.0, 1.0, 6).unwrap()
}

fn sampled(f: fn(f64) -> f64) -> Vec<f64> {
    partition().cores().iter().map(|&c| f(c)).collect()
}

/// max over a v-grid of the forward range of |g(v) − f⁻¹(v)|, plus |z|:
/// the distance of the whole adaptive inverse from the exact one.
fn distance(inv: &AdaptiveInverse, exact: &ExactInverse) -> f64 {
    let (lo, hi) = exact.range();
    let worst = (0..=200)
        .map(|k| {
            let v = lo + (hi - lo) * k as f64 / 200.0;
            (inv.feedforward(v).unwrap() - exact.invert(v).unwrap().u).abs()
        })
        .fold(0.0, f64::max);
    worst + inv.correction().abs()
}

/// A persistently exciting demand: random levels uniform over the range,
/// each held for `hold` samples (a multi-level random step signal).
struct Demand {
    rng: Lcg,
    hold: usize,
    k: usize,
    level: f64,
}

impl Demand {
    fn new(seed: u64, hold: usize) -> Self {
        Demand {
            rng: Lcg(seed),
            hold,
            k: 0,
            level: 0.0,
        }
    }

    /// The next demand as a fraction of the forward range.
    fn next(&mut self) -> f64 {
        if self.k % self.hold == 0 {
            self.level = self.rng.next();
        }
        self.k += 1;
        self.level
    }
}

/// One closed-loop sample: invert the demand, apply, let the forward model
/// give v for the applied input, adapt. Returns |v − f(u)|.
fn sample(inv: &mut AdaptiveInverse, f: &SingletonModel, demand: &mut Demand) -> f64 {
    let (lo, hi) = f.range();
    let v = lo + (hi - lo) * demand.next();
    let u = inv.invert(v).unwrap().u;
    let v_m = f.eval(u);
    inv.adapt(v, u, v_m).unwrap();
    (v - v_m).abs()
}

/// Samples until `distance` first stays below `tol` through sample `total`.
fn settle_count(history: &[f64], tol: f64) -> Option<usize> {
    match history.iter().rposition(|&e| e > tol) {
        None => Some(0),
        Some(k) if k + 1 < history.len() => Some(k + 1),
        Some(_) => None,
    }
}

/// The demand seeds every convergence figure is taken over: all must meet
/// the target, none is singled out.
const SEEDS: std::ops::RangeInclusive<u64> = 1..=50;

/// The 500-sample target of the issue, and its tolerance: 1 % of the input
/// range [0, 1].
const TARGET_SAMPLES: usize = 500;
const TOLERANCE: f64 = 0.01;

/// Sample counts over [`SEEDS`]: prints min / median / max and the worst
/// seed, returns the worst `(count, seed)` (`usize::MAX` if one never got
/// within the tolerance).
fn report(label: &str, counts: &[(u64, Option<usize>)]) -> (usize, u64) {
    let mut sorted: Vec<usize> = counts.iter().map(|c| c.1.unwrap_or(usize::MAX)).collect();
    sorted.sort_unstable();
    let (worst, seed) = counts
        .iter()
        .map(|&(seed, n)| (n.unwrap_or(usize::MAX), seed))
        .max()
        .unwrap();
    println!(
        "{label}: samples to within 1 % over seeds {}..={}: min {} median {} max {} (seed {seed})",
        SEEDS.start(),
        SEEDS.end(),
        sorted[0],
        sorted[sorted.len() / 2],
        worst
    );
    (worst, seed)
}

/// One cold start from θ = 0.5 everywhere: the sample count and the final
/// distance.
fn cold_start(seed: u64, hold: usize) -> (Option<usize>, f64, f64) {
    let d = sampled(log_a);
    let f = SingletonModel::new(partition(), d.clone()).unwrap();
    let exact = ExactInverse::new(partition(), &d, InverseSettings::default()).unwrap();
    let mut inv = AdaptiveInverse::new(partition(), &d, AdaptiveSettings::default()).unwrap();
    inv.set_consequents(&[0.5; 6]).unwrap();
    let mut demand = Demand::new(seed, hold);
    let history: Vec<f64> = (0..3000)
        .map(|_| {
            sample(&mut inv, &f, &mut demand);
            distance(&inv, &exact)
        })
        .collect();
    (settle_count(&history, TOLERANCE), history[0], history[2999])
}

/// From θ = 0.5 everywhere, for demands held 1 and 10 samples, over all
/// seeds. The feedback correction is what moves `u` at first (θ alone maps
/// every demand near 0.5).
///
/// What limited it before (worst 745 samples at hold 1, 932 at hold 10,
/// seeds 1–50; the crate docs give the equations):
/// - hold 1: θ_6 = 0.5 < θ_5 kept g below c_5 on the top segment, so
///   only z could push `u` into (0.8, 1] and the top set was first excited
///   at sample 742. The order projection applies θ̄_6 ≈ θ_5 (P-weighted:
///   θ_5 is the better determined), so a top demand with z > 0 reaches the
///   top set and its pairs correct θ_6.
/// - hold 10, seed 30: the few early pairs on the top set (small weight
///   μ̃_6) were shrunk towards θ_6 = 0.5 by the prior precision 1/p0 = 0.01,
///   and no demand reached the top segment again before sample 930. With
///   p0 = 1e4 those pairs fix θ_6.
#[test]
fn cold_start_converges_to_the_exact_inverse() {
    for hold in [1, 10] {
        let counts: Vec<(u64, Option<usize>)> = SEEDS
            .map(|seed| {
                let (n, first, last) = cold_start(seed, hold);
                assert!(first > 0.1, "the cold start should start far away");
                assert!(
                    last < 1e-4,
                    "seed {seed} hold {hold}: final distance {last}"
                );
                (seed, n)
            })
            .collect();
        let (worst, seed) = report(
            &format!("cold start (theta = 0.5), demand held {hold}"),
            &counts,
        );
        assert!(
            worst <= TARGET_SAMPLES,
            "hold {hold}, seed {seed}: {worst} samples"
        );
    }
}
/// Without feedback (ξ = 0) a cold start never learns: every demand maps
/// to u = 0.5, so the RLS sees a single point.
#[test]
fn cold_start_without_feedback_is_not_excited() {
    let d = sampled(log_a);
    let f = SingletonModel::new(partition(), d.clone()).unwrap();
    let exact = ExactInverse::new(partition(), &d, InverseSettings::default()).unwrap();
    let s = AdaptiveSettings {
        xi: 0.0,
        ..AdaptiveSettings::default()
    };
    let mut inv = AdaptiveInverse::new(partition(), &d, s).unwrap();
    inv.set_consequents(&[0.5; 6]).unwrap();
    let mut demand = Demand::new(1, 10);
    for _ in 0..2000 {
        sample(&mut inv, &f, &mut demand);
    }
    assert!(distance(&inv, &exact) > 0.4);
}

/// After 1000 samples from a cold start (demand held 10), the forward
/// consequents jump by `scale`; the demand then goes on with `hold`. With
/// `lagging` the antecedents follow the jumped model through a first-order
/// lag of 20 samples, as an identifier would, while the pairs come from the
/// jumped model at once; otherwise they get the new consequents at once.
/// Returns the sample count and the largest distance after the jump.
fn jump(
    settings: AdaptiveSettings,
    seed: u64,
    hold: usize,
    scale: f64,
    lagging: bool,
) -> (Option<usize>, f64) {
    let d = sampled(log_a);
    let mut f = SingletonModel::new(partition(), d.clone()).unwrap();
    let mut inv = AdaptiveInverse::new(partition(), &d, settings).unwrap();
    inv.set_consequents(&[0.5; 6]).unwrap();
    let mut demand = Demand::new(seed, 10);
    for _ in 0..1000 {
        sample(&mut inv, &f, &mut demand);
    }
    demand.hold = hold;
    let jumped: Vec<f64> = d.iter().map(|x| scale * x).collect();
    f.set_consequents(&jumped).unwrap();
    let exact = ExactInverse::new(partition(), &jumped, InverseSettings::default()).unwrap();
    let mut d_id = d.clone();
    let mut history = Vec::new();
    for _ in 0..1500 {
        if lagging {
            for (x, y) in d_id.iter_mut().zip(&jumped) {
                *x += (y - *x) / 20.0;
            }
        } else {
            d_id.copy_from_slice(&jumped);
        }
        inv.set_forward(&d_id).unwrap();
        sample(&mut inv, &f, &mut demand);
        history.push(distance(&inv, &exact));
    }
    let worst = history.iter().cloned().fold(0.0, f64::max);
    (settle_count(&history, TOLERANCE), worst)
}

/// The forward consequents jump by +20 % and −20 % after the adaptive
/// inverse has converged; antecedents refreshed at once or lagging, demand
/// held 10 or 1 samples; every seed must re-converge within 500 samples.
///
/// With the default re-anchoring every moved core resets its θ_j to c_j,
/// so while the antecedents lag, g is the exact inverse of the lagging
/// model plus the feedback correction, and it is within 1 % once the lag
/// has decayed (≈ 80–100 samples for a lag of 20). RLS then only learns
/// what the antecedents do not explain.
#[test]
fn re_converges_after_a_jump_of_the_forward_model() {
    for hold in [10, 1] {
        for scale in [1.2, 0.8] {
            for lagging in [false, true] {
                let mut largest = 0.0_f64;
                let counts: Vec<(u64, Option<usize>)> = SEEDS
                    .map(|seed| {
                        let (n, worst) =
                            jump(AdaptiveSettings::default(), seed, hold, scale, lagging);
                        largest = largest.max(worst);
                        (seed, n)
                    })
                    .collect();
                let label = format!(
                    "jump x{scale}, antecedents {}, demand held {hold}",
                    if lagging { "lagging" } else { "refreshed" }
                );
                let (worst, seed) = report(&label, &counts);
                println!("  largest distance after the jump {largest:.3e}");
                assert!(
                    worst <= TARGET_SAMPLES,
                    "{label}, seed {seed}: {worst} samples"
                );
                if lagging {
                    // The inverse really was far off after the jump.
                    assert!(largest > 0.05, "{label}: {largest}");
                }
            }
        }
    }
}

/// The update law before re-anchoring (`reanchor_tolerance = ∞`): what RLS
/// learned while the antecedents lagged has to be unlearned from data once
/// they arrive, which waits for the demand to revisit each segment. Some
/// seeds miss the target (seeds 1–50 before this crate's change: worst 670
/// samples for x0.8, 661 for x1.2; with the rest of the current law still
/// 670), which the test above therefore can detect.
#[test]
fn without_re_anchoring_a_lagging_jump_waits_for_excitation() {
    let never = AdaptiveSettings {
        reanchor_tolerance: f64::INFINITY,
        ..AdaptiveSettings::default()
    };
    let counts: Vec<(u64, Option<usize>)> = SEEDS
        .map(|seed| (seed, jump(never, seed, 10, 0.8, true).0))
        .collect();
    let (worst, _) = report(
        "jump x0.8, lagging, demand held 10, never re-anchored",
        &counts,
    );
    assert!(worst > TARGET_SAMPLES, "{worst}");
}

/// Near the exact inverse the correction obeys z(k+1) = (1 − ξ) z(k)
/// within a segment (closed form). Kicked by one actuator disturbance and
/// then left alone, a large ξ rings: count the samples until |z| < 1e-6.
#[test]
fn feedback_gain_xi_and_the_slow_drift() {
    let d = sampled(log_a);
    let f = SingletonModel::new(partition(), d.clone()).unwrap();
    let mut counts = Vec::new();
    for xi in [0.2, 0.6, 0.8, 1.0, 1.5, 1.9, 1.99] {
        let s = AdaptiveSettings {
            xi,
            ..AdaptiveSettings::default()
        };
        let mut inv = AdaptiveInverse::new(partition(), &d, s).unwrap();
        let v = f.eval(0.5);
        // One sample where the actuator delivered 0.5 + 0.01 instead of 0.5.
        let u = inv.invert(v).unwrap().u;
        inv.adapt(v, u + 0.01, f.eval(u + 0.01)).unwrap();
        let mut count = None;
        for k in 0..5000 {
            let z = inv.correction();
            if z.abs() < 1e-6 {
                count = Some(k);
                break;
            }
            let u = inv.invert(v).unwrap().u;
            inv.adapt(v, u, f.eval(u)).unwrap();
            let z_next = inv.correction();
            // u = 0.5 + z stays inside segment [0.4, 0.6] here.
            assert!(
                (z_next - (1.0 - xi) * z).abs() < 1e-14 + 1e-9 * z.abs(),
                "xi {xi}: z {z} -> {z_next}"
            );
        }
        let count = count.expect("did not settle");
        println!("xi = {xi}: correction settles to 1e-6 in {count} samples");
        counts.push((xi, count));
    }
    // Without the division by K(u) the factor would be 1 − ξ K(u): the
    // critical ξ is 2 / max K over the segments.
    let exact = ExactInverse::new(partition(), &d, InverseSettings::default()).unwrap();
    let k_max = (0..5)
        .map(|i| exact.local_gain(0.1 + 0.2 * i as f64).unwrap())
        .fold(0.0, f64::max);
    let xi_crit = 2.0 / k_max;
    println!(
        "an un-normalised correction would be unstable for xi > 2 / {k_max:.3} = {xi_crit:.3}"
    );
    // Closed form: the first segment, (ln 7 / 3.43) / 0.2.
    assert!((k_max - 7f64.ln() / 3.43 / 0.2).abs() < 1e-12);
    assert!(xi_crit > 0.6 && xi_crit < 0.8);
    let at = |x: f64| counts.iter().find(|c| c.0 == x).unwrap().1;
    // The seed's values settle fast; ξ near 2 rings for a long time.
    assert!(at(0.6) <= 20 && at(0.8) <= 20);
    assert!(at(1.99) > 20 * at(0.8));
}

/// With persistently exciting demand from a cold start, the late tracking
/// error |v − f(u)| for each ξ: no drift for any admissible ξ once θ has
/// converged (the error decays to rounding).
#[test]
fn no_late_drift_for_admissible_xi() {
    let d = sampled(log_a);
    let f = SingletonModel::new(partition(), d.clone()).unwrap();
    for xi in [0.2, 0.6, 0.8, 1.0, 1.5, 1.9] {
        let s = AdaptiveSettings {
            xi,
            ..AdaptiveSettings::default()
        };
        let mut inv = AdaptiveInverse::new(partition(), &d, s).unwrap();
        inv.set_consequents(&[0.5; 6]).unwrap();
        let mut demand = Demand::new(3, 10);
        let errors: Vec<f64> = (0..4000)
            .map(|_| sample(&mut inv, &f, &mut demand))
            .collect();
        let early = errors[..100].iter().cloned().fold(0.0, f64::max);
        let late = errors[3000..].iter().cloned().fold(0.0, f64::max);
        println!("xi = {xi}: max |v - f(u)| first 100 samples {early:.3e}, samples 3000..4000 {late:.3e}");
        assert!(late < 1e-9, "xi {xi}: late error {late}");
    }
}

/// A long run at the exact inverse with a cycling demand (the benchmark's
/// loop): rounding must neither make the covariance indefinite nor let θ
/// wander. (Before `P` was kept bit-symmetric this broke down into NaN
/// after about 2·10⁵ samples.)
#[test]
fn long_run_stays_at_the_exact_inverse() {
    let d = sampled(log_a);
    let f = SingletonModel::new(partition(), d.clone()).unwrap();
    let exact = ExactInverse::new(partition(), &d, InverseSettings::default()).unwrap();
    let mut inv = AdaptiveInverse::new(partition(), &d, AdaptiveSettings::default()).unwrap();
    let vs: Vec<f64> = (0..256)
        .map(|k| -0.05 + 1.1 * ((k * 97) % 256) as f64 / 255.0)
        .collect();
    for k in 0..300_000 {
        let v = vs[k & 255];
        let u = inv.invert(v).unwrap().u;
        let a = inv.adapt(v, u, f.eval(u)).unwrap();
        assert!(!a.covariance_reset, "reset at sample {k}");
    }
    let dist = distance(&inv, &exact);
    println!("after 3e5 samples: distance from the exact inverse {dist:.3e}");
    assert!(dist < 1e-12);
}
