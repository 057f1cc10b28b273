//! Fault scenarios with "nothing lost" assertions: each drives a noisy
//! first-order Hammerstein plant into a settled loop, injects one fault,
//! and checks what the plant and the controller went through (no NaN, `u`
//! within its limits and rate, the internal sample count) and that the loop
//! settles afterwards. The figures each test prints are quoted in
//! RELIABILITY.md.

use fhgpc::{flags, Config, Controller, InputError, Mode, Quality, StepInput, StepOutput};

/// y(k+1) = a y(k) + (1 − a) g f(u(k − delay)) + offset, f(u) = u² + 0.5u,
/// g = `gain` (1 unless a test changes the plant), measured with Gaussian
/// noise of standard deviation `SIGMA`.
#[derive(Clone)]
struct Plant {
    a: f64,
    x: f64,
    line: Vec<f64>,
    offset: f64,
    gain: f64,
    rng: u64,
}

const SIGMA: f64 = 0.002;
const DELAY: usize = 4;

impl Plant {
    fn new() -> Self {
        Plant {
            a: (-1.0f64 / 30.0).exp(),
            x: 0.0,
            line: vec![0.0; DELAY + 1],
            offset: 0.0,
            gain: 1.0,
            rng: 0x2545_f491_4f6c_dd1d,
        }
    }
    /// The noise-free output.
    fn y_true(&self) -> f64 {
        self.x + self.offset
    }
    /// A measurement: the output plus noise (sum of 12 uniforms, N(0, 1)).
    fn measure(&mut self) -> f64 {
        let mut s = -6.0;
        for _ in 0..12 {
            self.rng ^= self.rng << 13;
            self.rng ^= self.rng >> 7;
            self.rng ^= self.rng << 17;
            s += (self.rng >> 11) as f64 / (1u64 << 53) as f64;
        }
        self.y_true() + SIGMA * s
    }
    /// The static map before the gain.
    fn f(u: f64) -> f64 {
        u * u + 0.5 * u
    }
    fn apply(&mut self, u: f64) {
        self.line.rotate_right(1);
        self.line[0] = u;
        let ud = self.line[DELAY];
        self.x = self.a * self.x + (1.0 - self.a) * self.gain * Plant::f(ud);
    }
}

fn config() -> Config {
    Config {
        nd: DELAY,
        hp: 10,
        hc: 2,
        lambda: 0.1,
        dv_max: 0.1,
        du_max: 0.2,
        ..Config::default()
    }
}

/// A controller in closed loop with its plant.
struct Rig {
    c: Controller,
    p: Plant,
    cfg: Config,
    /// The last `u` the controller returned (or held).
    u: f64,
}

impl Rig {
    /// Learned and settled: set-point steps between 0.3 and 0.7, then 400
    /// samples at 0.5.
    fn settled() -> Self {
        let cfg = config();
        let mut rig = Rig {
            c: Controller::new(cfg).unwrap(),
            p: Plant::new(),
            cfg,
            u: cfg.u_init,
        };
        for k in 0..900 {
            rig.auto(if (k / 150) % 2 == 0 { 0.3 } else { 0.7 });
        }
        let e = rig.run(0.5, 400);
        assert!(e < 0.02, "the loop settles before the fault: {e}");
        rig
    }

    /// One sample: `input` from the measurement, the plant driven by the
    /// returned (or held) `u`, or by `stuck` when the actuator is stuck.
    /// Checks the contract of every output.
    fn sample(&mut self, input: StepInput, stuck: Option<f64>) -> Result<StepOutput, InputError> {
        let r = self.c.step_ex(&input);
        let u = match &r {
            Ok(out) => out.u,
            Err(e) => e.held.u,
        };
        assert!(
            u >= self.cfg.u_min && u <= self.cfg.u_max,
            "u = {u} outside the actuator range"
        );
        assert!(
            (u - self.u).abs() <= self.cfg.du_max + 1e-12 || input.mode != Mode::Auto,
            "rate limit: {} -> {u}",
            self.u
        );
        let d = self.c.diagnostics();
        for (name, v) in [("w", d.w), ("v", d.v), ("dv", d.dv), ("u", d.u)] {
            assert!(v.is_finite(), "diagnostics {name} = {v}");
        }
        self.u = u;
        self.p.apply(stuck.unwrap_or(u));
        r
    }

    /// A normal AUTO sample with a good measurement.
    fn auto(&mut self, setpoint: f64) -> StepOutput {
        let y = self.p.measure();
        let input = StepInput {
            setpoint,
            y,
            ..StepInput::default()
        };
        self.sample(input, None).expect("a good sample is accepted")
    }

    /// `n` normal samples at `setpoint`; returns the largest error of the
    /// noise-free output over the last 100.
    fn run(&mut self, setpoint: f64, n: usize) -> f64 {
        let mut worst = 0.0f64;
        for k in 0..n {
            self.auto(setpoint);
            if k + 100 >= n {
                worst = worst.max((self.p.y_true() - setpoint).abs());
            }
        }
        worst
    }

    fn steps(&self) -> u64 {
        self.c.diagnostics().steps
    }

    /// The model's static map `f(u) = Σ d_s μ_s(u)` at `u` (triangular
    /// sets on the cores).
    fn static_map(&self, u: f64) -> f64 {
        let (_, _, d) = self.c.model();
        let cores = self.c.cores();
        let s = cores.partition_point(|&c| c <= u).clamp(1, cores.len() - 1);
        let t = (u - cores[s - 1]) / (cores[s] - cores[s - 1]);
        (1.0 - t) * d[s - 1] + t * d[s]
    }
}

/// What the next measurement would show after settling, for a fault test:
/// the loop settles within `n` samples to 0.02 (ten noise deviations).
fn assert_settles(rig: &mut Rig, setpoint: f64, n: usize, what: &str) -> f64 {
    let e = rig.run(setpoint, n);
    eprintln!("{what}: largest error over the last 100 of {n} samples after: {e:.5}");
    assert!(e < 0.02, "{what}: does not settle, error {e}");
    e
}

// docs/ABI.md: with BAD or UNCERTAIN quality `y` is not inspected at all,
// and the controller's histories advance as for any sample.
#[test]
fn nan_bursts_with_bad_quality_hold_u_and_advance_time() {
    for len in [1usize, 20, 200] {
        let mut rig = Rig::settled();
        let (steps0, u0) = (rig.steps(), rig.u);
        for quality in [Quality::Bad, Quality::Uncertain] {
            for _ in 0..len {
                let input = StepInput {
                    setpoint: 0.5,
                    y: f64::NAN,
                    quality,
                    ..StepInput::default()
                };
                let out = rig
                    .sample(input, None)
                    .expect("BAD quality is a valid call");
                assert_eq!(out.u, u0, "the output is held");
                assert_ne!(out.flags & flags::MEASUREMENT_REJECT, 0);
                assert_ne!(out.flags & flags::ADAPTATION_FROZEN, 0);
            }
        }
        assert_eq!(rig.steps(), steps0 + 2 * len as u64, "time advances");
        assert_settles(&mut rig, 0.5, 400, &format!("NaN+BAD burst of {len}"));
    }
}

#[test]
fn bursts_with_bad_quality_and_garbage_values_hold_u_and_advance_time() {
    // the same outage with a finite garbage value (what a transmitter that
    // sends its last raw count does): holds today
    for len in [1usize, 20, 200] {
        let mut rig = Rig::settled();
        let (steps0, u0) = (rig.steps(), rig.u);
        let model0: Vec<f64> = rig.c.model().2.to_vec();
        for _ in 0..len {
            let input = StepInput {
                setpoint: 0.5,
                y: -7.0,
                quality: Quality::Bad,
                ..StepInput::default()
            };
            let out = rig
                .sample(input, None)
                .expect("BAD quality is a valid call");
            assert_eq!(out.u, u0, "the output is held");
            assert_ne!(out.flags & flags::MEASUREMENT_REJECT, 0);
        }
        assert_eq!(rig.steps(), steps0 + len as u64, "time advances");
        assert_eq!(
            rig.c.model().2,
            &model0[..],
            "nothing learned from the outage"
        );
        assert_settles(&mut rig, 0.5, 400, &format!("BAD burst of {len}"));
    }
}

#[test]
fn nan_bursts_with_good_quality_are_rejected_and_lose_nothing() {
    for len in [1usize, 20, 200] {
        let mut rig = Rig::settled();
        let (steps0, u0) = (rig.steps(), rig.u);
        let twin = rig.c.clone();
        for _ in 0..len {
            let input = StepInput {
                setpoint: 0.5,
                y: f64::NAN,
                ..StepInput::default()
            };
            let e = rig.sample(input, None).unwrap_err();
            assert_eq!(e.held.u, u0, "the output is held");
        }
        assert_eq!(rig.steps(), steps0, "rejected calls do not count");
        // Nothing of the learned state was lost or altered: from the same
        // measurements the controller answers as its copy from before.
        let mut twin = twin;
        for _ in 0..50 {
            let y = rig.p.measure();
            let a = rig.c.step(0.5, y).unwrap();
            let b = twin.step(0.5, y).unwrap();
            assert_eq!(a, b);
            rig.u = a.u;
            rig.p.apply(a.u);
        }
        assert_settles(&mut rig, 0.5, 400, &format!("NaN+GOOD burst of {len}"));
    }
}

#[test]
fn a_frozen_sensor_for_300_samples_is_survived() {
    let mut rig = Rig::settled();
    let steps0 = rig.steps();
    let frozen = rig.p.measure();
    let f0 = rig.static_map(0.5);
    let mut frozen_flags = 0;
    // the set point moves while the transmitter repeats its last value
    for k in 0..300 {
        let input = StepInput {
            setpoint: if k < 100 { 0.5 } else { 0.6 },
            y: frozen,
            ..StepInput::default()
        };
        let out = rig
            .sample(input, None)
            .expect("a frozen value is a valid value");
        if out.flags & flags::ADAPTATION_FROZEN != 0 {
            frozen_flags += 1;
        }
    }
    assert_eq!(rig.steps(), steps0 + 300);
    let drift = (rig.static_map(0.5) - f0).abs();
    eprintln!(
        "frozen sensor: learning frozen on {frozen_flags}/300 samples, f(0.5) moved {drift:.4}"
    );
    assert_settles(&mut rig, 0.6, 800, "frozen sensor");
}

// Issue 17: one spike of 0.5 (250 noise deviations) with GOOD quality was
// learned (the static map at the cores jumped by up to 0.67 within ten
// samples, a later candidate flat between the cores 0.4 and 0.6 was
// accepted and the loop limit-cycled). The outlier test on the innovation
// holds it: the model's prediction takes its place and it is not learned.
#[test]
fn a_one_sample_spike_is_survived() {
    let mut rig = Rig::settled();
    let d0 = rig.c.model().2.to_vec();
    let y = rig.p.measure() + 0.5;
    let input = StepInput {
        setpoint: 0.5,
        y,
        ..StepInput::default()
    };
    let out = rig
        .sample(input, None)
        .expect("a finite spike is a valid value");
    assert_ne!(out.flags & flags::OUTLIER, 0, "the spike is held");
    assert_ne!(out.flags & flags::ADAPTATION_FROZEN, 0, "and not learned");
    // without the test it reached the identifier through its regressor over
    // the next samples; with it the next ones are used as they come
    for _ in 0..10 {
        let out = rig.auto(0.5);
        assert_eq!(out.flags & flags::OUTLIER, 0);
    }
    let jump = d0
        .iter()
        .zip(rig.c.model().2)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!("spike of 0.5: 10 samples later the map at the cores moved by up to {jump:.4}");
    assert!(jump < 5.0 * SIGMA, "one spike moved the model by {jump}");
    assert_settles(&mut rig, 0.5, 1500, "spike");
}

#[test]
fn an_actuator_stuck_for_300_samples_is_survived() {
    // reported (the host sends the position it reads back) and not
    for reported in [true, false] {
        let mut rig = Rig::settled();
        let stuck = rig.u;
        let steps0 = rig.steps();
        for _ in 0..300 {
            let y = rig.p.measure();
            let input = StepInput {
                setpoint: 0.7,
                y,
                u_applied: if reported { stuck } else { f64::NAN },
                ..StepInput::default()
            };
            rig.sample(input, Some(stuck)).expect("valid");
        }
        assert_eq!(rig.steps(), steps0 + 300);
        let u_end = rig.u;
        let what =
            format!("actuator stuck at {stuck:.3}, reported {reported} (u at release {u_end:.3})");
        assert_settles(&mut rig, 0.7, 800, &what);
    }
}

#[test]
fn manual_for_500_samples_then_auto_is_bumpless() {
    let mut rig = Rig::settled();
    let steps0 = rig.steps();
    let manual = 0.4;
    for _ in 0..500 {
        let y = rig.p.measure();
        let input = StepInput {
            setpoint: 0.5,
            y,
            mode: Mode::Manual,
            u_applied: manual,
            ..StepInput::default()
        };
        let out = rig.sample(input, None).expect("valid");
        assert_eq!(out.u, manual, "MANUAL returns the applied input");
    }
    assert_eq!(rig.steps(), steps0 + 500);
    let out = rig.auto(0.5);
    let bump = (out.u - manual).abs();
    eprintln!(
        "MANUAL -> AUTO: first AUTO move {bump:.4} (du_max {})",
        rig.cfg.du_max
    );
    assert!(bump <= rig.cfg.du_max + 1e-12, "bump {bump}");
    assert_settles(&mut rig, 0.5, 600, "after MANUAL");
}

#[test]
fn an_output_step_is_rejected() {
    let mut rig = Rig::settled();
    rig.p.offset = 0.1;
    let mut peak = 0.0f64;
    for _ in 0..100 {
        rig.auto(0.5);
        peak = peak.max((rig.p.y_true() - 0.5).abs());
    }
    eprintln!("output step of 0.1: peak error {peak:.4}");
    assert_settles(&mut rig, 0.5, 600, "output step");
}

/// A load step is not a spike: its first sample is held (the outlier test
/// cannot tell the two apart from one sample), the second departs as far
/// from the history without it and puts it back, and from then on every
/// sample is used as it comes.
#[test]
fn an_output_step_is_held_for_one_sample_only() {
    for step in [0.05, 0.1, -0.3] {
        let mut rig = Rig::settled();
        rig.p.offset = step;
        let held: Vec<usize> = (0..300)
            .filter(|_| rig.auto(0.5).flags & flags::OUTLIER != 0)
            .collect();
        eprintln!("output step of {step}: samples held as outliers {held:?}");
        assert_eq!(held, [0], "output step {step}");
        assert_settles(&mut rig, 0.5, 600, &format!("output step of {step}"));
    }
}

/// A changed plant is learned, not held: the static gain rises by 40 %
/// while the set point keeps moving (with the time constant kept, and cut
/// from 30 to 5 samples, whose errors at each set-point step are beyond the
/// outlier test's threshold for several samples running), and the model
/// follows it where the loop settles.
#[test]
fn a_plant_gain_change_is_learned() {
    for tau in [30.0, 5.0] {
        let mut rig = Rig::settled();
        let gain = 1.4;
        rig.p.gain = gain;
        rig.p.a = (-1.0f64 / tau).exp();
        let (mut held, samples) = (0usize, 1800);
        for k in 0..samples {
            let out = rig.auto(if (k / 150) % 2 == 0 { 0.4 } else { 0.8 });
            held += usize::from(out.flags & flags::OUTLIER != 0);
        }
        let r = 0.6;
        let what = format!("plant gain × {gain}, time constant {tau}");
        assert_settles(&mut rig, r, 600, &what);
        // the plant's operating point: g (u² + 0.5 u) = r
        let u = (-0.5 + (0.25 + 4.0 * r / gain).sqrt()) / 2.0;
        let model = rig.static_map(u);
        eprintln!(
            "{what}: {held}/{samples} samples held as outliers; at the operating point u = \
             {u:.4} the model's map {model:.4}, the plant's {r} (before the change {:.4})",
            Plant::f(u)
        );
        // a miss of the map at the operating point is a steady offset the
        // GPC must integrate away; ten noise deviations is what
        // assert_settles allows the loop itself
        assert!(
            (model - r).abs() < 10.0 * SIGMA,
            "{what}: the model kept the old plant: {model} vs {r}"
        );
        assert!(held * 100 < samples, "{what}: {held} samples held");
    }
}

#[test]
fn a_restart_from_saved_state_continues_the_run() {
    let mut rig = Rig::settled();
    let mut buf = vec![0u8; rig.c.save_len()];
    let n = rig.c.save_into(&mut buf).unwrap();
    let restarted = Controller::load(&buf[..n]).unwrap();
    let mut other = Rig {
        c: restarted,
        p: rig.p.clone(),
        cfg: rig.cfg,
        u: rig.u,
    };
    let mut worst = 0.0f64;
    for k in 0..1500 {
        let r = if k < 500 { 0.5 } else { 0.65 };
        let (a, b) = (rig.auto(r), other.auto(r));
        worst = worst.max((a.u - b.u).abs());
        assert_eq!(a.flags, b.flags);
    }
    eprintln!("restart: largest |u difference| over 1500 samples {worst:e}");
    assert!(worst <= 1e-12, "the restarted run departs by {worst:e}");
    assert_eq!(rig.c.diagnostics(), other.c.diagnostics());
}

/// A save right after a held sample: the restored controller carries the
/// outlier episode (format 6) and continues bit for bit. `fault` is what
/// the held sample shows: a one-sample spike of +0.5 (it stays replaced)
/// or a load step of +0.1 that lasts (it goes back at the next sample,
/// which a restored controller could only do if it knew the held value;
/// format 5 kept the stand-in and the two runs parted).
fn restart_right_after_a_held_sample(spike: f64, load_step: f64, what: &str) {
    let mut rig = Rig::settled();
    rig.p.offset += load_step;
    let input = StepInput {
        setpoint: 0.5,
        y: rig.p.measure() + spike,
        ..StepInput::default()
    };
    let out = rig.sample(input, None).expect("a finite value is valid");
    assert_ne!(out.flags & flags::OUTLIER, 0, "{what}: the sample is held");
    let mut buf = vec![0u8; rig.c.save_len()];
    let n = rig.c.save_into(&mut buf).unwrap();
    let mut other = Rig {
        c: Controller::load(&buf[..n]).unwrap(),
        p: rig.p.clone(),
        cfg: rig.cfg,
        u: rig.u,
    };
    let mut worst = 0.0f64;
    for k in 0..600 {
        let r = if k < 300 { 0.5 } else { 0.65 };
        let (a, b) = (rig.auto(r), other.auto(r));
        worst = worst.max((a.u - b.u).abs());
        assert_eq!(a.flags, b.flags, "{what}: flags at sample {k} after");
        assert_eq!(
            rig.c.diagnostics(),
            other.c.diagnostics(),
            "{what}: diagnostics at sample {k} after"
        );
    }
    eprintln!("{what}: restart after a held sample, largest |u difference| {worst:e}");
    assert!(
        worst <= 1e-12,
        "{what}: the restarted run departs by {worst:e}"
    );
}

#[test]
fn a_restart_right_after_a_held_spike_continues_the_run() {
    restart_right_after_a_held_sample(0.5, 0.0, "spike of 0.5");
}

#[test]
fn a_restart_right_after_a_held_load_step_continues_the_run() {
    restart_right_after_a_held_sample(0.0, 0.1, "load step of 0.1");
}

#[test]
fn twenty_thousand_constant_samples_then_a_step() {
    let mut rig = Rig::settled();
    let bound = rig.c.tuning().covariance_max.max(rig.cfg.p0);
    let (p0, f0) = (rig.c.covariance_peak(), rig.static_map(0.5));
    let steps0 = rig.steps();
    let mut p_peak = 0.0f64;
    for _ in 0..20_000 {
        rig.auto(0.5);
        p_peak = p_peak.max(rig.c.covariance_peak());
    }
    assert_eq!(rig.steps(), steps0 + 20_000);
    let drift = (rig.static_map(0.5) - f0).abs();
    // the plant's own map at 0.5, for scale: f(0.5) = 0.5
    eprintln!(
        "20 000 constant samples: covariance peak {p0:.3} before, {p_peak:.3} at most during \
         (bound {bound}); f(0.5) moved {drift:.5} (noise sigma {SIGMA})"
    );
    assert!(
        p_peak <= bound * (1.0 + 1e-12),
        "covariance {p_peak} beyond its bound"
    );
    // the model is what the loop runs on: it must not have drifted beyond
    // what the noise moves an average over the forgetting window
    assert!(drift < 5.0 * SIGMA, "static map drifted by {drift}");
    assert_settles(&mut rig, 0.7, 600, "step after 20 000 constant samples");
}
