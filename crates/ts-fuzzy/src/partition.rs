use crate::Error;

/// Up to this many inner knots (18 knots) [`knot_segment`] counts the knots
/// at or below the point, beyond it binary-searches. Counting costs a vector
/// compare per two knots, the search a chain of dependent loads; counting
/// was the faster up to about 20 knots.
const LINEAR_SEARCH_MAX: usize = 16;

/// The segment of `x` among non-decreasing knots `k_0 ≤ k_1 ≤ … ≤ k_{m−1}`:
/// the number of inner knots `k_1 … k_{m−2}` at or below `x`, so `0` left
/// of `k_1` and `m − 2` from `k_{m−2}` on. A point at a knot belongs to the
/// segment on its right; on a run of equal knots, to the segment after the
/// run. NaN gives 0; fewer than 3 knots give 0. No allocation, no panic.
///
/// This is [`Partition::segment`] for non-uniform cores, usable on knots
/// that may repeat (the plateaus of an inverse model). Up to 18 knots it is
/// a branch-free count, beyond a binary search (std's `partition_point`,
/// which selects with a conditional move; a hand-written
/// `base += (k <= x) * half` loop was compiled to a jump on x86, about 3
/// mispredicts a call on scattered points).
///
/// ```
/// use ts_fuzzy::knot_segment;
/// let k = [0.0, 1.0, 1.0, 3.0];
/// assert_eq!(knot_segment(&k, 0.5), 0);
/// assert_eq!(knot_segment(&k, 1.0), 2); // after the run of equal knots
/// assert_eq!(knot_segment(&k, 9.0), 2);
/// assert_eq!(knot_segment(&k, f64::NAN), 0);
/// ```
#[inline(always)]
pub fn knot_segment(knots: &[f64], x: f64) -> usize {
    let [_, inner @ .., _] = knots else {
        return 0;
    };
    if inner.len() <= LINEAR_SEARCH_MAX {
        // Independent compares, not a chain of dependent loads, and no
        // data-dependent jump. NaN compares false.
        inner.iter().map(|&k| usize::from(k <= x)).sum()
    } else {
        inner.partition_point(|&k| k <= x)
    }
}

/// The (at most) two non-zero memberships of a point.
///
/// `μ_index = weights[0]`, `μ_{index+1} = weights[1]`, every other membership
/// is zero; `index <= n_sets - 2`. The weights sum to 1 (3.10) for every
/// finite point, and are NaN for a NaN point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Membership {
    /// The first of the two sets that may be non-zero.
    pub index: usize,
    /// `[μ_index, μ_{index+1}]`.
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
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_impl::PartitionRaw",
        into = "crate::serde_impl::PartitionRaw"
    )
)]
pub struct Partition {
    cores: Vec<f64>,
    /// `1 / (c_{i+1} - c_i)`: memberships without a division per call.
    inv_width: Vec<f64>,
    /// Present when the cores are evenly spaced: O(1) lookup.
    uniform: Option<UniformGrid>,
}

/// The O(1) segment lookup of evenly spaced cores `c_1 + i h`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct UniformGrid {
    /// `1 / h`.
    inv_h: f64,
    /// `c_1 / h + 1e-6`: `x / h − offset` is the scaled position
    /// `(x − c_1) / h` shifted down by 1e-6 segments, with one rounding
    /// fewer than `(x − c_1) / h − 1e-6`.
    offset: f64,
}

impl Partition {
    /// Builds a partition from strictly increasing, finite cores (at least 2).
    ///
    /// The cores count as uniform (O(1) segment lookup) when every core is
    /// within `1e-9 h` of `c_1 + i h` (and the grid is not extreme: at most
    /// 2^24 sets, `|c| <= 2^20 h`); the lookup is corrected against the
    /// stored cores, so the flag only decides speed, never the result.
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
        if let Some(i) = cores.windows(2).position(|w| !(w[1] - w[0]).is_finite()) {
            return Err(Error::SpanOverflow { index: i + 1 });
        }
        if let Some(i) = cores
            .windows(2)
            .position(|w| !(1.0 / (w[1] - w[0])).is_finite())
        {
            return Err(Error::TooNarrow { index: i + 1 });
        }
        let n = cores.len();
        let h = (cores[n - 1] - cores[0]) / (n - 1) as f64;
        // The O(1) lookup relies on the scaled position x/h − c_1/h being
        // accurate to 1e-7 segments between the outer cores: cores within
        // 1e-9 h of the grid, at most 2^24 sets and |c| <= 2^20 h keep
        // every rounding error below 3e-8 segments. Anything else takes the
        // general search.
        let is_uniform = n <= 1 << 24
            && h > 0.0
            && h.is_finite()
            && cores[0].abs().max(cores[n - 1].abs()) <= 1048576.0 * h
            && cores
                .iter()
                .enumerate()
                .all(|(i, &c)| (c - (cores[0] + i as f64 * h)).abs() <= 1e-9 * h);
        let uniform = is_uniform.then(|| UniformGrid {
            inv_h: 1.0 / h,
            offset: cores[0] * (1.0 / h) + 1e-6,
        });
        let mut inv_width = dense_kernels::try_with_capacity(n - 1)?;
        inv_width.extend(cores.windows(2).map(|w| 1.0 / (w[1] - w[0])));
        Ok(Partition {
            cores,
            inv_width,
            uniform,
        })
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
        if !(hi - lo).is_finite() {
            return Err(Error::SpanOverflow { index: n - 1 });
        }
        let h = (hi - lo) / (n - 1) as f64;
        let mut cores = dense_kernels::try_with_capacity(n)?;
        cores.extend((0..n).map(|i| if i == n - 1 { hi } else { lo + i as f64 * h }));
        Partition::new(cores)
    }

    /// A copy, allocated fallibly ([`Error::OutOfMemory`]) where `clone`
    /// would abort: what constructors that keep their own partition use.
    pub fn try_clone(&self) -> Result<Self, Error> {
        Ok(Partition {
            cores: dense_kernels::try_copy(&self.cores)?,
            inv_width: dense_kernels::try_copy(&self.inv_width)?,
            uniform: self.uniform,
        })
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

    /// Index `i` of the segment `[c_i, c_{i+1})` holding `x` (cores counted
    /// from 0 as in [`Partition::cores`]), clamped to the outer segments:
    /// `0` left of `c_1`, `n - 2` from `c_{n-2}` on.
    ///
    /// A point exactly at an inner core belongs to the segment on its right,
    /// for uniform and non-uniform partitions alike. NaN gives 0 (no panic);
    /// use [`Partition::try_membership`] to reject it.
    ///
    /// Cost: O(1) for uniform cores; otherwise [`knot_segment`] on the cores
    /// (a branch-free count up to 18 sets, a binary search beyond).
    ///
    /// ```
    /// use ts_fuzzy::Partition;
    /// let p = Partition::uniform(-1.0, 1.0, 21).unwrap();
    /// // (c_2 - c_0) / h rounds to 1.9999999999999996: the lookup still says 2.
    /// assert_eq!(p.segment(p.cores()[2]), 2);
    /// assert_eq!(p.segment(1.0), 19);
    /// assert_eq!(p.segment(-5.0), 0);
    /// ```
    #[inline(always)]
    pub fn segment(&self, x: f64) -> usize {
        let c = &self.cores;
        let last = c.len() - 2;
        match self.uniform {
            Some(UniformGrid { inv_h, offset }) => {
                // t is the scaled position shifted down by 1e-6 segments,
                // within 3e-8 of it (see `new`), so the guess ⌊t⌋ is the
                // true segment or the one to its left. The saturating cast
                // maps NaN and t < 0 to 0 and needs no second clamp (`last`
                // fits: at most 2^24 sets).
                let t = x * inv_h - offset;
                let last = last as u32;
                let guess = (t as u32).min(last);
                // The guess is one short only if t lies within 1.03e-6
                // below the next integer, that is within about 1e-6 h of a
                // core; only there (at the cores themselves too) does one
                // comparison with the stored core decide. A branch, not a
                // select: the dependent load of that core stays off the path
                // of the other points, and it is rarely taken.
                let frac = t.max(0.0).min(f64::from(last)) - f64::from(guess);
                let guess = guess as usize;
                if frac < 1.0 - 2e-6 {
                    guess
                } else {
                    guess + usize::from(x >= c[guess + 1])
                }
            }
            None => knot_segment(c, x),
        }
    }

    /// The sparse memberships of `x` (3.10): `μ_i = 1 - t`, `μ_{i+1} = t`
    /// with `t = (x - c_i) / (c_{i+1} - c_i)` clamped to `[0, 1]` and
    /// `i = segment(x)`. Exact at the cores (`weights == [1, 0]` at an inner
    /// core, `[0, 1]` at the last). NaN gives index 0 and NaN weights.
    #[inline(always)]
    pub fn membership(&self, x: f64) -> Membership {
        // NaN needs no branch: it lands in segment 0 and propagates into t.
        let i = self.segment(x);
        let seg = &self.cores[i..i + 2];
        let (lo, hi) = (seg[0], seg[1]);
        let t = ((x - lo) * self.inv_width[i]).clamp(0.0, 1.0);
        // Only the last segment holds points at or past its right core, where
        // the rounded reciprocal could leave t one ulp below 1.
        let t = if x >= hi { 1.0 } else { t };
        Membership {
            index: i,
            weights: [1.0 - t, t],
        }
    }

    /// [`Partition::membership`] that rejects NaN with
    /// [`Error::NanInput`] (index 0). Infinite `x` is fine (shoulders).
    ///
    /// ```
    /// use ts_fuzzy::{Error, Partition};
    /// let p = Partition::new(vec![0.0, 1.0, 3.0]).unwrap();
    /// assert_eq!(p.try_membership(2.0).unwrap().weights, [0.5, 0.5]);
    /// assert_eq!(p.try_membership(f64::NAN), Err(Error::NanInput { index: 0 }));
    /// ```
    #[inline]
    pub fn try_membership(&self, x: f64) -> Result<Membership, Error> {
        if x.is_nan() {
            return Err(Error::NanInput { index: 0 });
        }
        Ok(self.membership(x))
    }

    /// The dense membership vector `[μ_1(x), …, μ_n(x)]` into `out` (length
    /// `n_sets`); no allocation. NaN `x` fills `out` with NaN.
    ///
    /// ```
    /// use ts_fuzzy::Partition;
    /// let p = Partition::uniform(0.0, 3.0, 4).unwrap();
    /// let mut mu = [0.0; 4];
    /// p.memberships_into(2.25, &mut mu).unwrap();
    /// assert_eq!(mu, [0.0, 0.0, 0.75, 0.25]);
    /// ```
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructor_errors_name_the_index() {
        assert_eq!(
            Partition::new(vec![1.0]),
            Err(Error::TooFewSets { found: 1 })
        );
        assert_eq!(
            Partition::new(vec![0.0, f64::NAN, 2.0]),
            Err(Error::NonFinite { index: 1 })
        );
        assert_eq!(
            Partition::new(vec![0.0, 2.0, 1.0]),
            Err(Error::NotIncreasing { index: 2 })
        );
        assert_eq!(
            Partition::new(vec![-f64::MAX, f64::MAX]),
            Err(Error::SpanOverflow { index: 1 })
        );
        assert_eq!(
            Partition::new(vec![0.0, 1.0, 1.0 + f64::EPSILON, 2.0]).map(|p| p.len()),
            Ok(4)
        );
        assert_eq!(
            Partition::new(vec![-1.0, 0.0, 1e-310]),
            Err(Error::TooNarrow { index: 2 })
        );
        assert_eq!(
            Partition::uniform(0.0, 1.0, 1),
            Err(Error::TooFewSets { found: 1 })
        );
        assert_eq!(
            Partition::uniform(1.0, 0.0, 3),
            Err(Error::NotIncreasing { index: 1 })
        );
        assert_eq!(
            Partition::uniform(0.0, f64::INFINITY, 3),
            Err(Error::NonFinite { index: 2 })
        );
        assert_eq!(
            Partition::uniform(-f64::MAX, f64::MAX, 3),
            Err(Error::SpanOverflow { index: 2 })
        );
    }

    #[test]
    fn hand_computed_memberships() {
        let p = Partition::new(vec![0.0, 1.0, 3.0]).unwrap();
        assert!(!p.is_uniform());
        let cases = [
            (-1.0, 0, [1.0, 0.0]),
            (0.0, 0, [1.0, 0.0]),
            (0.25, 0, [0.75, 0.25]),
            (1.0, 1, [1.0, 0.0]),
            (2.5, 1, [0.25, 0.75]),
            (3.0, 1, [0.0, 1.0]),
            (8.0, 1, [0.0, 1.0]),
        ];
        for (x, index, weights) in cases {
            assert_eq!(p.membership(x), Membership { index, weights }, "x = {x}");
        }
        let mut mu = [9.0; 3];
        p.memberships_into(2.5, &mut mu).unwrap();
        assert_eq!(mu, [0.0, 0.25, 0.75]);
        p.memberships_into(f64::NAN, &mut mu).unwrap();
        assert!(mu.iter().all(|m| m.is_nan()));
        assert_eq!(
            p.memberships_into(0.0, &mut [0.0; 2]),
            Err(Error::LengthMismatch {
                expected: 3,
                found: 2
            })
        );
    }

    #[test]
    fn both_general_searches_agree_with_brute_force() {
        // Sizes on both sides of LINEAR_SEARCH_MAX (counted in inner cores).
        for n in [2, 3, 6, 17, 18, 19, 20, 40, 200] {
            let c: Vec<f64> = (0..n)
                .map(|i| {
                    let t = i as f64 / (n - 1) as f64;
                    t * t + t - 0.5
                })
                .collect();
            // Two cores are always uniform: force the general search.
            let p = Partition {
                uniform: None,
                ..Partition::new(c.clone()).unwrap()
            };
            let reference = |x: f64| (1..n - 1).rev().find(|&i| c[i] <= x).unwrap_or(0);
            let mut xs = vec![f64::NEG_INFINITY, f64::INFINITY, -1.0, 2.0];
            for &ci in &c {
                // The core and its two neighbouring doubles (no core is 0).
                let b = ci.to_bits();
                xs.extend([ci, f64::from_bits(b + 1), f64::from_bits(b - 1)]);
            }
            xs.extend((0..500).map(|k| -0.6 + 2.2 * k as f64 / 499.0));
            for x in xs {
                assert_eq!(p.segment(x), reference(x), "n = {n}, x = {x}");
            }
            assert_eq!(p.segment(f64::NAN), 0);
        }
        // Repeated knots (plateaus), both searches.
        for m in [0usize, 1, 2, 3, 6, 18, 19, 40] {
            let k: Vec<f64> = (0..m).map(|i| (i / 3) as f64).collect();
            for j in 0..=(4 * m) {
                let x = j as f64 / 12.0 - 0.5;
                let want = (1..m.saturating_sub(1)).filter(|&i| k[i] <= x).count();
                assert_eq!(knot_segment(&k, x), want, "m = {m}, x = {x}");
            }
            assert_eq!(knot_segment(&k, f64::NAN), 0);
        }
    }

    /// The neighbouring doubles of a finite `x` (the crate's MSRV predates
    /// `f64::next_up`).
    fn neighbours(x: f64) -> [f64; 2] {
        let b = x.to_bits();
        match x {
            0.0 => [-f64::from_bits(1), f64::from_bits(1)],
            _ if x > 0.0 => [f64::from_bits(b - 1), f64::from_bits(b + 1)],
            _ => [f64::from_bits(b + 1), f64::from_bits(b - 1)],
        }
    }

    #[test]
    fn uniform_lookup_is_exact_at_and_around_the_cores() {
        // Grids whose scaled cores round below and above the integers, off
        // the origin, with 2, 6, 21 and 200 sets, and one that is uniform
        // only to within 1e-9 h.
        let jittered: Vec<f64> = (0..9)
            .map(|i| 0.25 * (f64::from(i) + if i % 2 == 1 { 4e-10 } else { -4e-10 }))
            .collect();
        let grids = [
            Partition::uniform(-1.0, 1.0, 21).unwrap(),
            Partition::uniform(0.0, 1.0, 6).unwrap(),
            Partition::uniform(0.3, 0.7, 2).unwrap(),
            Partition::uniform(-3.7, 11.3, 200).unwrap(),
            Partition::uniform(1e3, 1e3 + 0.7, 8).unwrap(),
            Partition::new(vec![0.0, 0.1, 0.2, 0.3]).unwrap(),
            Partition::new(jittered).unwrap(),
        ];
        for p in &grids {
            assert!(p.is_uniform(), "{:?}", p.cores());
            let general = Partition {
                uniform: None,
                ..p.clone()
            };
            let c = p.cores();
            let n = c.len();
            let h = (c[n - 1] - c[0]) / (n - 1) as f64;
            let scan = |x: f64| c[..n - 1].iter().rposition(|&ci| ci <= x).unwrap_or(0);
            let mut xs = vec![f64::NEG_INFINITY, f64::INFINITY, -1e300, 1e300];
            for &ci in c {
                xs.push(ci);
                xs.extend(neighbours(ci));
                // Either side of the band in which the guess is corrected.
                for k in [0.5e-6, 1e-6, 1.5e-6, 2e-6, 3e-6, 1e-3, 0.5] {
                    xs.extend([ci - k * h, ci + k * h]);
                }
            }
            for x in xs {
                assert_eq!(p.segment(x), scan(x), "x = {x:e}, cores {c:?}");
                // Bit for bit the general lookup's memberships.
                assert_eq!(p.membership(x), general.membership(x), "x = {x:e}");
            }
            // The documented values at the cores: [1, 0] on the right
            // segment, [0, 1] on the last.
            for (j, &cj) in c.iter().enumerate() {
                let m = p.membership(cj);
                let (index, weights) = if j < n - 1 {
                    (j, [1.0, 0.0])
                } else {
                    (n - 2, [0.0, 1.0])
                };
                assert_eq!(m, Membership { index, weights }, "core {j}");
            }
            let m = p.membership(f64::NAN);
            assert_eq!(p.segment(f64::NAN), 0);
            assert!(m.index == 0 && m.weights.iter().all(|w| w.is_nan()));
        }
    }

    #[test]
    fn uniform_and_general_lookup_agree() {
        let u = Partition::uniform(-2.0, 5.0, 8).unwrap();
        let g = Partition {
            uniform: None,
            ..u.clone()
        };
        assert!(u.is_uniform() && !g.is_uniform());
        // Far from the origin relative to the spacing: the general lookup.
        let far = Partition::uniform(1e7, 1e7 + 5.0, 6).unwrap();
        assert!(!far.is_uniform());
        for (j, &c) in far.cores().iter().enumerate() {
            assert_eq!(far.segment(c), j.min(4));
            assert_eq!(far.segment(c - 1e-6), j.saturating_sub(1).min(4));
        }
        for k in -40..=90 {
            let x = k as f64 * 0.1 - 1.0;
            assert_eq!(u.segment(x), g.segment(x), "x = {x}");
            assert_eq!(u.membership(x), g.membership(x), "x = {x}");
        }
    }
}
