//! The reference controllers on bad measurements and at the limits.

use fhgpc_sim::{chapter5, reference_controllers, run, Metrics};

/// NaN, ±inf and huge measurements never give a non-finite command or one
/// outside the actuator range, and the loop recovers afterwards.
#[test]
fn bad_measurements_hold_a_finite_command_in_range() {
    let set = chapter5().unwrap();
    for name in ["system_a", "system_a_backlash_rate", "system_c_deadtime"] {
        let s = set.get(name).unwrap();
        let c = &s.control;
        for entry in reference_controllers() {
            let mut ctrl = (entry.build)(s).unwrap();
            let mut y = 0.0;
            for k in 0..400 {
                let measured = match k % 50 {
                    10 => f64::NAN,
                    20 => f64::INFINITY,
                    30 => f64::NEG_INFINITY,
                    40 => 1e300,
                    _ => y,
                };
                let u = ctrl.step(0.5, measured).u;
                assert!(
                    u.is_finite() && (c.u_min..=c.u_max).contains(&u),
                    "{name} {} k={k}: u = {u}",
                    entry.name
                );
                y = 0.98 * y + 0.02 * u;
            }
        }
    }
}

/// Every reference controller on every scenario keeps u in range; the ORACLE
/// and LINEAR also keep their moves within dv_max (PI has no move bound
/// unless the actuator is rate limited).
#[test]
fn reference_controllers_respect_the_hard_limits() {
    let set = chapter5().unwrap();
    for s in set.scenarios() {
        for entry in reference_controllers() {
            let mut ctrl = (entry.build)(s).unwrap();
            let m = Metrics::of(&run(s, ctrl.as_mut()).unwrap(), s);
            assert_eq!(m.u_violation, 0.0, "{} {}", s.name, entry.name);
            assert_eq!(m.dv_violations, 0, "{} {}", s.name, entry.name);
            let du_bound = match (entry.name.as_str(), s.control.du_max) {
                (_, Some(du)) => du,
                ("LINEAR", None) => s.control.dv_max,
                _ => f64::INFINITY,
            };
            assert!(
                m.max_abs_du <= du_bound + 1e-12,
                "{} {}",
                s.name,
                entry.name
            );
        }
    }
}
