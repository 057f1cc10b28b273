//! The outlier test on the innovation, before a sample is learned: a
//! measurement whose one-step prediction error is far beyond what the model
//! in use has recently been missing by is held, and the model's prediction
//! stands in for it, until the next sample shows whether it was real.
//!
//! The scale is robust: `σ̂ = max(1.4826 · median|e|, σ_floor)` over the
//! errors `e` of the model in use in the supervisor's acceptance window
//! (the median of `|e|` is `0.6745 σ` for normal errors, and one spike,
//! one value of fifty, cannot move it), floored at what measurement noise
//! of level `σₙ` alone gives through the model's output taps,
//! `σₙ √(1 + Σ aᵢ²)` (the innovation of `y = B/A u + n`; for noise that
//! enters the equation instead it is an underestimate, as a floor must be).
//! A sample is beyond when its error departs both from the model and from
//! the error the model made at the last sample: `|e(k)| > k σ̂` and
//! `|e(k) − e(k−1)| > √2 k σ̂` with `k` = [`OUTLIER_DEVIATIONS`] (for white
//! innovations the difference has deviation `√2 σ̂`, so each condition
//! alone has the same false-alarm rate). A spike moves both by its size; a
//! misfit that grows over samples (a plant that changed, an operating
//! region the model does not know yet) moves the first but not the second,
//! and is learned as it comes.
//!
//! **Replaced, then judged by the next sample.** A held measurement's place
//! in the history (the ARX regressor `y(k−1), …` of the next samples, of
//! the identifier, of the predictions and of the GPC) is taken by the
//! model's prediction. At the next sample both histories predict `y(k+1)`:
//! with the held value and with its stand-in. The held value goes back when
//! the history with it predicts at least as well (for equal-variance normal
//! errors, the likelihood ratio of "real" against "a one-sample outlier"):
//! a spike of size `s` makes the prediction with it miss by `a₁ s` while
//! its stand-in's is at the noise, so it stays replaced; a load step or the
//! start of a misfit of the model (a changed plant, a region it does not
//! know) leaves the prediction with it near the noise and the stand-in's a
//! whole step away, so it goes back, and the identifier, whose regressor
//! already took the stand-in, is kept from learning until that has left its
//! regressor (`na` samples). A departure that lasts (beyond the threshold
//! again right after a held value went back) is used as it comes while it
//! lasts: the window of errors then learns the new scale.
//!
//! Withholding alone would not do: a spike left in the regressor makes the
//! next prediction miss by `a₁` times the spike, so it would look
//! persistent, and a load step left in it makes the next error only
//! `(1 − a₁)` times the step, so it would look like a spike.

use super::statistics::WindowedSse;
use crate::persist::{LoadError, Words};

/// `k` of the test: the two-sided normal tail `P(|e| > k σ) = 10⁻⁶` for a
/// known scale (`erfc(k / √2) = 10⁻⁶`). The window's median scatters, so
/// on white noise the realised rate is higher; the noise floor bounds it
/// (measured in the tests below).
pub(crate) const OUTLIER_DEVIATIONS: f64 = 4.891_638_475_698_59;

/// `1 / Φ⁻¹(3/4)`: the standard deviation of normal errors per unit of the
/// median of their absolute values.
const MAD_TO_STD: f64 = 1.482_602_218_505_602;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Episode {
    Clear,
    /// The last sample was held; its measured value.
    Held(f64),
    /// The held value went back into the history at this sample.
    Restored,
    /// A departure lasting since two samples or more: used as it comes.
    Persisting,
}

/// The test's state: the episode (the sample held, if any) and the scratch
/// for the median (allocated once). The episode is saved (format 6): a
/// controller restored between a held sample and the next judges that
/// sample as the saved one would have (without it, a load step would be
/// answered one sample later and the two runs would part).
#[derive(Debug, Clone)]
pub(crate) struct OutlierTest {
    abs_errors: Vec<f64>,
    episode: Episode,
}

impl OutlierTest {
    /// For a window of `window` errors.
    pub(crate) fn new(window: usize) -> Result<Self, dense_kernels::AllocError> {
        Ok(OutlierTest {
            abs_errors: dense_kernels::try_filled(window, 0.0)?,
            episode: Episode::Clear,
        })
    }

    /// The measured value of the last sample, if it was held.
    pub(crate) fn held(&self) -> Option<f64> {
        match self.episode {
            Episode::Held(y) => Some(y),
            _ => None,
        }
    }

    /// The next sample judges the held one, from its errors with the held
    /// value in the history and with its stand-in: true when the held value
    /// predicts at least as well and goes back.
    pub(crate) fn judge(&mut self, e_with: f64, e_without: f64) -> bool {
        let real = e_with.abs() <= e_without.abs();
        self.episode = if real {
            Episode::Restored
        } else {
            Episode::Clear
        };
        real
    }

    /// One good measurement `y` with one-step error `e` (from the history
    /// after any judgement); `recent` the errors of the model in use (the
    /// newest that of the last sample learned from),
    /// `floor` the error scale noise alone gives. True when `y` is held.
    /// Without a full window the model has not shown how well it predicts:
    /// nothing is held.
    pub(crate) fn screen(&mut self, y: f64, e: f64, recent: &WindowedSse, floor: f64) -> bool {
        let jump = (e - recent.newest()).abs();
        // The limit is never below `k · floor` (rounding is monotone): a
        // sample within that on either count is not beyond, whatever the
        // median, which is then not selected (most samples; the selection
        // is most of the test's work).
        let least = OUTLIER_DEVIATIONS * floor;
        let beyond = e.abs() > least
            && jump > std::f64::consts::SQRT_2 * least
            && recent.abs_median(&mut self.abs_errors).is_some_and(|m| {
                let limit = OUTLIER_DEVIATIONS * (MAD_TO_STD * m).max(floor);
                e.abs() > limit && jump > std::f64::consts::SQRT_2 * limit
            });
        self.episode = match (self.episode, beyond) {
            (_, false) => Episode::Clear,
            (Episode::Restored | Episode::Persisting, true) => Episode::Persisting,
            (Episode::Clear | Episode::Held(_), true) => Episode::Held(y),
        };
        self.held().is_some()
    }

    /// A sample not screened (no usable measurement) ends any episode; a
    /// held value keeps its stand-in.
    pub(crate) fn interrupt(&mut self) {
        self.episode = Episode::Clear;
    }

    /// Two words: the episode's code and the held value (0 unless held).
    /// The scratch is not state: every screen overwrites it.
    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        let (code, y) = match self.episode {
            Episode::Clear => (0.0, 0.0),
            Episode::Held(y) => (1.0, y),
            Episode::Restored => (2.0, 0.0),
            Episode::Persisting => (3.0, 0.0),
        };
        w.extend([code, y]);
    }

    /// The words [`OutlierTest::save`] wrote; a held value was a good
    /// measurement, so it is finite.
    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        let code = r.size(3)?;
        let y = r.finite()?;
        self.episode = match code {
            0 => Episode::Clear,
            1 => Episode::Held(y),
            2 => Episode::Restored,
            _ => Episode::Persisting,
        };
        if code != 1 && y != 0.0 {
            return Err(LoadError::Corrupt("saved outlier episode is invalid"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// N(0, 1) by Box–Muller from xorshift uniforms: normal tails out to
    /// 8σ (a sum of uniforms would have too light ones at 5σ).
    struct Normal(u64);
    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            ((self.0 >> 11) as f64 + 1.0) / (1u64 << 53) as f64
        }
        fn next(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    /// Feeds `e` through the test as the supervisor does (a held sample's
    /// error does not join the window); true when held.
    fn feed(t: &mut OutlierTest, w: &mut WindowedSse, e: f64, floor: f64) -> bool {
        let held = t.screen(0.0, e, w, floor);
        if !held {
            w.push(e);
        }
        held
    }

    #[test]
    fn the_constants_are_the_normal_quantiles_they_claim() {
        // erfc(k/√2) = 1e-6 and the median of |N(0,1)| = 1/1.4826, checked
        // by simulation rather than by the same formula
        let mut n = Normal(0x9e37_79b9_7f4a_7c15);
        let draws = 400_000;
        let mut abs: Vec<f64> = (0..draws).map(|_| n.next().abs()).collect();
        abs.sort_by(f64::total_cmp);
        let median = abs[draws / 2];
        assert!((median * MAD_TO_STD - 1.0).abs() < 0.01, "{median}");
        // P(|e| > 3) = 2.70e-3 for a normal variable (about 1080 draws)
        let tail = abs.iter().filter(|&&a| a > 3.0).count() as f64 / draws as f64;
        assert!((tail / 2.70e-3 - 1.0).abs() < 0.12, "{tail}");
        // erfc(x/√2) from its continued fraction at k: 1e-6
        let x = OUTLIER_DEVIATIONS;
        let pdf = (-x * x / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let mut cf = x;
        for j in (1..60).rev() {
            cf = x + j as f64 / cf;
        }
        let two_sided = 2.0 * pdf / cf;
        assert!((two_sided / 1e-6 - 1.0).abs() < 1e-6, "{two_sided}");
    }

    #[test]
    fn false_alarms_on_white_noise_stay_rare() {
        // a window of 50 (the default), errors of unit scale. Without a
        // floor the median's scatter raises the rate of |e| > k σ̂ alone
        // from 1e-6 to 5.2e-5 (a Monte Carlo of the median of 50 |N(0,1)|,
        // 2e5 windows); a floor at 0.9 of the true scale bounds it by
        // erfc(0.9 k / √2) = 1.07e-5. The second condition (on the jump of
        // the error) can only lower both.
        let window = 50;
        let samples = 1_000_000;
        let rate = |floor: f64| {
            let (mut t, mut w) = (
                OutlierTest::new(window).unwrap(),
                WindowedSse::new(window).unwrap(),
            );
            let mut n = Normal(7);
            let held = (0..samples)
                .filter(|_| feed(&mut t, &mut w, n.next(), floor))
                .count();
            held as f64 / samples as f64
        };
        let (bare, floored) = (rate(0.0), rate(0.9));
        eprintln!(
            "outlier test on white noise: rate {bare:.1e} without a floor, {floored:.1e} with"
        );
        assert!(bare < 1e-4, "without a floor {bare}");
        assert!(floored < 2e-5, "with the floor {floored}");
    }

    #[test]
    fn a_misfit_growing_over_samples_is_not_held() {
        // the model's error ramps from the noise to 20 σ over 60 samples (a
        // plant that changed under a set-point move): never a jump
        let window = 50;
        let (mut t, mut w) = (
            OutlierTest::new(window).unwrap(),
            WindowedSse::new(window).unwrap(),
        );
        let mut n = Normal(5);
        let sigma = 0.002;
        for _ in 0..window {
            feed(&mut t, &mut w, sigma * n.next(), sigma);
        }
        // the same error reached in one jump from the noise is held
        let (mut t_jump, w_jump) = (t.clone(), w.clone());
        assert!(t_jump.screen(0.0, 20.0 * sigma, &w_jump, sigma));
        let held = (0..60)
            .filter(|&i| feed(&mut t, &mut w, sigma * (n.next() + i as f64 / 3.0), sigma))
            .count();
        assert_eq!(held, 0);
    }

    #[test]
    fn every_episode_round_trips_and_bad_words_are_refused() {
        // the episode decides the next sample (judge, Held or Persisting):
        // each one saved must load as itself
        for episode in [
            Episode::Clear,
            Episode::Held(0.734),
            Episode::Restored,
            Episode::Persisting,
        ] {
            let t = OutlierTest {
                abs_errors: vec![0.0; 4],
                episode,
            };
            let mut w = Vec::new();
            t.save(&mut w);
            assert_eq!(w.len(), 2);
            let mut back = OutlierTest::new(4).unwrap();
            back.load(&mut Words::new(&w)).unwrap();
            assert_eq!(back.episode, episode);
        }
        for bad in [[4.0, 0.0], [1.0, f64::NAN], [0.5, 0.0], [2.0, 0.1]] {
            let mut back = OutlierTest::new(4).unwrap();
            assert!(back.load(&mut Words::new(&bad)).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn a_spike_stays_replaced_and_a_lasting_departure_is_used() {
        let window = 50;
        let (mut t, mut w) = (
            OutlierTest::new(window).unwrap(),
            WindowedSse::new(window).unwrap(),
        );
        let mut n = Normal(11);
        let sigma = 0.002;
        assert!(!t.screen(0.9, 1.0, &w, sigma), "no window yet");
        for _ in 0..window {
            assert!(!feed(&mut t, &mut w, sigma * n.next(), sigma));
        }
        // a spike: held; the next sample's error with it in the history is
        // a1 times the spike, without it at the noise: it stays replaced
        assert!(t.screen(0.7, 0.5, &w, sigma));
        assert_eq!(t.held(), Some(0.7));
        assert!(!t.judge(-0.48, 0.001));
        assert!(!feed(&mut t, &mut w, 0.001, sigma));
        assert_eq!(t.held(), None);
        // a load step: held; with it in the history the next error is small,
        // without it a whole step: it goes back
        assert!(t.screen(0.3, 0.1, &w, sigma));
        assert!(t.judge(0.003, 0.1));
        assert!(!t.screen(0.3, 0.003, &w, sigma));
        // a lasting misfit: beyond again right after the held value went
        // back, and then used as it comes while it lasts
        assert!(t.screen(0.4, 0.05, &w, sigma));
        assert!(t.judge(0.04, 0.09));
        for _ in 0..5 {
            assert!(!t.screen(0.4, 0.04, &w, sigma));
        }
        // back at the noise, then a new departure is held again; a sample
        // without a measurement ends the episode (the stand-in stays)
        assert!(!t.screen(0.4, 0.001, &w, sigma));
        assert!(t.screen(0.4, 0.05, &w, sigma));
        t.interrupt();
        assert_eq!(t.held(), None);
    }
}
