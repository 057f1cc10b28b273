//! The running statistics the supervisor's rules read: windowed error
//! sums, the noise level, the change detector (rule 4).

use crate::ring::Ring;

/// Sum and sum of squares of errors over a sliding window, O(1) per sample.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct WindowedSse {
    e: Ring,
    sum: f64,
    sum_sq: f64,
    count: usize,
}

impl WindowedSse {
    pub(crate) fn new(window: usize) -> Result<Self, dense_kernels::AllocError> {
        Ok(WindowedSse {
            e: Ring::new(window, 0.0)?,
            sum: 0.0,
            sum_sq: 0.0,
            count: 0,
        })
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

    /// The newest error (0 while empty).
    pub(crate) fn newest(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.e.get(0)
        }
    }

    /// The median of `|e|` over a full window (the upper one of an even
    /// count), selected in `scratch` (the window's length); `None` until the
    /// window is full or with a scratch of another length.
    pub(crate) fn abs_median(&self, scratch: &mut [f64]) -> Option<f64> {
        if !self.is_full() || scratch.len() != self.e.capacity() {
            return None;
        }
        for (s, e) in scratch.iter_mut().zip(self.e.iter()) {
            *s = e.abs();
        }
        let mid = scratch.len() / 2;
        Some(*scratch.select_nth_unstable_by(mid, f64::total_cmp).1)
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

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        w.extend(self.e.iter());
        w.extend([self.sum]);
        w.extend([self.sum_sq]);
        w.extend([self.count as f64]);
    }

    pub(crate) fn load(
        &mut self,
        r: &mut crate::persist::Words<'_>,
    ) -> Result<(), crate::LoadError> {
        let n = self.e.capacity();
        self.e.load(r)?;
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

/// `(min, max)` of `d`, NaNs ignored (as `f64::min` does). By
/// comparisons, which compile to single instructions: they differ from
/// `f64::min` only in which of `0.0` and `−0.0` they return, which no
/// caller can tell (each reads the bounds through `hi − lo` or `|·|`,
/// compared with a positive limit or `hi − lo` of another map).
pub(crate) fn bounds(d: &[f64]) -> (f64, f64) {
    d.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (if x < l { x } else { l }, if x > h { x } else { h })
        })
}

/// Range (max − min) of the values in a ring (the extremes do not depend
/// on the order they are met in).
pub(crate) fn range(h: &Ring) -> f64 {
    let (lo, hi) = bounds(h.unordered());
    hi - lo
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bounds as `f64::min` and `f64::max` give, NaNs ignored.
    #[test]
    fn bounds_are_those_of_min_and_max() {
        let maps: [&[f64]; 5] = [
            &[0.3, -1.2, 2.5, 2.5, 0.0],
            &[f64::NAN, 1.0, -2.0],
            &[1.0, f64::NAN, f64::NEG_INFINITY],
            &[f64::NAN],
            &[],
        ];
        for d in maps {
            let want = d
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                    (l.min(x), h.max(x))
                });
            let got = bounds(d);
            assert_eq!(
                (got.0.to_bits(), got.1.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "{d:?}"
            );
        }
    }

    #[test]
    fn change_detector_fires_once_on_a_persistent_error_not_on_an_outlier() {
        let window = 50;
        let mut det = ChangeDetector::new();
        let mut sse = WindowedSse::new(window).unwrap();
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
        let mut w = WindowedSse::new(3).unwrap();
        for e in [1.0, 2.0, 3.0] {
            w.push(e);
        }
        assert!(w.is_full());
        assert!((w.sum_sq() - 14.0).abs() < 1e-12);
        assert!((w.mean() - 2.0).abs() < 1e-12);
        w.push(-4.0);
        assert!((w.sum_sq() - 29.0).abs() < 1e-12);
        assert!((w.mean() - 1.0 / 3.0).abs() < 1e-12);
        // |e| = 2, 3, 4: the median 3, whatever a spike does to one of them
        let mut scratch = [0.0; 3];
        assert_eq!(w.abs_median(&mut scratch), Some(3.0));
        w.push(1e9);
        assert_eq!(w.abs_median(&mut scratch), Some(4.0));
        assert_eq!(WindowedSse::new(3).unwrap().abs_median(&mut scratch), None);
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
