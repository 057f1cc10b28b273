//! The dead-time bank's choice: data that no longer tell the candidates
//! apart (a constant input, every error at the noise floor) leave the
//! dead time found while the input moved; they do not move it to the
//! largest candidate.

use hammerstein_rls::{DeadTimeBank, DeadTimeSettings, IdentifierSettings};
use ts_fuzzy::Partition;

/// Uniform pseudo-noise in [−1, 1] (a 64-bit LCG, its top 53 bits).
fn noise(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// `y(k) = x(k) + noise`, `x(k+1) = 0.7 x(k) + 0.3 u(k−4)²` (dead time 4, nb 1): a multilevel input for
/// `moving` samples, then the input held at 0.5 for `held` samples.
fn run(moving: usize, held: usize) -> (usize, usize, DeadTimeBank) {
    let p = Partition::uniform(0.0, 1.0, 3).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 8,
        ..DeadTimeSettings::default()
    };
    let mut bank = DeadTimeBank::new(p, 1, 1, IdentifierSettings::default(), dt).unwrap();
    let mut u_hist = [0.0f64; 4];
    let (mut x, mut rng) = (0.0, 7u64);
    let mut found = usize::MAX;
    for k in 0..moving + held {
        let y = x + 0.01 * noise(&mut rng);
        bank.update(u_hist[0], y).unwrap();
        if k + 1 == moving {
            found = bank.nd();
        }
        let u = if k < moving {
            ((k * 7919) % 13) as f64 / 12.0
        } else {
            0.5
        };
        x = 0.7 * x + 0.3 * u_hist[3] * u_hist[3];
        u_hist = [u, u_hist[0], u_hist[1], u_hist[2]];
    }
    (found, bank.nd(), bank)
}

#[test]
fn an_unexciting_stretch_keeps_the_dead_time_found() {
    let (found, last, bank) = run(1500, 3000);
    assert_eq!(found, 4, "found while the input moved");
    // The stretch did reach the noise floor: every candidate is
    // acceptable, the largest (nd_max) included.
    let c = bank.costs();
    let j_min = c.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    assert!(c.iter().all(|&v| v <= j_min / 0.7), "{c:?}");
    assert_eq!(last, found, "costs {c:?}");
}
