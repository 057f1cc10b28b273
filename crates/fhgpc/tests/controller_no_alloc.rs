//! After construction, no per-sample call allocates — on success, on
//! rejected input, in every mode, with dead-time estimation and backlash.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fhgpc::{Config, Controller, Mode, Quality, StepInput};

struct Counting;

thread_local! {
    /// Counted per thread: the harness and the other tests allocate on
    /// their own threads.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCS.with(|n| n.set(n.get() + 1));
    }
}

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn the_counter_counts() {
    COUNTING.with(|c| c.set(true));
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    COUNTING.with(|c| c.set(false));
    assert!(allocations() > before);
    drop(v);
}

#[test]
fn per_sample_calls_allocate_nothing() {
    let base = Config {
        nd: 3,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    for cfg in [
        base,
        Config { nd_max: 8, ..base },
        Config {
            backlash: 0.04,
            ..base
        },
        // rate limit comparable to the dead band: the backlash MIQP
        Config {
            backlash: 0.04,
            du_max: 0.01,
            ..base
        },
        Config { y_max: 0.6, ..base },
    ] {
        let mut c = Controller::new(cfg).unwrap();
        let (mut x, a) = (0.0f64, (-1.0f64 / 20.0).exp());
        let mut line = [0.0f64; 4];
        let mut mip_nodes = 0u32;
        let before = allocations();
        COUNTING.with(|c| c.set(true));
        for k in 0..3000 {
            let r = if (k / 200) % 2 == 0 { 0.2 } else { 0.7 };
            let mode = match k % 700 {
                600..=649 => Mode::Manual,
                650..=669 => Mode::Track,
                _ => Mode::Auto,
            };
            let quality = if k % 97 == 0 {
                Quality::Bad
            } else {
                Quality::Good
            };
            let u_applied = if mode == Mode::Auto { f64::NAN } else { 0.4 };
            let y = if k % 131 == 0 { f64::NAN } else { x };
            let out = match c.step_ex(&StepInput {
                setpoint: r,
                y,
                quality,
                mode,
                u_applied,
            }) {
                Ok(o) => o,
                Err(e) => e.held,
            };
            let _ = c.set_applied_input(f64::INFINITY);
            mip_nodes = mip_nodes.max(c.diagnostics().mip_nodes);
            line.rotate_right(1);
            line[0] = out.u;
            x = a * x + (1.0 - a) * (line[3] * line[3] + 0.5 * line[3]);
        }
        COUNTING.with(|c| c.set(false));
        let n = allocations() - before;
        assert_eq!(n, 0, "{n} allocations in 3000 samples with {cfg:?}");
        // backlash with a finite rate limit runs the MIQP
        assert_eq!(mip_nodes > 0, cfg.backlash > 0.0, "{cfg:?}");
    }
}
