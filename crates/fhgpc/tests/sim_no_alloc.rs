//! The per-sample paths of the plant and of the reference controllers
//! allocate nothing (a counting global allocator; one test binary of its own).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fhgpc::sim::{chapter5, HammersteinPlant, Linear, LinearSettings, LoopController, Oracle, Pi};

struct Counting;

thread_local! {
    /// Counted on the test's own thread only: the harness allocates on its
    /// threads at any time (a global counter made this test flaky under load).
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

#[test]
fn plant_and_controller_steps_do_not_allocate() {
    let set = chapter5().unwrap();
    for name in [
        "system_a_backlash_rate",
        "system_c_noise",
        "system_c_deadtime",
        "varying",
    ] {
        let s = set.get(name).unwrap();
        let mut plant = HammersteinPlant::new(&s.plant);
        let mut controllers: Vec<Box<dyn LoopController>> = vec![
            Box::new(Oracle::new(s).unwrap()),
            Box::new(Linear::new(s, LinearSettings::default()).unwrap()),
            Box::new(Pi::new(s)),
        ];
        let before = ALLOCATIONS.with(Cell::get);
        // Through set-point steps and, for `varying`, the first τ change.
        for k in 0..6000 {
            let r = s.reference.at(s.time(k));
            let y = plant.y();
            let mut u = 0.0;
            for (i, c) in controllers.iter_mut().enumerate() {
                let s = c.step(r, if k % 97 == 0 { f64::NAN } else { y });
                if i == 0 {
                    u = s.u;
                }
                let _ = c.identified();
            }
            plant.apply(u);
        }
        let after = ALLOCATIONS.with(Cell::get);
        assert_eq!(after - before, 0, "{name}: {} allocations", after - before);
    }
}
