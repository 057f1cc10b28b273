use crate::{Error, Partition};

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
pub struct SingletonModel {
    partition: Partition,
    consequents: Vec<f64>,
}

impl SingletonModel {
    /// Builds the model; one finite consequent per fuzzy set.
    pub fn new(partition: Partition, consequents: Vec<f64>) -> Result<Self, Error> {
        check_consequents(&partition, &consequents)?;
        Ok(SingletonModel {
            partition,
            consequents,
        })
    }

    pub fn partition(&self) -> &Partition {
        &self.partition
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
        Ok(())
    }

    /// `f(u)` (3.12). NaN gives NaN.
    #[inline]
    pub fn eval(&self, u: f64) -> f64 {
        let m = self.partition.membership(u);
        m.weights[0] * self.consequents[m.index] + m.weights[1] * self.consequents[m.index + 1]
    }

    /// The local slope `f'(u)`: piecewise constant, the slope of the segment
    /// to the right of `u` at a core (the right derivative), and the slope of
    /// the outer segment beyond the outer cores — not 0 — so that a linearisation
    /// there still points the right way. NaN gives NaN.
    #[inline]
    pub fn slope(&self, u: f64) -> f64 {
        if u.is_nan() {
            return f64::NAN;
        }
        let c = self.partition.cores();
        let i = self.partition.segment(u);
        (self.consequents[i + 1] - self.consequents[i]) / (c[i + 1] - c[i])
    }

    /// The reachable range `[min_j d_j, max_j d_j]`.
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
