//! The simulated plants against closed forms.

use fhgpc_sim::{chapter5, HammersteinPlant, Nonlinearity, ScenarioSet};

/// A one-scenario file on the chapter 5 defaults with extra keys.
fn scenario_with(extra: &str) -> ScenarioSet {
    ScenarioSet::parse(&format!(
        r#"
        [defaults]
        sample_time = 2.0
        delay = 4
        u_min = 0.0
        u_max = 1.0
        u_init = 0.0
        n_sets = 6
        dv_max = 0.1
        na = 1
        nb = 2
        reference = {{ kind = "pulse", low = 0.1, high = 0.7, half_period = 600.0 }}
        tuning = {{ lambda = 0.1, hc = 1, hp = 2, xi = 0.7 }}
        [[scenario]]
        name = "s"
        nonlinearity = "square_c"
        tau = 10.0
        duration = 200.0
        {extra}
        "#
    ))
    .unwrap()
}

/// The step response of `f` → lag → dead time: `y(k) = f(u) (1 − a^(k−delay))`
/// for `k ≥ delay`, 0 before (u steps at k = 0 from u_init = 0, f(0) = 0).
#[test]
fn step_response_matches_the_closed_form() {
    let set = chapter5().unwrap();
    for name in ["system_a", "system_b", "system_c", "varying"] {
        let spec = &set.get(name).unwrap().plant;
        for u in [0.25, 0.6, 1.0] {
            let mut plant = HammersteinPlant::new(spec);
            let a = (-spec.sample_time / spec.tau).exp();
            let gain = spec.nonlinearity.eval(u);
            for k in 0..3000 {
                let expected = if k < spec.delay {
                    0.0
                } else {
                    gain * (1.0 - a.powi((k - spec.delay) as i32))
                };
                assert!(
                    (plant.y() - expected).abs() < 1e-12,
                    "{name} u={u} k={k}: {} vs {expected}",
                    plant.y()
                );
                plant.apply(u);
            }
        }
    }
}

/// A change of τ at t = 60 s (k = 30): from there the lag relaxes towards
/// the same steady state with the new pole, `x(k) = v + (x(30) − v) a₂^(k−30)`.
#[test]
fn tau_change_switches_the_pole_at_its_sample() {
    let set = scenario_with("changes = [ { at = 60.0, tau = 4.0 } ]");
    let spec = &set.get("s").unwrap().plant;
    let (a1, a2) = ((-2.0f64 / 10.0).exp(), (-2.0f64 / 4.0).exp());
    let v = Nonlinearity::SquareC.eval(0.8);
    let x30 = v * (1.0 - a1.powi(30 - 4));
    let mut plant = HammersteinPlant::new(spec);
    for k in 0..100 {
        let expected = if k <= 30 {
            v * (1.0 - a1.powi(k - 4).min(1.0))
        } else {
            v + (x30 - v) * a2.powi(k - 30)
        };
        assert!((plant.y() - expected).abs() < 1e-12, "k={k}");
        plant.apply(0.8);
    }
}

/// A change of f at t = 40 s (k = 20) changes v(20), which reaches y after
/// the dead time: `y(k) = x_old(k)` up to k = 25, then the new input drives it.
#[test]
fn nonlinearity_change_enters_through_the_delay_line() {
    let set = scenario_with("changes = [ { at = 40.0, nonlinearity = \"cubic\" } ]");
    let spec = &set.get("s").unwrap().plant;
    let a = (-2.0f64 / 10.0).exp();
    let (v1, v2) = (
        Nonlinearity::SquareC.eval(0.5),
        Nonlinearity::Cubic.eval(0.5),
    );
    let mut plant = HammersteinPlant::new(spec);
    for k in 0..80 {
        let expected = if k <= 24 {
            v1 * (1.0 - a.powi(k - 4).min(1.0))
        } else {
            let x24 = v1 * (1.0 - a.powi(20));
            v2 + (x24 - v2) * a.powi(k - 24)
        };
        assert!((plant.y() - expected).abs() < 1e-12, "k={k}");
        plant.apply(0.5);
    }
}

/// Backlash: a constant command u settles at f(u − w/2); the rate limit turns
/// a step of the command into a ramp of the actuator output.
#[test]
fn actuator_backlash_and_rate_limit_reach_the_plant() {
    let set = scenario_with("backlash = 0.1\ndu_max = 0.05");
    let spec = &set.get("s").unwrap().plant;
    let mut plant = HammersteinPlant::new(spec);
    for k in 0..100 {
        let applied = plant.apply(0.6);
        let ramp = (0.05 * (k + 1) as f64).min(0.6);
        let expected_ua = (ramp - 0.05).max(0.0);
        assert!((applied.u_a - expected_ua).abs() < 1e-12, "k={k}");
        assert!((applied.v - Nonlinearity::SquareC.eval(expected_ua)).abs() < 1e-15);
    }
    assert!((plant.y() - Nonlinearity::SquareC.eval(0.55)).abs() < 1e-6);
}

/// The noise is additive and only on the measurement: y − x has the
/// requested standard deviation, and the same seed gives the same run.
#[test]
fn measurement_noise_is_seeded_and_additive() {
    let set = chapter5().unwrap();
    let spec = &set.get("system_c_noise").unwrap().plant;
    let run = || {
        let mut plant = HammersteinPlant::new(spec);
        let mut e = Vec::new();
        for _ in 0..20_000 {
            e.push(plant.y() - plant.x());
            plant.apply(0.5);
        }
        e
    };
    let e = run();
    assert_eq!(e, run());
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let std = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 5.0 * 0.005 / n.sqrt());
    assert!((std / 0.005 - 1.0).abs() < 5.0 / (2.0 * n).sqrt());
}
