//! Monotonicity of consequent sequences and the weighted isotonic projection.
//!
//! A singleton model (3.12) is monotone exactly when its consequents are,
//! since it interpolates them linearly; the exact inverse (4.10–4.13) needs
//! that. Identified consequents often are not (the seed's chapter 5 values),
//! so [`monotone_projection_into`] returns the closest monotone sequence in
//! the weighted least-squares sense,
//! `min_z Σ_j w_j (z_j − d_j)²` subject to `z_1 ≤ … ≤ z_n` (or `≥`),
//! by pool-adjacent-violators: `O(n)` work, no allocation.

use crate::Error;

/// Which way a sequence is meant to go.
///
/// ```
/// use ts_fuzzy::{monotone_projection, Direction};
/// let z = monotone_projection(&[3.0, 1.0, 2.0], None, Direction::Decreasing).unwrap();
/// assert_eq!(z, vec![3.0, 1.5, 1.5]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Direction {
    /// Non-decreasing: `z_1 ≤ z_2 ≤ … ≤ z_n`.
    Increasing,
    /// Non-increasing: `z_1 ≥ z_2 ≥ … ≥ z_n`.
    Decreasing,
}

/// The monotonicity of a sequence (of consequents).
///
/// ```
/// use ts_fuzzy::{monotonicity, Direction, Monotonicity};
/// assert_eq!(monotonicity(&[0.0, 1.0, 1.0]), Monotonicity::Increasing);
/// assert!(monotonicity(&[2.0, 1.0]).is_monotone(Direction::Decreasing, true));
/// assert_eq!(monotonicity(&[0.0, 1.0, 0.5]), Monotonicity::NotMonotone);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Monotonicity {
    /// All values equal (monotone both ways, strictly neither).
    Constant,
    /// `z_j < z_{j+1}` for every `j`.
    StrictlyIncreasing,
    /// `z_j ≤ z_{j+1}` with at least one tie and one rise.
    Increasing,
    /// `z_j > z_{j+1}` for every `j`.
    StrictlyDecreasing,
    /// `z_j ≥ z_{j+1}` with at least one tie and one fall.
    Decreasing,
    /// Rises and falls (or contains NaN).
    NotMonotone,
}

impl Monotonicity {
    /// Whether the sequence is monotone in `direction`; `strict` asks for
    /// no ties (what an exact inverse needs).
    pub fn is_monotone(self, direction: Direction, strict: bool) -> bool {
        use Monotonicity::*;
        match (direction, strict) {
            (Direction::Increasing, true) => self == StrictlyIncreasing,
            (Direction::Increasing, false) => {
                matches!(self, StrictlyIncreasing | Increasing | Constant)
            }
            (Direction::Decreasing, true) => self == StrictlyDecreasing,
            (Direction::Decreasing, false) => {
                matches!(self, StrictlyDecreasing | Decreasing | Constant)
            }
        }
    }
}

/// Classifies `values` (a sequence of fewer than two values is `Constant`).
/// No allocation.
pub fn monotonicity(values: &[f64]) -> Monotonicity {
    let (mut rise, mut fall, mut tie) = (false, false, false);
    for w in values.windows(2) {
        if w[1] > w[0] {
            rise = true;
        } else if w[1] < w[0] {
            fall = true;
        } else if w[1] == w[0] {
            tie = true;
        } else {
            return Monotonicity::NotMonotone; // NaN
        }
    }
    match (rise, fall, tie) {
        (true, true, _) => Monotonicity::NotMonotone,
        (true, false, false) => Monotonicity::StrictlyIncreasing,
        (true, false, true) => Monotonicity::Increasing,
        (false, true, false) => Monotonicity::StrictlyDecreasing,
        (false, true, true) => Monotonicity::Decreasing,
        (false, false, _) => Monotonicity::Constant,
    }
}

/// Scratch for [`monotone_projection_into`]: the weight and the last index
/// of every pooled block. Allocated once for sequences up to `capacity`.
///
/// ```
/// use ts_fuzzy::{monotone_projection_into, Direction, MonotoneWorkspace};
/// let mut work = MonotoneWorkspace::new(4).unwrap();
/// let mut z = [0.0; 4];
/// monotone_projection_into(&[1.0, 3.0, 2.0, 4.0], None, Direction::Increasing, &mut z, &mut work)
///     .unwrap();
/// assert_eq!(z, [1.0, 2.5, 2.5, 4.0]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MonotoneWorkspace {
    block_weight: Vec<f64>,
    block_end: Vec<usize>,
}

impl MonotoneWorkspace {
    /// Workspace for sequences of at most `capacity` values;
    /// [`Error::OutOfMemory`] when it cannot be allocated.
    pub fn new(capacity: usize) -> Result<Self, Error> {
        Ok(MonotoneWorkspace {
            block_weight: dense_kernels::try_filled(capacity, 0.0)?,
            block_end: dense_kernels::try_filled(capacity, 0)?,
        })
    }

    /// The longest sequence this workspace can project.
    pub fn capacity(&self) -> usize {
        self.block_end.len()
    }
}

/// Weighted least-squares projection of `values` onto the monotone
/// sequences of `direction`, written into `out`:
///
/// `out = argmin_z Σ_j w_j (z_j − values_j)²`, `z` monotone (non-strict),
///
/// with `w_j = weights[j]` (all 1 when `None`). Pool-adjacent-violators:
/// each block of pooled values takes its weighted mean; at most `n − 1`
/// merges, no allocation. The result is unique; it has ties wherever values
/// were pooled, so an exact inverse still has to treat flat segments.
///
/// Errors (and `out` untouched): a length mismatch (`out`, `weights`,
/// workspace capacity), non-finite `values[j]` ([`Error::NonFinite`]),
/// a weight that is not finite and positive ([`Error::BadWeight`]).
pub fn monotone_projection_into(
    values: &[f64],
    weights: Option<&[f64]>,
    direction: Direction,
    out: &mut [f64],
    work: &mut MonotoneWorkspace,
) -> Result<(), Error> {
    check_projection_args(values, weights, out.len(), work.capacity())?;
    out.copy_from_slice(values);
    pool_adjacent_violators(out, weights, direction, work);
    Ok(())
}

/// [`monotone_projection_into`] in place: `values` is replaced by its
/// projection (unchanged on error). No allocation.
///
/// ```
/// use ts_fuzzy::{monotone_projection_mut, Direction, MonotoneWorkspace};
/// let mut d = [0.0, 2.0, 1.0, 3.0];
/// let mut work = MonotoneWorkspace::new(d.len()).unwrap();
/// monotone_projection_mut(&mut d, Some(&[1.0, 1.0, 3.0, 1.0]), Direction::Increasing, &mut work)
///     .unwrap();
/// assert_eq!(d, [0.0, 1.25, 1.25, 3.0]);
/// ```
pub fn monotone_projection_mut(
    values: &mut [f64],
    weights: Option<&[f64]>,
    direction: Direction,
    work: &mut MonotoneWorkspace,
) -> Result<(), Error> {
    check_projection_args(values, weights, values.len(), work.capacity())?;
    pool_adjacent_violators(values, weights, direction, work);
    Ok(())
}

/// PAVA on validated arguments, in place on `y`.
fn pool_adjacent_violators(
    y: &mut [f64],
    weights: Option<&[f64]>,
    direction: Direction,
    work: &mut MonotoneWorkspace,
) {
    // Decreasing is the increasing problem of the negated sequence.
    let s = match direction {
        Direction::Increasing => 1.0,
        Direction::Decreasing => -1.0,
    };
    let (bw, be) = (&mut work.block_weight, &mut work.block_end);
    // Block b (0-based) keeps its mean in y[b]; b <= i, so no value still to
    // be read is overwritten.
    let mut nb = 0;
    for i in 0..y.len() {
        let mut mean = s * y[i];
        let mut wt = weights.map_or(1.0, |w| w[i]);
        while nb > 0 && y[nb - 1] > mean {
            nb -= 1;
            let pooled = wt + bw[nb];
            // The weighted mean as an update of the block's mean: no w·d
            // products that could overflow for large values.
            mean = y[nb] + (mean - y[nb]) * (wt / pooled);
            wt = pooled;
        }
        y[nb] = mean;
        bw[nb] = wt;
        be[nb] = i;
        nb += 1;
    }
    // Expand from the last block, whose range lies right of every stored mean.
    for b in (0..nb).rev() {
        let start = if b == 0 { 0 } else { be[b - 1] + 1 };
        let mean = s * y[b];
        y[start..=be[b]].fill(mean);
    }
}

/// [`monotone_projection_into`] into a new vector (allocates).
pub fn monotone_projection(
    values: &[f64],
    weights: Option<&[f64]>,
    direction: Direction,
) -> Result<Vec<f64>, Error> {
    let mut out = vec![0.0; values.len()];
    let mut work = MonotoneWorkspace::new(values.len())?;
    monotone_projection_into(values, weights, direction, &mut out, &mut work)?;
    Ok(out)
}

fn check_projection_args(
    values: &[f64],
    weights: Option<&[f64]>,
    out_len: usize,
    capacity: usize,
) -> Result<(), Error> {
    let n = values.len();
    if out_len != n {
        return Err(Error::LengthMismatch {
            expected: n,
            found: out_len,
        });
    }
    if capacity < n {
        return Err(Error::LengthMismatch {
            expected: n,
            found: capacity,
        });
    }
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite { index });
    }
    if let Some(w) = weights {
        if w.len() != n {
            return Err(Error::LengthMismatch {
                expected: n,
                found: w.len(),
            });
        }
        if let Some(index) = w.iter().position(|&x| !(x.is_finite() && x > 0.0)) {
            return Err(Error::BadWeight { index });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_weighted_pooling() {
        // values 1, 3, 2 with weights 1, 1, 3: the violators 3, 2 pool to
        // (3 + 6) / 4 = 2.25, which is above 1, so the result is 1, 2.25, 2.25.
        let z = monotone_projection(
            &[1.0, 3.0, 2.0],
            Some(&[1.0, 1.0, 3.0]),
            Direction::Increasing,
        )
        .unwrap();
        assert_eq!(z, vec![1.0, 2.25, 2.25]);
        // 4, 0, 1, 2 unit weights: 4, 0 pool to 2, then 1 joins (5/3), and
        // 2 is above 5/3 and stays.
        let z = monotone_projection(&[4.0, 0.0, 1.0, 2.0], None, Direction::Increasing).unwrap();
        assert!(z[..3].iter().all(|&v| (v - 5.0 / 3.0).abs() < 1e-15));
        assert_eq!(z[3], 2.0);
        // Decreasing: 0, 2, 1 → pool 0, 2 → 1, 1, 1.
        let z = monotone_projection(&[0.0, 2.0, 1.0], None, Direction::Decreasing).unwrap();
        assert_eq!(z, vec![1.0, 1.0, 1.0]);
    }

    #[test]
    fn monotone_input_is_returned_unchanged() {
        let d = [0.0, 0.5, 0.5, 2.0];
        assert_eq!(
            monotone_projection(&d, None, Direction::Increasing).unwrap(),
            d
        );
    }

    #[test]
    fn bad_arguments_name_the_index() {
        let d = [0.0, f64::NAN, 1.0];
        assert_eq!(
            monotone_projection(&d, None, Direction::Increasing),
            Err(Error::NonFinite { index: 1 })
        );
        assert_eq!(
            monotone_projection(&[0.0, 1.0], Some(&[1.0, 0.0]), Direction::Increasing),
            Err(Error::BadWeight { index: 1 })
        );
        assert_eq!(
            monotone_projection(&[0.0, 1.0], Some(&[1.0]), Direction::Increasing),
            Err(Error::LengthMismatch {
                expected: 2,
                found: 1
            })
        );
        let mut work = MonotoneWorkspace::new(1).unwrap();
        let mut out = [7.0; 2];
        assert_eq!(
            monotone_projection_into(
                &[0.0, 1.0],
                None,
                Direction::Increasing,
                &mut out,
                &mut work
            ),
            Err(Error::LengthMismatch {
                expected: 2,
                found: 1
            })
        );
        assert_eq!(out, [7.0; 2]);
    }

    #[test]
    fn classification() {
        use Monotonicity::*;
        assert_eq!(monotonicity(&[]), Constant);
        assert_eq!(monotonicity(&[1.0]), Constant);
        assert_eq!(monotonicity(&[1.0, 1.0]), Constant);
        assert_eq!(monotonicity(&[1.0, 2.0, 3.0]), StrictlyIncreasing);
        assert_eq!(monotonicity(&[1.0, 1.0, 3.0]), Increasing);
        assert_eq!(monotonicity(&[3.0, 2.0, 1.0]), StrictlyDecreasing);
        assert_eq!(monotonicity(&[3.0, 3.0, 1.0]), Decreasing);
        assert_eq!(monotonicity(&[1.0, 3.0, 2.0]), NotMonotone);
        assert_eq!(monotonicity(&[1.0, f64::NAN]), NotMonotone);
        assert!(Constant.is_monotone(Direction::Increasing, false));
        assert!(!Constant.is_monotone(Direction::Increasing, true));
        assert!(!Increasing.is_monotone(Direction::Decreasing, false));
        assert!(Decreasing.is_monotone(Direction::Decreasing, false));
        assert!(!Decreasing.is_monotone(Direction::Decreasing, true));
    }
}
