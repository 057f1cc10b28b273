//! One inversion (6 and 50 sets) and one adaptive update; the demands
//! cycle through 256 values so that the branch predictor cannot learn one.
//!
//! `cargo bench -p fuzzy-inverse --bench inverse -- --warm-up-time 1 --measurement-time 3`
//!
//! Every benchmark runs twice: under `wall/` with criterion's wall clock and
//! under `cpu/` with this thread's CPU time (`cpu_clock::ThreadCpuTime`),
//! which does not count the time the thread waits for a core, so a loaded
//! machine inflates it much less. Filter with `-- cpu/` or `-- wall/`.

use criterion::measurement::Measurement;
use criterion::{black_box, Criterion};
use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, ExactInverse, InverseSettings};
use ts_fuzzy::{Partition, SingletonModel};

fn log_a(u: f64) -> f64 {
    (30.0 * u + 1.0).ln() / 3.43
}

fn setup(n: usize) -> (Partition, Vec<f64>, Vec<f64>) {
    let p = Partition::uniform(0.0, 1.0, n).unwrap();
    let d: Vec<f64> = p.cores().iter().map(|&c| log_a(c)).collect();
    let vs: Vec<f64> = (0..256)
        .map(|k| -0.05 + 1.1 * ((k * 97) % 256) as f64 / 255.0)
        .collect();
    (p, d, vs)
}

fn bench<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
    for n in [6, 50] {
        let (p, d, vs) = setup(n);
        let inv = ExactInverse::new(p.clone(), &d, InverseSettings::default()).unwrap();
        let mut k = 0;
        c.bench_function(&format!("{clock}/invert/{n}"), |b| {
            b.iter(|| {
                k = (k + 1) & 255;
                inv.invert(black_box(vs[k]))
            })
        });
        let mut inv = inv;
        let wavy: Vec<f64> = d
            .iter()
            .enumerate()
            .map(|(j, x)| x + 0.05 * (j as f64).sin())
            .collect();
        c.bench_function(&format!("{clock}/update/{n}"), |b| {
            b.iter(|| inv.update(black_box(&wavy)))
        });
        let f = SingletonModel::new(p.clone(), d.clone()).unwrap();
        let mut ad = AdaptiveInverse::new(p, &d, AdaptiveSettings::default()).unwrap();
        let mut k = 0;
        c.bench_function(&format!("{clock}/adapt/{n}"), |b| {
            b.iter(|| {
                k = (k + 1) & 255;
                let v = vs[k];
                let u = ad.invert(black_box(v)).unwrap().u;
                ad.adapt(v, u, f.eval(u))
            })
        });
    }
}

cpu_clock::wall_and_cpu_main!(bench);
