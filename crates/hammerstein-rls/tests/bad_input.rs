//! Invalid use is an error, one test per argument; bad samples leave every
//! estimator unchanged.

mod support;

use hammerstein_rls::{
    batch_fit, BatchSettings, BiasCompensation, CovarianceBound, DeadTimeBank, DeadTimeSettings,
    Error, FhIdentifier, IdentifierSettings, ProjectionSettings, RlsSettings, Structure, UnityGain,
    VariableForgetting,
};
use support::{multilevel, simulate, Nonlinearity, Rng};
use ts_fuzzy::Partition;

const S: Structure = Structure {
    na: 1,
    nb: 2,
    nd: 3,
};

fn part() -> Partition {
    Partition::uniform(0.0, 1.0, 6).unwrap()
}

fn with_rls(rls: RlsSettings) -> IdentifierSettings {
    IdentifierSettings {
        rls,
        ..IdentifierSettings::default()
    }
}

#[test]
fn constructor_rejects_forgetting_outside_the_seed_range() {
    for lambda in [0.89, 1.0 + 1e-12, f64::NAN, -1.0] {
        let s = with_rls(RlsSettings {
            lambda,
            ..RlsSettings::default()
        });
        assert!(matches!(
            FhIdentifier::new(part(), S, s),
            Err(Error::ForgettingOutOfRange { .. })
        ));
    }
    for lambda in [0.9, 1.0] {
        let s = with_rls(RlsSettings {
            lambda,
            ..RlsSettings::default()
        });
        assert!(FhIdentifier::new(part(), S, s).is_ok());
    }
}

#[test]
fn constructor_rejects_non_positive_p0() {
    for p0 in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let s = with_rls(RlsSettings {
            p0,
            ..RlsSettings::default()
        });
        assert!(matches!(
            FhIdentifier::new(part(), S, s),
            Err(Error::NonPositiveP0 { .. })
        ));
    }
}

#[test]
fn constructor_rejects_zero_orders() {
    let s = IdentifierSettings::default();
    assert!(matches!(
        FhIdentifier::new(part(), Structure { na: 0, ..S }, s),
        Err(Error::ZeroOrder { name: "na" })
    ));
    assert!(matches!(
        FhIdentifier::new(part(), Structure { nb: 0, ..S }, s),
        Err(Error::ZeroOrder { name: "nb" })
    ));
}

#[test]
fn constructor_rejects_inconsistent_cores() {
    let s = IdentifierSettings::default();
    for cores in [
        vec![0.0, 0.5, 0.5, 1.0],
        vec![0.0, 1.0, 0.5],
        vec![0.0],
        vec![0.0, f64::NAN],
    ] {
        assert!(matches!(
            FhIdentifier::with_cores(&cores, S, s),
            Err(Error::InvalidCores(_))
        ));
    }
    // A batch fit on other cores cannot warm-start this identifier.
    let mut rng = Rng(1);
    let u = multilevel(400, &mut rng);
    let y = simulate(Nonlinearity::SquareC, 20.0, &u, 0.0, &mut rng);
    let other = Partition::uniform(0.0, 2.0, 6).unwrap();
    let fit = batch_fit(&other, S, &u, &y, &BatchSettings::default()).unwrap();
    let mut id = FhIdentifier::new(part(), S, s).unwrap();
    assert_eq!(id.warm_start(&fit), Err(Error::InconsistentCores));
}

#[test]
fn constructor_rejects_other_bad_settings() {
    let bad = [
        with_rls(RlsSettings {
            covariance_bound: CovarianceBound::Diagonal { p_max: 0.0 },
            ..RlsSettings::default()
        }),
        with_rls(RlsSettings {
            lambda: 0.95,
            variable_forgetting: Some(VariableForgetting {
                lambda_max: 0.94,
                ..Default::default()
            }),
            ..RlsSettings::default()
        }),
        with_rls(RlsSettings {
            variable_forgetting: Some(VariableForgetting {
                noise_std: 0.0,
                ..Default::default()
            }),
            ..RlsSettings::default()
        }),
        IdentifierSettings {
            projection: ProjectionSettings {
                max_iterations: 0,
                ..Default::default()
            },
            ..IdentifierSettings::default()
        },
        IdentifierSettings {
            bias_compensation: BiasCompensation::KnownNoise { std: -1.0 },
            ..IdentifierSettings::default()
        },
        IdentifierSettings {
            gain_tolerance: 0.0,
            ..IdentifierSettings::default()
        },
    ];
    for s in bad {
        assert!(FhIdentifier::new(part(), S, s).is_err(), "{s:?}");
    }
    let dt = DeadTimeSettings {
        nd_min: 5,
        nd_max: 4,
        ..Default::default()
    };
    assert!(matches!(
        DeadTimeBank::new(part(), 1, 2, IdentifierSettings::default(), dt),
        Err(Error::EmptyDeadTimeRange { .. })
    ));
}

#[test]
fn non_finite_samples_are_rejected_and_change_nothing() {
    let mut rng = Rng(2);
    let u = multilevel(500, &mut rng);
    let y = simulate(Nonlinearity::ExpB, 20.0, &u, 0.0, &mut rng);
    let settings = IdentifierSettings {
        bias_compensation: BiasCompensation::EstimatedNoise,
        ..IdentifierSettings::default()
    };
    let mut id = FhIdentifier::new(part(), S, settings).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 5,
        ..Default::default()
    };
    let mut bank = DeadTimeBank::new(part(), 1, 2, settings, dt).unwrap();
    let future = [0.5; 8];
    for k in 1..u.len() {
        let before_theta = id.theta_gfh().to_vec();
        let before_d = id.d().to_vec();
        let mut before_pred = [0.0; 8];
        id.predict_into(&future, &mut before_pred).unwrap();
        let bank_costs = bank.costs().to_vec();
        for (bu, by) in [
            (f64::NAN, y[k]),
            (u[k - 1], f64::NAN),
            (f64::INFINITY, y[k]),
            (u[k - 1], f64::NEG_INFINITY),
        ] {
            assert!(matches!(id.update(bu, by), Err(Error::NonFinite { .. })));
            assert!(matches!(bank.update(bu, by), Err(Error::NonFinite { .. })));
        }
        assert_eq!(id.theta_gfh(), before_theta.as_slice());
        assert_eq!(id.d(), before_d.as_slice());
        let mut after_pred = [0.0; 8];
        id.predict_into(&future, &mut after_pred).unwrap();
        assert_eq!(
            before_pred, after_pred,
            "history changed by a rejected sample"
        );
        assert_eq!(bank.costs(), bank_costs.as_slice());
        id.update(u[k - 1], y[k]).unwrap();
        bank.update(u[k - 1], y[k]).unwrap();
    }
}

#[test]
fn prediction_rejects_bad_arguments() {
    let id = FhIdentifier::new(part(), S, IdentifierSettings::default()).unwrap();
    let mut out = [0.0; 10];
    // nd = 3: ŷ(k+1) … ŷ(k+10) need u(k) … u(k+6).
    assert!(matches!(
        id.predict_into(&[0.5; 6], &mut out),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(id.predict_into(&[0.5; 7], &mut out).is_ok());
    assert!(matches!(
        id.predict_into(&[0.5, f64::NAN, 0.5, 0.5, 0.5, 0.5, 0.5], &mut out),
        Err(Error::NonFinite { .. })
    ));
}

#[test]
fn batch_fit_rejects_bad_records() {
    let p = part();
    let b = BatchSettings::default();
    assert!(matches!(
        batch_fit(&p, S, &[0.5; 10], &[0.5; 11], &b),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        batch_fit(&p, S, &[0.5; 5], &[0.5; 5], &b),
        Err(Error::NotEnoughData { .. })
    ));
    let mut y = vec![0.5; 50];
    y[7] = f64::NAN;
    assert!(matches!(
        batch_fit(&p, S, &[0.5; 50], &y, &b),
        Err(Error::NonFinite { name: "y", .. })
    ));
    assert!(matches!(
        batch_fit(
            &p,
            S,
            &[0.5; 50],
            &[0.5; 50],
            &BatchSettings { p0: -1.0, ..b }
        ),
        Err(Error::NonPositiveP0 { .. })
    ));
}

/// An integrating plant (a = 1, Σb ≠ 0): 1 − Σa → 0, so unity gain is
/// undefined. The identifier must neither divide by zero nor report NaN:
/// below the gain tolerance it holds the last extraction, above it it
/// extracts at unity gain.
#[test]
fn integrating_plant_holds_the_extraction_without_nan() {
    let p = part();
    let s = Structure {
        na: 1,
        nb: 1,
        nd: 0,
    };
    let tol = 1e-3;
    let settings = IdentifierSettings {
        gain_tolerance: tol,
        ..with_rls(RlsSettings {
            lambda: 1.0,
            ..Default::default()
        })
    };
    let mut id = FhIdentifier::new(p, s, settings).unwrap();
    let mut rng = Rng(3);
    let u = multilevel(600, &mut rng);
    // y(k) = y(k−1) + 0.01 (u(k−1) − 0.5): integrator, a = 1 exactly.
    let mut y = 0.0;
    let (mut held, mut normalised) = (0, 0);
    for k in 1..u.len() {
        let before = (id.a().to_vec(), id.b().to_vec(), id.d().to_vec());
        let r = id.update(u[k - 1], y).unwrap();
        assert!(id
            .a()
            .iter()
            .chain(id.b())
            .chain(id.d())
            .all(|v| v.is_finite()));
        if r.regressed {
            let gain = 1.0 - id.theta_constrained()[0];
            if gain.abs() <= tol {
                assert_eq!(r.gain, UnityGain::Held, "gain {gain}");
                assert_eq!((id.a().to_vec(), id.b().to_vec(), id.d().to_vec()), before);
                held += 1;
            } else if r.gain == UnityGain::Normalised {
                assert!((id.b()[0] - (1.0 - id.a()[0])).abs() <= 1e-12);
                normalised += 1;
            }
        }
        y += 0.01 * (u[k] - 0.5);
    }
    assert!(id.theta_constrained().iter().all(|v| v.is_finite()));
    println!("held {held}, normalised {normalised}; a = {:?}", id.a());
    assert!(held > 100, "held only {held} times");
}

/// A sample on which one candidate's RLS step overflows (absurd but finite
/// state) leaves the whole bank unchanged, including the candidates before it.
#[test]
fn dead_time_bank_update_is_all_or_nothing() {
    let mut rng = Rng(4);
    let u = multilevel(400, &mut rng);
    let y = simulate(Nonlinearity::SquareC, 20.0, &u, 0.0, &mut rng);
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 5,
        ..Default::default()
    };
    let mut bank = DeadTimeBank::new(part(), 1, 2, IdentifierSettings::default(), dt).unwrap();
    for k in 1..300 {
        bank.update(u[k - 1], y[k]).unwrap();
    }
    let mut words = Vec::new();
    bank.save_state(&mut words);
    let mut first = Vec::new();
    bank.identifiers()[0].save_state(&mut first);
    // Candidate nd = 1's state follows candidate 0's and opens with θ: a_1 = 1e200
    // makes its a-priori error overflow when squared; candidate 0 is unaffected.
    words[first.len()] = 1e200;
    bank.load_state(&mut words.iter().copied()).unwrap();
    let bits = |b: &DeadTimeBank| {
        let mut w = Vec::new();
        b.save_state(&mut w);
        w.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    };
    let before = bits(&bank);
    assert!(matches!(bank.update(u[299], y[300]), Err(Error::Overflow)));
    let after = bits(&bank);
    let changed = before.iter().zip(&after).position(|(x, z)| x != z);
    assert_eq!(
        changed, None,
        "a half-applied bank update (first changed word)"
    );
    // The single identifier is just as atomic.
    let mut id = bank.identifiers()[1].clone();
    let mut w0 = Vec::new();
    id.save_state(&mut w0);
    assert!(matches!(id.update(u[299], y[300]), Err(Error::Overflow)));
    let mut w1 = Vec::new();
    id.save_state(&mut w1);
    assert_eq!(w0, w1);
}

// Fuzz finding (target `load`, issue 17): a saved sample count beyond the
// saver's cap (2^52) was cast to u64::MAX and the next update overflowed
// `filled + 1` (a panic with overflow checks). Such a count is corrupt.
#[test]
fn a_saved_sample_count_beyond_its_cap_is_refused() {
    let mut id = FhIdentifier::new(part(), S, IdentifierSettings::default()).unwrap();
    for k in 0..20 {
        let u = 0.1 * f64::from(k % 7);
        id.update(u, 0.5 * u).unwrap();
    }
    let mut words = Vec::new();
    id.save_state(&mut words);
    let count = words.len() - 2;
    assert_eq!(words[count], 20.0, "the sample count's word");
    for bad in [1e300, 2f64.powi(52) + 2.0, 0.5] {
        let mut w = words.clone();
        w[count] = bad;
        let mut fresh = FhIdentifier::new(part(), S, IdentifierSettings::default()).unwrap();
        assert!(
            fresh.load_state(&mut w.iter().copied()).is_err(),
            "count {bad} accepted"
        );
    }
    let mut fresh = FhIdentifier::new(part(), S, IdentifierSettings::default()).unwrap();
    fresh.load_state(&mut words.iter().copied()).unwrap();
    fresh.update(0.3, 0.15).unwrap();
}

// Fuzz finding (target `load`, issue 17), the same class: the projection's
// cold-start count saved as 1e300 became usize::MAX and overflowed at the
// next warm projection. The projection's part of the state ends with its
// four counters and H⁻¹; the count is the fourth counter.
#[test]
fn a_saved_cold_start_count_beyond_its_cap_is_refused() {
    let mut id = FhIdentifier::new(part(), S, IdentifierSettings::default()).unwrap();
    for k in 0..40 {
        let u = 0.1 * f64::from(k % 7);
        id.update(u, 0.5 * u).unwrap();
    }
    let mut words = Vec::new();
    id.save_state(&mut words);
    let mut refused = 0;
    for i in 0..words.len() {
        // every word that holds a small count is tried
        if words[i] == 0.0 || words[i].fract() != 0.0 || words[i] > 100.0 {
            continue;
        }
        let mut w = words.clone();
        w[i] = 1e300;
        let mut fresh = FhIdentifier::new(part(), S, IdentifierSettings::default()).unwrap();
        if fresh.load_state(&mut w.iter().copied()).is_err() {
            refused += 1;
            continue;
        }
        // whatever loads must keep running without a panic
        for k in 0..30 {
            let u = 0.1 * f64::from(k % 5);
            let _ = fresh.update(u, 0.5 * u);
        }
    }
    assert!(refused > 0, "no count word refused");
}
