//! The dead-time bank projects only the candidates its choice reads; the
//! model it hands out must still be the one an identifier that projects on
//! every sample computes.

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
    let (mut worst, mut compared, mut switched_to_3) = (0.0f64, 0, false);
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
        }
    }
    println!("max |bank − eager| over {compared} samples: {worst:e}");
    // The switch happens after the warm-up, so the chosen candidate had gone
    // unprojected for hundreds of samples when it was chosen.
    assert!(switched_to_3, "the bank never chose nd = 3");
    assert!(compared > 1000, "nd = 3 chosen for {compared} samples only");
    assert!(worst <= 1e-7, "lazily fitted model off by {worst:e}");
}
