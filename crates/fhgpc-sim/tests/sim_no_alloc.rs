//! The per-sample paths of the plant and of the reference controllers
//! allocate nothing (a counting global allocator; one test binary of its own).

use fhgpc_sim::{chapter5, HammersteinPlant, Linear, LinearSettings, LoopController, Oracle, Pi};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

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
        // Through set-point steps and, for `varying`, the first τ change.
        let n = alloc_count::allocations_in(|| {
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
        });
        assert_eq!(n, 0, "{name}: {n} allocations");
    }
}
