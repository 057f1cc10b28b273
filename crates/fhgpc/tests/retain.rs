//! Retain memory: the state size is known from the configuration before
//! the first sample, saving into the caller's buffer allocates nothing, and
//! a state written by an earlier version (a committed file) still loads.

use fhgpc::{Config, Controller, LoadError, Tuning};

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

fn configs() -> Vec<Config> {
    let base = Config {
        nd: 2,
        hp: 12,
        hc: 2,
        dv_max: 0.1,
        du_max: 0.3,
        lambda: 0.2,
        ..Config::default()
    };
    vec![
        base,
        Config { nd_max: 6, ..base },
        Config {
            backlash: 0.04,
            ..base
        },
        Config {
            backlash: 0.04,
            nd_max: 4,
            hc: 4,
            du_max: 0.02,
            ..base
        },
    ]
}

/// y(k+1) = 0.9 y(k) + 0.1 u(k−2), set point alternating 0.6 / 0.3.
fn run(c: &mut Controller, n: usize) {
    let (mut y, mut line) = (0.0f64, [0.0f64; 3]);
    for k in 0..n {
        let r = if (k / 60) % 2 == 0 { 0.6 } else { 0.3 };
        let u = c.step(r, y).unwrap().u;
        y = 0.9 * y + 0.1 * line[2];
        line = [u, line[0], line[1]];
    }
}

#[test]
fn the_state_size_is_known_before_the_first_sample() {
    for cfg in configs() {
        let size = Controller::state_size(cfg, Tuning::default()).unwrap();
        let mut c = Controller::new(cfg).unwrap();
        assert_eq!(c.save_len(), size);
        run(&mut c, 400);
        assert_eq!(c.save_len(), size, "{cfg:?}: the size does not grow");
        let mut buf = vec![0u8; size];
        assert_eq!(c.save_into(&mut buf), Ok(size));
    }
    let bad = Config {
        hc: 0,
        ..Config::default()
    };
    assert!(Controller::state_size(bad, Tuning::default()).is_err());
}

#[test]
fn saving_into_the_callers_buffer_allocates_nothing() {
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 64]))) > 0);
    for cfg in configs() {
        let mut c = Controller::new(cfg).unwrap();
        run(&mut c, 300);
        let mut buf = vec![0u8; c.save_len()];
        let mut short = vec![0u8; 16];
        let n = allocations_in(|| {
            assert_eq!(c.save_len(), buf.len());
            assert_eq!(c.save_into(&mut short), Err(buf.len()));
            assert_eq!(c.save_into(&mut buf), Ok(buf.len()));
        });
        assert_eq!(n, 0, "{cfg:?}");
        let back = Controller::load(&buf).unwrap();
        let mut again = vec![0u8; buf.len()];
        back.save_into(&mut again).unwrap();
        assert_eq!(again, buf, "the saved state round-trips");
    }
}

/// `tests/data/state-v5.bin` was written by format version 5 (the fourth
/// configuration of [`configs`] after 300 samples of [`run`]); it loads, and
/// saving it again gives the same bytes: the format is unchanged. A future
/// format must keep loading it, or this test must assert the documented
/// `LoadError::UnsupportedVersion(5)` (INVALID_INPUT through the C ABI), as
/// the next test does for version 4.
#[test]
fn a_state_written_by_format_version_5_loads() {
    let bytes = include_bytes!("data/state-v5.bin");
    let c = Controller::load(bytes).expect("a version-5 state loads");
    assert_eq!(*c.config(), configs()[3]);
    assert_eq!(c.diagnostics().steps, 300);
    let mut again = vec![0u8; c.save_len()];
    assert_eq!(c.save_into(&mut again), Ok(bytes.len()));
    assert_eq!(&again[..], &bytes[..]);
    let mut c = c;
    let out = c.step(0.6, 0.5).unwrap();
    assert!((0.0..=1.0).contains(&out.u));

    let mut other = bytes.to_vec();
    other[8] = 6; // another format version (the CRC is checked after it)
    assert_eq!(
        Controller::load(&other).unwrap_err(),
        LoadError::UnsupportedVersion(6)
    );
}

/// `tests/data/state-v4.bin` was written by format version 4, before the
/// tuning gained the loop monitor, the actuator move penalty, the backlash
/// compensation switch and the time budget (format 5): it is refused with
/// the documented `LoadError::UnsupportedVersion(4)`, nothing half-loaded.
#[test]
fn a_state_written_by_format_version_4_is_refused_with_its_version() {
    let bytes = include_bytes!("data/state-v4.bin");
    assert_eq!(
        Controller::load(bytes).unwrap_err(),
        LoadError::UnsupportedVersion(4)
    );
}
