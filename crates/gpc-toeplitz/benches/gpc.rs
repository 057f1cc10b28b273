//! Building H, P, Q (Toeplitz vs Diophantine), the unconstrained move, and
//! the constrained move with the model unchanged and changed, for the
//! chapter-5 structure of `scenario/mod.rs` (na = 1, nb = 2, nd = 10).
//!
//! `cargo bench -p gpc-toeplitz --bench gpc -- --warm-up-time 1 --measurement-time 3`
//!
//! Every benchmark runs twice: `wall/…` with criterion's wall clock, and
//! `cpu/…` with the thread's CPU clock ([`cpu_clock::ThreadCpuTime`]), which
//! leaves out the time the thread waits for a core on a shared machine.
//! Instruction counts of the same kernels: `examples/move_loop.rs`.

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::Criterion;
use gpc_toeplitz::{
    DiophantinePredictor, Gpc, GpcSettings, Horizons, ModelDims, Prediction, Reference,
};

mod scenario;
use scenario::{Record, DIMS, LIMITS, MODEL_A, MODEL_B};

fn benches<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
    for (hp, hc) in [(15usize, 2usize), (60, 20)] {
        let hz = Horizons::after_dead_time(hp, hc);
        let tag = format!("hp{hp}_hc{hc}");

        let mut pred = Prediction::new(DIMS, hz).unwrap();
        let mut dio = DiophantinePredictor::new(DIMS, hz).unwrap();
        let mut flip = false;
        c.bench_function(&format!("{clock}/build_hpq_toeplitz/{tag}"), |b| {
            b.iter(|| {
                flip = !flip;
                let (a, bb) = if flip { &MODEL_A } else { &MODEL_B };
                pred.update_model(black_box(a), black_box(bb), 10).unwrap();
            })
        });
        c.bench_function(&format!("{clock}/build_hpq_diophantine/{tag}"), |b| {
            b.iter(|| {
                flip = !flip;
                let (a, bb) = if flip { &MODEL_A } else { &MODEL_B };
                dio.update_model(black_box(a), black_box(bb), 10).unwrap();
            })
        });

        let rec = Record::new(hz);
        let mut gpc = Gpc::new(DIMS, hz, GpcSettings::default()).unwrap();
        gpc.update_model_and_dead_time(&MODEL_A.0, &MODEL_A.1, 10)
            .unwrap();
        c.bench_function(&format!("{clock}/update_model_full/{tag}"), |b| {
            b.iter(|| {
                flip = !flip;
                let (a, bb) = if flip { &MODEL_A } else { &MODEL_B };
                gpc.update_model(black_box(a), black_box(bb)).unwrap();
            })
        });
        gpc.update_model(&MODEL_A.0, &MODEL_A.1).unwrap();

        let mut i = 0;
        c.bench_function(&format!("{clock}/unconstrained_move/{tag}"), |b| {
            b.iter(|| {
                i = (i + 1) % rec.len();
                gpc.unconstrained_move(black_box(&rec.past(i)), Reference::Constant(1.0))
                    .unwrap()
            })
        });
        c.bench_function(&format!("{clock}/constrained_move_unchanged/{tag}"), |b| {
            b.iter(|| {
                i = (i + 1) % rec.len();
                let w = Reference::Constant(Record::set_point(i));
                gpc.constrained_move(black_box(&rec.past(i)), w, &LIMITS)
                    .unwrap()
            })
        });
        c.bench_function(&format!("{clock}/constrained_move_changed/{tag}"), |b| {
            b.iter(|| {
                i = (i + 1) % rec.len();
                flip = !flip;
                let (a, bb) = if flip { &MODEL_A } else { &MODEL_B };
                gpc.update_model(black_box(a), black_box(bb)).unwrap();
                let w = Reference::Constant(Record::set_point(i));
                gpc.constrained_move(black_box(&rec.past(i)), w, &LIMITS)
                    .unwrap()
            })
        });
    }

    // The seed's claim that the Toeplitz form is cheaper, at the largest
    // sizes the issue tests: na = nb = 4, nd = 20, hp = 100.
    let dims = ModelDims {
        na: 4,
        nb: 4,
        nd_max: 20,
    };
    let hz = Horizons::after_dead_time(100, 10);
    let (a, b4) = ([0.5, 0.2, -0.1, 0.05], [0.1, 0.2, 0.1, 0.05]);
    let mut pred = Prediction::new(dims, hz).unwrap();
    let mut dio = DiophantinePredictor::new(dims, hz).unwrap();
    c.bench_function(
        &format!("{clock}/build_hpq_toeplitz/na4_nb4_nd20_hp100"),
        |b| {
            b.iter(|| {
                pred.update_model(black_box(&a), black_box(&b4), 20)
                    .unwrap()
            })
        },
    );
    c.bench_function(
        &format!("{clock}/build_hpq_diophantine/na4_nb4_nd20_hp100"),
        |b| b.iter(|| dio.update_model(black_box(&a), black_box(&b4), 20).unwrap()),
    );
}

cpu_clock::wall_and_cpu_main!(benches);
