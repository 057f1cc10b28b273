//! The controller's contract beyond control quality: bad input, modes,
//! fallbacks and persistence (ABI.md). Each test drives a simulated
//! first-order Hammerstein plant so the controller is in a realistic state.

use fhgpc::{flags, Config, Controller, Mode, Quality, StepInput, StepStatus};

/// y(k+1) = a y(k) + (1 − a) f(u(k − delay)), f(u) = u² + 0.5u.
struct Plant {
    a: f64,
    x: f64,
    line: Vec<f64>,
}

impl Plant {
    fn new(delay: usize) -> Self {
        Plant {
            a: (-1.0f64 / 30.0).exp(),
            x: 0.0,
            line: vec![0.0; delay + 1],
        }
    }
    fn y(&self) -> f64 {
        self.x
    }
    fn apply(&mut self, u: f64) {
        self.line.rotate_right(1);
        self.line[0] = u;
        let ud = *self.line.last().unwrap();
        self.x = self.a * self.x + (1.0 - self.a) * (ud * ud + 0.5 * ud);
    }
}

fn config() -> Config {
    Config {
        nd: 4,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.1,
        du_max: 0.2,
        ..Config::default()
    }
}

fn setpoint(k: usize) -> f64 {
    if (k / 150) % 2 == 0 {
        0.2
    } else {
        0.8
    }
}

/// Runs `n` samples from `k0`, returning the outputs.
fn drive(c: &mut Controller, p: &mut Plant, k0: usize, n: usize) -> Vec<f64> {
    (k0..k0 + n)
        .map(|k| {
            let u = c.step(setpoint(k), p.y()).unwrap().u;
            p.apply(u);
            u
        })
        .collect()
}

#[test]
fn outputs_respect_amplitude_and_rate_limits() {
    let cfg = config();
    let (mut c, mut p) = (Controller::new(cfg).unwrap(), Plant::new(4));
    let u = drive(&mut c, &mut p, 0, 1200);
    let mut prev = cfg.u_init;
    for &x in &u {
        assert!((cfg.u_min..=cfg.u_max).contains(&x));
        assert!((x - prev).abs() <= cfg.du_max + 1e-12);
        prev = x;
    }
    // It controls: the late error at the high level is small.
    let e = (setpoint(1199) - p.y()).abs();
    assert!(e < 0.02, "final error {e}");
}

#[test]
fn invalid_inputs_are_rejected_and_change_nothing() {
    let (mut c, mut p) = (Controller::new(config()).unwrap(), Plant::new(4));
    drive(&mut c, &mut p, 0, 300);
    let twin = c.clone();
    let before = c.diagnostics();
    let snan = f64::from_bits(0x7ff0_0000_0000_0001);
    for (r, y) in [
        (0.5, f64::NAN),
        (0.5, snan),
        (0.5, f64::INFINITY),
        (0.5, 2e12),
        (f64::NAN, 0.3),
        (-f64::INFINITY, 0.3),
    ] {
        let e = c.step(r, y).unwrap_err();
        assert_eq!(e.held.u, before.u, "the last output is held");
    }
    for u in [f64::INFINITY, -0.1, 1.5] {
        let input = StepInput {
            setpoint: 0.5,
            y: 0.3,
            u_applied: u,
            ..StepInput::default()
        };
        assert!(c.step_ex(&input).is_err());
        assert!(c.set_applied_input(u).is_err());
    }
    assert_eq!(
        c.diagnostics().steps,
        before.steps,
        "rejected calls do not count"
    );
    // The diagnostics describe the last call: a rejected u_applied.
    assert_eq!(c.diagnostics().flags & flags::MEASUREMENT_REJECT, 0);
    assert_ne!(c.diagnostics().flags & flags::INPUT_REJECT, 0);
    // The learned state is unchanged: the continuation equals the twin's.
    let mut twin = twin;
    let mut p2 = Plant {
        a: p.a,
        x: p.x,
        line: p.line.clone(),
    };
    assert_eq!(
        drive(&mut c, &mut p, 300, 200),
        drive(&mut twin, &mut p2, 300, 200)
    );
}

#[test]
fn bad_quality_holds_the_output_and_learns_nothing() {
    let (mut c, mut p) = (Controller::new(config()).unwrap(), Plant::new(4));
    drive(&mut c, &mut p, 0, 400);
    let model_before: Vec<f64> = {
        let (a, b, d) = c.model();
        a.iter().chain(b).chain(d).copied().collect()
    };
    let held = c.diagnostics().u;
    for quality in [Quality::Bad, Quality::Uncertain] {
        for _ in 0..5 {
            let out = c
                .step_ex(&StepInput {
                    setpoint: 0.9,
                    y: 123.0,
                    quality,
                    ..StepInput::default()
                })
                .unwrap();
            assert_eq!(out.u, held);
            assert_ne!(out.flags & flags::MEASUREMENT_REJECT, 0);
            p.apply(out.u);
        }
    }
    let (a, b, d) = c.model();
    let after: Vec<f64> = a.iter().chain(b).chain(d).copied().collect();
    assert_eq!(model_before, after);
    // And it resumes control afterwards.
    drive(&mut c, &mut p, 410, 600);
    assert!((setpoint(1009) - p.y()).abs() < 0.03);
}

#[test]
fn manual_mode_tracks_and_the_return_to_auto_is_bumpless() {
    let cfg = config();
    let (mut c, mut p) = (Controller::new(cfg).unwrap(), Plant::new(4));
    drive(&mut c, &mut p, 0, 400);
    let manual_u = 0.35;
    for mode in [Mode::Manual, Mode::Track] {
        for _ in 0..100 {
            let out = c
                .step_ex(&StepInput {
                    setpoint: 0.8,
                    y: p.y(),
                    mode,
                    u_applied: manual_u,
                    ..StepInput::default()
                })
                .unwrap();
            assert_eq!(out.u, manual_u);
            assert_eq!(out.status, StepStatus::Ok);
            p.apply(out.u);
        }
    }
    let out = c.step(0.8, p.y()).unwrap();
    assert!(
        (out.u - manual_u).abs() <= cfg.du_max + 1e-12,
        "bump {}",
        out.u - manual_u
    );
    let dv = c.diagnostics().dv;
    assert!(dv.abs() <= cfg.dv_max + 1e-12);
}

#[test]
fn save_and_load_continue_bit_for_bit() {
    for cfg in [
        config(),
        Config {
            nd: 2,
            nd_max: 6,
            ..config()
        },
        Config {
            backlash: 0.04,
            ..config()
        },
    ] {
        let (mut c, mut p) = (Controller::new(cfg).unwrap(), Plant::new(4));
        drive(&mut c, &mut p, 0, 500);
        let n = c.save_len();
        assert_eq!(c.save_into(&mut vec![0u8; n - 1]), Err(n));
        let mut buf = vec![0u8; n];
        assert_eq!(c.save_into(&mut buf), Ok(n));
        let mut restored = Controller::load(&buf).unwrap();
        assert_eq!(restored.diagnostics(), c.diagnostics());
        let mut p2 = Plant {
            a: p.a,
            x: p.x,
            line: p.line.clone(),
        };
        assert_eq!(
            drive(&mut c, &mut p, 500, 300),
            drive(&mut restored, &mut p2, 500, 300)
        );
    }
}

#[test]
fn corrupted_saved_states_are_errors() {
    let (mut c, mut p) = (Controller::new(config()).unwrap(), Plant::new(4));
    drive(&mut c, &mut p, 0, 200);
    let mut buf = vec![0u8; c.save_len()];
    c.save_into(&mut buf).unwrap();
    for len in [0, 1, 19, 20, 100, buf.len() - 1] {
        assert!(Controller::load(&buf[..len]).is_err());
    }
    let mut s: u64 = 99;
    for _ in 0..300 {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
        let mut bad = buf.clone();
        let i = (s >> 20) as usize % bad.len();
        bad[i] ^= 1 << ((s >> 8) % 8);
        assert!(Controller::load(&bad).is_err());
    }
    assert!(Controller::load(b"not a state at all, just bytes.").is_err());
}

#[test]
fn dither_excites_a_settled_loop_only_when_asked() {
    let cfg = config();
    let spread = |tuning: fhgpc::Tuning| {
        let (mut c, mut p) = (Controller::with_tuning(cfg, tuning).unwrap(), Plant::new(4));
        let ys: Vec<f64> = (0..3000)
            .map(|_| {
                let u = c.step(0.5, p.y()).unwrap().u;
                p.apply(u);
                p.y()
            })
            .collect();
        let late = &ys[2000..];
        let (lo, hi) = late
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &y| {
                (l.min(y), h.max(y))
            });
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        (hi - lo, mean)
    };
    let (still, _) = spread(fhgpc::Tuning::default());
    let (dithered, mean) = spread(fhgpc::Tuning {
        dither_amplitude: 0.02,
        ..fhgpc::Tuning::default()
    });
    assert!(
        still < 1e-3,
        "without dither the settled output stays put: spread {still}"
    );
    // It runs only while the loop is settled, so the output moves by a
    // fraction of the amplitude before the excitation test stops it again.
    assert!(
        dithered > 0.005 && dithered > 10.0 * still,
        "the dither moves the output: spread {dithered}"
    );
    assert!(
        (mean - 0.5).abs() < 0.01,
        "and keeps it centred on the set point: mean {mean}"
    );
}

// Fuzz finding (target `load`, issue 17): a backlash crossing longer than
// any horizon, backlash / du_max = 5e299 moves, overflowed the plan's length
// `hc + crossing` (a panic with overflow checks, a wrapped length without).
// The plan is capped at its move limit instead.
#[test]
fn a_backlash_wider_than_any_rate_can_cross_is_planned_within_the_move_cap() {
    let cfg = Config {
        backlash: 0.5,
        du_max: 1e-300,
        ..config()
    };
    let mut c = Controller::new(cfg).expect("a valid configuration");
    let mut p = Plant::new(4);
    let u = drive(&mut c, &mut p, 0, 20);
    assert!(u
        .iter()
        .all(|u| u.is_finite() && (cfg.u_min..=cfg.u_max).contains(u)));
}
