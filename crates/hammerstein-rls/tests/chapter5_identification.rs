//! Identification of the chapter 5 plants (issue 4, "How it is checked"):
//! multi-level random excitation, dead-time bank over nd ∈ [0, 30], and the
//! noisy case with and without bias compensation, and with instrumental
//! variables. The figures are printed
//! (`cargo test -- --nocapture`) for the report.

mod support;

use hammerstein_rls::{
    BiasCompensation, DeadTimeBank, DeadTimeSettings, Estimator, FhIdentifier, IdentifierSettings,
    RlsSettings, Structure,
};
use support::{best_fit, multilevel, simulate, Rng, Scenario, DELAY, SAMPLE_TIME, SCENARIOS};
use ts_fuzzy::Partition;

fn settings(bias: BiasCompensation) -> IdentifierSettings {
    IdentifierSettings {
        rls: RlsSettings {
            lambda: 1.0,
            ..RlsSettings::default()
        },
        bias_compensation: bias,
        ..IdentifierSettings::default()
    }
}

fn iv_settings() -> IdentifierSettings {
    IdentifierSettings {
        estimator: Estimator::InstrumentalVariables,
        ..settings(BiasCompensation::Off)
    }
}

fn max_abs_diff(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).fold(0.0, |m, (a, b)| m.max((a - b).abs()))
}

fn true_f_at_cores(sc: &Scenario) -> Vec<f64> {
    (0..6)
        .map(|i| sc.nonlinearity.eval(i as f64 / 5.0))
        .collect()
}

fn print_model(label: &str, id: &FhIdentifier, sc: &Scenario, best: &[f64]) {
    let tau = -SAMPLE_TIME / id.a()[0].ln();
    println!(
        "{} [{label}]: a = {:.5?}, b = {:.6?}, tau = {tau:.2} (true {}, {:+.2}%)",
        sc.name,
        id.a(),
        id.b(),
        sc.tau,
        100.0 * (tau - sc.tau) / sc.tau
    );
    println!("  d          = {:.4?}", id.d());
    println!(
        "  best 6-set = {:.4?}  (max |d - best| = {:.4})",
        best,
        max_abs_diff(id.d(), best)
    );
    let f = true_f_at_cores(sc);
    println!(
        "  f(cores)   = {:.4?}  (max |d - f| = {:.4}; best vs f {:.4})",
        f,
        max_abs_diff(id.d(), &f),
        max_abs_diff(best, &f)
    );
    println!(
        "  seed       : a = {:?}, b = {:?}, d = {:?} (max |d - f| = {:.4})",
        sc.seed_a,
        sc.seed_b,
        sc.seed_d,
        max_abs_diff(&sc.seed_d, &f)
    );
}

/// Feeds the record with the identifier's timing: `update(u(k−1), y(k))`.
fn pairs<'a>(u: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    (0..y.len()).map(move |k| (if k > 0 { u[k - 1] } else { 0.0 }, y[k]))
}

#[test]
fn noise_free_bank_finds_dead_time_time_constant_and_consequents() {
    for (i, sc) in SCENARIOS.iter().enumerate() {
        let mut rng = Rng(100 + i as u64);
        let u = multilevel(3000, &mut rng);
        let y = simulate(sc.nonlinearity, sc.tau, &u, 0.0, &mut rng);
        let p = Partition::uniform(0.0, 1.0, 6).unwrap();
        let dt = DeadTimeSettings {
            nd_min: 0,
            nd_max: 30,
            ..DeadTimeSettings::default()
        };
        let mut bank = DeadTimeBank::new(p, 1, 2, settings(BiasCompensation::Off), dt).unwrap();
        let mut switches = Vec::new();
        for (k, (up, yk)) in pairs(&u, &y).enumerate() {
            let r = bank.update(up, yk).unwrap();
            if r.switched {
                switches.push((k, r.nd));
            }
        }
        let id = bank.chosen();
        let best = best_fit(sc.nonlinearity, &u, 6);
        print_model("noise-free, bank", id, sc, &best);
        println!("  dead-time choices (sample, nd): {switches:?}");
        assert_eq!(bank.nd(), DELAY, "{}: nd", sc.name);
        // No chattering: the choice never returns to a value it left, and it
        // has settled in the first half of the run.
        for (n, (_, nd)) in switches.iter().enumerate() {
            let revisited = switches[..n].iter().any(|(_, earlier)| earlier == nd);
            assert!(!revisited, "{}: chattering {switches:?}", sc.name);
        }
        let last = switches.last().map_or(0, |(k, _)| *k);
        assert!(last < 1500, "{}: still switching at {last}", sc.name);
        let a = id.a()[0];
        let tau = -SAMPLE_TIME / a.ln();
        assert!(
            (tau - sc.tau).abs() <= 0.05 * sc.tau,
            "{}: tau {tau}",
            sc.name
        );
        let sb: f64 = id.b().iter().sum();
        assert!((sb - (1.0 - a)).abs() <= 1e-9, "{}: unity gain", sc.name);
        let err = max_abs_diff(id.d(), &best);
        assert!(err <= 0.03, "{}: d off the best fit by {err}", sc.name);
    }
}

#[test]
fn noisy_output_bias_compensation_meets_targets() {
    let structure = Structure {
        na: 1,
        nb: 2,
        nd: DELAY,
    };
    for (i, sc) in SCENARIOS.iter().enumerate() {
        let mut rng = Rng(200 + i as u64);
        let u = multilevel(6000, &mut rng);
        let y = simulate(sc.nonlinearity, sc.tau, &u, 0.005, &mut rng);
        let best = best_fit(sc.nonlinearity, &u, 6);
        let run = |settings| {
            let p = Partition::uniform(0.0, 1.0, 6).unwrap();
            let mut id = FhIdentifier::new(p, structure, settings).unwrap();
            for (up, yk) in pairs(&u, &y) {
                id.update(up, yk).unwrap();
            }
            id
        };
        let plain = run(settings(BiasCompensation::Off));
        let bc = run(settings(BiasCompensation::EstimatedNoise));
        let iv = run(iv_settings());
        print_model("noise 0.005, plain RLS", &plain, sc, &best);
        print_model("noise 0.005, bias-compensated", &bc, sc, &best);
        print_model("noise 0.005, instrumental variables", &iv, sc, &best);
        for (what, id) in [("bias-compensated", &bc), ("IV", &iv)] {
            let tau = -SAMPLE_TIME / id.a()[0].ln();
            assert!(
                (tau - sc.tau).abs() <= 0.10 * sc.tau,
                "{} {what}: tau {tau}",
                sc.name
            );
            let err = max_abs_diff(id.d(), &best);
            assert!(
                err <= 0.06,
                "{} {what}: d off the best fit by {err}",
                sc.name
            );
            let sb: f64 = id.b().iter().sum();
            assert!((sb - (1.0 - id.a()[0])).abs() <= 1e-9);
        }
    }
}
