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
}

#[cfg(test)]
mod tests {
    use crate::{ExactInverse, InverseSettings};
    use ts_fuzzy::{Partition, SingletonModel};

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
