//! The dead-time bank projects only the candidates its choice reads, and
//! keeps their information matrices only while it reads them; the model it
//! hands out must still be the one an identifier that projects and
//! propagates on every sample computes.

use hammerstein_rls::{
    DeadTimeBank, DeadTimeSettings, FhIdentifier, IdentifierSettings, Structure,
};
use ts_fuzzy::Partition;

/// `y(k+1) = 0.9 y(k) + 0.1 f(u(k−nd))`, `f(u) = u²`, nd = 3, on a
/// multilevel input.
fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let nd = 3;
    let u: Vec<f64> = (0..n)
        .map(|k| ((k / 9 * 7919) % 11) as f64 / 10.0)
        .collect();
    let mut y = vec![0.0; n];
    for k in 0..n - 1 {
        let ud = if k >= nd { u[k - nd] } else { 0.0 };
        y[k + 1] = 0.9 * y[k] + 0.1 * ud * ud;
    }
    (u, y)
}

fn max_diff(x: &[f64], y: &[f64]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn chosen_model_equals_an_eagerly_projected_identifier() {
    let (u, y) = data(2000);
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 6,
        ..DeadTimeSettings::default()
    };
    let settings = IdentifierSettings::default();
    let mut bank = DeadTimeBank::new(p.clone(), 1, 2, settings, dt).unwrap();
    let structure = Structure {
        na: 1,
        nb: 2,
        nd: 3,
    };
    let mut eager = FhIdentifier::new(p, structure, settings).unwrap();
    let (mut worst, mut worst_w, mut compared, mut switched_to_3) = (0.0f64, 0.0f64, 0, false);
    for k in 1..u.len() {
        let r = bank.update(u[k - 1], y[k]).unwrap();
        eager.update(u[k - 1], y[k]).unwrap();
        switched_to_3 |= r.switched && r.nd == 3;
        if bank.nd() == 3 {
            let c = bank.chosen();
            let diff = max_diff(c.a(), eager.a())
                .max(max_diff(c.b(), eager.b()))
                .max(max_diff(c.d(), eager.d()));
            worst = worst.max(diff);
            compared += 1;
            // The RLS step is the same for every candidate, read or not.
            assert_eq!(c.rls().ud(), eager.rls().ud(), "sample {k}");
            assert_eq!(c.theta_gfh(), eager.theta_gfh(), "sample {k}");
            // The metric of the projection: rebuilt from U, D when the
            // candidate was chosen, propagated since; the eager one
            // propagated from the start.
            let (w, w_eager) = (c.rls().information(), eager.rls().information());
            let scale = w_eager.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            worst_w = worst_w.max(max_diff(w, w_eager) / scale);
        }
    }
    println!("max |bank − eager| over {compared} samples: {worst:e}, W {worst_w:e} of max |W|");
    // The switch happens after the warm-up, so the chosen candidate had gone
    // unprojected for hundreds of samples when it was chosen.
    assert!(switched_to_3, "the bank never chose nd = 3");
    assert!(compared > 1000, "nd = 3 chosen for {compared} samples only");
    assert!(worst <= 1e-7, "lazily fitted model off by {worst:e}");
    assert!(
        worst_w <= 1e-9,
        "rebuilt information matrix off by {worst_w:e}"
    );
}

/// The a-priori error in the bank's report is that of the chosen
/// candidate's projected model of the previous update, `y(k) − φᵀ(k) θ^c`
/// (the bank computes it only for the candidates it fits), checked against
/// the regressor built here from the data and the memberships. The late
/// computation for a candidate fitted after its update is checked in
/// `identifier.rs` (`late_fit_reports_as_a_fit_in_the_update`).
#[test]
fn reported_prior_error_is_that_of_the_chosen_model() {
    let (u, y) = data(2000);
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 6,
        ..DeadTimeSettings::default()
    };
    let (na, nb, ns) = (1, 2, p.len());
    let mut bank = DeadTimeBank::new(p.clone(), na, nb, IdentifierSettings::default(), dt).unwrap();
    let mut checked = 0;
    for k in 1..u.len() {
        let before: Vec<(bool, Vec<f64>)> = bank
            .identifiers()
            .iter()
            .map(|id| (id.is_identified(), id.theta_constrained().to_vec()))
            .collect();
        let r = bank.update(u[k - 1], y[k]).unwrap();
        let nd = r.nd;
        let (identified, theta) = &before[nd - dt.nd_min];
        if !r.chosen.regressed {
            assert_eq!(r.chosen.prior_error, None);
            continue;
        }
        if !identified {
            assert_eq!(r.chosen.prior_error, None, "sample {k}");
            continue;
        }
        // φ(k) = [y(k−1); μ(u(k−nd−1)); μ(u(k−nd−2))], u(k−1) = u[k−1].
        let mut predicted = theta[0] * y[k - 1];
        for j in 1..=nb {
            let m = p.membership(u[k - nd - j]);
            let base = na + (j - 1) * ns + m.index;
            predicted += m.weights[0] * theta[base] + m.weights[1] * theta[base + 1];
        }
        let want = y[k] - predicted;
        let got = r
            .chosen
            .prior_error
            .expect("a regressed, identified candidate");
        assert!(
            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "sample {k}: reported {got}, recomputed {want}"
        );
        checked += 1;
    }
    assert!(checked > 1500, "{checked} samples checked");
}
