//! The adaptation supervisor: when to learn, and when a newly identified
//! model may replace the one the controller uses.
//!
//! Rules (each also stated in the crate docs):
//! 1. **Excitation.** Learning runs only while the output moved by more than
//!    `excitation_threshold` noise standard deviations over the last
//!    `accept_window` samples, or while the model in use mispredicts a still
//!    output persistently (the mean of its one-step errors over the window
//!    beyond `excitation_threshold` standard errors of that mean): a model
//!    whose static map disagrees with where the plant rests would otherwise
//!    hold the loop there for ever, since nothing moves. The noise level is estimated online from the
//!    second difference of `y` (for white noise `E[(Δ²y)²] = 6σ²`; a smooth
//!    plant adds little to it), so a settled loop, which carries no
//!    information about the plant, does not wind the estimator up.
//! 2. **Plausibility.** A candidate model must be finite, strictly stable
//!    (Jury test on `A(z)`), have a non-degenerate static map (its
//!    consequents span more than a millionth of their scale) that is
//!    monotone up to a tenth of its range (its least-squares monotone
//!    projection is that close), input taps that do not nearly cancel
//!    (`Σ|bⱼ| ≤ 6 |Σbⱼ|`), and a step
//!    response that ends the GPC window with the sign of its static gain.
//! 3. **No worse.** Over the last `accept_window` samples the candidate,
//!    simulated from the measured inputs alone (output error), must fit the
//!    measured outputs (in squares) no worse than the current model, both
//!    started from the measured outputs before the window and started at
//!    rest on its own static map; four times better when its static gain
//!    has the other sign. One-step prediction is no test for a
//!    predictive controller: on noisy data it favours `Σa → 1` models with a
//!    vanishing input gain. The replaced model is kept as the fallback.
//! 4. **Change.** When the current model's mean square prediction error over
//!    the last `accept_window` samples stays above 10 times its own normal
//!    level (a slow average, floored at the noise variance) for more than a
//!    whole window, the plant has changed: the estimator's covariance is
//!    reset to its bound `covariance_max` (the estimate is kept), once per
//!    episode ([`ChangeDetector`]). The old information would otherwise pin
//!    the well-determined parameters (the pole) to the old plant and push
//!    the misfit into the static map.
//! 5. **Direction.** While the sign of the plant is still the prior's guess,
//!    a command stuck at a limit with the output still is probed
//!    (`crate::probe`). The first model accepted on a whole window of
//!    moving data that shows its sign (the same model with its map mirrored
//!    about its value at the window's mean input simulates four times
//!    worse) fixes the sign; from then on rule 2 rejects every candidate of
//!    the other sign.

use crate::history::History;

/// Sum and sum of squares of errors over a sliding window, O(1) per sample.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct WindowedSse {
    e: History,
    sum: f64,
    sum_sq: f64,
    count: usize,
}

impl WindowedSse {
    pub(crate) fn new(window: usize) -> Self {
        WindowedSse {
            e: History::new(window, 0.0),
            sum: 0.0,
            sum_sq: 0.0,
            count: 0,
        }
    }

    pub(crate) fn push(&mut self, e: f64) {
        let oldest = if self.count >= self.e.capacity() {
            self.e.get(self.e.capacity() - 1)
        } else {
            0.0
        };
        self.e.push(e);
        self.sum += e - oldest;
        // The subtraction cancels exactly only in exact arithmetic; clamp.
        self.sum_sq = (self.sum_sq + e * e - oldest * oldest).max(0.0);
        self.count = (self.count + 1).min(self.e.capacity());
    }

    pub(crate) fn sum_sq(&self) -> f64 {
        self.sum_sq
    }

    /// The mean error (0 while empty).
    pub(crate) fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum / self.count as f64
        }
    }

    pub(crate) fn is_full(&self) -> bool {
        self.count >= self.e.capacity()
    }

    pub(crate) fn clear(&mut self) {
        self.e.restore(std::iter::repeat(0.0));
        self.sum = 0.0;
        self.sum_sq = 0.0;
        self.count = 0;
    }

    pub(crate) fn copy_from(&mut self, other: &WindowedSse) {
        self.e.copy_from(&other.e);
        self.sum = other.sum;
        self.sum_sq = other.sum_sq;
        self.count = other.count;
    }

    pub(crate) fn save(&self, w: &mut Vec<f64>) {
        w.extend(self.e.iter());
        w.push(self.sum);
        w.push(self.sum_sq);
        w.push(self.count as f64);
    }

    pub(crate) fn load(
        &mut self,
        r: &mut crate::persist::Words<'_>,
    ) -> Result<(), crate::LoadError> {
        let n = self.e.capacity();
        let values = (0..n).map(|_| r.finite()).collect::<Result<Vec<_>, _>>()?;
        self.e.restore(values.into_iter());
        self.sum = r.finite()?;
        self.sum_sq = r.finite()?.max(0.0);
        self.count = r.size(n)?;
        Ok(())
    }
}

/// Online estimate of the measurement noise variance from `Δ²y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NoiseEstimate {
    /// Exponentially weighted mean of `(Δ²y)² / 6`.
    var: f64,
    y1: f64,
    y2: f64,
    seen: u32,
}

impl NoiseEstimate {
    /// Forgetting of the estimate: about 200 samples of memory.
    const ALPHA: f64 = 1.0 / 200.0;

    pub(crate) fn new() -> Self {
        NoiseEstimate {
            var: 0.0,
            y1: 0.0,
            y2: 0.0,
            seen: 0,
        }
    }

    pub(crate) fn push(&mut self, y: f64) {
        if self.seen >= 2 {
            let d2 = y - 2.0 * self.y1 + self.y2;
            let x = d2 * d2 / 6.0;
            // Robust to outliers: one sample moves the estimate at most 4x.
            let x = if self.var > 0.0 {
                x.min(16.0 * self.var.max(1e-300) + 1e-300)
            } else {
                x
            };
            // The plain mean until the exponential memory is reached: an
            // average started at 0 would call noise excitation for the first
            // hundreds of samples.
            let n = f64::from(self.seen - 1);
            self.var += Self::ALPHA.max(1.0 / n) * (x - self.var);
        }
        self.y2 = self.y1;
        self.y1 = y;
        self.seen = self.seen.saturating_add(1);
    }

    pub(crate) fn std(&self) -> f64 {
        self.var.max(0.0).sqrt()
    }

    pub(crate) fn words(&self) -> [f64; 4] {
        [self.var, self.y1, self.y2, f64::from(self.seen)]
    }

    pub(crate) fn from_words(w: [f64; 4]) -> Self {
        NoiseEstimate {
            var: w[0].max(0.0),
            y1: w[1],
            y2: w[2],
            seen: w[3].clamp(0.0, u32::MAX as f64) as u32,
        }
    }
}

/// Detection of a change of the plant from the active model's one-step
/// prediction errors (rule 4 of the supervisor).
///
/// The mean square error over the supervisor's window is compared with the
/// model's own normal level: a slow, outlier-clipped average of the squared
/// errors, floored at the noise variance. When the window's mean square stays
/// above [`ChangeDetector::RATIO`] times that level for more than a whole
/// window (so one outlier, which leaves the window after `window` samples,
/// can never raise the alarm alone), the data no longer fit the plant the
/// estimator's information describes: the controller resets the covariance.
/// The detector then stays disarmed until the error has come back below the
/// threshold, so a persistent mismatch resets once, not at every sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChangeDetector {
    /// Slow average of the clipped squared errors (the model's normal level).
    base: f64,
    /// Consecutive samples in alarm.
    count: u32,
    armed: bool,
}

impl ChangeDetector {
    /// Mean square error ratio that counts as a change: an RMS error more
    /// than three times (√10) the normal level for over a whole window; the
    /// mean square of 50 samples of noise scatters by ±20 % and exceeds
    /// twice its mean with a probability below 1e-4, so noise alone never
    /// holds it there.
    pub(crate) const RATIO: f64 = 10.0;
    /// Memory of the normal level, in windows.
    const MEMORY: f64 = 20.0;

    pub(crate) fn new() -> Self {
        ChangeDetector {
            base: 0.0,
            count: 0,
            armed: true,
        }
    }

    /// One sample: `e` the active model's prediction error, `sse` the sum of
    /// its squares over the last `window` samples (`full` once the window
    /// is), `noise_var` the floor. True when the covariance is to be reset.
    pub(crate) fn push(
        &mut self,
        e: f64,
        sse: f64,
        full: bool,
        window: usize,
        noise_var: f64,
    ) -> bool {
        let level = self.base.max(noise_var);
        let alpha = 1.0 / (Self::MEMORY * window as f64);
        self.base += alpha * ((e * e).min(Self::RATIO * level) - self.base);
        let alarm = full && sse / window as f64 > Self::RATIO * level;
        if !alarm {
            self.count = 0;
            self.armed = true;
            return false;
        }
        self.count = self.count.saturating_add(1);
        if self.armed && self.count as usize > window {
            self.armed = false;
            return true;
        }
        false
    }

    pub(crate) fn words(&self) -> [f64; 3] {
        [
            self.base,
            f64::from(self.count),
            if self.armed { 1.0 } else { 0.0 },
        ]
    }

    pub(crate) fn from_words(w: [f64; 3]) -> Self {
        ChangeDetector {
            base: w[0].max(0.0),
            count: w[1].clamp(0.0, u32::MAX as f64) as u32,
            armed: w[2] != 0.0,
        }
    }
}

/// Range (max − min) of the values in a history.
pub(crate) fn range(h: &History) -> f64 {
    let (lo, hi) = h
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    hi - lo
}

/// Largest `Σ|bⱼ| / |Σbⱼ|` of a plausible model (rule 2): input taps that
/// nearly cancel, large against the static gain they sum to, describe an
/// undershoot over 2.5 times the final response (`[−x, 1 + x]` has the
/// ratio `1 + 2x`). Process plants like that are rare; least squares on
/// noisy closed-loop data drifts into them (a flat static map at the
/// output's current level and taps like `[0.08, −0.32, 0.25]` on a slow
/// second-order plant, `[−0.16, 0.08, 0.13]` on an inverse-response one:
/// the lifted regressor's sets sum to one, so a constant map acts as an
/// intercept), which fit a window at rest well and leave the GPC with
/// almost no gain. The inverse-response plants of the robustness run have
/// a ratio of 4.
const MAX_TAP_CANCELLATION: f64 = 6.0;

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

#[cfg(test)]
mod tests {
    use super::*;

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
        // The boundary: [−x, 1 + x] has ratio 1 + 2x, 6 at x = 2.5.
        assert!(!taps_nearly_cancel(&[-2.4, 3.4]));
        assert!(taps_nearly_cancel(&[-2.6, 3.6]));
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

    #[test]
    fn change_detector_fires_once_on_a_persistent_error_not_on_an_outlier() {
        let window = 50;
        let mut det = ChangeDetector::new();
        let mut sse = WindowedSse::new(window);
        let mut push = |det: &mut ChangeDetector, e: f64| {
            sse.push(e);
            det.push(e, sse.sum_sq(), sse.is_full(), window, 1e-6)
        };
        // Noise-level errors, then one large outlier: no reset.
        for k in 0..2000 {
            let e = if k == 1000 {
                0.5
            } else if k % 2 == 0 {
                1e-3
            } else {
                -1e-3
            };
            assert!(!push(&mut det, e), "outlier fired at {k}");
        }
        // A persistent error ten times the normal RMS: exactly one reset,
        // a little more than a window after it began.
        let fired: Vec<usize> = (0..500).filter(|_| push(&mut det, 1e-2)).collect();
        assert_eq!(fired.len(), 1, "{fired:?}");
        assert!(fired[0] > window && fired[0] < 2 * window, "{fired:?}");
    }

    #[test]
    fn windowed_sum_of_squares_and_mean() {
        let mut w = WindowedSse::new(3);
        for e in [1.0, 2.0, 3.0] {
            w.push(e);
        }
        assert!(w.is_full());
        assert!((w.sum_sq() - 14.0).abs() < 1e-12);
        assert!((w.mean() - 2.0).abs() < 1e-12);
        w.push(-4.0);
        assert!((w.sum_sq() - 29.0).abs() < 1e-12);
        assert!((w.mean() - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn noise_estimate_recovers_white_noise() {
        let mut n = NoiseEstimate::new();
        // A deterministic pseudo-random ±σ sequence (variance σ²).
        let sigma = 0.01;
        let mut s: u64 = 12345;
        for k in 0..20_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let e = if (s >> 33) & 1 == 1 { sigma } else { -sigma };
            n.push(0.5 + 1e-4 * k as f64 + e);
        }
        assert!((n.std() / sigma - 1.0).abs() < 0.15, "std {}", n.std());
    }
}
