//! The runner and the metrics on a tiny run computed by hand.

use fhgpc_sim::{run, Identified, LoopController, Metrics, Sample, ScenarioSet, SimError};

/// Ts = 2, a = 0.5 (τ = 2/ln 2), delay 1, f(u) = u² + 0.5u, six samples,
/// r = 1, 1, 1, 2, 2, 2.
fn tiny() -> ScenarioSet {
    ScenarioSet::parse(&format!(
        r#"
        [[scenario]]
        name = "tiny"
        sample_time = 2.0
        duration = 12.0
        delay = 1
        nonlinearity = "square_c"
        tau = {tau:.17}
        u_min = 0.0
        u_max = 1.0
        u_init = 0.0
        n_sets = 3
        dv_max = 0.1
        na = 1
        nb = 2
        reference = {{ kind = "pulse", low = 1.0, high = 2.0, half_period = 6.0 }}
        tuning = {{ lambda = 0.1, hc = 1, hp = 2, xi = 0.7 }}
        "#,
        tau = 2.0 / std::f64::consts::LN_2
    ))
    .unwrap()
}

/// Replays fixed commands, reports a model from sample 2 on.
struct Script {
    k: usize,
    seen: Vec<(f64, f64)>,
}

const U: [f64; 6] = [1.0, 1.0, 0.0, 0.0, 0.5, 2.0];
const V: [f64; 6] = [0.2, 0.3, 0.1, 0.1, 0.35, 0.5];
const CORES: [f64; 3] = [0.0, 0.5, 1.0];
const D: [f64; 3] = [0.1, 0.5, 1.5];

impl LoopController for Script {
    fn step(&mut self, r: f64, y: f64) -> Sample {
        self.seen.push((r, y));
        let s = Sample {
            u: U[self.k],
            v: V[self.k],
        };
        self.k += 1;
        s
    }

    fn identified(&self) -> Option<Identified<'_>> {
        (self.k > 2).then_some(Identified {
            a: &[0.5],
            b: &[0.5, 0.0],
            cores: &CORES,
            d: &D,
            nd: 1,
        })
    }
}

/// By hand: u_a = 1, 1, 0, 0, 0.5, 1 → v = 1.5, 1.5, 0, 0, 0.5, 1.5;
/// x(k+1) = x/2 + v(k−1)/2 → y = 0, 0, 0.75, 1.125, 0.5625, 0.28125;
/// |e| = 1, 1, 0.25, 0.875, 1.4375, 1.71875.
#[test]
fn metrics_of_a_hand_computed_run() {
    let set = tiny();
    let s = set.get("tiny").unwrap();
    let mut c = Script {
        k: 0,
        seen: Vec::new(),
    };
    let trace = run(s, &mut c).unwrap();
    let y = [0.0, 0.0, 0.75, 1.125, 0.5625, 0.28125];
    let r = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
    for k in 0..6 {
        assert!((trace.y[k] - y[k]).abs() < 1e-12, "y({k})");
        assert_eq!(c.seen[k], (r[k], trace.y[k]));
        assert_eq!(trace.t[k], 2.0 * k as f64);
    }
    assert_eq!(trace.u_a, vec![1.0, 1.0, 0.0, 0.0, 0.5, 1.0]);
    assert_eq!(trace.v_true, vec![1.5, 1.5, 0.0, 0.0, 0.5, 1.5]);

    let m = Metrics::of(&trace, s);
    assert!((m.iae - 2.0 * 6.28125).abs() < 1e-12);
    assert!((m.iae_late - 2.0 * 4.03125).abs() < 1e-12);
    // Δv = 0.2, 0.1, −0.2, 0, 0.25, 0.15 from v(−1) = f(0) = 0.
    assert!((m.max_abs_dv - 0.25).abs() < 1e-15);
    assert_eq!(m.dv_violations, 4);
    // Δu = 1, 0, −1, 0, 0.5, 1.5; u = 2 is 1 above u_max.
    assert_eq!(m.max_abs_du, 1.5);
    assert_eq!(m.max_abs_du_late, 1.5);
    assert_eq!(m.u_violation, 1.0);
    // Plant side, f(u_a): Δv_p = 1.5, 0, −1.5, 0, 0.5, 1.0 from f(u_init) = 0.
    assert_eq!(m.max_abs_dv_plant, 1.5);
    assert_eq!(m.max_abs_dv_plant_late, 1.0);
    assert_eq!(m.dv_violations_plant, 4);
    // Second half: e² = 0.875², 1.4375², 1.71875², λ Δu² = 0.1 (0, 0.25, 2.25).
    assert!(
        (m.cost_u_late - 6.0361328125).abs() < 1e-12,
        "{}",
        m.cost_u_late
    );
    // d − f(c) = 0.1, 0, 0.
    assert!((m.d_error - 0.1).abs() < 1e-15);
    assert_eq!(m.levels.len(), 2);
    assert_eq!((m.levels[0].start, m.levels[0].end), (0, 3));
    assert!((m.levels[0].mean_abs_error - 0.75).abs() < 1e-12);
    assert_eq!(m.levels[1].setpoint, 2.0);
    assert!((m.levels[1].mean_abs_error - 4.03125 / 3.0).abs() < 1e-12);

    let log = trace.model.as_ref().unwrap();
    assert_eq!(log.samples(), 6);
    assert!(log.a_at(1)[0].is_nan() && log.nd[1].is_nan());
    assert_eq!(log.a_at(2), &[0.5]);
    assert_eq!(log.d_at(5), &D);
    assert_eq!(log.cores, CORES);
}

/// A controller without v or model: Δv and d_error are NaN, not zero.
#[test]
fn controllers_without_v_report_nan() {
    struct Hold;
    impl LoopController for Hold {
        fn step(&mut self, _r: f64, _y: f64) -> Sample {
            Sample {
                u: 0.5,
                v: f64::NAN,
            }
        }
    }
    let set = tiny();
    let s = set.get("tiny").unwrap();
    let trace = run(s, &mut Hold).unwrap();
    assert!(trace.model.is_none());
    let m = Metrics::of(&trace, s);
    assert!(m.max_abs_dv.is_nan() && m.d_error.is_nan());
    assert_eq!(m.dv_violations, 0);
    assert_eq!(m.max_abs_du, 0.5);
}

#[test]
fn a_non_finite_command_is_an_error() {
    struct Broken(usize);
    impl LoopController for Broken {
        fn step(&mut self, _r: f64, _y: f64) -> Sample {
            self.0 += 1;
            let u = if self.0 == 4 { f64::NAN } else { 0.1 };
            Sample { u, v: 0.0 }
        }
    }
    let set = tiny();
    let err = run(set.get("tiny").unwrap(), &mut Broken(0)).unwrap_err();
    assert_eq!(err, SimError::NonFiniteCommand { sample: 3 });
}

/// Ten levels of ten samples, |e| = 0.01 × level index; τ changes at 25 s,
/// f at 62 s. After the first change the whole levels are [30, 40), [40, 50),
/// [50, 60) (the one holding 62 s belongs to neither); after the second,
/// [70, 80), [80, 90), [90, 100).
#[test]
fn settled_levels_count_whole_levels_after_each_change() {
    let set = ScenarioSet::parse(
        r#"
        [[scenario]]
        name = "steps"
        sample_time = 1.0
        duration = 100.0
        delay = 1
        nonlinearity = "square_c"
        tau = 5.0
        u_min = 0.0
        u_max = 1.0
        u_init = 0.0
        n_sets = 3
        dv_max = 0.1
        na = 1
        nb = 2
        reference = { kind = "pulse", low = 0.2, high = 0.4, half_period = 10.0 }
        tuning = { lambda = 0.1, hc = 1, hp = 2, xi = 0.7 }
        changes = [ { at = 25.0, tau = 2.0 }, { at = 62.0, nonlinearity = "cubic" } ]
        "#,
    )
    .unwrap();
    let s = set.get("steps").unwrap();
    let n = s.samples;
    let r: Vec<f64> = (0..n).map(|k| s.reference.at(k as f64)).collect();
    let y: Vec<f64> = (0..n).map(|k| r[k] - 0.01 * (k / 10) as f64).collect();
    let trace = fhgpc_sim::Trace {
        t: (0..n).map(|k| k as f64).collect(),
        r,
        y,
        u: vec![0.0; n],
        v: vec![0.0; n],
        dv: vec![0.0; n],
        u_a: vec![0.0; n],
        v_true: vec![0.0; n],
        model: None,
    };
    let m = Metrics::of(&trace, s);
    assert_eq!(m.levels.len(), 10);
    for (i, l) in m.levels.iter().enumerate() {
        assert!((l.mean_abs_error - 0.01 * i as f64).abs() < 1e-12);
    }
    let settled = m.settled_after_changes(s, 2, 3);
    assert_eq!(settled.len(), 2);
    assert_eq!((settled[0].from_level, settled[0].checked), (2, 2));
    assert!((settled[0].worst - 0.05).abs() < 1e-12);
    assert_eq!((settled[1].from_level, settled[1].checked), (3, 1));
    assert!((settled[1].worst - 0.09).abs() < 1e-12);
    let none = m.settled_after_changes(s, 4, 4);
    assert_eq!(none[0].checked, 0);
    assert!(none[0].worst.is_nan());
}
