//! A restored controller continues exactly as the saved one would have
//! (docs/ABI.md, "State and retain memory"), also right after the first
//! samples: findings of the `capi_step` fuzz target (RELIABILITY.md,
//! "Fuzzing").

use fhgpc::{Config, Controller};

fn restored(c: &Controller) -> Controller {
    let mut buf = vec![0u8; c.save_len()];
    let n = c.save_into(&mut buf).expect("save_len bytes suffice");
    Controller::load(&buf[..n]).expect("a saved state loads")
}

/// The fuzzer's input (`capi_step`, 10 bytes): dead time estimated in
/// [1, 4], soft output limits; one sample, a save and load, then both
/// controllers fed the same samples must agree bit for bit, diagnostics
/// included.
///
/// Before state format 7 they did not: the first sample's QP ended with
/// the rate bound active, and the GPC keeps that active set, shifted, as
/// the next sample's warm start (`gpc-toeplitz`'s `Gpc`, `warm`/`n_warm`),
/// which was not part of the saved state. The saved controller took the
/// next move from the warm start without iterating (`qp_iterations` 0,
/// `dv` = 0.2 exactly); the restored one solved cold (4 iterations, `dv` =
/// 0.1999999999999993) and its `u` differed by 13 ulps
/// (0.3999999999999993 vs 0.3999999999999986), a difference the learning
/// then carried on. Format 7 saves the warm start (and the rest of the
/// GPC's next-move state; `restart_anywhere.rs`).
#[test]
fn a_restart_after_the_first_sample_with_dead_time_estimation_continues_exactly() {
    let cfg = Config {
        nd: 1,
        nd_max: 4,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.2,
        y_min: 0.0,
        y_max: 0.8,
        ..Config::default()
    };
    let mut a = Controller::new(cfg).unwrap();
    a.step(0.6, 0.0).unwrap();
    let mut b = restored(&a);
    for k in 0..20 {
        let (oa, ob) = (a.step(0.6, 0.0).unwrap(), b.step(0.6, 0.0).unwrap());
        assert_eq!(
            oa.u.to_bits(),
            ob.u.to_bits(),
            "sample {k}: {oa:?} vs {ob:?}"
        );
        assert_eq!(oa, ob, "sample {k}");
        assert_eq!(a.diagnostics(), b.diagnostics(), "sample {k}");
    }
}

/// The fuzzer's input `capi_step/8c1097cf…` (21 bytes, replayed from the
/// committed corpus once the twin was the saved handle): the configuration
/// above, two samples on a first-order lag `y(k+1) = 0.9 y(k) + 0.1 u(k)`,
/// a save and load, then both controllers on the same samples.
///
/// Before state format 8 they parted at the second sample after the load
/// (`u` 0.7999999999999992 vs 0.7999999999999994). The first sample's QP
/// built the soft output rows and their slack; the model changed after it,
/// which marks the rows stale but keeps their shape, and format 7 saved
/// stale rows as "none". The next move, found without the QP, shifts its
/// warm start to at most `n` slots, `n = hc + 1` with the slack: the saved
/// controller kept three, the restored one (`n = hc`) two, and one sample
/// later the saved one went to the QP (4 iterations) while the restored
/// one took its shortcut. Format 8 records the stale blocks.
#[test]
fn a_restart_after_two_samples_with_dead_time_estimation_continues_exactly() {
    let cfg = Config {
        nd: 1,
        nd_max: 4,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.2,
        y_min: 0.0,
        y_max: 0.8,
        ..Config::default()
    };
    let mut a = Controller::new(cfg).unwrap();
    let mut y = 0.0;
    for _ in 0..2 {
        let u = a.step(0.6, y).unwrap().u;
        y = 0.9 * y + 0.1 * u;
    }
    let mut b = restored(&a);
    for k in 0..20 {
        let (oa, ob) = (a.step(0.6, y).unwrap(), b.step(0.6, y).unwrap());
        assert_eq!(
            oa.u.to_bits(),
            ob.u.to_bits(),
            "sample {k}: {oa:?} vs {ob:?}"
        );
        assert_eq!(oa, ob, "sample {k}");
        assert_eq!(a.diagnostics(), b.diagnostics(), "sample {k}");
        y = 0.9 * y + 0.1 * oa.u;
    }
}
