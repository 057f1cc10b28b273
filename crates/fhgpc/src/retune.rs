//! Online retune: the limits and the tuning of the regulator change on a
//! running controller, what was learned stays.

use crate::persist::{WordCount, Words};
use crate::supervisor::probe::DirectionProbe;
use crate::{Config, ConfigError, Controller, Tuning};

/// What the identified model, the identifier, the inverse, the supervisor's
/// statistics or the histories were built for: a change of any of these
/// needs a new controller. Each entry is the field as named in
/// `FhgpcConfig`/`FhgpcTuning` and whether it differs.
fn fixed_fields(a: (&Config, &Tuning), b: (&Config, &Tuning)) -> [(&'static str, bool); 19] {
    let ((c, t), (n, u)) = (a, b);
    [
        ("sample_time", c.sample_time != n.sample_time),
        ("n_sets", c.n_sets != n.n_sets),
        ("u_min", c.u_min != n.u_min),
        ("u_max", c.u_max != n.u_max),
        ("na", c.na != n.na),
        ("nb", c.nb != n.nb),
        ("nd", c.nd != n.nd),
        ("nd_max", c.nd_max != n.nd_max),
        ("forgetting", c.forgetting != n.forgetting),
        ("p0", c.p0 != n.p0),
        ("xi", c.xi != n.xi),
        ("backlash", c.backlash != n.backlash),
        (
            "prior_time_constant",
            t.prior_time_constant != u.prior_time_constant,
        ),
        ("covariance_max", t.covariance_max != u.covariance_max),
        ("forgetting_max", t.forgetting_max != u.forgetting_max),
        ("noise_std", t.noise_std != u.noise_std),
        ("accept_window", t.accept_window != u.accept_window),
        (
            "excitation_threshold",
            t.excitation_threshold != u.excitation_threshold,
        ),
        // The mirrored identifier exists only with the probe on.
        ("probe_amplitude", t.probe_amplitude != u.probe_amplitude),
    ]
}

impl Controller {
    /// Changes the limits and the regulator's tuning of a running
    /// controller: `du_max`, `dv_max`, `y_min`/`y_max`, `lambda`, `hp`,
    /// `hc`, `ref_filter_pole`, `u_init` (for a later [`Controller::reset`])
    /// and `output_penalty`, `qp_max_iter`, `mip_max_nodes`,
    /// `dither_amplitude`, `oscillation_monitor`, `actuator_move_penalty`,
    /// `backlash_compensation`, `time_budget_us`. The identified model, the inverse, the
    /// identifier, the supervisor's statistics and the signal histories are
    /// kept, so the next move continues from the last one (bumpless: the
    /// command moves by at most the new `du_max`, `Δv` by at most the new
    /// `dv_max`).
    ///
    /// Any other field (the structure and the learning settings: `n_sets`,
    /// `u_min`, `u_max`, `na`, `nb`, `nd`, `nd_max`, `sample_time`, …)
    /// fixes what was learned; changing it is a [`ConfigError`] naming the
    /// field. [`ND_UNKNOWN`](crate::ND_UNKNOWN) resolves as at construction,
    /// to `max(nd, hp)` of the new `hp`: to change `hp` of a controller
    /// built with it, pass the running bound (`config().nd_max`). Atomic: on any error nothing changes; the running settings
    /// again change nothing at all (the saved state stays the same bytes).
    /// Allocates (it is not a
    /// per-sample call), fallibly: a refused allocation is
    /// [`ConfigError::out_of_memory`], nothing changed.
    pub fn retune(&mut self, config: Config, tuning: Tuning) -> Result<(), ConfigError> {
        config.validate()?;
        tuning.validate()?;
        let config = config.resolved();
        let old = (&self.cfg, &self.tuning);
        let new = (&config, &tuning);
        let unchanged = "unchanged by retune (it needs a new model: build a new controller)";
        if let Some((field, _)) = fixed_fields(old, new)
            .into_iter()
            .find(|&(_, differs)| differs)
        {
            return Err(ConfigError::new(field, unchanged));
        }
        if config == self.cfg && tuning == self.tuning {
            // The running settings again: nothing to rebuild. A rebuilt
            // GPC would start its plan and warm start afresh, so the next
            // move could differ from an untouched controller's by ulps.
            return Ok(());
        }

        // Built afresh for the new settings, then given the old state:
        // everything fallible happens before `self` changes.
        let mut next = Controller::with_tuning(config, tuning)?;
        // Counted first, so that the buffer too is allocated fallibly.
        let mut count = WordCount::default();
        self.carried_words(config.hc, &mut count);
        let mut words = dense_kernels::try_with_capacity(count.0)?;
        self.carried_words(config.hc, &mut words);
        let mut r = Words::new(&words);
        let carried = next.regulator.load_reference(&mut r).is_ok()
            && (config.hc != self.cfg.hc || next.fallback.load(&mut r).is_ok())
            && r.end().is_ok();
        // A running probe keeps running, within the new plan's bounds.
        let mut probe = self.probe.words();
        probe[1] = probe[1].min(next.probe_plan.patience as f64);
        probe[2] = probe[2].min(next.probe_plan.hold as f64);
        let probe = DirectionProbe::from_words(probe, &next.probe_plan);
        let Some(probe) = probe.filter(|_| carried) else {
            // Both hold what this controller saved itself.
            return Err(ConfigError::new("hp", "consistent with the running state"));
        };
        next.probe = probe;
        next.actuation.carry_over(&self.actuation);

        // Moved, not cloned: a clone keeps the lengths of the identifier's
        // workspaces but not their capacity.
        std::mem::swap(&mut next.signals, &mut self.signals);
        std::mem::swap(&mut next.supervisor, &mut self.supervisor);
        std::mem::swap(&mut next.identification, &mut self.identification);
        std::mem::swap(&mut next.models, &mut self.models);
        std::mem::swap(&mut next.inverse, &mut self.inverse);
        // The loop monitor's detuning applies to the new move penalty; a
        // monitor switched on or off by the retune starts afresh.
        if next.tuning.oscillation_monitor == self.tuning.oscillation_monitor {
            std::mem::swap(&mut next.monitor, &mut self.monitor);
            let _ = next.regulator.detune(next.monitor.lambda(1.0));
        }
        next.last = self.last;
        next.y_pred_next = self.y_pred_next;
        next.diag = self.diag;
        next.refresh_model();
        *self = next;
        Ok(())
    }

    /// What a retune to the control horizon `hc` carries over into the new
    /// controller, in the order it is read back: the reference filter and
    /// the settling count, and with the same horizon the fallback's plan.
    fn carried_words(&self, hc: usize, w: &mut impl Extend<f64>) {
        self.regulator.save_reference(w);
        if hc == self.cfg.hc {
            // The plan of the last verified move; with another control
            // horizon there is none to shift, and a failure holds.
            self.fallback.save(w);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::persist::{decode, encode, encoded_len};
    use crate::{Mode, StepInput};

    /// y(k+1) = a y(k) + (1 − a) f(u(k − 3)), f(u) = u² + 0.5u.
    #[derive(Clone, Copy)]
    struct Plant {
        x: f64,
        line: [f64; 4],
    }

    impl Plant {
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
        [0.2, 0.8, 0.5, 0.3, 0.7][(k / 150) % 5]
    }

    /// Runs samples `k0 .. k0 + n`; returns the inputs and `Σ|r − y|`.
    fn drive(c: &mut Controller, p: &mut Plant, k0: usize, n: usize) -> (Vec<f64>, f64) {
        let mut iae = 0.0;
        let u = (k0..k0 + n)
            .map(|k| {
                iae += (setpoint(k) - p.x).abs();
                let u = c.step(setpoint(k), p.x).unwrap().u;
                p.apply(u);
                u
            })
            .collect();
        (u, iae)
    }

    fn learned() -> (Controller, Plant) {
        let mut c = Controller::new(config()).unwrap();
        let mut p = Plant {
            x: 0.0,
            line: [0.0; 4],
        };
        drive(&mut c, &mut p, 0, 1500);
        (c, p)
    }

    /// The reference: the saved state of `c` with the configuration words
    /// replaced, loaded (the path of a restart under a new configuration).
    fn reloaded_with(c: &Controller, cfg: &Config) -> Controller {
        let mut buf = vec![0u8; c.save_len()];
        c.save_into(&mut buf).unwrap();
        let (_, mut w) = decode(&buf).unwrap();
        let old = c.config();
        // The words of persist's layout this test rewrites, checked first.
        let slots = [
            (4, old.du_max, cfg.du_max),
            (11, old.hp as f64, cfg.hp as f64),
            (13, old.lambda, cfg.lambda),
            (14, old.dv_max, cfg.dv_max),
            (16, old.y_max, cfg.y_max),
            (18, old.ref_filter_pole, cfg.ref_filter_pole),
        ];
        for (i, was, now) in slots {
            assert_eq!(w[i], was, "word {i} of the saved layout");
            w[i] = now;
        }
        let mut out = vec![0u8; encoded_len(w.len())];
        encode(&w, &mut out).unwrap();
        Controller::load(&out).unwrap()
    }

    #[test]
    fn a_retune_performs_as_a_controller_built_with_the_new_tuning() {
        let (mut c, mut p) = learned();
        let new = Config {
            hp: 20,
            lambda: 0.5,
            dv_max: 0.05,
            du_max: 0.1,
            y_max: 0.75,
            ref_filter_pole: 0.5,
            ..config()
        };
        let mut reference = reloaded_with(&c, &new);
        let (mut unchanged, mut p_unchanged) = (c.clone(), p);
        let mut p_ref = p;
        c.retune(new, *c.tuning()).unwrap();
        assert_eq!(c.config(), &new);
        assert_eq!(c.model(), reference.model());
        let (_, iae) = drive(&mut c, &mut p, 1500, 1500);
        let (_, iae_ref) = drive(&mut reference, &mut p_ref, 1500, 1500);
        // The new tuning does act: without the retune the loop differs.
        let (_, iae_unchanged) = drive(&mut unchanged, &mut p_unchanged, 1500, 1500);
        assert!((iae_unchanged - iae_ref).abs() > 0.05 * iae_ref);
        let rel = (iae - iae_ref).abs() / iae_ref;
        eprintln!("iae after retune {iae:.6}, reference {iae_ref:.6}, relative {rel:.2e}, not retuned {iae_unchanged:.6}");
        assert!(rel < 0.01, "iae {iae} against {iae_ref}");
    }

    #[test]
    fn the_same_settings_change_nothing() {
        let (mut c, mut p) = learned();
        let (mut twin, mut p_twin) = (c.clone(), p);
        c.retune(*c.config(), *c.tuning()).unwrap();
        // the saved state too (the GPC's plan and warm start are in it
        // since format 7; before the retune of the same settings returned
        // early, it rebuilt them, C++ test_retune)
        let bytes = |c: &Controller| {
            let mut b = vec![0u8; c.save_len()];
            c.save_into(&mut b).unwrap();
            b
        };
        assert!(bytes(&c) == bytes(&twin), "the saved state changed");
        let (u, _) = drive(&mut c, &mut p, 1500, 600);
        let (u_twin, _) = drive(&mut twin, &mut p_twin, 1500, 600);
        assert!(u
            .iter()
            .zip(&u_twin)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn a_retune_is_bumpless() {
        let (mut c, mut p) = learned();
        for (k, (hc, du_max)) in [(1, 0.02), (4, 0.05), (2, 0.01)].into_iter().enumerate() {
            let u_last = c.diagnostics().u;
            let cfg = Config {
                hc,
                du_max,
                ..*c.config()
            };
            c.retune(cfg, *c.tuning()).unwrap();
            // Straight after the retune, and across a set-point change.
            let k0 = 1500 + 150 * k + 149;
            let (u, _) = drive(&mut c, &mut p, k0, 20);
            let mut prev = u_last;
            for u in u {
                assert!((u - prev).abs() <= du_max * (1.0 + 1e-12), "{prev} -> {u}");
                prev = u;
            }
        }
    }

    #[test]
    fn structural_changes_are_refused_naming_the_field() {
        let (mut c, _) = learned();
        let before = format!("{c:?}");
        let t = *c.tuning();
        let cases = [
            (
                "n_sets",
                Config {
                    n_sets: 7,
                    ..config()
                },
                t,
            ),
            (
                "u_max",
                Config {
                    u_max: 2.0,
                    ..config()
                },
                t,
            ),
            (
                "u_min",
                Config {
                    u_min: -1.0,
                    ..config()
                },
                t,
            ),
            ("na", Config { na: 2, ..config() }, t),
            ("nb", Config { nb: 3, ..config() }, t),
            ("nd", Config { nd: 4, ..config() }, t),
            (
                "nd_max",
                Config {
                    nd_max: 8,
                    ..config()
                },
                t,
            ),
            (
                "sample_time",
                Config {
                    sample_time: 0.5,
                    ..config()
                },
                t,
            ),
            (
                "backlash",
                Config {
                    backlash: 0.1,
                    ..config()
                },
                t,
            ),
            (
                "accept_window",
                config(),
                Tuning {
                    accept_window: 80,
                    ..t
                },
            ),
            // The first offending field is named, and nothing is applied
            // of the changes that would be allowed.
            (
                "nd",
                Config {
                    nd: 5,
                    hp: 30,
                    lambda: 1.0,
                    ..config()
                },
                t,
            ),
            // An invalid value is refused as by the constructor.
            ("hc", Config { hc: 20, ..config() }, t),
        ];
        for (field, cfg, tuning) in cases {
            let e = c.retune(cfg, tuning).unwrap_err();
            assert_eq!(e.field, field);
            assert_eq!(format!("{c:?}"), before, "{field}: state changed");
        }
        // Still steps after the refusals.
        c.step_ex(&StepInput {
            setpoint: 0.5,
            y: 0.5,
            mode: Mode::Auto,
            ..StepInput::default()
        })
        .unwrap();
    }
}
