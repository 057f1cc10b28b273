//! The contract defects of issue 17, each pinned by a test that failed
//! before its fix (docs/ABI.md; RELIABILITY.md, "Contract defects fixed").

use fhgpc::{flags, Config, Controller, Mode, Quality, StepInput, StepStatus, Tuning};

/// y(k+1) = a y(k) + (1 − a) f(u(k − 3)), f(u) = u² + 0.5u.
#[derive(Clone)]
struct Plant {
    x: f64,
    line: [f64; 4],
}

impl Plant {
    fn new() -> Self {
        Plant {
            x: 0.0,
            line: [0.0; 4],
        }
    }
    fn apply(&mut self, u: f64) {
        let a = (-1.0f64 / 30.0).exp();
        self.line.rotate_right(1);
        self.line[0] = u;
        let ud = self.line[3];
        self.x = a * self.x + (1.0 - a) * (ud * ud + 0.5 * ud);
    }
}

fn config() -> Config {
    Config {
        nd: 3,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.1,
        du_max: 0.2,
        ..Config::default()
    }
}

fn setpoint(k: usize) -> f64 {
    if (k / 100) % 2 == 0 {
        0.3
    } else {
        0.7
    }
}

fn drive(c: &mut Controller, p: &mut Plant, k0: usize, n: usize) -> Vec<f64> {
    (k0..k0 + n)
        .map(|k| {
            let u = c.step(setpoint(k), p.x).unwrap().u;
            p.apply(u);
            u
        })
        .collect()
}

fn sample(setpoint: f64, y: f64, quality: Quality, mode: Mode, u_applied: f64) -> StepInput {
    StepInput {
        setpoint,
        y,
        quality,
        mode,
        u_applied,
    }
}

/// `forgetting = 1` (no forgetting) is in the contract's range; the
/// default `forgetting_max` (0.9995) below it used to make it
/// INVALID_CONFIG. Now the variation is simply off.
#[test]
fn forgetting_one_is_accepted_with_the_default_tuning() {
    let cfg = Config {
        forgetting: 1.0,
        ..config()
    };
    let mut c = Controller::new(cfg).expect("forgetting = 1 is valid");
    let mut p = Plant::new();
    let u = drive(&mut c, &mut p, 0, 300);
    assert!(u.iter().all(|u| (cfg.u_min..=cfg.u_max).contains(u)));
    // forgetting_max is judged on its own range.
    let bad = Tuning {
        forgetting_max: 0.5,
        ..Tuning::default()
    };
    assert_eq!(
        Controller::with_tuning(cfg, bad).unwrap_err().field,
        "forgetting_max"
    );
}

/// A failed transmitter: BAD quality with a NaN value. `y` is not
/// inspected, so the sample is the same as BAD with any other value: the
/// histories advance (time does not slip), the output is held, and the
/// continuation equals that of a twin that got BAD with a number.
#[test]
fn bad_quality_is_read_before_the_value() {
    let (mut c, mut p) = (Controller::new(config()).unwrap(), Plant::new());
    drive(&mut c, &mut p, 0, 250);
    let (mut twin, mut p2) = (c.clone(), p.clone());
    let steps = c.diagnostics().steps;
    let snan = f64::from_bits(0x7ff0_0000_0000_0001);
    for (k, y) in [f64::NAN, snan, f64::INFINITY, 1e300]
        .into_iter()
        .enumerate()
    {
        for quality in [Quality::Bad, Quality::Uncertain] {
            let r = setpoint(250 + k);
            let a = c.step_ex(&sample(r, y, quality, Mode::Auto, f64::NAN));
            let b = twin.step_ex(&sample(r, 0.123, quality, Mode::Auto, f64::NAN));
            let (a, b) = (a.expect("BAD quality: y not inspected"), b.unwrap());
            assert_eq!(a, b);
            assert_ne!(a.flags & flags::MEASUREMENT_REJECT, 0);
            p.apply(a.u);
            p2.apply(b.u);
        }
    }
    assert_eq!(c.diagnostics().steps, steps + 8, "time advanced");
    assert_eq!(
        drive(&mut c, &mut p, 258, 200),
        drive(&mut twin, &mut p2, 258, 200)
    );
}

/// In MANUAL and TRACK a NaN `y` (GOOD quality) or set point still records
/// `u_applied` and returns it: the call reports INVALID_INPUT and still
/// runs, an unusable `y` as a BAD-quality sample (a twin given BAD quality,
/// or the same `y` and any set point, continues identically).
#[test]
fn manual_and_track_track_through_a_bad_value() {
    for mode in [Mode::Manual, Mode::Track] {
        let (mut c, mut p) = (Controller::new(config()).unwrap(), Plant::new());
        drive(&mut c, &mut p, 0, 200);
        let mut twin = c.clone();
        for (r, y, ua) in [
            (0.5, f64::NAN, 0.3),
            (f64::NAN, p.x, 0.35),
            (0.5, 2e12, 0.4),
        ] {
            let e = c
                .step_ex(&sample(r, y, Quality::Good, mode, ua))
                .unwrap_err();
            assert_eq!(e.held.u, ua, "{mode:?}: u_applied recorded and returned");
            assert_ne!(e.held.flags & flags::MEASUREMENT_REJECT, 0);
            assert_eq!(c.diagnostics().u, ua);
            // The twin: BAD quality where y was unusable, else the same y
            // (outside AUTO the set point is not used).
            let twin_input = if y.is_finite() && y.abs() <= 1e12 {
                sample(0.5, y, Quality::Good, mode, ua)
            } else {
                sample(0.5, 0.0, Quality::Bad, mode, ua)
            };
            let t = twin.step_ex(&twin_input).unwrap();
            assert_eq!(t.u, ua);
            p.apply(ua);
        }
        let mut p2 = p.clone();
        assert_eq!(
            drive(&mut c, &mut p, 203, 150),
            drive(&mut twin, &mut p2, 203, 150)
        );
    }
}

/// Each call's flags describe that call: the output's and the
/// diagnostics' agree on every call, rejections included, and a rejection
/// does not linger into the next sample's diagnostics.
#[test]
fn flags_describe_each_call_alone() {
    let (mut c, mut p) = (Controller::new(config()).unwrap(), Plant::new());
    let mut rejected = 0;
    for k in 0..600 {
        let input = match k % 7 {
            3 => sample(setpoint(k), f64::NAN, Quality::Good, Mode::Auto, f64::NAN),
            5 => sample(setpoint(k), p.x, Quality::Good, Mode::Auto, 7.0),
            _ => sample(setpoint(k), p.x, Quality::Good, Mode::Auto, f64::NAN),
        };
        let out = match c.step_ex(&input) {
            Ok(o) => o,
            Err(e) => {
                rejected += 1;
                let want = if k % 7 == 3 {
                    flags::MEASUREMENT_REJECT
                } else {
                    flags::INPUT_REJECT
                };
                assert_ne!(e.held.flags & want, 0, "sample {k}");
                e.held
            }
        };
        let d = c.diagnostics();
        assert_eq!(
            d.flags, out.flags,
            "sample {k}: output and diagnostics agree"
        );
        assert_eq!(d.u, out.u, "sample {k}");
        if k % 7 != 3 && k % 7 != 5 {
            assert_eq!(
                d.flags & (flags::MEASUREMENT_REJECT | flags::INPUT_REJECT),
                0
            );
        }
        p.apply(out.u);
    }
    assert!(rejected > 100);
    // An unknown code from C: its own flag, not a measurement rejection.
    let e = c.reject_input("unknown mode");
    assert_eq!(e.held.flags & flags::MEASUREMENT_REJECT, 0);
    assert_ne!(e.held.flags & flags::INPUT_REJECT, 0);
    assert_eq!(c.diagnostics().flags, e.held.flags);
}

/// Every diagnostic is a finite number from construction on: before a
/// prediction exists `y_pred = y` is implied and `prediction_error = 0`.
#[test]
fn every_diagnostic_is_finite_from_the_first_sample() {
    let finite = |c: &Controller| {
        let d = c.diagnostics();
        [d.w, d.v, d.dv, d.u, d.y_pred, d.prediction_error]
            .iter()
            .all(|x| x.is_finite())
    };
    for first in [Quality::Good, Quality::Bad] {
        let mut c = Controller::new(config()).unwrap();
        assert!(finite(&c));
        c.step_ex(&sample(0.5, 0.2, first, Mode::Auto, f64::NAN))
            .unwrap();
        assert!(finite(&c), "{first:?}");
        assert_eq!(c.diagnostics().prediction_error, 0.0, "{first:?}");
        c.step(0.5, 0.2).unwrap();
        assert!(finite(&c));
    }
}

/// Every size within its own cap could still ask for 2.4 GB and minutes of
/// construction (255 candidate dead times of 520 parameters): the
/// identifiers' total size is capped, naming `nd_max`.
#[test]
fn the_identification_size_is_capped() {
    let big = Config {
        n_sets: 64,
        na: 8,
        nb: 8,
        ..config()
    };
    // 520 parameters: three candidates fit (811 200 entries), four do not.
    let at_cap = Config {
        nd_max: big.nd + 2,
        ..big
    };
    assert!(at_cap.identification_size() <= fhgpc::MAX_IDENTIFICATION_SIZE);
    assert!(Controller::new(at_cap).is_ok());
    for nd_max in [big.nd + 3, 255] {
        let e = Controller::new(Config { nd_max, ..big }).unwrap_err();
        assert_eq!(e.field, "nd_max");
    }
}

/// A backlash MIQP held to a node limit of 1 on plans of 4 moves at a
/// command rate of 1/8 of the dead band. Before the branch-and-bound tried
/// the caller's incumbent on an unresolved root, 4 of these 600 plans
/// failed, and their output (the exact inverse of the verified GPC move)
/// was labelled level 1, which the contract defines as the shifted
/// previous plan. Now every plan is found (the shifted incumbent is always
/// solved); a failed plan's label, level 0 with FALLBACK and
/// BACKLASH_UNPLANNED, is checked by the fallback ladder's unit tests.
/// Whatever happens, no output of this loop is a shifted plan (level 1).
#[test]
fn a_failed_backlash_plan_is_labelled_what_it_is() {
    let cfg = Config {
        nd: 2,
        hp: 12,
        hc: 4,
        dv_max: 0.1,
        du_max: 0.005,
        lambda: 0.2,
        backlash: 0.04,
        ..Config::default()
    };
    let tuning = Tuning {
        mip_max_nodes: 1,
        ..Tuning::default()
    };
    let mut c = Controller::with_tuning(cfg, tuning).unwrap();
    let (mut y, mut line) = (0.0f64, [0.0f64; 3]);
    let mut unplanned = 0;
    for k in 0..600 {
        let r = if (k / 60) % 2 == 0 { 0.6 } else { 0.3 };
        let o = c.step(r, y).unwrap();
        if o.flags & flags::BACKLASH_UNPLANNED != 0 {
            unplanned += 1;
            assert_eq!(o.fallback_level, 0, "sample {k}");
            assert_ne!(o.flags & flags::FALLBACK, 0);
            assert_eq!(o.status, StepStatus::Numerical);
        }
        assert_ne!(o.fallback_level, 1, "sample {k}: no shifted plan here");
        y = 0.9 * y + 0.1 * line[2];
        line = [o.u, line[0], line[1]];
    }
    assert_eq!(unplanned, 0, "the incumbent gives a plan at any node limit");
}
