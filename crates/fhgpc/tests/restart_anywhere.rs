//! A controller restored from a state saved at any sample continues bit for
//! bit as the one that was not interrupted (docs/ABI.md, "State and retain
//! memory"; issue 17: "the continued run equals the uninterrupted one").
//! A closed loop with set-point steps on a Hammerstein plant, restarted at
//! samples spread over learning, settling and the limits, in configurations
//! with a rate-limited backlash (plans of 6 and 4 moves), output limits, a
//! rate limit, the dead-time bank and the actuator move penalty: every
//! later output, flag and diagnostic must be equal. Before format 7 the GPC's warm start, row blocks, weight
//! in use and the QP's factor history were not part of the state and the
//! runs parted by up to 0.3 in u (a 1e-15 difference in the first QP after
//! the load flipped a rate-limit decision a few samples later).

use fhgpc::{Config, Controller, Tuning};

fn restored(c: &Controller) -> Controller {
    let mut buf = vec![0u8; c.save_len()];
    let n = c.save_into(&mut buf).expect("save_len bytes suffice");
    Controller::load(&buf[..n]).expect("a saved state loads")
}

/// y(k+1) = 0.9 y(k) + 0.1 f(u(k − 2)), f(u) = u² + 0.5u.
struct Plant {
    y: f64,
    line: [f64; 3],
}

impl Plant {
    fn apply(&mut self, u: f64) {
        self.y = 0.9 * self.y + 0.1 * (self.line[1] * self.line[1] + 0.5 * self.line[1]);
        self.line = [u, self.line[0], self.line[1]];
    }
}

fn setpoint(k: usize) -> f64 {
    if (k / 200) % 2 == 0 {
        0.3
    } else {
        0.65
    }
}

#[test]
fn a_restart_at_any_sample_continues_bit_for_bit() {
    let cases: [(Config, Tuning); 6] = [
        (
            Config {
                nd: 2,
                hp: 12,
                hc: 2,
                lambda: 0.2,
                backlash: 0.04,
                du_max: 0.01,
                dv_max: 0.1,
                ..Config::default()
            },
            Tuning::default(),
        ),
        (
            Config {
                nd: 2,
                hp: 12,
                hc: 2,
                lambda: 0.2,
                backlash: 0.04,
                du_max: 0.02,
                dv_max: 0.1,
                ..Config::default()
            },
            Tuning::default(),
        ),
        (
            Config {
                nd: 1,
                nd_max: 4,
                hp: 10,
                hc: 2,
                lambda: 0.1,
                dv_max: 0.2,
                y_min: 0.0,
                y_max: 0.8,
                ..Config::default()
            },
            Tuning::default(),
        ),
        (
            Config {
                nd: 2,
                hp: 10,
                hc: 2,
                lambda: 0.1,
                dv_max: 0.1,
                y_max: 0.7,
                ..Config::default()
            },
            Tuning::default(),
        ),
        (
            Config {
                nd: 2,
                hp: 10,
                hc: 3,
                lambda: 0.05,
                dv_max: 0.05,
                du_max: 0.1,
                ..Config::default()
            },
            Tuning::default(),
        ),
        (
            Config {
                nd: 2,
                hp: 12,
                hc: 2,
                lambda: 0.2,
                du_max: 0.1,
                dv_max: f64::INFINITY,
                ..Config::default()
            },
            Tuning {
                actuator_move_penalty: true,
                ..Tuning::default()
            },
        ),
    ];
    let restarts = [1usize, 3, 10, 40, 150, 203, 400, 777, 1000];
    let after = 1500;
    for (ci, (cfg, tuning)) in cases.iter().enumerate() {
        let mut a = Controller::with_tuning(*cfg, *tuning).unwrap();
        let mut plant = Plant {
            y: 0.0,
            line: [0.0; 3],
        };
        let last = restarts[restarts.len() - 1] + after;
        let mut twins: Vec<(usize, Controller, Plant)> = Vec::new();
        for k in 0..last {
            if restarts.contains(&k) {
                twins.push((k, restored(&a), Plant { ..plant }));
            }
            let r = setpoint(k);
            let oa = a.step(r, plant.y).unwrap();
            for (from, b, p) in twins.iter_mut() {
                let ob = b.step(r, p.y).unwrap();
                assert_eq!(
                    (oa.u.to_bits(), oa.flags, oa.fallback_level),
                    (ob.u.to_bits(), ob.flags, ob.fallback_level),
                    "case {ci}, restarted at {from}, sample {k}: {oa:?} vs {ob:?}"
                );
                assert_eq!(
                    a.diagnostics(),
                    b.diagnostics(),
                    "case {ci}, restarted at {from}, sample {k}"
                );
                p.apply(ob.u);
            }
            twins.retain(|(from, _, _)| k < from + after);
            plant.apply(oa.u);
        }
    }
}
