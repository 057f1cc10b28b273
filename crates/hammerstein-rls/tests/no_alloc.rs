//! After construction, updates and predictions allocate nothing (a counting
//! global allocator; this file is its own test binary).

mod support;

use hammerstein_rls::{
    BiasCompensation, DeadTimeBank, DeadTimeSettings, Estimator, FhIdentifier, IdentifierSettings,
    RlsSettings, Structure, VariableForgetting,
};
use support::{multilevel, simulate, Nonlinearity, Rng};
use ts_fuzzy::Partition;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn updates_and_predictions_do_not_allocate() {
    let mut rng = Rng(5);
    let u = multilevel(1500, &mut rng);
    let y = simulate(Nonlinearity::SquareC, 60.0, &u, 0.005, &mut rng);
    let settings = IdentifierSettings {
        rls: RlsSettings {
            lambda: 0.95,
            variable_forgetting: Some(VariableForgetting {
                noise_std: 0.005,
                ..Default::default()
            }),
            ..RlsSettings::default()
        },
        bias_compensation: BiasCompensation::EstimatedNoise,
        ..IdentifierSettings::default()
    };
    let p = Partition::uniform(0.0, 1.0, 6).unwrap();
    let mut id = FhIdentifier::new(
        p.clone(),
        Structure {
            na: 2,
            nb: 3,
            nd: 10,
        },
        settings,
    )
    .unwrap();
    let dt = DeadTimeSettings {
        nd_min: 5,
        nd_max: 12,
        ..Default::default()
    };
    let mut bank = DeadTimeBank::new(p, 1, 2, settings, dt).unwrap();
    let iv_settings = IdentifierSettings {
        bias_compensation: BiasCompensation::Off,
        estimator: Estimator::InstrumentalVariables,
        ..settings
    };
    let mut iv = FhIdentifier::new(
        Partition::uniform(0.0, 1.0, 6).unwrap(),
        Structure {
            na: 2,
            nb: 2,
            nd: 1,
        },
        iv_settings,
    )
    .unwrap();
    let future = vec![0.4; 30];
    let mut out = vec![0.0; 30];

    let mut sum = 0.0;
    let allocations = alloc_count::allocations_in(|| {
        for k in 1..u.len() {
            // Including the warm-up samples and the first projection from scratch.
            let r = id.update(u[k - 1], y[k]).unwrap();
            sum += r.prior_error.unwrap_or(0.0);
            bank.update(u[k - 1], y[k]).unwrap();
            // Past the start of the instrumental variables (50 n = 700 samples).
            iv.update(u[k - 1], y[k]).unwrap();
            if k % 97 == 0 {
                iv.observe(u[k - 1], y[k]).unwrap();
                iv.reset_covariance(100.0).unwrap();
            }
            id.predict_into(&future, &mut out).unwrap();
            sum += out[29] + id.predict_next(0.3).unwrap();
            assert!(id.update(f64::NAN, y[k]).is_err());
        }
    });
    assert!(sum.is_finite());
    assert_eq!(
        iv.update(u[1], y[1]).unwrap().bias,
        hammerstein_rls::BiasStatus::Instrumental
    );
    assert_eq!(allocations, 0, "allocations in the per-sample path");
}
