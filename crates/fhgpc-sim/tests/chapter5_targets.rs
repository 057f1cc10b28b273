//! Issue 8's targets for the fuzzy Hammerstein GPC on the chapter 5
//! scenarios, each against the ORACLE run on the same plant in the same
//! test (one set of controller defaults for every scenario; only the seed's
//! hp, hc, λ and ξ come from the scenario).

use fhgpc::Tuning;
use fhgpc_sim::{chapter5, config_for, run, FhgpcLoop, Metrics, Oracle, Scenario, DV_TOLERANCE};

fn fhgpc_metrics(s: &Scenario) -> (Metrics, FhgpcLoop) {
    let mut c = FhgpcLoop::new(s).unwrap();
    let t = run(s, &mut c).unwrap();
    (Metrics::of(&t, s), c)
}

fn oracle_late(s: &Scenario) -> f64 {
    let mut o = Oracle::new(s).unwrap();
    Metrics::of(&run(s, &mut o).unwrap(), s).iae_late
}

fn assert_limits(name: &str, m: &Metrics, s: &Scenario) {
    assert_eq!(m.u_violation, 0.0, "{name}: u left [u_min, u_max]");
    assert_eq!(m.dv_violations, 0, "{name}: |dv| above dv_max");
    assert!(m.max_abs_dv <= s.control.dv_max + DV_TOLERANCE, "{name}");
}

#[test]
fn fixed_plants_within_five_percent_of_the_oracle() {
    let set = chapter5().unwrap();
    let mut report = String::new();
    let mut failed = false;
    for name in [
        "system_a",
        "system_b",
        "system_c",
        "system_c_noise",
        "system_a_backlash",
    ] {
        let s = set.get(name).unwrap();
        let (m, _) = fhgpc_metrics(s);
        assert_limits(name, &m, s);
        let o = oracle_late(s);
        let ratio = m.iae_late / o;
        report += &format!(
            "{name}: iae_late {:.1} vs ORACLE {o:.1} (x{ratio:.3})\n",
            m.iae_late
        );
        failed |= ratio > 1.05;
    }
    println!("{report}");
    assert!(!failed, "{report}");
}

#[test]
fn varying_plant_levels_settle_without_retuning() {
    let set = chapter5().unwrap();
    let s = set.get("varying").unwrap();
    let (m, _) = fhgpc_metrics(s);
    assert_limits("varying", &m, s);
    // From the third level after each change of the linear part, and the
    // fifth after the change of nonlinearity (levels of 600 s).
    for settled in m.settled_after_changes(s, 3, 5) {
        assert!(
            settled.checked > 0,
            "change {}: no level to check",
            settled.change
        );
        assert!(
            settled.worst < 0.012,
            "change {}: worst mean |e| {:.4} from level {}",
            settled.change,
            settled.worst,
            settled.from_level
        );
    }
}

/// Measured 2026-12-14: iae_late 268.4 against the ORACLE's 251.3 (x1.068),
/// with the supervisor's change detection and covariance reset (x1.342
/// without: the old covariance kept `a` near the old plant's for levels).
#[test]
fn varying_plant_within_fifteen_percent_of_the_oracle() {
    let set = chapter5().unwrap();
    let s = set.get("varying").unwrap();
    let (m, _) = fhgpc_metrics(s);
    let o = oracle_late(s);
    assert!(
        m.iae_late <= 1.15 * o,
        "iae_late {:.1} vs ORACLE {o:.1}",
        m.iae_late
    );
}

#[test]
fn dead_time_estimate_settles_on_the_truth() {
    let set = chapter5().unwrap();
    let s = set.get("system_c_deadtime").unwrap();
    assert!(
        s.control.nd_max > s.control.nd,
        "the scenario estimates the dead time"
    );
    let mut c = FhgpcLoop::new(s).unwrap();
    let t = run(s, &mut c).unwrap();
    let nd = &t
        .model
        .as_ref()
        .expect("the controller reports its model")
        .nd;
    let late = &nd[nd.len() / 2..];
    let wrong = late.iter().filter(|&&x| x != s.plant.delay as f64).count();
    assert_eq!(
        wrong, 0,
        "{wrong} samples of the second half use another dead time"
    );
}
