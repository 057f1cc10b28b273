use crate::monotone::{monotone_projection_mut, monotonicity};
use crate::{Direction, Error, MonotoneWorkspace, Monotonicity, Partition};

/// The 0th-order (singleton) SISO Takagi-Sugeno model (3.12):
/// `f(u) = Σ_j μ_j(u) d_j`, piecewise linear through the points `(c_j, d_j)`
/// and constant beyond the outer cores.
///
/// ```
/// use ts_fuzzy::{Partition, SingletonModel};
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let m = SingletonModel::new(p, vec![0.0, 1.0, 4.0]).unwrap();
/// assert!((m.eval(0.75) - 2.5).abs() < 1e-12);
/// assert_eq!(m.slope(0.75), 6.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_impl::SingletonRaw",
        into = "crate::serde_impl::SingletonRaw"
    )
)]
pub struct SingletonModel {
    partition: Partition,
    consequents: Vec<f64>,
    /// `(d_{i+1} − d_i) / (c_{i+1} − c_i)` per segment, kept in step with
    /// the consequents.
    slopes: Vec<f64>,
}

impl SingletonModel {
    /// Builds the model; one finite consequent per fuzzy set.
    pub fn new(partition: Partition, consequents: Vec<f64>) -> Result<Self, Error> {
        check_consequents(&partition, &consequents)?;
        let mut m = SingletonModel {
            slopes: dense_kernels::try_filled(consequents.len() - 1, 0.0)?,
            partition,
            consequents,
        };
        m.update_slopes();
        Ok(m)
    }

    /// The antecedent partition.
    pub fn partition(&self) -> &Partition {
        &self.partition
    }

    /// The partition and the consequents, giving up the model.
    pub fn into_parts(self) -> (Partition, Vec<f64>) {
        (self.partition, self.consequents)
    }

    /// The consequents `d_1 … d_n`.
    pub fn consequents(&self) -> &[f64] {
        &self.consequents
    }

    /// Replaces the consequents in place (no allocation); on error the model
    /// is unchanged.
    pub fn set_consequents(&mut self, d: &[f64]) -> Result<(), Error> {
        check_consequents(&self.partition, d)?;
        self.consequents.copy_from_slice(d);
        self.update_slopes();
        Ok(())
    }

    /// `f(u) = Σ_j μ_j(u) d_j` (3.12), using the two active sets only.
    /// Exactly `d_j` at the core `c_j`, `d_1` / `d_n` beyond the outer cores.
    /// NaN gives NaN (documented, no panic); [`SingletonModel::try_eval`]
    /// rejects it instead. No allocation.
    #[inline]
    pub fn eval(&self, u: f64) -> f64 {
        let m = self.partition.membership(u);
        let d = &self.consequents[m.index..m.index + 2];
        m.weights[0] * d[0] + m.weights[1] * d[1]
    }

    /// The local slope `f'(u)`: piecewise constant,
    /// `(d_{i+1} − d_i) / (c_{i+1} − c_i)` on `[c_i, c_{i+1})`. At an inner
    /// core it is the slope of the segment on the right (the right
    /// derivative); at and beyond the last core, and before the first, it is
    /// the slope of the outer segment — not the 0 of the flat shoulders — so
    /// that a linearisation there still points the right way. NaN gives NaN.
    /// The value is the IEEE quotient, precomputed whenever the consequents
    /// change: ±inf only if a difference over a very narrow segment
    /// overflows.
    /// No allocation.
    #[inline]
    pub fn slope(&self, u: f64) -> f64 {
        if u.is_nan() {
            return f64::NAN;
        }
        self.slopes[self.partition.segment(u)]
    }

    /// [`SingletonModel::eval`] that rejects NaN with [`Error::NanInput`].
    ///
    /// ```
    /// use ts_fuzzy::{Error, Partition, SingletonModel};
    /// let m = SingletonModel::new(Partition::uniform(0.0, 1.0, 2).unwrap(), vec![1.0, 3.0]).unwrap();
    /// assert_eq!(m.try_eval(0.5), Ok(2.0));
    /// assert_eq!(m.try_eval(f64::NAN), Err(Error::NanInput { index: 0 }));
    /// assert!(m.eval(f64::NAN).is_nan());
    /// ```
    #[inline]
    pub fn try_eval(&self, u: f64) -> Result<f64, Error> {
        if u.is_nan() {
            return Err(Error::NanInput { index: 0 });
        }
        Ok(self.eval(u))
    }

    /// [`SingletonModel::slope`] that rejects NaN with [`Error::NanInput`].
    #[inline]
    pub fn try_slope(&self, u: f64) -> Result<f64, Error> {
        if u.is_nan() {
            return Err(Error::NanInput { index: 0 });
        }
        Ok(self.slope(u))
    }

    /// Whether `f` is increasing, decreasing or neither: the model is
    /// monotone exactly when its consequents are, as it interpolates them
    /// linearly. No allocation.
    ///
    /// ```
    /// use ts_fuzzy::{Direction, Monotonicity, Partition, SingletonModel};
    /// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
    /// let m = SingletonModel::new(p, vec![0.0, 2.0, 1.0]).unwrap();
    /// assert_eq!(m.monotonicity(), Monotonicity::NotMonotone);
    /// assert!(!m.is_monotone(Direction::Increasing, false));
    /// ```
    pub fn monotonicity(&self) -> Monotonicity {
        monotonicity(&self.consequents)
    }

    /// Whether the consequents are monotone in `direction` (`strict`: no ties).
    pub fn is_monotone(&self, direction: Direction, strict: bool) -> bool {
        self.monotonicity().is_monotone(direction, strict)
    }

    /// The model with the weighted least-squares closest monotone
    /// consequents (see [`crate::monotone_projection_into`]); `weights`
    /// default to 1. Allocates the new model.
    ///
    /// ```
    /// use ts_fuzzy::{Direction, Partition, SingletonModel};
    /// let p = Partition::uniform(0.0, 1.0, 4).unwrap();
    /// let m = SingletonModel::new(p, vec![0.0, 2.0, 1.0, 3.0]).unwrap();
    /// let z = m.monotone_projection(None, Direction::Increasing).unwrap();
    /// assert_eq!(z.consequents(), &[0.0, 1.5, 1.5, 3.0]);
    /// ```
    pub fn monotone_projection(
        &self,
        weights: Option<&[f64]>,
        direction: Direction,
    ) -> Result<SingletonModel, Error> {
        let mut projected = self.clone();
        let mut work = MonotoneWorkspace::new(self.consequents.len())?;
        projected.project_monotone_mut(weights, direction, &mut work)?;
        Ok(projected)
    }

    /// Replaces the consequents by their monotone projection, in place with
    /// the caller's workspace: no allocation (the per-sample form). On error
    /// the model is unchanged.
    pub fn project_monotone_mut(
        &mut self,
        weights: Option<&[f64]>,
        direction: Direction,
        work: &mut MonotoneWorkspace,
    ) -> Result<(), Error> {
        monotone_projection_mut(&mut self.consequents, weights, direction, work)?;
        self.update_slopes();
        Ok(())
    }

    fn update_slopes(&mut self) {
        let c = self.partition.cores();
        let d = &self.consequents;
        for (i, s) in self.slopes.iter_mut().enumerate() {
            *s = (d[i + 1] - d[i]) / (c[i + 1] - c[i]);
        }
    }

    /// The reachable range `[min_j d_j, max_j d_j]`: the image of `f` over the
    /// whole real line (piecewise linear with flat shoulders). No allocation.
    pub fn range(&self) -> (f64, f64) {
        self.consequents
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &d| {
                (lo.min(d), hi.max(d))
            })
    }
}

fn check_consequents(partition: &Partition, d: &[f64]) -> Result<(), Error> {
    if d.len() != partition.len() {
        return Err(Error::LengthMismatch {
            expected: partition.len(),
            found: d.len(),
        });
    }
    if let Some(index) = d.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { index });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(cores: &[f64], d: &[f64]) -> SingletonModel {
        SingletonModel::new(Partition::new(cores.to_vec()).unwrap(), d.to_vec()).unwrap()
    }

    #[test]
    fn hand_computed_values_and_slopes() {
        // Cores 0, 1, 3; consequents 2, 4, 0: slopes 2 on [0,1), -2 on [1,3).
        let m = model(&[0.0, 1.0, 3.0], &[2.0, 4.0, 0.0]);
        assert_eq!(m.eval(0.25), 2.5);
        assert_eq!(m.eval(2.0), 2.0);
        assert_eq!(m.eval(-7.0), 2.0);
        assert_eq!(m.eval(9.0), 0.0);
        assert_eq!(m.slope(0.5), 2.0);
        assert_eq!(m.slope(1.0), -2.0); // right side at an inner core
        assert_eq!(m.slope(0.0), 2.0);
        assert_eq!(m.slope(-1.0), 2.0); // outer segment beyond the first core
        assert_eq!(m.slope(3.0), -2.0);
        assert_eq!(m.slope(10.0), -2.0);
        assert_eq!(m.range(), (0.0, 4.0));
    }

    #[test]
    fn uniform_cores_are_exact_despite_rounding() {
        // With h = 0.1 on [-1, 1], (c_j - c_1) / h rounds below j for j = 1
        // and 2; every core must still evaluate to its own consequent and
        // take the slope on its right.
        let p = Partition::uniform(-1.0, 1.0, 21).unwrap();
        assert!(p.is_uniform());
        let d: Vec<f64> = (0..21).map(|j| (j * j) as f64).collect();
        let m = SingletonModel::new(p.clone(), d.clone()).unwrap();
        for (j, &c) in p.cores().iter().enumerate() {
            assert_eq!(m.eval(c), d[j], "core {j}");
            let right = j.min(19);
            assert_eq!(p.segment(c), right, "core {j}");
            let expected = (d[right + 1] - d[right]) / (p.cores()[right + 1] - p.cores()[right]);
            assert_eq!(m.slope(c), expected, "core {j}");
        }
        // Just left of a core the left segment holds.
        let below = f64::from_bits(p.cores()[15].to_bits() - 1);
        assert_eq!(p.segment(below), 14);
        // Hand-written cores that are uniform only up to rounding.
        let q = Partition::new(vec![0.0, 0.1, 0.2, 0.3]).unwrap();
        assert!(q.is_uniform());
        for (j, &c) in q.cores().iter().enumerate() {
            assert_eq!(q.segment(c), j.min(2));
        }
    }

    #[test]
    fn nan_is_nan_and_checked_api_errs() {
        let m = model(&[0.0, 1.0], &[0.0, 1.0]);
        assert!(m.eval(f64::NAN).is_nan());
        assert!(m.slope(f64::NAN).is_nan());
        assert_eq!(m.try_eval(f64::NAN), Err(Error::NanInput { index: 0 }));
        assert_eq!(m.try_slope(f64::NAN), Err(Error::NanInput { index: 0 }));
        assert_eq!(m.try_eval(f64::INFINITY), Ok(1.0));
        assert_eq!(m.try_eval(f64::NEG_INFINITY), Ok(0.0));
    }

    #[test]
    fn bad_consequents_are_rejected_and_leave_the_model() {
        let p = Partition::uniform(0.0, 1.0, 3).unwrap();
        assert_eq!(
            SingletonModel::new(p.clone(), vec![0.0, 1.0]),
            Err(Error::LengthMismatch {
                expected: 3,
                found: 2
            })
        );
        assert_eq!(
            SingletonModel::new(p.clone(), vec![0.0, 1.0, f64::INFINITY]),
            Err(Error::NonFinite { index: 2 })
        );
        let mut m = SingletonModel::new(p, vec![0.0, 1.0, 2.0]).unwrap();
        assert_eq!(
            m.set_consequents(&[0.0, f64::NAN, 1.0]),
            Err(Error::NonFinite { index: 1 })
        );
        assert_eq!(m.consequents(), &[0.0, 1.0, 2.0]);
    }

    #[test]
    fn projection_in_place_matches_projected_model() {
        let mut m = model(&[0.0, 1.0, 2.0, 4.0], &[3.0, 1.0, 2.0, 0.0]);
        assert_eq!(m.monotonicity(), Monotonicity::NotMonotone);
        let w = [1.0, 2.0, 1.0, 1.0];
        let z = m
            .monotone_projection(Some(&w), Direction::Decreasing)
            .unwrap();
        // 3 | 1 (w2), 2 pool to 4/3, then 0: 3, 4/3, 4/3, 0.
        assert_eq!(z.consequents()[0], 3.0);
        assert!((z.consequents()[1] - 4.0 / 3.0).abs() < 1e-15);
        assert_eq!(z.consequents()[1], z.consequents()[2]);
        assert_eq!(z.consequents()[3], 0.0);
        assert!(z.is_monotone(Direction::Decreasing, false));
        let mut work = MonotoneWorkspace::new(4).unwrap();
        m.project_monotone_mut(Some(&w), Direction::Decreasing, &mut work)
            .unwrap();
        assert_eq!(m, z);
    }
}
