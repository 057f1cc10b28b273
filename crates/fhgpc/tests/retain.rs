//! Retain memory: the state size is known from the configuration before
//! the first sample, saving into the caller's buffer allocates nothing, and
//! states written by this and the earlier format versions (committed
//! files) still load.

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
    let default = Controller::state_size(Config::default(), Tuning::default()).unwrap();
    eprintln!("state size of the default configuration: {default} bytes");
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

/// The loop of [`run`] carried on from a state (its plant restarted at
/// rest: what matters is that both controllers see the same samples), with
/// `b` fed what `a` is fed; asserts that `b` gives the same `u` (to 1e-12),
/// flags and diagnostics at every one of `n` samples.
fn continue_identically(a: &mut Controller, b: &mut Controller, n: usize, what: &str) {
    let (mut y, mut line) = (0.0f64, [0.0f64; 3]);
    for k in 0..n {
        let r = if (k / 60) % 2 == 0 { 0.6 } else { 0.3 };
        let (oa, ob) = (a.step(r, y).unwrap(), b.step(r, y).unwrap());
        assert!((oa.u - ob.u).abs() <= 1e-12, "{what}: u at sample {k}");
        assert_eq!(oa.flags, ob.flags, "{what}: flags at sample {k}");
        assert_eq!(a.diagnostics(), b.diagnostics(), "{what}: sample {k}");
        y = 0.9 * y + 0.1 * line[2];
        line = [oa.u, line[0], line[1]];
    }
}

/// Saves `c` into a fresh buffer of exactly its size.
fn saved(c: &Controller) -> Vec<u8> {
    let mut buf = vec![0u8; c.save_len()];
    assert_eq!(c.save_into(&mut buf), Ok(buf.len()));
    buf
}

/// The format version field of a saved state.
fn version_of(bytes: &[u8]) -> u32 {
    u32::from_le_bytes(bytes[8..12].try_into().unwrap())
}

/// Loads a committed state of format `version` written right after a
/// held spike (the fourth configuration of [`configs`], 301 samples): the
/// held sample is in it.
fn load_held_spike(bytes: &[u8], version: u32) -> Controller {
    assert_eq!(version_of(bytes), version);
    let c = Controller::load(bytes).expect("the state loads");
    assert_eq!(*c.config(), configs()[3]);
    assert_eq!(c.diagnostics().steps, 301);
    assert_ne!(c.diagnostics().flags & fhgpc::flags::OUTLIER, 0);
    c
}

/// The longest run of zero words in a saved state's payload.
fn longest_zero_run(bytes: &[u8]) -> usize {
    let payload = &bytes[8 + 4 + 8..bytes.len() - 4];
    let (mut longest, mut run) = (0, 0);
    for w in payload.chunks_exact(8) {
        run = if f64::from_le_bytes(w.try_into().unwrap()) == 0.0 {
            run + 1
        } else {
            0
        };
        longest = longest.max(run);
    }
    longest
}

/// Words format 7 adds to a state of configuration `cfg`: the GPC's weight
/// in use and the monitor's detuning, and the GPC's moves (`hc` planned
/// moves, its row blocks, the warm start's count and `2(hc + 2)` slots).
fn v7_words(cfg: &Config) -> usize {
    2 + cfg.hc + 2 + 2 * (cfg.hc + 2)
}

/// `tests/data/state-v5.bin` was written by format version 5 (the fourth
/// configuration of [`configs`] after 300 samples of [`run`]). Version 9
/// keeps loading it: its words are version 7's without the outlier
/// episode, which loads as "nothing held", and without the regulator's
/// weight, detuning and moves, which load as the configured weight, no
/// detuning and a cold first QP. Saved again it is a version-9 state
/// (format 7's words; versions 8 and 9 change only their meaning), which loads
/// and continues exactly as the controller loaded from version 5.
#[test]
fn a_state_written_by_format_version_5_loads() {
    let bytes = include_bytes!("data/state-v5.bin");
    assert_eq!(version_of(bytes), 5);
    let mut c = Controller::load(bytes).expect("a version-5 state loads");
    assert_eq!(*c.config(), configs()[3]);
    assert_eq!(c.diagnostics().steps, 300);
    let again = saved(&c);
    assert_eq!(version_of(&again), 9);
    assert_eq!(
        again.len(),
        bytes.len() + 8 * (2 + v7_words(&configs()[3])),
        "the outlier episode's two words and format 7's"
    );
    let mut resaved = Controller::load(&again).expect("its re-save loads");
    assert_eq!(saved(&resaved), again, "and re-saves to the same bytes");
    continue_identically(&mut c, &mut resaved, 600, "v5 and its v9 re-save");
}

/// Writes `tests/data/state-v9.bin`: the fourth configuration of
/// [`configs`] after 300 samples of [`run`] and one sample with a spike of
/// +0.5, held as an outlier, so the file carries a pending episode. Run by
/// hand (`cargo test -p fhgpc --test retain -- --ignored`) only when a new
/// format version is committed.
#[test]
#[ignore = "writes the committed state file"]
fn write_the_version_9_state() {
    let mut c = Controller::new(configs()[3]).unwrap();
    run(&mut c, 300);
    let out = c.step(0.3, c.diagnostics().y_pred + 0.5).unwrap();
    assert_ne!(out.flags & fhgpc::flags::OUTLIER, 0, "the spike is held");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/state-v9.bin");
    std::fs::write(path, saved(&c)).unwrap();
}

/// `tests/data/state-v6.bin` was written by format version 6 right after a
/// held spike: it loads with the held sample in it; saved again it is a
/// version-9 state (the regulator's words longer) that loads and continues
/// exactly as the controller loaded from version 6.
#[test]
fn a_state_written_by_format_version_6_loads() {
    let bytes = include_bytes!("data/state-v6.bin");
    let mut c = load_held_spike(bytes, 6);
    let again = saved(&c);
    assert_eq!(version_of(&again), 9);
    assert_eq!(again.len(), bytes.len() + 8 * v7_words(&configs()[3]));
    let mut resaved = Controller::load(&again).expect("its re-save loads");
    assert_eq!(saved(&resaved), again, "and re-saves to the same bytes");
    continue_identically(&mut c, &mut resaved, 600, "v6 and its v9 re-save");
}

/// `tests/data/state-v7.bin` was written by format version 7 right after a
/// held spike: it loads with the held sample in it; saved again it is a
/// version-9 state of the same length that loads, re-saves to the same
/// bytes and continues exactly as the controller loaded from version 7.
#[test]
fn a_state_written_by_format_version_7_loads() {
    let bytes = include_bytes!("data/state-v7.bin");
    let mut c = load_held_spike(bytes, 7);
    let again = saved(&c);
    assert_eq!(version_of(&again), 9);
    assert_eq!(again.len(), bytes.len());
    let mut resaved = Controller::load(&again).expect("its re-save loads");
    assert_eq!(saved(&resaved), again, "and re-saves to the same bytes");
    continue_identically(&mut c, &mut resaved, 600, "v7 and its v9 re-save");
}

/// `tests/data/state-v8.bin` was written by format version 8 right after a
/// held spike: it loads with the held sample in it, every information
/// matrix of its dead-time bank kept (version 8 propagated all of them);
/// saved again it is a version-9 state with the same words, which loads
/// and continues exactly as the controller loaded from version 8.
#[test]
fn a_state_written_by_format_version_8_loads() {
    let bytes = include_bytes!("data/state-v8.bin");
    let mut c = load_held_spike(bytes, 8);
    let again = saved(&c);
    assert_eq!(version_of(&again), 9);
    assert_eq!(again.len(), bytes.len());
    let payload = 8 + 4 + 8..bytes.len() - 4;
    assert_eq!(again[payload.clone()], bytes[payload], "the same words");
    let mut resaved = Controller::load(&again).expect("its re-save loads");
    continue_identically(&mut c, &mut resaved, 600, "v8 and its v9 re-save");
}

/// `tests/data/state-v9.bin` was written by format version 9 right after a
/// held spike ([`write_the_version_9_state`]): it loads, the held sample is
/// in it, and saving it again gives the same bytes: the format is
/// unchanged. Its bank holds candidates whose information matrix was left
/// behind (written as zeros), which a restored controller rebuilds when
/// read (that it then continues bit for bit as the saved one is
/// `restart_exact.rs`'s and hammerstein-rls' `state.rs`'s). A future format must keep
/// loading it, or this test must assert the documented
/// `LoadError::UnsupportedVersion(9)` (INVALID_INPUT through the C ABI), as
/// the test below does for version 4.
#[test]
fn a_state_written_by_format_version_9_loads() {
    let bytes = include_bytes!("data/state-v9.bin");
    let c = load_held_spike(bytes, 9);
    assert_eq!(saved(&c), bytes, "re-saved to the same bytes");
    // Matrices left behind: runs of zero words longer than any in a
    // version-8 state, where every matrix is kept (the longest zero run
    // there is a ring's or a gauge-fixed block's).
    assert!(
        longest_zero_run(bytes) > longest_zero_run(include_bytes!("data/state-v8.bin")),
        "the bank left an information matrix behind"
    );
    // Left behind at the save, rebuilt when read: the loaded controller
    // and one loaded from its re-save continue alike.
    let mut c = c;
    let mut resaved = Controller::load(&saved(&c)).expect("its re-save loads");
    continue_identically(&mut c, &mut resaved, 600, "v9 and its re-save");

    let mut other = bytes.to_vec();
    other[8] = 10; // another format version (the CRC is checked after it)
    assert_eq!(
        Controller::load(&other).unwrap_err(),
        LoadError::UnsupportedVersion(10)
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
