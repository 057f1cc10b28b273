//! Property tests of the exact inverse against the forward model of
//! `ts-fuzzy` (an independent evaluation of `f`).

use fuzzy_inverse::{ExactInverse, InverseSettings, Shape};
use proptest::prelude::*;
use ts_fuzzy::{Partition, SingletonModel};

/// Strictly monotone models: cores with gaps in [0.05, 1], consequents with
/// steps in [0.05, 1] (so |slope| ∈ [0.05, 20]), increasing or decreasing.
fn strict_model() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..=50).prop_flat_map(|n| {
        (
            -2.0..2.0f64,
            prop::collection::vec(0.05..1.0f64, n - 1),
            -2.0..2.0f64,
            prop::collection::vec(0.05..1.0f64, n - 1),
            any::<bool>(),
        )
            .prop_map(|(c0, gaps, d0, steps, up)| {
                let mut c = vec![c0];
                let mut d = vec![d0];
                for (g, s) in gaps.iter().zip(&steps) {
                    c.push(c.last().unwrap() + g);
                    d.push(d.last().unwrap() + if up { *s } else { -*s });
                }
                (c, d)
            })
    })
}

fn any_model() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..=20).prop_flat_map(|n| {
        (
            prop::collection::vec(0.05..1.0f64, n - 1),
            // Coarse values so that ties (flat segments) occur often.
            prop::collection::vec((-4i32..=4).prop_map(|k| k as f64 * 0.25), n),
        )
            .prop_map(|(gaps, d)| {
                let mut c = vec![0.0];
                for g in gaps {
                    c.push(c.last().unwrap() + g);
                }
                (c, d)
            })
    })
}

fn build(c: &[f64], d: &[f64]) -> (ExactInverse, SingletonModel) {
    let p = Partition::new(c.to_vec()).unwrap();
    let inv = ExactInverse::new(p.clone(), d, InverseSettings::default()).unwrap();
    (inv, SingletonModel::new(p, d.to_vec()).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases::cases(512)))]

    #[test]
    fn forward_of_inverse_is_identity_in_range((c, d) in strict_model(), t in 0.0..=1.0f64) {
        let (inv, f) = build(&c, &d);
        prop_assert_eq!(inv.shape(), Shape::Strict);
        let (lo, hi) = f.range();
        let v = lo + t * (hi - lo);
        let r = inv.invert(v).unwrap();
        prop_assert!(!r.clipped);
        prop_assert!((f.eval(r.u) - v).abs() <= 1e-12, "v {} u {} f(u) {}", v, r.u, f.eval(r.u));
        // The nearest-branch policy has only one branch to choose from.
        let near = inv.invert_nearest(v, c[0] - 1.0).unwrap();
        prop_assert!((near.u - r.u).abs() <= 1e-12 && !near.clipped);
    }

    #[test]
    fn inverse_of_forward_is_identity_in_domain((c, d) in strict_model(), t in 0.0..=1.0f64) {
        let (inv, f) = build(&c, &d);
        let u = c[0] + t * (c[c.len() - 1] - c[0]);
        let r = inv.invert(f.eval(u)).unwrap();
        prop_assert!((r.u - u).abs() <= 1e-12, "u {} back {}", u, r.u);
    }

    #[test]
    fn clipping_returns_the_extreme_core_exactly((c, d) in strict_model(), excess in 1e-9..10.0f64) {
        let (inv, f) = build(&c, &d);
        let (lo, hi) = f.range();
        let n = c.len();
        let (at_hi, at_lo) = if d[n - 1] > d[0] { (c[n - 1], c[0]) } else { (c[0], c[n - 1]) };
        for (v, want) in [(hi + excess, at_hi), (lo - excess, at_lo)] {
            let r = inv.invert(v).unwrap();
            prop_assert!(r.clipped);
            prop_assert_eq!(r.u, want);
            let near = inv.invert_nearest(v, 0.0).unwrap();
            prop_assert!(near.clipped);
            prop_assert_eq!(near.u, want);
        }
        // At the bounds themselves: the core, exactly, and not clipped.
        prop_assert_eq!(inv.invert(hi).unwrap().u, at_hi);
        prop_assert!(!inv.invert(hi).unwrap().clipped);
    }

    #[test]
    fn non_monotone_results_are_in_the_domain_and_deterministic(
        (c, d) in any_model(),
        t in -0.2..1.2f64,
        s in 0.0..=1.0f64,
    ) {
        let (mut inv, f) = build(&c, &d);
        let (lo, hi) = f.range();
        let v = lo + t * (hi - lo);
        let (c0, cn) = (c[0], c[c.len() - 1]);
        let u_prev = c0 + s * (cn - c0);
        let r = inv.invert(v).unwrap();
        let near = inv.invert_nearest(v, u_prev).unwrap();
        prop_assert!(r.u >= c0 && r.u <= cn && near.u >= c0 && near.u <= cn);
        // Deterministic: same bits again, after a rebuild through other
        // consequents, and from a fresh object.
        let reversed: Vec<f64> = d.iter().rev().copied().collect();
        inv.update(&reversed).unwrap();
        inv.update(&d).unwrap();
        let (fresh, _) = build(&c, &d);
        for other in [&inv, &fresh] {
            prop_assert_eq!(other.invert(v).unwrap(), r);
            prop_assert_eq!(other.invert_nearest(v, u_prev).unwrap(), near);
        }
        // The default policy inverts a monotone model exactly where it
        // reaches v, checked with ts-fuzzy's evaluation of that model.
        let proj = SingletonModel::new(Partition::new(c.clone()).unwrap(),
            inv.inverted_consequents().to_vec()).unwrap();
        let m = ts_fuzzy::monotonicity(proj.consequents());
        prop_assert!(m.is_monotone(inv.direction(), false));
        let (plo, phi) = proj.range();
        prop_assert_eq!(r.clipped, v < plo || v > phi);
        prop_assert!((proj.eval(r.u) - v.clamp(plo, phi)).abs() <= 1e-12);
        // The nearest-branch policy lands on a true branch of the original
        // model: f(u) = v clipped to the range.
        prop_assert_eq!(near.clipped, v < lo || v > hi);
        prop_assert!((f.eval(near.u) - v.clamp(lo, hi)).abs() <= 1e-12);
    }

    /// Brute force: no solution of f(u) = v found on a fine grid is nearer
    /// to u_prev than the chosen branch (up to the grid spacing).
    #[test]
    fn nearest_branch_is_nearest_by_brute_force(
        (c, d) in any_model(),
        t in 0.0..=1.0f64,
        s in 0.0..=1.0f64,
    ) {
        let (inv, f) = build(&c, &d);
        let (lo, hi) = f.range();
        let v = lo + t * (hi - lo);
        let (c0, cn) = (c[0], c[c.len() - 1]);
        let u_prev = c0 + s * (cn - c0);
        let near = inv.invert_nearest(v, u_prev).unwrap();
        let m = 20_000;
        let h = (cn - c0) / m as f64;
        let mut best = f64::INFINITY;
        let mut prev = f.eval(c0) - v;
        for k in 0..=m {
            let u = c0 + k as f64 * h;
            let g = f.eval(u) - v;
            if g == 0.0 || (k > 0 && (g > 0.0) != (prev > 0.0) && prev != 0.0) {
                best = best.min((u - u_prev).abs());
            }
            prev = g;
        }
        prop_assert!((near.u - u_prev).abs() <= best + h + 1e-12,
            "chose {} (dist {}), grid found dist {}", near.u, (near.u - u_prev).abs(), best);
    }
}
