//! Rule 2 of the supervisor: whether a candidate model is a plausible
//! process model at all (stable, a monotone static map, input taps that do
//! not cancel), before any comparison with data.

use ts_fuzzy::{monotone_projection_into, Direction, MonotoneWorkspace};

/// Largest `Σ|bⱼ| / |Σbⱼ|` of a plausible model (rule 2), from the largest
/// undershoot of real inverse-response processes
/// ([`crate::MAX_UNDERSHOOT_RATIO`] = 20 times the final response: the
/// numerator `[−ρ, 1 + ρ]` has the ratio `1 + 2ρ`), so 41. Beyond it the
/// taps nearly cancel against the static gain they sum to: least squares
/// on noisy closed-loop data drifts into such fits (a flat static map at
/// the output's current level and taps like `[0.08, −0.32, 0.25]`, ratio
/// 65, on a slow second-order plant: the lifted regressor's sets sum to
/// one, so a constant map acts as an intercept), which fit a window at
/// rest and leave the GPC with almost no gain. Fits inside the bound are
/// judged by their simulation of the data (rule 3), not here.
const MAX_TAP_CANCELLATION: f64 = 1.0 + 2.0 * crate::MAX_UNDERSHOOT_RATIO;

/// Whether the input taps nearly cancel: `Σ|bⱼ| > MAX_TAP_CANCELLATION ·
/// |Σbⱼ|` (rule 2).
pub(crate) fn taps_nearly_cancel(b: &[f64]) -> bool {
    b.iter().map(|x| x.abs()).sum::<f64>() > MAX_TAP_CANCELLATION * b.iter().sum::<f64>().abs()
}

/// Whether `A(z) = z^na − a₁ z^(na−1) − … − a_na` has every root strictly
/// inside the unit circle, by the Schur–Cohn (Jury) recursion: reduce the
/// polynomial degree by one while every reflection coefficient is below 1 in
/// magnitude. `a.len() <= 8`.
pub(crate) fn is_schur_stable(a: &[f64]) -> bool {
    let n = a.len();
    // Coefficients of A(q⁻¹) = 1 − Σ aᵢ q⁻ⁱ, highest power first in z.
    let mut p = [0.0f64; 9];
    p[0] = 1.0;
    for (i, &ai) in a.iter().enumerate() {
        p[i + 1] = -ai;
    }
    let mut deg = n;
    while deg > 0 {
        let k = p[deg] / p[0];
        if !k.is_finite() || k.abs() >= 1.0 {
            return false;
        }
        let mut q = [0.0f64; 9];
        for i in 0..deg {
            q[i] = (p[i] - k * p[deg - i]) / (1.0 - k * k);
        }
        p = q;
        deg -= 1;
    }
    true
}

/// Largest departure from monotone, as a fraction of the map's range, that a
/// new static map may have: beyond it the inverse (of the monotone
/// projection) and the v-domain limits `f(u_min)`, `f(u_max)` no longer
/// describe the map, and a loop can settle on a wrong branch.
const MONOTONE_TOLERANCE: f64 = 0.1;

/// Whether `d` is within [`MONOTONE_TOLERANCE`] of `range` of its least-squares
/// monotone projection in one direction or the other (ts-fuzzy's weighted
/// pool-adjacent-violators). No allocation.
pub(crate) fn nearly_monotone(
    d: &[f64],
    range: f64,
    out: &mut [f64],
    work: &mut MonotoneWorkspace,
) -> bool {
    // A monotone map is its own projection (at distance 0): no projection
    // needed to pass.
    if d.windows(2).all(|p| p[0] <= p[1]) || d.windows(2).all(|p| p[0] >= p[1]) {
        return true;
    }
    [Direction::Increasing, Direction::Decreasing]
        .into_iter()
        .any(|dir| {
            monotone_projection_into(d, None, dir, out, work).is_ok()
                && d.iter()
                    .zip(out.iter())
                    .all(|(x, p)| (x - p).abs() <= MONOTONE_TOLERANCE * range)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A monotone map passes as it is, in either direction and with ties;
    /// the projection decides the rest.
    #[test]
    fn monotone_maps_pass_and_the_projection_judges_the_rest() {
        let mut out = [0.0; 5];
        let mut work = MonotoneWorkspace::new(5).unwrap();
        let mut near = |d: &[f64]| {
            let range = d.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x))
                - d.iter().fold(f64::INFINITY, |m, &x| m.min(x));
            nearly_monotone(d, range, &mut out, &mut work)
        };
        assert!(near(&[0.0, 0.1, 0.1, 0.5, 1.0]));
        assert!(near(&[1.0, 0.5, 0.5, 0.1, 0.0]));
        // 0.05 of the range against the projection: within the tenth.
        assert!(near(&[0.0, 0.3, 0.25, 0.6, 1.0]));
        // 0.3 of it: not.
        assert!(!near(&[0.0, 0.6, 0.0, 0.6, 1.0]));
    }

    #[test]
    fn nearly_cancelling_taps_are_told_from_an_inverse_response() {
        // The degenerate fit seen on a noisy second-order plant: ratio 65.
        assert!(taps_nearly_cancel(&[0.08, -0.32, 0.25]));
        // Inverse response with an undershoot of 1.5 times the final value
        // (ratio 4), a lag, a pure gain, a negative gain: plausible.
        assert!(!taps_nearly_cancel(&[-0.015, 0.025]));
        assert!(!taps_nearly_cancel(&[0.04, 0.02]));
        assert!(!taps_nearly_cancel(&[0.0083, 0.0]));
        assert!(!taps_nearly_cancel(&[-0.01, -0.005]));
        // The limit: [−ρ, 1 + ρ] has ratio 1 + 2ρ, 41 at the largest
        // undershoot ρ = 20; the second-order inverse-response
        // plant (ratio 16) and the limit itself, at the scale of a slow
        // plant's taps, and either sign of the gain, are plausible.
        assert!(!taps_nearly_cancel(&[-20.0, 21.0]));
        assert!(!taps_nearly_cancel(&[20.0, -21.0]));
        assert!(!taps_nearly_cancel(&[-7.5 * 0.004, 8.5 * 0.004]));
        let g = 0.0123;
        assert!(!taps_nearly_cancel(&[-19.99 * g, 20.99 * g]));
        assert!(taps_nearly_cancel(&[-20.01 * g, 21.01 * g]));
        assert!(taps_nearly_cancel(&[-20.5, 21.5]));
        // Three taps: the ratio is of the sums.
        assert!(!taps_nearly_cancel(&[-10.0, -10.0, 21.0]));
        assert!(taps_nearly_cancel(&[-10.5, -10.5, 22.0]));
        // No gain at all is cancellation, whatever the scale.
        assert!(taps_nearly_cancel(&[1e-3, -1e-3]));
    }

    /// Roots of z² − a₁ z − a₂ by the quadratic formula, for comparison.
    fn quadratic_stable(a1: f64, a2: f64) -> bool {
        let disc = a1 * a1 + 4.0 * a2;
        if disc >= 0.0 {
            let r1 = (a1 + disc.sqrt()) / 2.0;
            let r2 = (a1 - disc.sqrt()) / 2.0;
            r1.abs() < 1.0 && r2.abs() < 1.0
        } else {
            // |r|² = product of the roots = −a₂.
            -a2 < 1.0
        }
    }

    #[test]
    fn jury_test_matches_the_roots() {
        assert!(is_schur_stable(&[0.99]));
        assert!(!is_schur_stable(&[1.0]));
        assert!(!is_schur_stable(&[-1.2]));
        let mut mismatches = 0;
        for i in 0..81 {
            for j in 0..81 {
                let a1 = -2.05 + 0.0517 * i as f64;
                let a2 = -1.05 + 0.0263 * j as f64;
                if is_schur_stable(&[a1, a2]) != quadratic_stable(a1, a2) {
                    mismatches += 1;
                }
            }
        }
        assert_eq!(mismatches, 0);
        // (z − 0.5)³ is stable, (z − 0.5)²(z − 1.1) is not.
        assert!(is_schur_stable(&[1.5, -0.75, 0.125]));
        assert!(!is_schur_stable(&[2.1, -1.35, 0.275]));
    }
}
