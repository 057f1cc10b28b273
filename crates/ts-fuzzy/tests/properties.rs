//! Property tests of the partition, the singleton model and the monotone
//! projection, each against an independent computation.

use proptest::prelude::*;
use ts_fuzzy::{
    monotone_projection, monotone_projection_into, monotonicity, Direction, MonotoneWorkspace,
    Partition, SingletonModel,
};

/// Strictly increasing cores: a start and 2..=max positive gaps, spread over
/// several orders of magnitude.
fn cores(max: usize) -> impl Strategy<Value = Vec<f64>> {
    (
        -100.0..100.0f64,
        prop::collection::vec(
            prop_oneof![1e-3..1e-2f64, 1e-2..1.0f64, 1.0..50.0f64],
            1..max,
        ),
    )
        .prop_map(|(start, gaps)| {
            let mut c = vec![start];
            for g in gaps {
                let next = c[c.len() - 1] + g;
                c.push(next);
            }
            c
        })
}

/// Either a general partition or a uniform one.
fn partition() -> impl Strategy<Value = Partition> {
    prop_oneof![
        cores(40).prop_map(|c| Partition::new(c).unwrap()),
        (-50.0..50.0f64, 1e-2..100.0f64, 2usize..60).prop_map(|(lo, w, n)| Partition::uniform(
            lo,
            lo + w,
            n
        )
        .unwrap()),
    ]
}

/// Dense memberships straight from (3.10), one set at a time, with the
/// shoulders outside the outer cores: an independent formulation of the
/// sparse lookup.
fn dense_by_definition(c: &[f64], x: f64) -> Vec<f64> {
    let n = c.len();
    (0..n)
        .map(|j| {
            if (j == 0 && x <= c[0]) || (j == n - 1 && x >= c[n - 1]) {
                1.0
            } else if j > 0 && c[j - 1] <= x && x <= c[j] {
                (x - c[j - 1]) / (c[j] - c[j - 1])
            } else if j + 1 < n && c[j] <= x && x <= c[j + 1] {
                (c[j + 1] - x) / (c[j + 1] - c[j])
            } else {
                0.0
            }
        })
        .collect()
}

/// A point inside, on, or outside the cores.
fn point_for(p: &Partition, s: f64, k: usize, kind: u8) -> f64 {
    let c = p.cores();
    let (lo, hi) = (c[0], c[c.len() - 1]);
    match kind {
        0 => c[k % c.len()],
        1 => lo - (hi - lo) * s,
        2 => hi + (hi - lo) * s,
        _ => lo + (hi - lo) * s,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases::cases(400)))]

    #[test]
    fn memberships_are_a_partition_of_unity(
        p in partition(), s in 0.0..1.0f64, k in 0usize..100, kind in 0u8..5
    ) {
        let x = point_for(&p, s, k, kind);
        let m = p.membership(x);
        prop_assert!(m.index + 1 < p.len());
        for w in m.weights {
            prop_assert!((0.0..=1.0).contains(&w), "weight {w} at x = {x}");
        }
        prop_assert!((m.weights[0] + m.weights[1] - 1.0).abs() <= 1e-12);
        let mut dense = vec![0.0; p.len()];
        p.memberships_into(x, &mut dense).unwrap();
        prop_assert!((dense.iter().sum::<f64>() - 1.0).abs() <= 1e-12);
        let reference = dense_by_definition(p.cores(), x);
        for (j, (a, b)) in dense.iter().zip(&reference).enumerate() {
            prop_assert!((a - b).abs() <= 1e-12, "set {j} at x = {x}: {a} vs {b}");
        }
    }

    #[test]
    fn segment_matches_a_linear_scan(p in partition(), s in 0.0..1.0f64, k in 0usize..100, kind in 0u8..5) {
        let x = point_for(&p, s, k, kind);
        let c = p.cores();
        // Last i with c_i <= x, clamped to the segments 0..=n-2.
        let scan = c[..c.len() - 1].iter().rposition(|&ci| ci <= x).unwrap_or(0);
        prop_assert_eq!(p.segment(x), scan);
    }

    #[test]
    fn singleton_model_interpolates_samples_of_f(
        p in partition(), a in -3.0..3.0f64, b in -3.0..3.0f64, s in 0.0..1.0f64
    ) {
        let f = |u: f64| (a * u).sin() + b * u * u;
        let d: Vec<f64> = p.cores().iter().map(|&c| f(c)).collect();
        let m = SingletonModel::new(p.clone(), d.clone()).unwrap();
        let c = p.cores();
        for (j, &cj) in c.iter().enumerate() {
            // Exact at the cores, not merely close.
            prop_assert_eq!(m.eval(cj), d[j]);
        }
        // Linear between the cores: the chord through the two neighbours.
        let n = c.len();
        for i in 0..n - 1 {
            let u = c[i] + s * (c[i + 1] - c[i]);
            let chord = d[i] + (d[i + 1] - d[i]) * (u - c[i]) / (c[i + 1] - c[i]);
            let scale = 1.0 + d[i].abs().max(d[i + 1].abs());
            prop_assert!((m.eval(u) - chord).abs() <= 1e-12 * scale, "segment {i}");
            if u > c[i] && u < c[i + 1] {
                prop_assert_eq!(m.slope(u), (d[i + 1] - d[i]) / (c[i + 1] - c[i]));
            }
        }
        // Flat shoulders, and the outer slopes beyond them.
        let w = c[n - 1] - c[0];
        prop_assert_eq!(m.eval(c[0] - w * (1.0 + s)), d[0]);
        prop_assert_eq!(m.eval(c[n - 1] + w * (1.0 + s)), d[n - 1]);
        prop_assert_eq!(m.slope(c[0] - w), (d[1] - d[0]) / (c[1] - c[0]));
        prop_assert_eq!(m.slope(c[n - 1] + w), (d[n - 1] - d[n - 2]) / (c[n - 1] - c[n - 2]));
        let (lo, hi) = m.range();
        prop_assert!(lo <= m.eval(c[0] + w * s) && m.eval(c[0] + w * s) <= hi);
    }

    #[test]
    fn projection_is_the_weighted_least_squares_monotone_fit(
        d in prop::collection::vec(-10.0..10.0f64, 1..=7),
        w in prop::collection::vec(0.05..5.0f64, 7),
        unit in any::<bool>(),
        increasing in any::<bool>(),
    ) {
        let n = d.len();
        let w = &w[..n];
        let dir = if increasing { Direction::Increasing } else { Direction::Decreasing };
        let weights = (!unit).then_some(w);
        let z = monotone_projection(&d, weights, dir).unwrap();
        prop_assert!(monotonicity(&z).is_monotone(dir, false), "{z:?}");
        let ones = vec![1.0; n];
        let wv = if unit { &ones[..] } else { w };
        let (best, best_cost) = brute_force_isotonic(&d, wv, dir);
        let cost: f64 = (0..n).map(|j| wv[j] * (z[j] - d[j]).powi(2)).sum();
        prop_assert!((cost - best_cost).abs() <= 1e-9 * (1.0 + best_cost));
        for j in 0..n {
            prop_assert!((z[j] - best[j]).abs() <= 1e-9, "j = {j}: {} vs {}", z[j], best[j]);
        }
        // The in-place and caller-buffer forms agree bit for bit.
        let mut out = vec![0.0; n];
        let mut work = MonotoneWorkspace::new(n + 3).unwrap();
        monotone_projection_into(&d, weights, dir, &mut out, &mut work).unwrap();
        prop_assert_eq!(&out, &z);
    }
}

/// The isotonic fit by exhaustion: the optimum is constant on consecutive
/// blocks, each at its weighted mean, so the best feasible one of the
/// `2^(n-1)` block splittings is the answer.
fn brute_force_isotonic(d: &[f64], w: &[f64], dir: Direction) -> (Vec<f64>, f64) {
    let n = d.len();
    let mut best = (Vec::new(), f64::INFINITY);
    for cuts in 0u32..(1 << (n - 1)) {
        let mut z = vec![0.0; n];
        let mut start = 0;
        for end in 0..n {
            if end == n - 1 || cuts & (1 << end) != 0 {
                let sw: f64 = w[start..=end].iter().sum();
                let swd: f64 = (start..=end).map(|j| w[j] * d[j]).sum();
                z[start..=end].fill(swd / sw);
                start = end + 1;
            }
        }
        let feasible = z.windows(2).all(|p| match dir {
            Direction::Increasing => p[0] <= p[1] + 1e-12,
            Direction::Decreasing => p[0] + 1e-12 >= p[1],
        });
        let cost: f64 = (0..n).map(|j| w[j] * (z[j] - d[j]).powi(2)).sum();
        if feasible && cost < best.1 {
            best = (z, cost);
        }
    }
    best
}
