//! The per-sample calls allocate nothing: a counting global allocator
//! (this file is its own test binary, so the count is not shared).

use std::hint::black_box;

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, ExactInverse, InverseSettings};
use ts_fuzzy::Partition;

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn per_sample_calls_do_not_allocate() {
    for n in [6, 50] {
        let p = Partition::uniform(0.0, 1.0, n).unwrap();
        let inc: Vec<f64> = (0..n).map(|j| (j as f64).sqrt()).collect();
        let dec: Vec<f64> = inc.iter().map(|x| -x).collect();
        // Non-monotone: forces the projection (both directions under Auto).
        let wavy: Vec<f64> = (0..n).map(|j| j as f64 + 2.0 * (j as f64).sin()).collect();
        let w = vec![2.0; n];
        let mut exact = ExactInverse::new(p.clone(), &inc, InverseSettings::default()).unwrap();
        let mut adaptive = AdaptiveInverse::new(p, &inc, AdaptiveSettings::default()).unwrap();
        let count = allocations_in(|| {
            for k in 0..200 {
                let v = black_box(-0.5 + k as f64 * 0.05);
                black_box(exact.invert(v).unwrap());
                black_box(exact.invert_nearest(v, 0.3).unwrap());
                black_box(exact.local_gain(v / 8.0).unwrap());
                black_box(exact.forward(v / 8.0).unwrap());
                let d = [&inc, &dec, &wavy][k % 3];
                black_box(exact.update(d).unwrap());
                black_box(exact.update_weighted(d, Some(&w)).unwrap());
                black_box(adaptive.set_forward(d).unwrap());
                let r = adaptive.invert(v).unwrap();
                let v_m = exact.forward(r.u).unwrap();
                black_box(adaptive.adapt(v, r.u, v_m).unwrap());
                // Error paths allocate nothing either.
                black_box(exact.invert(f64::NAN).unwrap_err());
                black_box(adaptive.adapt(f64::NAN, 0.0, 0.0).unwrap_err());
            }
        });
        assert_eq!(count, 0, "{n} sets: {count} allocations");
    }
}
