//! The local gain `K(u) = f'(u)` for mapping input limits into the
//! v-domain (seed 4.82–4.85).

use crate::{Error, ExactInverse};

impl ExactInverse {
    /// The local gain `K(u) = dv/du` of the inverted model at `u`, bounded
    /// away from zero:
    ///
    /// `K(u) = s · max(s · (p_{i+1} − p_i)/(c_{i+1} − c_i), K_min)`,
    /// `K_min = max(min_gain_fraction · (max p − min p)/(c_n − c_1), min_gain_abs)`,
    ///
    /// with `s = ±1` the model's direction and `i` the segment holding `u`
    /// (the right segment at a core, the outer segment beyond the outer
    /// cores, as `ts_fuzzy::SingletonModel::slope`). It maps the rate limit
    /// `|Δu| ≤ Δu_max` to `|Δv| ≤ |K(u)| Δu_max` (4.82, 4.85). The slope is
    /// that of the model the inverse actually inverts (the projection when
    /// the consequents are not monotone), so `Δu = Δv / K` holds within a
    /// segment. The bound keeps a flat segment from mapping every rate limit
    /// to `Δv = 0`, which would freeze the virtual input there.
    ///
    /// Errors: [`Error::NonFiniteInput`] for a NaN or infinite `u`.
    ///
    /// ```
    /// use fuzzy_inverse::{ExactInverse, InverseSettings};
    /// use ts_fuzzy::Partition;
    /// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
    /// let inv = ExactInverse::new(p, &[0.0, 1.0, 1.0], InverseSettings::default()).unwrap();
    /// assert_eq!(inv.local_gain(0.2).unwrap(), 2.0);
    /// assert_eq!(inv.local_gain(0.7).unwrap(), 0.01); // floor: 1 % of the mean slope 1
    /// ```
    #[inline]
    pub fn local_gain(&self, u: f64) -> Result<f64, Error> {
        if !u.is_finite() {
            return Err(Error::NonFiniteInput);
        }
        Ok(self.gain_of_segment(self.partition().segment(u)))
    }

    /// The local gain averaged over `[lo, hi]`, `(1/(hi − lo)) ∫ K(u) du`:
    /// the secant of the inverted model over the interval where no segment
    /// of it lies below the floor of [`local_gain`](Self::local_gain), so
    /// never zero either. It maps a rate limit to the v-domain for a move
    /// across the interval, where the local gain holds for one segment only.
    /// `K(lo)` when `hi <= lo`.
    ///
    /// Errors: [`Error::NonFiniteInput`] for a NaN or infinite end.
    ///
    /// ```
    /// use fuzzy_inverse::{ExactInverse, InverseSettings};
    /// use ts_fuzzy::Partition;
    /// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
    /// let inv = ExactInverse::new(p, &[0.0, 1.0, 1.0], InverseSettings::default()).unwrap();
    /// // Half of [0.25, 0.75] at slope 2, half at the floor 0.01.
    /// assert!((inv.mean_gain(0.25, 0.75).unwrap() - 1.005).abs() < 1e-12);
    /// assert_eq!(inv.mean_gain(0.1, 0.3).unwrap(), 2.0);
    /// ```
    pub fn mean_gain(&self, lo: f64, hi: f64) -> Result<f64, Error> {
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(Error::NonFiniteInput);
        }
        let p = self.partition();
        let (first, last) = (p.segment(lo), p.segment(hi));
        if hi <= lo || first == last {
            return Ok(self.gain_of_segment(first));
        }
        let cores = p.cores();
        let mut area = self.gain_of_segment(first) * (cores[first + 1] - lo);
        for i in first + 1..last {
            area += self.gain_of_segment(i) * (cores[i + 1] - cores[i]);
        }
        area += self.gain_of_segment(last) * (hi - cores[last]);
        Ok(area / (hi - lo))
    }
}

#[cfg(test)]
mod tests {
    use crate::{ExactInverse, InverseSettings};
    use ts_fuzzy::{Partition, SingletonModel};

    /// The mean gain against a midpoint-rule integral of the local gain.
    #[test]
    fn mean_gain_is_the_average_of_the_local_gain() {
        let p = Partition::new(vec![0.0, 0.3, 0.5, 1.0]).unwrap();
        let inv = ExactInverse::new(p, &[0.0, 0.6, 0.6, 1.0], InverseSettings::default()).unwrap();
        for (lo, hi) in [
            (0.1, 0.2),
            (0.25, 0.45),
            (0.1, 0.9),
            (-0.2, 1.3),
            (0.3, 0.5),
        ] {
            let n = 100_000;
            let h = (hi - lo) / n as f64;
            let integral: f64 = (0..n)
                .map(|k| inv.local_gain(lo + (k as f64 + 0.5) * h).unwrap() * h)
                .sum();
            let mean = inv.mean_gain(lo, hi).unwrap();
            assert!(
                (mean - integral / (hi - lo)).abs() < 1e-4,
                "[{lo}, {hi}]: {mean}"
            );
        }
        assert_eq!(
            inv.mean_gain(0.4, 0.4).unwrap(),
            inv.local_gain(0.4).unwrap()
        );
        assert!(inv.mean_gain(f64::NAN, 0.4).is_err());
    }

    #[test]
    fn gain_matches_the_forward_slope_where_above_the_floor() {
        let p = Partition::new(vec![0.0, 0.3, 0.5, 1.0]).unwrap();
        let d = [1.0, 0.4, 0.35, -1.0];
        let inv = ExactInverse::new(p.clone(), &d, InverseSettings::default()).unwrap();
        let model = SingletonModel::new(p, d.to_vec()).unwrap();
        let floor = 0.01 * 2.0;
        for k in 0..=40 {
            let u = -0.5 + k as f64 * 0.05;
            let slope = model.slope(u);
            let want = -(-slope).max(floor);
            assert_eq!(inv.local_gain(u).unwrap(), want, "u = {u}");
            assert!(inv.local_gain(u).unwrap() < 0.0);
        }
    }
}
