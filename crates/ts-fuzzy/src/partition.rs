use crate::Error;

/// The (at most) two non-zero memberships of a point.
///
/// `μ_index = weights[0]`, `μ_{index+1} = weights[1]`, every other membership
/// is zero; `index <= n_sets - 2`. The weights sum to 1 (3.10) for every
/// finite point, and are NaN for a NaN point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Membership {
    pub index: usize,
    pub weights: [f64; 2],
}

/// A triangular Ruspini partition with strictly increasing cores `c_1 < … < c_n`.
///
/// Between two neighbouring cores the memberships are the linear ramps of
/// (3.10); outside the outer cores the outer set has membership 1 (shoulders).
///
/// ```
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 6).unwrap();
/// let m = p.membership(0.3);
/// assert_eq!(m.index, 1);
/// assert!((m.weights[0] - 0.5).abs() < 1e-12 && (m.weights[1] - 0.5).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    cores: Vec<f64>,
    /// `Some((c_1, 1/h))` when the cores are evenly spaced: O(1) lookup.
    uniform: Option<(f64, f64)>,
}

impl Partition {
    /// Builds a partition from strictly increasing, finite cores (at least 2).
    pub fn new(cores: Vec<f64>) -> Result<Self, Error> {
        if cores.len() < 2 {
            return Err(Error::TooFewSets { found: cores.len() });
        }
        if let Some(index) = cores.iter().position(|c| !c.is_finite()) {
            return Err(Error::NonFinite { index });
        }
        if let Some(i) = cores.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::NotIncreasing { index: i + 1 });
        }
        let n = cores.len();
        let h = (cores[n - 1] - cores[0]) / (n - 1) as f64;
        let is_uniform = h > 0.0
            && h.is_finite()
            && cores
                .iter()
                .enumerate()
                .all(|(i, &c)| (c - (cores[0] + i as f64 * h)).abs() <= 1e-12 * h.max(c.abs()));
        let uniform = is_uniform.then(|| (cores[0], 1.0 / h));
        Ok(Partition { cores, uniform })
    }

    /// `n` cores evenly spaced over `[lo, hi]`.
    pub fn uniform(lo: f64, hi: f64, n: usize) -> Result<Self, Error> {
        if n < 2 {
            return Err(Error::TooFewSets { found: n });
        }
        if !lo.is_finite() {
            return Err(Error::NonFinite { index: 0 });
        }
        if !hi.is_finite() {
            return Err(Error::NonFinite { index: n - 1 });
        }
        let h = (hi - lo) / (n - 1) as f64;
        let cores = (0..n)
            .map(|i| if i == n - 1 { hi } else { lo + i as f64 * h })
            .collect();
        Partition::new(cores)
    }

    /// Number of fuzzy sets.
    #[allow(clippy::len_without_is_empty)] // a partition is never empty
    pub fn len(&self) -> usize {
        self.cores.len()
    }

    /// The cores `c_1 … c_n`.
    pub fn cores(&self) -> &[f64] {
        &self.cores
    }

    /// Whether the cores are evenly spaced (O(1) lookup).
    pub fn is_uniform(&self) -> bool {
        self.uniform.is_some()
    }

    /// Index `i` of the segment `[c_i, c_{i+1}]` holding `x` (clamped to the
    /// outer segments); `x` must not be NaN.
    #[inline]
    pub fn segment(&self, x: f64) -> usize {
        let last = self.cores.len() - 2;
        match self.uniform {
            Some((lo, inv_h)) => {
                let t = (x - lo) * inv_h;
                // `as usize` saturates: negative and NaN give 0, huge gives max.
                (t as usize).min(last)
            }
            None => self.cores[1..=last].partition_point(|&c| c <= x),
        }
    }

    /// The sparse memberships of `x` (3.10). NaN gives NaN weights.
    #[inline]
    pub fn membership(&self, x: f64) -> Membership {
        if x.is_nan() {
            return Membership {
                index: 0,
                weights: [f64::NAN, f64::NAN],
            };
        }
        let i = self.segment(x);
        let (lo, hi) = (self.cores[i], self.cores[i + 1]);
        let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
        Membership {
            index: i,
            weights: [1.0 - t, t],
        }
    }

    /// The dense membership vector of `x` into `out` (length `n_sets`).
    pub fn memberships_into(&self, x: f64, out: &mut [f64]) -> Result<(), Error> {
        if out.len() != self.len() {
            return Err(Error::LengthMismatch {
                expected: self.len(),
                found: out.len(),
            });
        }
        let m = self.membership(x);
        out.fill(if x.is_nan() { f64::NAN } else { 0.0 });
        out[m.index] = m.weights[0];
        out[m.index + 1] = m.weights[1];
        Ok(())
    }
}
