//! The per-sample path allocates nothing: moves with an unchanged model, and
//! moves after model, dead-time and λ changes. A counting global allocator
//! (this file is its own test binary) that counts only on the thread being
//! measured, so the test harness's own threads do not interfere.

use gpc_toeplitz::{
    DiophantinePredictor, Gpc, GpcSettings, Horizons, Limits, ModelDims, Past, QpStatus, Reference,
    ReferenceFilter,
};

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn moves_and_model_updates_do_not_allocate() {
    let dims = ModelDims {
        na: 1,
        nb: 2,
        nd_max: 10,
    };
    let hz = Horizons::after_dead_time(15, 2);
    let mut gpc = Gpc::new(dims, hz, GpcSettings::default()).unwrap();
    // The counter does count: construction allocates.
    assert!(allocations_in(|| drop(Gpc::new(dims, hz, GpcSettings::default()))) > 0);
    let mut dio = DiophantinePredictor::new(dims, hz).unwrap();
    let mut filter = ReferenceFilter::new(0.8, 0.0).unwrap();
    let models = [
        ([0.9], [0.05, 0.05], 10),
        ([0.85], [0.1, 0.05], 7),
        ([1.02], [0.02, 0.0], 3),
    ];
    gpc.update_model_and_dead_time(&models[0].0, &models[0].1, models[0].2)
        .unwrap();
    let limits = Limits {
        v_min: -1.0,
        v_max: 1.0,
        dv_max: 0.05,
        y_min: -0.2,
        y_max: 0.8,
    };
    let mut dv_p = [0.0; 11];
    let mut y_p = [0.0; 2];
    let mut v = 0.0;
    let profile = [0.5; 15];
    let mut optimal = 0;
    let mut binding = 0;
    let mut step = |gpc: &mut Gpc, k: usize, filter: &mut ReferenceFilter| {
        let w = filter.step(1.0).unwrap();
        let past = Past {
            dv: &dv_p,
            y: &y_p,
            v,
        };
        let reference = if k % 2 == 0 {
            Reference::Constant(w)
        } else {
            Reference::Profile(&profile)
        };
        let free = gpc.unconstrained_move(&past, reference).unwrap();
        let out = gpc.constrained_move(&past, reference, &limits).unwrap();
        optimal += usize::from(out.status == QpStatus::Optimal);
        binding += usize::from((out.dv - free).abs() > 1e-9);
        // A crude plant stand-in: the loop only needs changing states.
        dv_p.copy_within(..10, 1);
        dv_p[0] = out.dv;
        v = out.v;
        y_p[1] = y_p[0];
        y_p[0] = 0.9 * y_p[0] + 0.1 * v;
    };

    let unchanged = allocations_in(|| {
        for k in 0..200 {
            step(&mut gpc, k, &mut filter);
        }
    });
    assert_eq!(unchanged, 0, "allocations with an unchanged model");

    let changed = allocations_in(|| {
        for k in 0..200 {
            let (a, b, nd) = &models[k % models.len()];
            gpc.update_model_and_dead_time(a, b, *nd).unwrap();
            gpc.update_model(a, b).unwrap();
            dio.update_model(a, b, *nd).unwrap();
            if k % 50 == 0 {
                gpc.set_lambda(0.5 + (k % 3) as f64).unwrap();
            }
            step(&mut gpc, k, &mut filter);
        }
    });
    assert_eq!(
        changed, 0,
        "allocations with the model changing every sample"
    );
    // The loop did exercise the constrained solver with binding limits.
    assert!(optimal >= 300, "optimal {optimal}");
    assert!(binding >= 50, "binding {binding}");
}
