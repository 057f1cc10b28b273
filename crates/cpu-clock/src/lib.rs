//! Benchmark support shared by the workspace's criterion benches: a
//! [`Measurement`] in the calling thread's CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`).
//!
//! The wall clock counts the time a thread waits for a core; on a machine
//! shared with other jobs that wait dominates short kernels and criterion's
//! wall-clock medians grow 2-5x. Thread CPU time only advances while the
//! thread runs, so a bench reports both: its usual group under the wall
//! clock and a second group under [`ThreadCpuTime`]:
//!
//! ```no_run
//! use criterion::measurement::Measurement;
//! use criterion::Criterion;
//!
//! fn benches<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str) {
//!     c.bench_function(&format!("{clock}/sum"), |b| b.iter(|| (0..100u64).sum::<u64>()));
//! }
//!
//! cpu_clock::wall_and_cpu_main!(benches);
//! ```
//!
//! Values are nanoseconds, like criterion's `WallTime`, and are printed with
//! the same duration formatter, so the two groups read alike.

use criterion::measurement::{Measurement, ValueFormatter, WallTime};

/// Criterion measurement in the calling thread's CPU time, in nanoseconds.
///
/// criterion runs the timed routine on the thread that calls `start` and
/// `end`, so the difference is the routine's own CPU time plus one clock
/// read per sample, which criterion's linear sampling spreads over the
/// sample's iterations as it does for the wall clock.
///
/// Panics if the system has no per-thread CPU clock (not the case on Linux
/// or macOS): a bench cannot report the figure without it.
///
/// ```
/// use criterion::measurement::Measurement;
/// use cpu_clock::ThreadCpuTime;
///
/// let clock = ThreadCpuTime;
/// let start = clock.start();
/// let mut x = 0u64;
/// for k in 0..100_000u64 {
///     x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(k));
/// }
/// let ns = clock.to_f64(&clock.end(start));
/// assert!(ns > 0.0);
/// println!("{}", clock.formatter().format_value(ns));
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct ThreadCpuTime;

/// The calling thread's CPU time since it started, in nanoseconds.
///
/// ```
/// let t0 = cpu_clock::thread_cpu_ns();
/// assert!(cpu_clock::thread_cpu_ns() >= t0);
/// ```
pub fn thread_cpu_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "CLOCK_THREAD_CPUTIME_ID unavailable");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        thread_cpu_ns()
    }

    fn end(&self, start: u64) -> u64 {
        // The clock is monotonic per thread; saturate rather than wrap should
        // a platform ever step it back.
        thread_cpu_ns().saturating_sub(start)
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
        // Nanoseconds, as for the wall clock: criterion's duration formatter
        // (ns/µs/ms/s and per-second throughputs) fits unchanged.
        WallTime.formatter()
    }
}

/// The `main` of a bench whose functions
/// `fn f<M: Measurement + 'static>(c: &mut Criterion<M>, clock: &str)` run
/// twice, with `clock` `"wall"` under criterion's wall clock and `"cpu"`
/// under [`ThreadCpuTime`] (what `criterion_group!` twice and
/// `criterion_main!` would write; command-line filters apply to both).
#[macro_export]
macro_rules! wall_and_cpu_main {
    ($($bench:path),+ $(,)?) => {
        fn main() {
            let mut wall = ::criterion::Criterion::default().configure_from_args();
            $( $bench(&mut wall, "wall"); )+
            let mut cpu = ::criterion::Criterion::default()
                .with_measurement($crate::ThreadCpuTime)
                .configure_from_args();
            $( $bench(&mut cpu, "cpu"); )+
            ::criterion::Criterion::default()
                .configure_from_args()
                .final_summary();
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    fn spin(d: Duration) {
        let t0 = Instant::now();
        while t0.elapsed() < d {
            std::hint::black_box(());
        }
    }

    #[test]
    fn counts_running_not_sleeping() {
        let clock = ThreadCpuTime;
        let start = clock.start();
        std::thread::sleep(Duration::from_millis(50));
        let slept = clock.to_f64(&clock.end(start));
        // Waking up costs microseconds of CPU, not the 50 ms of the sleep.
        assert!(slept < 10e6, "sleep counted {slept} ns of CPU time");

        // Spin until 5 ms of CPU time have passed (bounded by 10 s of wall
        // time): however loaded the machine, the CPU time cannot exceed the
        // wall time it took.
        let start = clock.start();
        let t0 = Instant::now();
        while clock.end(start) < 5_000_000 && t0.elapsed() < Duration::from_secs(10) {
            std::hint::black_box(());
        }
        let wall = t0.elapsed().as_nanos() as f64;
        let busy = clock.to_f64(&clock.end(start));
        assert!(busy >= 5e6, "10 s of spinning counted only {busy} ns");
        assert!(busy <= wall * 1.001 + 1e4, "cpu {busy} ns > wall {wall} ns");
    }

    #[test]
    fn other_threads_do_not_count() {
        let clock = ThreadCpuTime;
        let start = clock.start();
        std::thread::spawn(|| spin(Duration::from_millis(30)))
            .join()
            .unwrap();
        let ns = clock.to_f64(&clock.end(start));
        assert!(ns < 10e6, "another thread's spin counted {ns} ns here");
    }

    #[test]
    fn formats_as_durations() {
        let f = ThreadCpuTime.formatter();
        assert_eq!(f.format_value(8.9), WallTime.formatter().format_value(8.9));
        assert!(f.format_value(8.9).contains("ns"));
    }
}
