//! The outlier test on the innovation, before a sample is learned: a
//! measurement whose one-step prediction error is far beyond what the model
//! in use has recently been missing by is held, and the model's prediction
//! stands in for it, unless the next sample shows the same departure.
//!
//! The scale is robust: `σ̂ = max(1.4826 · median|e|, σ_floor)` over the
//! errors `e` of the model in use in the supervisor's acceptance window
//! (the median of `|e|` is `0.6745 σ` for normal errors, and one spike,
//! one value of fifty, cannot move it), floored at what measurement noise
//! of level `σₙ` alone gives through the model's output taps,
//! `σₙ √(1 + Σ aᵢ²)` (the innovation of `y = B/A u + n`; for noise that
//! enters the equation instead it is an underestimate, as a floor must be).
//! A sample is beyond when `|e| > k σ̂` with `k` = [`OUTLIER_DEVIATIONS`].
//!
//! **Replaced, not merely withheld.** A held measurement's place in the
//! history (the ARX regressor `y(k−1), …` of the next samples, of the
//! identifier, of the predictions and of the GPC) is taken by the model's
//! prediction. Withholding alone is not enough: a spike left in the
//! regressor makes the next prediction miss by `a₁` times the spike, so a
//! spike would look persistent; and a load step left in it makes the next
//! error only `(1 − a₁)` times the step, so a step would look like a spike.
//! With the prediction in its place, the next sample's error asks the
//! right question: does `y(k+1)` agree with the history without `y(k)`? A
//! spike's does, and the spike stays replaced; a load step's or a changed
//! plant's does not, and then the held measurement was real: it is put back
//! into the history, and the identifier, whose regressor already took the
//! prediction, is kept from learning until that value has left its
//! regressor (`na` samples).

use super::statistics::WindowedSse;

/// `k` of the test: the two-sided normal tail `P(|e| > k σ) = 10⁻⁶` for a
/// known scale (`erfc(k / √2) = 10⁻⁶`). The window's median scatters, so
/// on white noise the realised rate is higher; the noise floor bounds it
/// (measured in the tests below).
pub(crate) const OUTLIER_DEVIATIONS: f64 = 4.891_638_475_698_59;

/// `1 / Φ⁻¹(3/4)`: the standard deviation of normal errors per unit of the
/// median of their absolute values.
const MAD_TO_STD: f64 = 1.482_602_218_505_602;

/// What to do with a good measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Screen {
    /// Use it.
    Accept,
    /// The first sample beyond the threshold: hold it; the model's
    /// prediction takes its place, and it is not learned.
    Hold,
    /// The second sample beyond it running: the held measurement (carried
    /// here) was real and goes back into the history; this one is used.
    Restore(f64),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Episode {
    Clear,
    /// The last sample was held; its measured value.
    Held(f64),
    /// A departure lasting since two samples or more: used as it comes.
    Persisting,
}

/// The test's state: the sample held, if any, and the scratch for the
/// median (allocated once). Not saved: a controller restored between a
/// held sample and the next treats that next one afresh, which delays the
/// response to a load step by one sample and changes nothing for a spike.
#[derive(Debug, Clone)]
pub(crate) struct OutlierTest {
    abs_errors: Vec<f64>,
    episode: Episode,
}

impl OutlierTest {
    /// For a window of `window` errors.
    pub(crate) fn new(window: usize) -> Self {
        OutlierTest {
            abs_errors: vec![0.0; window],
            episode: Episode::Clear,
        }
    }

    /// One good measurement `y` with one-step error `e` (from the history
    /// with any held sample replaced); `recent` the errors of the model in
    /// use, `floor` the error scale noise alone gives. Without a full
    /// window the model has not shown how well it predicts: accepted.
    pub(crate) fn screen(&mut self, y: f64, e: f64, recent: &WindowedSse, floor: f64) -> Screen {
        let beyond = recent
            .abs_median(&mut self.abs_errors)
            .is_some_and(|m| e.abs() > OUTLIER_DEVIATIONS * (MAD_TO_STD * m).max(floor));
        let (episode, screen) = match (self.episode, beyond) {
            (_, false) => (Episode::Clear, Screen::Accept),
            (Episode::Clear, true) => (Episode::Held(y), Screen::Hold),
            (Episode::Held(held), true) => (Episode::Persisting, Screen::Restore(held)),
            (Episode::Persisting, true) => (Episode::Persisting, Screen::Accept),
        };
        self.episode = episode;
        screen
    }

    /// A sample not screened (no usable measurement) ends any episode.
    pub(crate) fn interrupt(&mut self) {
        self.episode = Episode::Clear;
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
    /// error does not join the window).
    fn feed(t: &mut OutlierTest, w: &mut WindowedSse, e: f64, floor: f64) -> Screen {
        let s = t.screen(0.0, e, w, floor);
        if s != Screen::Hold {
            w.push(e);
        }
        s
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
        // floor the median's scatter raises the rate from 1e-6 to 5.2e-5 (a
        // Monte Carlo of the median of 50 |N(0,1)|, 2e5 windows); a floor at
        // 0.9 of the true scale bounds it by erfc(0.9 k / √2) = 1.07e-5
        let window = 50;
        let samples = 1_000_000;
        let rate = |floor: f64| {
            let (mut t, mut w) = (OutlierTest::new(window), WindowedSse::new(window));
            let mut n = Normal(7);
            let held = (0..samples)
                .filter(|_| feed(&mut t, &mut w, n.next(), floor) == Screen::Hold)
                .count();
            held as f64 / samples as f64
        };
        let (bare, floored) = (rate(0.0), rate(0.9));
        eprintln!(
            "outlier test on white noise: rate {bare:.1e} without a floor, {floored:.1e} with"
        );
        assert!(bare > 2.5e-5 && bare < 1e-4, "without a floor {bare}");
        assert!(floored < 2e-5, "with the floor {floored}");
    }

    #[test]
    fn a_spike_is_held_and_a_lasting_step_is_restored() {
        let window = 50;
        let (mut t, mut w) = (OutlierTest::new(window), WindowedSse::new(window));
        let mut n = Normal(11);
        let sigma = 0.002;
        assert_eq!(
            t.screen(0.9, 1.0, &w, sigma),
            Screen::Accept,
            "no window yet"
        );
        for _ in 0..window {
            assert_eq!(
                feed(&mut t, &mut w, sigma * n.next(), sigma),
                Screen::Accept
            );
        }
        // a spike: held, the next sample (the history without it) normal
        assert_eq!(t.screen(0.7, 0.5, &w, sigma), Screen::Hold);
        assert_eq!(
            feed(&mut t, &mut w, sigma * n.next(), sigma),
            Screen::Accept
        );
        // a step: held, then the same departure again gives the held value
        // back, and from then on it is used as it comes
        assert_eq!(t.screen(0.3, 0.1, &w, sigma), Screen::Hold);
        assert_eq!(t.screen(0.31, 0.1, &w, sigma), Screen::Restore(0.3));
        assert_eq!(t.screen(0.32, 0.1, &w, sigma), Screen::Accept);
        // an interruption ends the episode: the next departure is held
        t.interrupt();
        assert_eq!(t.screen(0.33, 0.1, &w, sigma), Screen::Hold);
    }
}
