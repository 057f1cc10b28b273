//! Building H, P, Q (Toeplitz vs Diophantine), the unconstrained move, and
//! the constrained move with the model unchanged and changed, for the
//! chapter-5 structure (na = 1, nb = 2, nd = 10).
//!
//! `cargo bench -p gpc-toeplitz --bench gpc -- --warm-up-time 1 --measurement-time 3`
//!
//! Every benchmark runs twice: `wall/…` with criterion's wall clock, and
//! `cpu/…` with the thread's CPU clock (`CLOCK_THREAD_CPUTIME_ID`), which
//! leaves out the time the thread waits for a core on a shared machine.

use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

/// CPU time of the calling thread, in nanoseconds.
struct ThreadCpu;

fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "CLOCK_THREAD_CPUTIME_ID unavailable");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

impl Measurement for ThreadCpu {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns() - start
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &Nanoseconds
    }
}

struct Nanoseconds;

impl ValueFormatter for Nanoseconds {
    fn scale_values(&self, _typical: f64, _values: &mut [f64]) -> &'static str {
        "ns"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        _values: &mut [f64],
    ) -> &'static str {
        "ns"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}
use gpc_toeplitz::{
    DiophantinePredictor, Gpc, GpcSettings, Horizons, Limits, ModelDims, Past, Prediction,
    QpStatus, Reference,
};

const DIMS: ModelDims = ModelDims {
    na: 1,
    nb: 2,
    nd_max: 10,
};
const MODEL_A: ([f64; 1], [f64; 2]) = ([0.992], [0.004, 0.004]);
const MODEL_B: ([f64; 1], [f64; 2]) = ([0.99], [0.006, 0.004]);
const LIMITS: Limits = Limits {
    v_min: 0.0,
    v_max: 1.2,
    dv_max: 0.02,
    y_min: -0.05,
    y_max: 1.02,
};

/// Past vectors of a closed loop through a set-point step, so that the rate
/// and output limits bind in part of the record and the warm start sees
/// consecutive states.
struct Record {
    dv: Vec<[f64; 11]>,
    y: Vec<[f64; 2]>,
    v: Vec<f64>,
}

fn record(hz: Horizons) -> Record {
    let mut gpc = Gpc::new(DIMS, hz, GpcSettings::default()).unwrap();
    gpc.update_model_and_dead_time(&MODEL_A.0, &MODEL_A.1, 10)
        .unwrap();
    let n = 400;
    let (mut v, mut y) = (vec![0.0; n + 13], vec![0.0; n + 13]);
    let mut rec = Record {
        dv: Vec::new(),
        y: Vec::new(),
        v: Vec::new(),
    };
    for k in 13..n + 13 {
        y[k] = 0.992 * y[k - 1] + 0.004 * (v[k - 11] + v[k - 12]);
        let mut dv = [0.0; 11];
        for (p, d) in dv.iter_mut().enumerate() {
            *d = v[k - 1 - p] - v[k - 2 - p];
        }
        let yp = [y[k], y[k - 1]];
        let r = if k < 200 { 1.0 } else { 0.2 };
        let past = Past {
            dv: &dv,
            y: &yp,
            v: v[k - 1],
        };
        let out = gpc
            .constrained_move(&past, Reference::Constant(r), &LIMITS)
            .unwrap();
        assert_eq!(out.status, QpStatus::Optimal);
        v[k] = out.v;
        rec.dv.push(dv);
        rec.y.push(yp);
        rec.v.push(v[k - 1]);
    }
    rec
}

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

        let rec = record(hz);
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
                i = (i + 1) % rec.v.len();
                let past = Past {
                    dv: &rec.dv[i],
                    y: &rec.y[i],
                    v: rec.v[i],
                };
                gpc.unconstrained_move(black_box(&past), Reference::Constant(1.0))
                    .unwrap()
            })
        });
        c.bench_function(&format!("{clock}/constrained_move_unchanged/{tag}"), |b| {
            b.iter(|| {
                i = (i + 1) % rec.v.len();
                let past = Past {
                    dv: &rec.dv[i],
                    y: &rec.y[i],
                    v: rec.v[i],
                };
                let r = if i < 187 { 1.0 } else { 0.2 };
                gpc.constrained_move(black_box(&past), Reference::Constant(r), &LIMITS)
                    .unwrap()
            })
        });
        c.bench_function(&format!("{clock}/constrained_move_changed/{tag}"), |b| {
            b.iter(|| {
                i = (i + 1) % rec.v.len();
                flip = !flip;
                let (a, bb) = if flip { &MODEL_A } else { &MODEL_B };
                gpc.update_model(black_box(a), black_box(bb)).unwrap();
                let past = Past {
                    dv: &rec.dv[i],
                    y: &rec.y[i],
                    v: rec.v[i],
                };
                let r = if i < 187 { 1.0 } else { 0.2 };
                gpc.constrained_move(black_box(&past), Reference::Constant(r), &LIMITS)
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

fn wall(c: &mut Criterion<WallTime>) {
    benches(c, "wall");
}

fn cpu(c: &mut Criterion<ThreadCpu>) {
    benches(c, "cpu");
}

criterion_group!(wall_clock, wall);
criterion_group! {
    name = cpu_clock;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = cpu
}
criterion_main!(wall_clock, cpu_clock);
