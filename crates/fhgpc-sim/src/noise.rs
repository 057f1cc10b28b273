//! Deterministic Gaussian measurement noise.

/// A seeded stream of independent `N(0, σ²)` samples: SplitMix64 (Steele,
/// Lea & Flood 2014) for uniform bits, the Box–Muller transform for the
/// normal pairs. The same seed gives the same sequence on every platform.
///
/// ```
/// use fhgpc_sim::GaussianNoise;
/// let mut a = GaussianNoise::new(0.1, 7);
/// let mut b = GaussianNoise::new(0.1, 7);
/// assert_eq!(a.sample(), b.sample());
/// assert_eq!(GaussianNoise::new(0.0, 7).sample(), 0.0);
/// ```
#[derive(Clone, Debug)]
pub struct GaussianNoise {
    std: f64,
    state: u64,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A stream with standard deviation `std` (0 gives exact zeros) from `seed`.
    pub fn new(std: f64, seed: u64) -> Self {
        Self {
            std,
            state: seed,
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on (0, 1]: the top 53 bits, shifted off zero so `ln` is
    /// finite (also the draws of the plant family).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// The next sample.
    pub fn sample(&mut self) -> f64 {
        if self.std == 0.0 {
            return 0.0;
        }
        if let Some(z) = self.spare.take() {
            return self.std * z;
        }
        let radius = (-2.0 * self.uniform().ln()).sqrt();
        let angle = std::f64::consts::TAU * self.uniform();
        self.spare = Some(radius * angle.sin());
        self.std * radius * angle.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Moments and tail mass of 200 000 samples against N(0, 1): the
    /// tolerances are about five standard errors.
    #[test]
    fn moments_match_the_standard_normal() {
        let n = 200_000;
        let mut g = GaussianNoise::new(1.0, 42);
        let (mut s1, mut s2, mut s4, mut beyond2) = (0.0, 0.0, 0.0, 0usize);
        for _ in 0..n {
            let z = g.sample();
            s1 += z;
            s2 += z * z;
            s4 += z * z * z * z;
            beyond2 += usize::from(z.abs() > 2.0);
        }
        let n = n as f64;
        assert!((s1 / n).abs() < 5.0 / n.sqrt());
        assert!((s2 / n - 1.0).abs() < 5.0 * 2f64.sqrt() / n.sqrt());
        assert!((s4 / n - 3.0).abs() < 5.0 * 96f64.sqrt() / n.sqrt());
        // P(|Z| > 2) = 0.0455003.
        let p = beyond2 as f64 / n;
        assert!((p - 0.0455003).abs() < 5.0 * (0.0455 * 0.9545 / n).sqrt());
    }

    #[test]
    fn seeds_give_distinct_reproducible_streams() {
        let draw = |seed| {
            let mut g = GaussianNoise::new(0.5, seed);
            (0..8).map(|_| g.sample()).collect::<Vec<_>>()
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
    }

    /// Consecutive samples are uncorrelated (lag-1 autocorrelation).
    #[test]
    fn consecutive_samples_are_uncorrelated() {
        let n = 100_000;
        let mut g = GaussianNoise::new(1.0, 9);
        let mut prev = g.sample();
        let mut s = 0.0;
        for _ in 0..n {
            let z = g.sample();
            s += prev * z;
            prev = z;
        }
        assert!((s / n as f64).abs() < 5.0 / (n as f64).sqrt());
    }
}
