//! The optional non-monotone policy: the branch nearest the previous input.

use crate::{Error, ExactInverse, Inversion};

impl ExactInverse {
    /// `u` with `f(u) = v` on the *original* consequents `d_j` (not the
    /// projection), chosen among all branches that reach `v` as the one
    /// nearest `u_prev` (ties: the smaller `u`). On a flat segment at `v`
    /// every `u` of the segment qualifies, so `u_prev` clamped to it is
    /// taken. Outside `[min d, max d]`, `v` is clipped to the nearer bound
    /// first (so `u` is an extreme core — the one nearest `u_prev` if several
    /// share the extreme value) and the result says so.
    ///
    /// For strictly monotone consequents only one branch exists and this
    /// equals [`invert`](Self::invert). No allocation, `O(n)`; deterministic.
    ///
    /// Errors: [`Error::NonFiniteInput`] for a NaN or infinite `v` or `u_prev`.
    ///
    /// ```
    /// use fuzzy_inverse::{ExactInverse, InverseSettings};
    /// use ts_fuzzy::Partition;
    /// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
    /// let inv = ExactInverse::new(p, &[0.0, 1.0, 0.0], InverseSettings::default()).unwrap();
    /// assert_eq!(inv.invert_nearest(0.5, 0.1).unwrap().u, 0.25);
    /// assert_eq!(inv.invert_nearest(0.5, 0.9).unwrap().u, 0.75);
    /// ```
    pub fn invert_nearest(&self, v: f64, u_prev: f64) -> Result<Inversion, Error> {
        if !(v.is_finite() && u_prev.is_finite()) {
            return Err(Error::NonFiniteInput);
        }
        let (d, _, c) = self.d_p_and_cores();
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        let target = v.clamp(lo, hi);
        let mut best = f64::NAN;
        let mut best_dist = f64::INFINITY;
        for i in 0..d.len() - 1 {
            let (a, b) = (d[i], d[i + 1]);
            if target < a.min(b) || target > a.max(b) {
                continue;
            }
            let u = if a == b {
                u_prev.clamp(c[i], c[i + 1])
            } else {
                // Convex form: t = 0 or 1 gives the core exactly.
                let t = ((target - a) / (b - a)).clamp(0.0, 1.0);
                (1.0 - t) * c[i] + t * c[i + 1]
            };
            let dist = (u - u_prev).abs();
            if dist < best_dist {
                best = u;
                best_dist = dist;
            }
        }
        Ok(Inversion {
            u: best,
            clipped: target != v,
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::{ExactInverse, InverseSettings, Inversion};
    use ts_fuzzy::Partition;

    #[test]
    fn picks_the_nearest_branch_and_clips_to_the_nearest_extreme_core() {
        let p = Partition::uniform(0.0, 1.0, 5).unwrap();
        let inv =
            ExactInverse::new(p, &[0.0, 2.0, 1.0, 2.0, 1.0], InverseSettings::default()).unwrap();
        // v = 1.5 is reached on segments 0, 1, 2 and 3.
        assert_eq!(inv.invert_nearest(1.5, 0.0).unwrap().u, 0.1875);
        assert_eq!(inv.invert_nearest(1.5, 0.45).unwrap().u, 0.375);
        assert_eq!(inv.invert_nearest(1.5, 0.55).unwrap().u, 0.625);
        assert_eq!(inv.invert_nearest(1.5, 2.0).unwrap().u, 0.875);
        // Max 2.0 at cores 0.25 and 0.75.
        assert_eq!(
            inv.invert_nearest(7.0, 0.9).unwrap(),
            Inversion {
                u: 0.75,
                clipped: true
            }
        );
        assert_eq!(
            inv.invert_nearest(7.0, 0.1).unwrap(),
            Inversion {
                u: 0.25,
                clipped: true
            }
        );
        // Equidistant: the smaller u.
        assert_eq!(inv.invert_nearest(2.0, 0.5).unwrap().u, 0.25);
    }

    #[test]
    fn flat_segment_takes_the_clamped_previous_input() {
        let p = Partition::uniform(0.0, 1.0, 3).unwrap();
        let inv = ExactInverse::new(p, &[0.0, 1.0, 1.0], InverseSettings::default()).unwrap();
        assert_eq!(inv.invert_nearest(1.0, 0.7).unwrap().u, 0.7);
        assert_eq!(inv.invert_nearest(1.0, 3.0).unwrap().u, 1.0);
        assert_eq!(inv.invert_nearest(1.0, 0.1).unwrap().u, 0.5);
    }
}
