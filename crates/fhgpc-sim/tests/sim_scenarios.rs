//! The project's scenario file against the published chapter 5 plants, and
//! the parser's rejection of bad files.

use fhgpc_sim::{chapter5, Nonlinearity, Reference, ScenarioSet, SimError, Tuning};

/// The published values (shared/scenarios/chapter5.toml), written out here
/// so the test does not depend on the published file being present.
#[test]
fn chapter5_matches_the_published_plants() {
    let set = chapter5().unwrap();
    let names: Vec<&str> = set.scenarios().iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "system_a",
            "system_b",
            "system_c",
            "varying",
            "system_a_backlash",
            "system_c_noise",
            "system_a_backlash_rate",
            "system_a_backlash_rate_0.02",
            "system_a_backlash_rate_0.03",
            "system_a_backlash_rate_0.04",
            "system_c_deadtime"
        ]
    );
    use Nonlinearity::*;
    let t = |lambda, hc, hp, xi| Tuning { lambda, hc, hp, xi };
    #[rustfmt::skip]
    let expected = [
        ("system_a", LogA, 120.0, 8000, 0.0, 0.0, None, t(0.4, 2, 15, 0.6), 10, 10),
        ("system_b", ExpB, 50.0, 6000, 0.0, 0.0, None, t(0.1, 1, 5, 0.7), 10, 10),
        ("system_c", SquareC, 60.0, 6000, 0.0, 0.0, None, t(0.1, 1, 2, 0.7), 10, 10),
        ("varying", ExpB, 120.0, 21000, 0.0, 0.0, None, t(0.1, 1, 5, 0.7), 10, 10),
        ("system_a_backlash", LogA, 120.0, 8000, 0.04, 0.0, None, t(0.4, 2, 15, 0.6), 10, 10),
        ("system_c_noise", SquareC, 60.0, 6000, 0.0, 0.005, None, t(0.1, 1, 2, 0.7), 10, 10),
        ("system_a_backlash_rate", LogA, 120.0, 8000, 0.04, 0.0, Some(0.01), t(0.4, 2, 15, 0.6), 10, 10),
        ("system_a_backlash_rate_0.02", LogA, 120.0, 8000, 0.04, 0.0, Some(0.02), t(0.4, 2, 15, 0.6), 10, 10),
        ("system_a_backlash_rate_0.03", LogA, 120.0, 8000, 0.04, 0.0, Some(0.03), t(0.4, 2, 15, 0.6), 10, 10),
        ("system_a_backlash_rate_0.04", LogA, 120.0, 8000, 0.04, 0.0, Some(0.04), t(0.4, 2, 15, 0.6), 10, 10),
        ("system_c_deadtime", SquareC, 60.0, 6000, 0.0, 0.0, None, t(0.1, 1, 2, 0.7), 5, 20),
    ];
    for (name, f, tau, n, w, noise, du, tuning, nd, nd_max) in expected {
        let s = set.get(name).unwrap();
        let p = &s.plant;
        assert_eq!(
            (
                p.nonlinearity,
                p.tau,
                s.samples,
                p.backlash,
                p.noise_std,
                p.du_max
            ),
            (f, tau, n, w, noise, du),
            "{name}"
        );
        assert_eq!(
            (p.sample_time, p.delay, p.u_min, p.u_max, p.u_init),
            (1.0, 10, 0.0, 1.0, 0.0)
        );
        let c = &s.control;
        assert_eq!(c.tuning, tuning, "{name}");
        assert_eq!((c.nd, c.nd_max), (nd, nd_max), "{name}");
        assert_eq!((c.n_sets, c.na, c.nb, c.dv_max), (6, 1, 2, 0.1));
        assert_eq!((c.backlash, c.du_max), (w, du));
        assert_eq!(
            s.reference,
            Reference::Pulse {
                low: 0.1,
                high: 0.7,
                half_period: 600.0
            }
        );
        if name != "varying" {
            assert!(p.changes.is_empty());
        }
    }
    let v = &set.get("varying").unwrap().plant;
    assert_eq!(v.changes.len(), 3);
    assert_eq!((v.tau_at(5534), v.tau_at(5535)), (120.0, 60.0));
    assert_eq!((v.tau_at(10639), v.tau_at(10640)), (60.0, 20.0));
    assert_eq!(v.tau_at(20999), 20.0);
    assert_eq!(
        (v.nonlinearity_at(16039), v.nonlinearity_at(16040)),
        (ExpB, Cubic)
    );

    let seed = |n: &str| set.get(n).unwrap().seed_identified.clone().unwrap();
    assert_eq!(seed("system_a").a, [0.992]);
    assert_eq!(seed("system_b").b, [0.0099, 0.0099]);
    assert_eq!(
        seed("system_c").d,
        [0.0022, 0.2433, 0.4914, 0.8299, 0.4551, 0.6051]
    );
    assert!(set.get("varying").unwrap().seed_identified.is_none());
}

const BASE: &str = r#"
[defaults]
sample_time = 1.0
delay = 10
u_min = 0.0
u_max = 1.0
u_init = 0.0
n_sets = 6
dv_max = 0.1
na = 1
nb = 2
reference = { kind = "pulse", low = 0.1, high = 0.7, half_period = 600.0 }
tuning = { lambda = 0.1, hc = 1, hp = 5, xi = 0.7 }
"#;

fn parse_one(fields: &str) -> Result<ScenarioSet, SimError> {
    ScenarioSet::parse(&format!("{BASE}\n[[scenario]]\nname = \"s\"\n{fields}"))
}

fn invalid_field(result: Result<ScenarioSet, SimError>) -> &'static str {
    match result {
        Err(SimError::InvalidScenario { field, .. }) => field,
        other => panic!("expected InvalidScenario, got {other:?}"),
    }
}

const GOOD: &str = "nonlinearity = \"log_a\"\ntau = 10.0\nduration = 100.0";

#[test]
fn the_minimal_scenario_parses_with_defaults() {
    let set = parse_one(GOOD).unwrap();
    let s = set.get("s").unwrap();
    assert_eq!(
        (s.plant.backlash, s.plant.noise_std, s.plant.du_max),
        (0.0, 0.0, None)
    );
    assert_eq!((s.control.nd, s.control.nd_max), (10, 10));
    assert_eq!(
        set.get("t").unwrap_err(),
        SimError::UnknownScenario("t".into())
    );
}

#[test]
fn syntax_types_and_unknown_keys_are_parse_errors() {
    for bad in [
        "tau = ",
        "tau = \"slow\"",
        "nonlinearity = \"sine\"",
        "colour = 3",
        "reference = { kind = \"step\", at = 1.0 }",
        "tuning = { lambda = 0.1, hc = 1, hp = 5, xi = 0.7, mu = 1.0 }",
    ] {
        let r = parse_one(&format!("{GOOD}\n{bad}"));
        assert!(matches!(r, Err(SimError::Parse(_))), "{bad}: {r:?}");
    }
    assert!(matches!(
        ScenarioSet::parse("[[scenario]]\ntau = 1.0"),
        Err(SimError::Parse(_))
    ));
}

#[test]
fn missing_fields_and_duplicates_are_named() {
    assert_eq!(
        parse_one("tau = 10.0\nduration = 100.0").unwrap_err(),
        SimError::MissingField {
            scenario: "s".into(),
            field: "nonlinearity"
        }
    );
    let twice =
        format!("{BASE}\n[[scenario]]\nname = \"s\"\n{GOOD}\n[[scenario]]\nname = \"s\"\n{GOOD}");
    assert_eq!(
        ScenarioSet::parse(&twice).unwrap_err(),
        SimError::DuplicateScenario("s".into())
    );
}

#[test]
fn out_of_domain_values_are_rejected() {
    let cases = [
        ("tau = -1.0", "tau"),
        ("duration = 100.5", "duration"),
        ("duration = 1.0", "duration"),
        ("u_min = 2.0", "u_max"),
        ("u_init = 1.5", "u_init"),
        ("backlash = 1.0", "backlash"),
        ("du_max = 0.0", "du_max"),
        ("noise_std = -0.1", "noise_std"),
        ("u_min = -0.05", "u_min"),
        ("n_sets = 1", "n_sets"),
        ("nb = 0", "nb"),
        ("nd = 12\nnd_max = 11", "nd_max"),
        ("dv_max = 0.0", "dv_max"),
        (
            "tuning = { lambda = 0.1, hc = 3, hp = 2, xi = 0.7 }",
            "tuning",
        ),
        (
            "tuning = { lambda = -0.1, hc = 1, hp = 2, xi = 0.7 }",
            "tuning",
        ),
        ("changes = [ { at = 10.0 } ]", "changes"),
        (
            "changes = [ { at = 10.0, tau = 1.0 }, { at = 5.0, tau = 2.0 } ]",
            "changes",
        ),
        ("changes = [ { at = 10.0, tau = 0.0 } ]", "changes"),
        (
            "reference = { kind = \"pulse\", low = 0.1, high = 0.7, half_period = 0.0 }",
            "reference",
        ),
        (
            "seed_identified = { a = [0.9], b = [0.1], d = [0.0] }",
            "seed_identified",
        ),
    ];
    for (extra, field) in cases {
        // The scenario's own value comes after GOOD's and would be a TOML
        // duplicate key, so override GOOD's keys by building the text per case.
        let mut own: Vec<&str> = GOOD
            .lines()
            .filter(|l| {
                !extra
                    .lines()
                    .any(|e| e.split('=').next() == l.split('=').next())
            })
            .collect();
        own.extend(extra.lines());
        assert_eq!(invalid_field(parse_one(&own.join("\n"))), field, "{extra}");
    }
}
