//! The per-sample calls allocate nothing: a counting global allocator
//! (this file is its own test binary, so the count is not shared).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, ExactInverse, InverseSettings};
use ts_fuzzy::Partition;

struct Counting;

thread_local! {
    /// Counted on the test's own thread only: the harness may allocate on
    /// its threads at any time.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    ALLOCATIONS.with(|n| n.set(n.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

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
