//! The chapter 5 nonlinearities sampled at 6 cores: the composed map
//! `f(f̂⁻¹(v))` deviates from `v` by at most the piecewise-linear
//! interpolation error of `f`, which is computed here independently (by a
//! golden-section search for the extremum of `f − L` on each segment; each
//! `f` has a single-signed `f''` on [0, 1], so `f − L` is unimodal there).

use fuzzy_inverse::{ExactInverse, InverseSettings};
use ts_fuzzy::Partition;

type Nonlinearity = (&'static str, fn(f64) -> f64);

fn nonlinearities() -> [Nonlinearity; 4] {
    [
        ("log_a", |u| (30.0 * u + 1.0).ln() / 3.43),
        ("exp_b", |u| u * (0.9 * u).exp()),
        ("square_c", |u| u * u + 0.5 * u),
        ("cubic", |u| u * u * u + 0.5 * u),
    ]
}

/// max over [a, b] of |f(u) − L(u)|, L the chord through (a, f(a)), (b, f(b)).
fn chord_error(f: fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (fa, fb) = (f(a), f(b));
    let gap = |u: f64| (f(u) - (fa + (fb - fa) * (u - a) / (b - a))).abs();
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (a, b);
    for _ in 0..200 {
        let (x1, x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
        if gap(x1) > gap(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    gap(0.5 * (lo + hi))
}

#[test]
fn composed_map_error_is_bounded_by_the_interpolation_error() {
    let n = 6;
    let cores: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
    for (name, f) in nonlinearities() {
        let d: Vec<f64> = cores.iter().map(|&c| f(c)).collect();
        let p = Partition::uniform(0.0, 1.0, n).unwrap();
        let inv = ExactInverse::new(p, &d, InverseSettings::default()).unwrap();
        let bound: Vec<f64> = (0..n - 1)
            .map(|i| chord_error(f, cores[i], cores[i + 1]))
            .collect();
        let (lo, hi) = (d[0], d[n - 1]);
        let mut worst = 0.0_f64;
        let m = 100_000;
        for k in 0..=m {
            let v = lo + (hi - lo) * k as f64 / m as f64;
            let r = inv.invert(v).unwrap();
            assert!(!r.clipped);
            let seg = ((r.u * (n - 1) as f64) as usize).min(n - 2);
            let dev = (f(r.u) - v).abs();
            assert!(
                dev <= bound[seg] + 1e-12,
                "{name}: v {v} u {} deviates {dev} > segment bound {}",
                r.u,
                bound[seg]
            );
            worst = worst.max(dev);
        }
        let max_bound = bound.iter().cloned().fold(0.0, f64::max);
        if name == "square_c" {
            // Closed form for a quadratic: (u − a)(u − b) peaks at h²/4.
            for b in &bound {
                assert!((b - 0.01).abs() < 1e-12, "{b}");
            }
        }
        println!("{name}: max |f(inv(v)) - v| = {worst:.6e}, interpolation error bound = {max_bound:.6e}");
        // The bound is attained (up to the v-grid), so the check is tight.
        assert!(worst > 0.99 * max_bound, "{name}: {worst} vs {max_bound}");
    }
}
