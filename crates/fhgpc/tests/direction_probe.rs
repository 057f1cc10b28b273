//! Supervisor rule 5: the direction probe finds a reverse-acting plant the
//! increasing prior cannot see, and confirms a plant of the prior's sign
//! whose set point is out of reach, each with one probe.

use fhgpc::{flags, Config, Controller, Mode, StepInput};

/// First-order plant `x(k+1) = a x(k) + (1 − a) f(u(k − 2))`, at rest at
/// `f(0)`, measured with uniform noise of standard deviation 0.002 (without
/// noise an output still to 1e-8 would already count as moving); returns
/// the noise-free output trace, the samples with the probe flag, and the
/// controller.
fn run(
    f: fn(f64) -> f64,
    setpoints: &[(usize, f64)],
    samples: usize,
) -> (Vec<f64>, usize, Controller) {
    let cfg = Config {
        nd: 2,
        hp: 12,
        dv_max: 0.1,
        ..Config::default()
    };
    let mut c = Controller::new(cfg).unwrap();
    let a = (-1.0f64 / 20.0).exp();
    let mut x = f(0.0);
    let mut line = [0.0f64; 3];
    let (mut ys, mut probing) = (Vec::new(), 0);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        // Uniform on ±√3·0.002: standard deviation 0.002.
        (seed as f64 / u64::MAX as f64 - 0.5) * 2.0 * 3f64.sqrt() * 0.002
    };
    for k in 0..samples {
        let r = setpoints
            .iter()
            .rev()
            .find(|(from, _)| k >= *from)
            .map_or(0.0, |s| s.1);
        let out = c.step(r, x + noise()).unwrap();
        assert!((0.0..=1.0).contains(&out.u));
        // The probe, too, keeps |Δv| <= dv_max.
        let dv = c.diagnostics().dv;
        assert!(dv.abs() <= c.config().dv_max + 1e-12, "k {k}: dv {dv}");
        if out.flags & flags::PROBING != 0 {
            probing += 1;
        }
        line.rotate_right(1);
        line[0] = out.u;
        x = a * x + (1.0 - a) * f(line[2]);
        ys.push(x);
    }
    (ys, probing, c)
}

fn mean_abs_error(ys: &[f64], r: f64) -> f64 {
    ys.iter().map(|y| (y - r).abs()).sum::<f64>() / ys.len() as f64
}

#[test]
fn a_reverse_acting_plant_is_found_and_controlled() {
    let f = |u: f64| 1.0 - u.powf(1.5);
    let (ys, probing, c) = run(f, &[(0, 0.5), (1500, 0.2), (2500, 0.8)], 3500);
    // Without the probe the loop sits at u = 0, y = 1 for ever.
    assert!(probing > 0);
    let d = c.model().2;
    assert!(d[d.len() - 1] < d[0], "map not decreasing: {d:?}");
    for (level, r) in [(1500, 0.5), (2500, 0.2), (3500, 0.8)] {
        let e = mean_abs_error(&ys[level - 200..level], r);
        assert!(e < 0.01, "level {r}: mean |e| {e}");
    }
}

#[test]
fn an_unreachable_set_point_costs_one_probe_and_keeps_the_sign() {
    let f = |u: f64| 0.2 + 0.6 * u + 0.2 * u * u;
    // 0.1 is below f(0): the command rests at u_min, the output still.
    let (ys, probing, c) = run(f, &[(0, 0.1), (1500, 0.6)], 2500);
    assert!(probing > 0);
    // One probe, held for its whole length, then never again.
    let cfg = c.config();
    let hold = cfg.nd + 90; // nd + 3 prior time constants (30 s)
    assert_eq!(probing, hold, "probe samples");
    let d = c.model().2;
    assert!(d[d.len() - 1] > d[0], "map not increasing: {d:?}");
    let e = mean_abs_error(&ys[2300..2500], 0.6);
    assert!(e < 0.01, "mean |e| {e}");
}

/// A static map of a plant.
type Map = fn(f64) -> f64;

/// Rule 2: once a model learned from moving data has fixed the sign of the
/// static gain, no candidate reverses it, however well it fits. The data
/// come from an operator's exciting input in MANUAL (the controller learns
/// from what is applied), first on an increasing plant, then on one that
/// reverses: the strongest evidence a candidate can bring, and something no
/// process does in operation. The map stays increasing; the same data
/// reverse it when the direction was never confirmed (the check that the
/// test can fail).
#[test]
fn a_confirmed_direction_is_never_reversed_by_a_candidate() {
    let cfg = Config {
        nd: 2,
        hp: 12,
        dv_max: 0.1,
        ..Config::default()
    };
    let a = (-1.0f64 / 20.0).exp();
    let increasing = |u: f64| 0.2 + 0.6 * u;
    let decreasing = |u: f64| 0.8 - 0.6 * u;
    // Levels held 150 samples (7 time constants), in a fixed order over
    // the range.
    let level = |k: usize| [0.5, 0.1, 0.9, 0.3, 0.7, 0.2, 0.8, 0.4][(k / 150) % 8];
    let run = |phases: &[(usize, Map)]| {
        let mut c = Controller::new(cfg).unwrap();
        let (mut x, mut line) = (0.2, [0.0f64; 3]);
        let mut signs = Vec::new();
        let mut k = 0;
        for &(samples, f) in phases {
            for _ in 0..samples {
                let u = level(k);
                let input = StepInput {
                    setpoint: 0.5,
                    y: x,
                    mode: Mode::Manual,
                    u_applied: u,
                    ..StepInput::default()
                };
                c.step_ex(&input).unwrap();
                line.rotate_right(1);
                line[0] = u;
                x = a * x + (1.0 - a) * f(line[2]);
                k += 1;
            }
            let d = c.model().2;
            signs.push((d[d.len() - 1] - d[0]).signum());
        }
        signs
    };
    // Confirmed increasing, then the plant reverses: kept.
    assert_eq!(run(&[(2400, increasing), (2400, decreasing)]), [1.0, 1.0]);
    // Never confirmed (the plant reverses from the first sample, a prior
    // is no confirmation): the same decreasing data reverse the map.
    assert_eq!(run(&[(2400, decreasing)]), [-1.0]);
}
