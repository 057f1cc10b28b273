//! Persistence and start-up of the identifier: a restored identifier
//! continues bit for bit, a prior is in use before the first regression, and
//! `observe` keeps the regressor aligned while learning is frozen.

use hammerstein_rls::{
    BiasStatus, DeadTimeBank, DeadTimeSettings, Estimator, FhIdentifier, IdentifierSettings,
    Structure,
};
use ts_fuzzy::Partition;

fn input(k: usize) -> f64 {
    ((k * 7919) % 23) as f64 / 22.0
}

/// y(k) = 0.9 y(k−1) + 0.1 f(u(k−3)), f(u) = u² (nd = 2).
fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let u: Vec<f64> = (0..n).map(input).collect();
    let mut y = vec![0.0; n];
    for k in 3..n {
        y[k] = 0.9 * y[k - 1] + 0.1 * u[k - 3] * u[k - 3];
    }
    (u, y)
}

fn identifier() -> FhIdentifier {
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    FhIdentifier::new(
        p,
        Structure {
            na: 1,
            nb: 1,
            nd: 2,
        },
        IdentifierSettings::default(),
    )
    .unwrap()
}

#[test]
fn restored_identifier_continues_bit_for_bit() {
    let (u, y) = data(400);
    let mut id = identifier();
    for k in 1..200 {
        id.update(u[k - 1], y[k]).unwrap();
    }
    let mut words = Vec::new();
    id.save_state(&mut words);
    let mut restored = identifier();
    restored.load_state(&mut words.iter().copied()).unwrap();
    for k in 200..400 {
        let (a, b) = (
            id.update(u[k - 1], y[k]).unwrap(),
            restored.update(u[k - 1], y[k]).unwrap(),
        );
        assert_eq!(a, b);
    }
    assert_eq!(
        (id.a(), id.b(), id.d()),
        (restored.a(), restored.b(), restored.d())
    );

    // Short or non-finite states are errors and change nothing.
    let before = (restored.a().to_vec(), restored.d().to_vec());
    assert!(restored
        .load_state(&mut words[..words.len() - 1].iter().copied())
        .is_err());
    let mut bad = words.clone();
    bad[3] = f64::NAN;
    assert!(restored.load_state(&mut bad.iter().copied()).is_err());
    assert_eq!(before, (restored.a().to_vec(), restored.d().to_vec()));
}

#[test]
fn instrumental_variables_state_round_trips() {
    let (u, y) = data(1200);
    let make = || {
        let p = Partition::uniform(0.0, 1.0, 5).unwrap();
        let s = Structure {
            na: 1,
            nb: 2,
            nd: 2,
        };
        let settings = IdentifierSettings {
            estimator: Estimator::InstrumentalVariables,
            ..IdentifierSettings::default()
        };
        FhIdentifier::new(p, s, settings).unwrap()
    };
    let mut id = make();
    // Past the start of the IV recursion (50 n = 550 samples).
    for k in 1..700 {
        id.update(u[k - 1], y[k]).unwrap();
    }
    let mut words = Vec::new();
    id.save_state(&mut words);
    let mut restored = make();
    restored.load_state(&mut words.iter().copied()).unwrap();
    for k in 700..1200 {
        let (a, b) = (
            id.update(u[k - 1], y[k]).unwrap(),
            restored.update(u[k - 1], y[k]).unwrap(),
        );
        assert_eq!(a, b);
        assert_eq!(a.bias, BiasStatus::Instrumental);
    }
    assert_eq!(id.theta_compensated(), restored.theta_compensated());
    // A least-squares state lacks the IV words; a bad flag is refused.
    let mut ls = Vec::new();
    identifier_nb2().save_state(&mut ls);
    assert!(make().load_state(&mut ls.iter().copied()).is_err());
    // The IV words follow the least-squares layout, their flag first.
    let flag = ls.len();
    let mut bad = words.clone();
    bad[flag] = 0.5;
    assert!(make().load_state(&mut bad.iter().copied()).is_err());
    assert!((id.a()[0] - 0.9).abs() < 0.01, "a = {:?}", id.a());
}

fn identifier_nb2() -> FhIdentifier {
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    let s = Structure {
        na: 1,
        nb: 2,
        nd: 2,
    };
    FhIdentifier::new(p, s, IdentifierSettings::default()).unwrap()
}

#[test]
fn bank_state_round_trips() {
    let (u, y) = data(600);
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 4,
        ..DeadTimeSettings::default()
    };
    let mut bank = DeadTimeBank::new(p.clone(), 1, 1, IdentifierSettings::default(), dt).unwrap();
    for k in 1..300 {
        bank.update(u[k - 1], y[k]).unwrap();
    }
    let mut words = Vec::new();
    bank.save_state(&mut words);
    let mut restored = DeadTimeBank::new(p, 1, 1, IdentifierSettings::default(), dt).unwrap();
    restored.load_state(&mut words.iter().copied()).unwrap();
    for k in 300..600 {
        assert_eq!(
            bank.update(u[k - 1], y[k]).unwrap(),
            restored.update(u[k - 1], y[k]).unwrap()
        );
    }
    assert_eq!(bank.nd(), 2);
}

/// A bank saved at any sample continues bit for bit: the candidates the
/// choice did not read have their information matrix rebuilt from `U`, `D`
/// when it is next read, in the restored bank at the same sample as in the
/// saved one (the saved words mark it as not kept). Saved at every sample,
/// so that some saves fall just before a candidate is read again.
#[test]
fn bank_restored_at_any_sample_continues_bit_for_bit() {
    let (u, y) = data(700);
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 4,
        warmup: 50,
        confirm: 10,
        ..DeadTimeSettings::default()
    };
    // nb = 2: the target can be a candidate past the largest acceptable one
    // (its negligible leading b_j), read next sample without having been fitted.
    let new_bank =
        || DeadTimeBank::new(p.clone(), 1, 2, IdentifierSettings::default(), dt).unwrap();
    let words = |bank: &DeadTimeBank| {
        let mut w = Vec::new();
        bank.save_state(&mut w);
        w.iter().map(|x| x.to_bits()).collect::<Vec<u64>>()
    };
    let mut bank = new_bank();
    let mut switches = 0;
    for k in 1..600 {
        switches += usize::from(bank.update(u[k - 1], y[k]).unwrap().switched);
        let mut original = bank.clone();
        let mut restored = new_bank();
        let mut saved = Vec::new();
        bank.save_state(&mut saved);
        restored.load_state(&mut saved.iter().copied()).unwrap();
        for j in k + 1..k + 20 {
            let (a, b) = (
                original.update(u[j - 1], y[j]).unwrap(),
                restored.update(u[j - 1], y[j]).unwrap(),
            );
            assert_eq!(a, b, "saved at {k}, sample {j}");
        }
        assert_eq!(words(&original), words(&restored), "saved at {k}");
    }
    assert!(switches >= 2, "{switches} switches of the choice");
}

#[test]
fn prior_is_used_until_data_replace_it() {
    let mut id = identifier();
    let d = [0.0, 0.25, 0.5, 0.75, 1.0];
    id.set_prior(&[0.8], &[0.2], &d).unwrap();
    assert!(id.is_identified());
    assert_eq!((id.a(), id.b(), id.d()), (&[0.8][..], &[0.2][..], &d[..]));
    assert!(id.set_prior(&[0.8], &[0.2], &d[..4]).is_err());
    assert!(id.set_prior(&[f64::NAN], &[0.2], &d).is_err());
    // The data replace the prior: the estimate ends where an identifier
    // started from θ = 0 ends on the same data, near the truth (a = 0.9,
    // d = c² but for the 5-triangle approximation of u²).
    let (u, y) = data(3000);
    let mut cold = identifier();
    for k in 1..3000 {
        id.update(u[k - 1], y[k]).unwrap();
        cold.update(u[k - 1], y[k]).unwrap();
    }
    assert!(
        (id.a()[0] - cold.a()[0]).abs() < 1e-4,
        "a = {:?} vs {:?}",
        id.a(),
        cold.a()
    );
    assert!((id.a()[0] - 0.9).abs() < 0.01, "a = {:?}", id.a());
    for ((dj, dc), c) in id.d().iter().zip(cold.d()).zip([0.0, 0.25, 0.5, 0.75, 1.0]) {
        assert!((dj - dc).abs() < 1e-3, "d = {:?} vs {:?}", id.d(), cold.d());
        assert!((dj - c * c).abs() < 0.05, "d = {:?}", id.d());
    }
}

#[test]
fn observe_keeps_the_regressor_aligned() {
    let (u, y) = data(2000);
    let (mut learning, mut frozen) = (identifier(), identifier());
    for k in 1..2000 {
        learning.update(u[k - 1], y[k]).unwrap();
        // Frozen for a stretch in the middle, but time still passes.
        if (800..1000).contains(&k) {
            frozen.observe(u[k - 1], y[k]).unwrap();
        } else {
            frozen.update(u[k - 1], y[k]).unwrap();
        }
    }
    for (a, b) in learning.d().iter().zip(frozen.d()) {
        assert!(
            (a - b).abs() < 1e-3,
            "{:?} vs {:?}",
            learning.d(),
            frozen.d()
        );
    }
    assert!(frozen.observe(f64::NAN, 0.0).is_err());
}
