//! One-step and multi-step prediction against the true future of an exact
//! FH plant and against an independent simulation of the identified model.

mod support;

use hammerstein_rls::{CovarianceBound, FhIdentifier, IdentifierSettings, RlsSettings, Structure};
use support::{multilevel, Rng};
use ts_fuzzy::Partition;

#[test]
fn multi_step_prediction_matches_the_plant_and_the_model() {
    let (na, nb, nd) = (2, 2, 4);
    let a = [1.3, -0.4];
    let gain: f64 = 1.0 - a.iter().sum::<f64>();
    let b = [0.6 * gain, 0.4 * gain];
    let d = [0.0, 0.3, 0.5, 0.9, 1.0, 1.6];
    let p = Partition::uniform(0.0, 1.0, 6).unwrap();
    let f = |u: f64| {
        let m = p.membership(u);
        m.weights[0] * d[m.index] + m.weights[1] * d[m.index + 1]
    };
    let mut rng = Rng(9);
    let n_past = 1500;
    let horizon = 25;
    let u = multilevel(n_past + horizon, &mut rng);
    // y(k) = Σ a_i y(k−i) + Σ b_j f(u(k−nd−j)), the whole record including the future.
    let mut y = vec![0.0; u.len()];
    for k in 0..u.len() {
        let mut s = 0.0;
        for i in 1..=na {
            if k >= i {
                s += a[i - 1] * y[k - i];
            }
        }
        for j in 1..=nb {
            if k >= nd + j {
                s += b[j - 1] * f(u[k - nd - j]);
            }
        }
        y[k] = s;
    }
    let settings = IdentifierSettings {
        rls: RlsSettings {
            lambda: 1.0,
            p0: 1e8,
            covariance_bound: CovarianceBound::Diagonal { p_max: 1e8 },
            variable_forgetting: None,
        },
        ..IdentifierSettings::default()
    };
    let mut id = FhIdentifier::new(p.clone(), Structure { na, nb, nd }, settings).unwrap();
    let k_now = n_past - 1;
    for k in 1..=k_now {
        id.update(u[k - 1], y[k]).unwrap();
    }
    // Predict ŷ(k+1) … ŷ(k+H) given u(k) … u(k+H−1).
    let mut pred = vec![0.0; horizon];
    id.predict_into(&u[k_now..k_now + horizon], &mut pred)
        .unwrap();
    for h in 0..horizon {
        let truth = y[k_now + 1 + h];
        assert!(
            (pred[h] - truth).abs() < 1e-6,
            "h = {h}: {} vs {truth}",
            pred[h]
        );
    }
    assert!((id.predict_next(u[k_now]).unwrap() - pred[0]).abs() < 1e-15);

    // Independent simulation of the identified model from the recorded past.
    let (ia, ib) = (id.a().to_vec(), id.b().to_vec());
    let fd = |x: f64| id.f(x);
    let mut sim = y[..=k_now].to_vec();
    for k in k_now + 1..=k_now + horizon {
        let mut s = 0.0;
        for i in 1..=na {
            s += ia[i - 1] * sim[k - i];
        }
        for j in 1..=nb {
            s += ib[j - 1] * fd(u[k - nd - j]);
        }
        sim.push(s);
    }
    for h in 0..horizon {
        assert!((pred[h] - sim[k_now + 1 + h]).abs() < 1e-12);
    }
}
