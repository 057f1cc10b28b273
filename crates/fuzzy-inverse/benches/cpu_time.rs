//! The same calls as `benches/inverse.rs`, timed in thread CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`), which excludes the time the thread is
//! descheduled: on a machine shared with other jobs the wall-clock medians
//! of criterion are inflated by the load, this figure much less. Prints the
//! median over 21 batches of ns per call.

use std::hint::black_box;

use fuzzy_inverse::{AdaptiveInverse, AdaptiveSettings, ExactInverse, InverseSettings};
use ts_fuzzy::{Partition, SingletonModel};

fn thread_cpu_ns() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0);
    t.tv_sec as f64 * 1e9 + t.tv_nsec as f64
}

fn median_ns_per_call(iters: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut batches: Vec<f64> = (0..21)
        .map(|_| {
            let t0 = thread_cpu_ns();
            for k in 0..iters {
                f(k);
            }
            (thread_cpu_ns() - t0) / iters as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[10]
}

fn log_a(u: f64) -> f64 {
    (30.0 * u + 1.0).ln() / 3.43
}

fn main() {
    // `cargo bench` passes filter arguments such as `--bench`; ignore them.
    let vs: Vec<f64> = (0..256).map(|k| k as f64 / 255.0).collect();
    let t = median_ns_per_call(1 << 20, |k| {
        black_box(black_box(vs[k & 255]));
    });
    println!("loop overhead (load one demand): {t:.2} ns");
    for n in [6, 50] {
        let p = Partition::uniform(0.0, 1.0, n).unwrap();
        let d: Vec<f64> = p.cores().iter().map(|&c| log_a(c)).collect();
        let vs: Vec<f64> = (0..256)
            .map(|k| -0.05 + 1.1 * ((k * 97) % 256) as f64 / 255.0)
            .collect();
        let inv = ExactInverse::new(p.clone(), &d, InverseSettings::default()).unwrap();
        let t = median_ns_per_call(1 << 20, |k| {
            black_box(inv.invert(black_box(vs[k & 255])).unwrap());
        });
        println!("invert/{n}: {t:.2} ns (thread CPU time, median of 21 batches)");
        let mut inv = inv;
        let wavy: Vec<f64> = d
            .iter()
            .enumerate()
            .map(|(j, x)| x + 0.05 * (j as f64).sin())
            .collect();
        let t = median_ns_per_call(1 << 14, |_| {
            black_box(inv.update(black_box(&wavy)).unwrap());
        });
        println!("update/{n}: {t:.1} ns");
        let f = SingletonModel::new(p.clone(), d.clone()).unwrap();
        let mut ad = AdaptiveInverse::new(p, &d, AdaptiveSettings::default()).unwrap();
        let t = median_ns_per_call(1 << 14, |k| {
            let v = vs[k & 255];
            let u = ad.invert(black_box(v)).unwrap().u;
            black_box(ad.adapt(v, u, f.eval(u)).unwrap());
        });
        println!("adapt/{n} (invert + adapt): {t:.1} ns");
    }
}
