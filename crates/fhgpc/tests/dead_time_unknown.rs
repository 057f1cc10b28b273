//! `nd_max = ND_UNKNOWN`: a user who does not know the dead time says so,
//! and the controller estimates it over the prediction horizon.

use fhgpc::{Config, Controller, ND_UNKNOWN};

/// The plant's dead time, not told to the controller.
const DELAY: usize = 8;
/// Set-point levels, each held `LEVEL` samples.
const LEVELS: [f64; 8] = [0.5, 0.3, 0.7, 0.4, 0.6, 0.25, 0.75, 0.45];
const LEVEL: usize = 600;

/// First-order plant `x(k+1) = a x(k) + (1 − a) f(u(k − DELAY))`, `τ` = 15
/// samples, `f(u) = 0.1 + 0.8 √u`, measured with uniform noise of standard
/// deviation 0.002, under `cfg`; returns per level the mean `|r − x|` over
/// its last 100 samples, and the controller.
fn run(cfg: Config) -> (Vec<f64>, Controller) {
    let mut c = Controller::new(cfg).unwrap();
    let f = |u: f64| 0.1 + 0.8 * u.sqrt();
    let a = (-1.0f64 / 15.0).exp();
    let mut x = f(0.0);
    let mut line = [0.0f64; DELAY + 1];
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed as f64 / u64::MAX as f64 - 0.5) * 2.0 * 3f64.sqrt() * 0.002
    };
    let mut errors = Vec::new();
    for r in LEVELS {
        let mut e = 0.0;
        for k in 0..LEVEL {
            let u = c.step(r, x + noise()).unwrap().u;
            line.rotate_right(1);
            line[0] = u;
            x = a * x + (1.0 - a) * f(line[DELAY]);
            if k >= LEVEL - 100 {
                e += (r - x).abs() / 100.0;
            }
        }
        errors.push(e);
    }
    (errors, c)
}

fn config(nd_max: usize) -> Config {
    Config {
        hp: 20,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.1,
        nd_max,
        ..Config::default()
    }
}

/// Measured: with `ND_UNKNOWN` the bank over `0..=20` finds the dead time
/// (8) and every level settles (mean |r − x| over its last 100 samples
/// 0.0020–0.0058); told nothing (`nd_max = 0`, a dead time of zero) no
/// level settles to 0.01 and the mean over the levels is 0.203 (up to
/// 0.49 on one).
#[test]
fn an_untold_dead_time_is_found_over_the_horizon_and_the_loop_settles() {
    let (errors, c) = run(config(ND_UNKNOWN));
    assert_eq!(c.config().nd_max, 20, "resolved to max(nd, hp)");
    assert_eq!(c.diagnostics().nd_estimate, DELAY);
    for (r, e) in LEVELS.iter().zip(&errors) {
        assert!(*e < 0.01, "level {r}: mean |e| {e}");
    }

    let (errors, c) = run(config(0));
    assert_eq!(c.diagnostics().nd_estimate, 0);
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean > 0.1, "told a dead time of zero: mean |e| {mean}");
    assert!(errors.iter().all(|e| *e > 0.01), "{errors:?}");
}

#[test]
fn the_unknown_bound_resolves_at_construction_to_the_horizon() {
    let unknown = Config {
        nd: 3,
        ..config(ND_UNKNOWN)
    };
    assert!(unknown.validate().is_ok());
    assert!(unknown.estimates_dead_time());
    let resolved = unknown.resolved();
    assert_eq!(
        resolved,
        Config {
            nd_max: 20,
            ..unknown
        }
    );
    assert_eq!(
        unknown.identification_size(),
        resolved.identification_size()
    );
    // A told bound is left as it is.
    assert_eq!(resolved.resolved(), resolved);
    assert_eq!(config(0).resolved(), config(0));
    // A minimum at or past the horizon: a fixed dead time.
    let late = Config { nd: 25, ..unknown };
    assert_eq!(late.resolved().nd_max, 25);
    assert!(!late.estimates_dead_time());

    let c = Controller::new(unknown).unwrap();
    assert_eq!(*c.config(), resolved);
    assert_eq!(
        Controller::state_size(unknown, Default::default()).unwrap(),
        Controller::state_size(resolved, Default::default()).unwrap()
    );
    // Saved as the number: the restarted controller reports it.
    let mut state = vec![0u8; c.save_len()];
    c.save_into(&mut state).unwrap();
    assert_eq!(Controller::load(&state).unwrap().config().nd_max, 20);
}

#[test]
fn an_unknown_bound_past_the_size_limits_is_the_typed_error() {
    // Past 255 candidates' bound.
    let long = Config {
        hp: 300,
        hc: 2,
        ..config(ND_UNKNOWN)
    };
    assert_eq!(long.validate().unwrap_err().field, "nd_max");
    assert_eq!(Controller::new(long).unwrap_err().field, "nd_max");
    // Past the identifiers' size: (na + nb n_sets)^2 = 81^2 = 6561 entries
    // a candidate, 159 candidates at most; a told bank of 101 fits, the
    // unknown one of 201 does not.
    let wide = Config {
        n_sets: 20,
        nb: 4,
        hp: 200,
        ..config(ND_UNKNOWN)
    };
    assert!(Config {
        nd_max: 100,
        ..wide
    }
    .validate()
    .is_ok());
    let e = Controller::new(wide).unwrap_err();
    assert_eq!(e.field, "nd_max");
    assert!(e.requirement.contains("1048576"), "{e}");
    // Any other number past 255 is still refused.
    assert_eq!(config(256).validate().unwrap_err().field, "nd_max");
    assert_eq!(
        config(ND_UNKNOWN - 1).validate().unwrap_err().field,
        "nd_max"
    );
}

#[test]
fn a_retune_cannot_change_the_resolved_bound() {
    let mut c = Controller::new(config(ND_UNKNOWN)).unwrap();
    let tuning = *c.tuning();
    // The same configuration, a new move penalty: the same bound.
    let calmer = Config {
        lambda: 0.2,
        ..config(ND_UNKNOWN)
    };
    c.retune(calmer, tuning).unwrap();
    assert_eq!(c.config().nd_max, 20);
    assert_eq!(c.config().lambda, 0.2);
    // A longer horizon would resolve to another bank: refused, unchanged.
    let longer = Config { hp: 25, ..calmer };
    assert_eq!(c.retune(longer, tuning).unwrap_err().field, "nd_max");
    assert_eq!(*c.config(), calmer.resolved());
    // With the running number, the horizon changes and the bank stays.
    c.retune(
        Config {
            nd_max: 20,
            ..longer
        },
        tuning,
    )
    .unwrap();
    assert_eq!((c.config().hp, c.config().nd_max), (25, 20));
}
