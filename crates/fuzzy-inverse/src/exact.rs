//! The exact inverse of a singleton model (seed 4.10–4.13, Fig 4.10–4.11).

use ts_fuzzy::{
    knot_segment, monotone_projection_into, monotonicity, Direction, MonotoneWorkspace,
    Monotonicity, Partition, SingletonModel,
};

use crate::error::allocation;
use crate::Error;

/// Which monotone direction the inverse assumes for the forward model.
///
/// ```
/// use fuzzy_inverse::DirectionPolicy;
/// assert_eq!(DirectionPolicy::default(), DirectionPolicy::Auto);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DirectionPolicy {
    /// The direction of the consequents when they are monotone; otherwise
    /// the direction whose projection has the smaller weighted squared
    /// residual (ties and constant consequents: increasing). With
    /// identified consequents near the tie the choice can change between
    /// refreshes; when the actuator's direction is known, say so instead.
    #[default]
    Auto,
    /// Always non-decreasing (a known actuator direction).
    Increasing,
    /// Always non-increasing.
    Decreasing,
}

/// How the consequents of the last refresh were turned into an invertible
/// model.
///
/// ```
/// use fuzzy_inverse::{ExactInverse, InverseSettings, Shape};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let inv = ExactInverse::new(p, &[0.0, 1.0, 0.5], InverseSettings::default()).unwrap();
/// assert_eq!(inv.shape(), Shape::Projected);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Strictly monotone: the inverse is exact everywhere in range.
    Strict,
    /// Monotone with flat segments (or constant): exact, but a flat segment
    /// maps a whole interval of `u` to one `v` and the inverse picks one end.
    Flat,
    /// Not monotone in the chosen direction: the inverse is that of the
    /// weighted monotone projection of the consequents.
    Projected,
}

/// Settings of [`ExactInverse`]; every default is given beside its field.
///
/// ```
/// use fuzzy_inverse::InverseSettings;
/// let s = InverseSettings { min_gain_fraction: 0.05, ..InverseSettings::default() };
/// assert_eq!(s.min_gain_abs, 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseSettings {
    /// Direction of the forward model. Default [`DirectionPolicy::Auto`].
    pub direction: DirectionPolicy,
    /// Lower bound of the local gain `|K(u)|` as a fraction of the mean
    /// slope `(max p − min p) / (c_n − c_1)` of the inverted model, so that a
    /// flat segment never maps a rate limit to `Δv = 0` (which would freeze
    /// the virtual input). Must be in `[0, 1]`. Default `0.01`.
    pub min_gain_fraction: f64,
    /// Absolute lower bound of `|K(u)|`, for a model whose consequents are
    /// all equal. Must be finite and positive. Default `1e-9`.
    pub min_gain_abs: f64,
}

impl Default for InverseSettings {
    fn default() -> Self {
        InverseSettings {
            direction: DirectionPolicy::Auto,
            min_gain_fraction: 0.01,
            min_gain_abs: 1e-9,
        }
    }
}

impl InverseSettings {
    fn validate(&self) -> Result<(), Error> {
        if !(0.0..=1.0).contains(&self.min_gain_fraction) {
            return Err(Error::InvalidSetting {
                name: "min_gain_fraction",
            });
        }
        if !(self.min_gain_abs.is_finite() && self.min_gain_abs > 0.0) {
            return Err(Error::InvalidSetting {
                name: "min_gain_abs",
            });
        }
        Ok(())
    }
}

/// One inversion: the plant input and whether `v` lay outside the reachable
/// range `[min p, max p]` and was clipped to the extreme core.
///
/// ```
/// use fuzzy_inverse::Inversion;
/// let r = Inversion { u: 1.0, clipped: true };
/// assert!(r.clipped);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inversion {
    /// The input `u` found.
    pub u: f64,
    /// Whether the target was outside the reachable range and `u` is the
    /// nearest end.
    pub clipped: bool,
}

/// The exact inverse `u = f⁻¹(v)` of a 0th-order TS model
/// `f(u) = Σ_j μ_j(u) d_j` (3.12) on the cores `c_1 < … < c_n`.
///
/// The inverse rules (4.13) are *if `v` is `Ã_j` then `u = c_j`*, where the
/// triangular sets `Ã_j` of Fig 4.10 have their cores at the consequents
/// `p_j` (the consequents `d_j` themselves when monotone, their monotone
/// projection otherwise). In the segment `p_i ≤ v ≤ p_{i+1}`
///
/// `u = c_i + (c_{i+1} − c_i) (v − p_i) / (p_{i+1} − p_i)`,
///
/// so `f(f⁻¹(v)) = v` on `[min p, max p]`. Outside, `v` is clipped to the
/// extreme core, the input whose output is nearest to `v` (the minimal-error
/// action of section 4.6.1.2.1), and [`Inversion::clipped`] says so.
///
/// Flat segments (`p_i = p_{i+1}`) are never divided by: a `v` on a plateau
/// returns the plateau's end at the larger knot index in increasing-`v`
/// order — the largest such `u` for an increasing model, the smallest for a
/// decreasing one (see [`ExactInverse::invert_nearest`] for a choice by the
/// previous input).
///
/// [`ExactInverse::update`] rebuilds everything in place from new
/// consequents without allocating, so the controller refreshes it every
/// sample from the identified `d`.
///
/// ```
/// use fuzzy_inverse::{ExactInverse, InverseSettings};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let mut inv = ExactInverse::new(p, &[0.0, 1.0, 4.0], InverseSettings::default()).unwrap();
/// let r = inv.invert(2.5).unwrap();
/// assert!((r.u - 0.75).abs() < 1e-12 && !r.clipped);
/// assert_eq!(inv.invert(9.0).unwrap().u, 1.0); // clipped to the last core
/// inv.update(&[4.0, 1.0, 0.0]).unwrap(); // decreasing, rebuilt in place
/// assert!((inv.invert(2.5).unwrap().u - 0.25).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ExactInverse {
    settings: InverseSettings,
    partition: Partition,
    /// The consequents `d_j` of the last refresh, in core order.
    d: Vec<f64>,
    /// The inverted consequents `p_j` (monotone), in core order.
    p: Vec<f64>,
    /// The other direction's projection, only used by the `Auto` choice.
    p_alt: Vec<f64>,
    work: MonotoneWorkspace,
    /// Knots `(v_knots[k], u_knots[k])` with `v_knots` non-decreasing.
    v_knots: Vec<f64>,
    u_knots: Vec<f64>,
    /// Knot segment `k` as one record (one bounds check, one cache line
    /// per inversion): `(v_knots[k], u_knots[k], du/dv)`, `du/dv = 0` on a
    /// flat segment.
    segments: Vec<KnotSegment>,
    /// The interior knots `v_1 … v_{n−2}` padded with `+∞` to
    /// `SMALL_INTERIOR` entries, when they fit: the segment is then a count
    /// over a fixed length (unrolled, no loop, no jump).
    small_interior: [f64; SMALL_INTERIOR],
    /// The floored local gain `dv/du` of core segment `i`.
    gain: Vec<f64>,
    direction: Direction,
    shape: Shape,
}

impl ExactInverse {
    /// The inverse of the model with `consequents` on `partition`; fails on
    /// a length mismatch, non-finite consequents or invalid settings.
    pub fn new(
        partition: Partition,
        consequents: &[f64],
        settings: InverseSettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        let n = partition.len();
        let mut inv = ExactInverse {
            settings,
            partition,
            d: dense_kernels::try_filled(n, 0.0)?,
            p: dense_kernels::try_filled(n, 0.0)?,
            p_alt: dense_kernels::try_filled(n, 0.0)?,
            work: MonotoneWorkspace::new(n).map_err(allocation)?,
            v_knots: dense_kernels::try_filled(n, 0.0)?,
            u_knots: dense_kernels::try_filled(n, 0.0)?,
            segments: dense_kernels::try_filled(
                n - 1,
                KnotSegment {
                    v: 0.0,
                    u: 0.0,
                    du_dv: 0.0,
                },
            )?,
            small_interior: [f64::INFINITY; SMALL_INTERIOR],
            gain: dense_kernels::try_filled(n - 1, 0.0)?,
            direction: Direction::Increasing,
            shape: Shape::Strict,
        };
        inv.update(consequents)?;
        Ok(inv)
    }

    /// The inverse of a forward model.
    pub fn from_model(model: &SingletonModel, settings: InverseSettings) -> Result<Self, Error> {
        let partition = model.partition().try_clone().map_err(allocation)?;
        ExactInverse::new(partition, model.consequents(), settings)
    }

    /// Rebuilds the inverse in place from new consequents (unit weights for
    /// the projection). No allocation, `O(n)` work; on error nothing changes.
    pub fn update(&mut self, consequents: &[f64]) -> Result<Shape, Error> {
        self.update_weighted(consequents, None)
    }

    /// [`update`](Self::update) with weights `w_j > 0` for the monotone
    /// projection `min_p Σ_j w_j (p_j − d_j)²` (for example the identifier's
    /// confidence in each consequent).
    pub fn update_weighted(
        &mut self,
        consequents: &[f64],
        weights: Option<&[f64]>,
    ) -> Result<Shape, Error> {
        let n = self.partition.len();
        check_values(consequents, n)?;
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
        // Everything below is infallible: validated input, sized buffers.
        self.d.copy_from_slice(consequents);
        let (direction, shape) = self.choose_shape(weights);
        self.direction = direction;
        self.shape = shape;
        self.rebuild_knots();
        Ok(shape)
    }

    fn choose_shape(&mut self, weights: Option<&[f64]>) -> (Direction, Shape) {
        let m = monotonicity(&self.d);
        let wanted = match self.settings.direction {
            DirectionPolicy::Increasing => Some(Direction::Increasing),
            DirectionPolicy::Decreasing => Some(Direction::Decreasing),
            DirectionPolicy::Auto => match m {
                Monotonicity::StrictlyIncreasing
                | Monotonicity::Increasing
                | Monotonicity::Constant => Some(Direction::Increasing),
                Monotonicity::StrictlyDecreasing | Monotonicity::Decreasing => {
                    Some(Direction::Decreasing)
                }
                Monotonicity::NotMonotone => None,
            },
        };
        if let Some(dir) = wanted {
            if m.is_monotone(dir, true) {
                self.p.copy_from_slice(&self.d);
                return (dir, Shape::Strict);
            }
            if m.is_monotone(dir, false) {
                self.p.copy_from_slice(&self.d);
                return (dir, Shape::Flat);
            }
            self.project(dir, weights);
            return (dir, Shape::Projected);
        }
        self.project(Direction::Increasing, weights);
        core::mem::swap(&mut self.p, &mut self.p_alt);
        self.project(Direction::Decreasing, weights);
        let r_dec = residual(&self.p, &self.d, weights);
        let r_inc = residual(&self.p_alt, &self.d, weights);
        if r_inc <= r_dec {
            core::mem::swap(&mut self.p, &mut self.p_alt);
            (Direction::Increasing, Shape::Projected)
        } else {
            (Direction::Decreasing, Shape::Projected)
        }
    }

    fn project(&mut self, dir: Direction, weights: Option<&[f64]>) {
        // Arguments were validated by the caller and the buffers are sized
        // for this partition, so the projection cannot fail.
        let done = monotone_projection_into(&self.d, weights, dir, &mut self.p, &mut self.work);
        debug_assert!(done.is_ok());
    }

    fn rebuild_knots(&mut self) {
        let n = self.p.len();
        let c = self.partition.cores();
        for k in 0..n {
            let j = match self.direction {
                Direction::Increasing => k,
                Direction::Decreasing => n - 1 - k,
            };
            self.v_knots[k] = self.p[j];
            self.u_knots[k] = c[j];
        }
        for k in 0..n - 1 {
            let (v, u) = (self.v_knots[k], self.u_knots[k]);
            let dv = self.v_knots[k + 1] - v;
            self.segments[k] = KnotSegment {
                v,
                u,
                du_dv: if dv > 0.0 {
                    (self.u_knots[k + 1] - u) / dv
                } else {
                    0.0
                },
            };
        }
        if n - 2 <= SMALL_INTERIOR {
            self.small_interior[..n - 2].copy_from_slice(&self.v_knots[1..n - 1]);
        }
        let (lo, hi) = (self.v_knots[0], self.v_knots[n - 1]);
        let mean = (hi - lo) / (c[n - 1] - c[0]);
        let floor = (self.settings.min_gain_fraction * mean).max(self.settings.min_gain_abs);
        let sign = match self.direction {
            Direction::Increasing => 1.0,
            Direction::Decreasing => -1.0,
        };
        for i in 0..n - 1 {
            let k = (self.p[i + 1] - self.p[i]) / (c[i + 1] - c[i]);
            self.gain[i] = sign * (sign * k).max(floor);
        }
    }

    /// `u = f⁻¹(v)` (4.10–4.13) by the default policy: the exact inverse of
    /// the (projected) monotone model, clipped to the extreme core outside
    /// `[min p, max p]`. No allocation, `O(log n)`.
    ///
    /// Errors: [`Error::NonFiniteInput`] for a NaN or infinite `v`.
    #[inline]
    pub fn invert(&self, v: f64) -> Result<Inversion, Error> {
        if !v.is_finite() {
            return Err(Error::NonFiniteInput);
        }
        let (vk, uk) = (&self.v_knots[..], &self.u_knots[..]);
        let last = vk.len() - 1;
        if v < vk[0] {
            return Ok(Inversion {
                u: uk[0],
                clipped: true,
            });
        }
        if v >= vk[last] {
            return Ok(Inversion {
                u: uk[last],
                clipped: v > vk[last],
            });
        }
        let s = self.segments[self.knot_segment(v)];
        Ok(Inversion {
            u: s.u + s.du_dv * (v - s.v),
            clipped: false,
        })
    }

    /// The knot segment `k` with `v_k ≤ v < v_{k+1}` for
    /// `v_0 ≤ v < v_{n−1}`: the number of interior knots at or below `v`, so
    /// on a plateau the upper end.
    #[inline(always)]
    fn knot_segment(&self, v: f64) -> usize {
        if self.v_knots.len() - 2 <= SMALL_INTERIOR {
            // +∞ padding never counts (v is finite).
            self.small_interior
                .iter()
                .map(|&x| usize::from(x <= v))
                .sum()
        } else {
            knot_segment(&self.v_knots, v)
        }
    }

    /// The antecedent memberships of `v` in the inverse's sets `Ã_j`
    /// (Fig 4.10): two core indices `j` and their weights (summing to 1).
    /// Outside the range the extreme set has membership 1. `v` must be finite.
    #[inline]
    pub(crate) fn antecedent(&self, v: f64) -> ([usize; 2], [f64; 2]) {
        let vk = &self.v_knots[..];
        let last = vk.len() - 1;
        let k_to_j = |k: usize| match self.direction {
            Direction::Increasing => k,
            Direction::Decreasing => last - k,
        };
        if v < vk[0] {
            return ([k_to_j(0); 2], [1.0, 0.0]);
        }
        if v >= vk[last] {
            return ([k_to_j(last); 2], [1.0, 0.0]);
        }
        let k = self.knot_segment(v);
        let t = (v - vk[k]) / (vk[k + 1] - vk[k]);
        ([k_to_j(k), k_to_j(k + 1)], [1.0 - t, t])
    }

    /// The inverted (monotone) forward model `f(u) = Σ_j μ_j(u) p_j`, the
    /// map that [`invert`](Self::invert) inverts exactly.
    pub fn forward(&self, u: f64) -> Result<f64, Error> {
        if !u.is_finite() {
            return Err(Error::NonFiniteInput);
        }
        let m = self.partition.membership(u);
        Ok(m.weights[0] * self.p[m.index] + m.weights[1] * self.p[m.index + 1])
    }

    /// The reachable range `[min p, max p]`; `v` outside it is clipped.
    pub fn range(&self) -> (f64, f64) {
        (self.v_knots[0], self.v_knots[self.v_knots.len() - 1])
    }

    /// The direction of the inverted model.
    pub fn direction(&self) -> Direction {
        self.direction
    }

    /// How the last refresh made the consequents invertible.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The consequents `d_j` of the last refresh.
    pub fn consequents(&self) -> &[f64] {
        &self.d
    }

    /// The inverted consequents `p_j` (`= d_j` unless [`Shape::Projected`]).
    pub fn inverted_consequents(&self) -> &[f64] {
        &self.p
    }

    /// The forward partition (cores `c_j`, the inverse's consequents).
    pub fn partition(&self) -> &Partition {
        &self.partition
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &InverseSettings {
        &self.settings
    }

    pub(crate) fn d_p_and_cores(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.d, &self.p, self.partition.cores())
    }

    pub(crate) fn gain_of_segment(&self, i: usize) -> f64 {
        self.gain[i]
    }
}

/// Up to this many interior knots (10 sets) the segment search counts over
/// a fixed-length copy of them.
const SMALL_INTERIOR: usize = 8;

/// One knot segment of the inverse: `u = u + du_dv (v' − v)` on it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct KnotSegment {
    v: f64,
    u: f64,
    du_dv: f64,
}

fn check_values(values: &[f64], n: usize) -> Result<(), Error> {
    if values.len() != n {
        return Err(Error::LengthMismatch {
            expected: n,
            found: values.len(),
        });
    }
    match values.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFiniteConsequent { index }),
        None => Ok(()),
    }
}

fn residual(p: &[f64], d: &[f64], weights: Option<&[f64]>) -> f64 {
    p.iter()
        .zip(d)
        .enumerate()
        .map(|(j, (a, b))| weights.map_or(1.0, |w| w[j]) * (a - b) * (a - b))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inv(d: &[f64]) -> ExactInverse {
        let p = Partition::uniform(0.0, 1.0, d.len()).unwrap();
        ExactInverse::new(p, d, InverseSettings::default()).unwrap()
    }

    #[test]
    fn hand_solved_increasing_and_decreasing() {
        let a = inv(&[0.0, 1.0, 4.0]);
        assert_eq!(a.invert(1.0).unwrap().u, 0.5);
        assert_eq!(
            a.invert(0.0).unwrap(),
            Inversion {
                u: 0.0,
                clipped: false
            }
        );
        assert_eq!(
            a.invert(4.0).unwrap(),
            Inversion {
                u: 1.0,
                clipped: false
            }
        );
        assert_eq!(
            a.invert(-1.0).unwrap(),
            Inversion {
                u: 0.0,
                clipped: true
            }
        );
        let b = inv(&[4.0, 1.0, 0.0]);
        assert_eq!(b.direction(), Direction::Decreasing);
        assert_eq!(b.invert(1.0).unwrap().u, 0.5);
        assert_eq!(
            b.invert(5.0).unwrap(),
            Inversion {
                u: 0.0,
                clipped: true
            }
        );
        assert_eq!(
            b.invert(-5.0).unwrap(),
            Inversion {
                u: 1.0,
                clipped: true
            }
        );
        assert!((b.invert(3.0).unwrap().u - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn plateaus_pick_the_upper_knot_and_never_divide_by_zero() {
        let a = inv(&[0.0, 1.0, 1.0, 2.0, 2.0]);
        assert_eq!(a.shape(), Shape::Flat);
        assert_eq!(a.invert(1.0).unwrap().u, 0.5);
        assert_eq!(a.invert(2.0).unwrap().u, 1.0);
        let flat = inv(&[3.0, 3.0, 3.0]);
        assert_eq!(
            flat.invert(3.0).unwrap(),
            Inversion {
                u: 1.0,
                clipped: false
            }
        );
        assert_eq!(
            flat.invert(2.0).unwrap(),
            Inversion {
                u: 0.0,
                clipped: true
            }
        );
        let b = inv(&[2.0, 2.0, 1.0]);
        assert_eq!(b.direction(), Direction::Decreasing);
        // Decreasing: knots reversed, the plateau's upper knot is core 0.
        assert_eq!(b.invert(2.0).unwrap().u, 0.0);
        assert!((b.invert(1.5).unwrap().u - 0.75).abs() < 1e-15);
    }

    /// Both segment searches (a fixed-length count up to 10 sets, the
    /// general search beyond) against a scan of the knots.
    #[test]
    fn segment_searches_agree_with_a_scan() {
        for n in [2, 3, 6, 10, 11, 13, 30] {
            // Plateaus every third knot: d = 0, 1, 1, 2, 3, 3, 4, ...
            let d: Vec<f64> = (0..n).map(|j| (j - j / 3) as f64).collect();
            let a = inv(&d);
            let c = a.partition().cores();
            for k in 0..=(8 * n) {
                let v = k as f64 / 8.0 - 0.5;
                let r = a.invert(v).unwrap();
                let top = d[n - 1];
                let want = if v < 0.0 {
                    c[0]
                } else if v >= top {
                    c[n - 1]
                } else {
                    // The last knot segment [d_j, d_j+1) holding v.
                    let j = (0..n - 1).rev().find(|&j| d[j] <= v).unwrap();
                    c[j] + (c[j + 1] - c[j]) * (v - d[j]) / (d[j + 1] - d[j])
                };
                assert!(
                    (r.u - want).abs() < 1e-12,
                    "n = {n}, v = {v}: {r:?} vs {want}"
                );
                assert_eq!(r.clipped, !(0.0..=top).contains(&v));
            }
        }
    }

    #[test]
    fn non_monotone_inverts_the_projection() {
        // Seed system A's identified consequents (chapter 5).
        let d = [0.358, 0.7050, 0.7003, 1.3024, 1.0936, 1.2436];
        let a = inv(&d);
        assert_eq!(a.shape(), Shape::Projected);
        assert_eq!(a.direction(), Direction::Increasing);
        // Pooled by hand: (0.7050 + 0.7003)/2 and (1.3024 + 1.0936)/2.
        let p = a.inverted_consequents();
        let want = [0.358, 0.70265, 0.70265, 1.198, 1.198, 1.2436];
        for (x, w) in p.iter().zip(want) {
            assert!((x - w).abs() < 1e-15, "{p:?}");
        }
        for k in 0..=100 {
            let v = 0.3 + k as f64 * 0.01;
            let r = a.invert(v).unwrap();
            assert!((0.0..=1.0).contains(&r.u));
            if !r.clipped {
                assert!((a.forward(r.u).unwrap() - v).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn weights_steer_the_projection() {
        let mut a = inv(&[0.0, 1.0, 2.0]);
        // [1, 3, 2] pooled with weights 3 and 1 on the last two: 2.75.
        a.update_weighted(&[1.0, 3.0, 2.0], Some(&[1.0, 3.0, 1.0]))
            .unwrap();
        assert_eq!(a.inverted_consequents(), &[1.0, 2.75, 2.75]);
        a.update(&[1.0, 3.0, 2.0]).unwrap();
        assert_eq!(a.inverted_consequents(), &[1.0, 2.5, 2.5]);
    }

    #[test]
    fn errors_leave_the_inverse_unchanged() {
        let mut a = inv(&[0.0, 1.0, 4.0]);
        let before = a.clone();
        assert_eq!(
            a.update(&[0.0, 1.0]),
            Err(Error::LengthMismatch {
                expected: 3,
                found: 2
            })
        );
        assert_eq!(
            a.update(&[0.0, f64::NAN, 1.0]),
            Err(Error::NonFiniteConsequent { index: 1 })
        );
        assert_eq!(
            a.update_weighted(&[0.0, 2.0, 1.0], Some(&[1.0, 0.0, 1.0])),
            Err(Error::BadWeight { index: 1 })
        );
        assert_eq!(a.invert(f64::NAN), Err(Error::NonFiniteInput));
        assert_eq!(a.v_knots, before.v_knots);
        assert_eq!(a.d, before.d);
        let p = Partition::uniform(0.0, 1.0, 3).unwrap();
        let bad = InverseSettings {
            min_gain_abs: 0.0,
            ..Default::default()
        };
        assert_eq!(
            ExactInverse::new(p, &[0.0, 1.0, 2.0], bad).unwrap_err(),
            Error::InvalidSetting {
                name: "min_gain_abs"
            }
        );
    }
}
