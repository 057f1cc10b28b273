//! Memberships and singleton evaluation for 6, 20 and 200 sets, uniform and
//! non-uniform cores; plus the monotone projection and a 2-input grid model.
//!
//! `cargo bench -p ts-fuzzy --bench eval -- --warm-up-time 1 --measurement-time 3`
//!
//! Every benchmark runs twice: under `wall/` with criterion's wall clock, and
//! under `cpu/` with this thread's CPU time (`cpu_clock::ThreadCpuTime`),
//! which does not count the time the thread waits for a core. On a shared
//! machine (2 cores, many builds) the wall clock mostly measures the queue;
//! filter with `-- cpu/` or `-- wall/`.
//!
//! Each iteration handles one point, taken in turn from 1024 points spread
//! over (and a little beyond) the cores, so branch prediction cannot learn a
//! single segment. Models and points are built outside the timing.

use criterion::measurement::Measurement;
use criterion::{black_box, BenchmarkId, Criterion};
use ts_fuzzy::{
    monotone_projection_into, Direction, GridModel, MonotoneWorkspace, Partition, SingletonModel,
};

/// A deterministic sequence in [0, 1) (64-bit LCG, top 53 bits).
fn unit_points(n: usize, mut state: u64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

/// `n` cores on [0, 1]: evenly spaced (the O(1) lookup), or with gaps growing
/// linearly (not uniform, so the lookup is `knot_segment`: the count up to 18
/// sets, the binary search beyond).
fn partition(n: usize, uniform: bool) -> Partition {
    if uniform {
        Partition::uniform(0.0, 1.0, n).unwrap()
    } else {
        let c = (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64;
                0.5 * t + 0.5 * t * t
            })
            .collect();
        let p = Partition::new(c).unwrap();
        assert!(!p.is_uniform());
        p
    }
}

fn siso<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
    let xs: Vec<f64> = unit_points(1024, 7)
        .into_iter()
        .map(|t| 1.1 * t - 0.05)
        .collect();
    for kind in ["uniform", "nonuniform"] {
        let mut group = c.benchmark_group(format!("{clock}/siso_{kind}"));
        for n in [6usize, 20, 200] {
            let p = partition(n, kind == "uniform");
            let d: Vec<f64> = p.cores().iter().map(|&u| u * (0.9 * u).exp()).collect();
            let m = SingletonModel::new(p.clone(), d).unwrap();
            group.bench_with_input(BenchmarkId::new("membership", n), &n, |b, _| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) & 1023;
                    p.membership(black_box(xs[i]))
                })
            });
            group.bench_with_input(BenchmarkId::new("eval", n), &n, |b, _| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) & 1023;
                    m.eval(black_box(xs[i]))
                })
            });
            group.bench_with_input(BenchmarkId::new("slope", n), &n, |b, _| {
                let mut i = 0;
                b.iter(|| {
                    i = (i + 1) & 1023;
                    m.slope(black_box(xs[i]))
                })
            });
        }
        group.finish();
    }
}

fn projection<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
    let mut group = c.benchmark_group(format!("{clock}/monotone_projection_into"));
    for n in [6usize, 20, 200] {
        // A rising trend with noise of the trend's step size: many violators.
        let d: Vec<f64> = unit_points(n, 11)
            .into_iter()
            .enumerate()
            .map(|(j, e)| j as f64 + 3.0 * e)
            .collect();
        let mut out = vec![0.0; n];
        let mut work = MonotoneWorkspace::new(n).unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                monotone_projection_into(
                    black_box(&d),
                    None,
                    Direction::Increasing,
                    &mut out,
                    &mut work,
                )
                .unwrap();
                out[n / 2]
            })
        });
    }
    group.finish();
}

fn grid<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
    let p = Partition::uniform(0.0, 1.0, 6).unwrap();
    let m = GridModel::affine(vec![p.clone(), p], unit_points(36 * 3, 5)).unwrap();
    let xs = unit_points(2048, 9);
    c.bench_function(&format!("{clock}/grid_affine_6x6/eval"), |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 2) & 2047;
            m.eval(black_box(&xs[i..i + 2])).unwrap()
        })
    });
}

cpu_clock::wall_and_cpu_main!(siso, projection, grid);
